# SPDX-License-Identifier: MIT
# Equivalence of the benchmark baselines (benchmarks/baselines: hand-written and naive full
# tick) with poise::LateralSteppingController<double>::update on the recorded Box2D balance
# trace and a seeded synthetic sequence: executable poise_baselines_test, CTest
# baselines_equivalence (label benchmark).
if(NOT TARGET doctest::doctest)
  find_package(doctest REQUIRED)
endif()
if(NOT TARGET poise_sim)
  add_subdirectory(${PROJECT_SOURCE_DIR}/examples/sim ${CMAKE_BINARY_DIR}/sim_for_baselines)
endif()

add_executable(poise_baselines_test
  test_baselines.cpp
  ${PROJECT_SOURCE_DIR}/benchmarks/src/bench_inputs.cpp)
target_include_directories(poise_baselines_test PRIVATE ${PROJECT_SOURCE_DIR}/benchmarks)
target_link_libraries(poise_baselines_test PRIVATE poise_doctest_main_cxx17 poise::poise poise::sim doctest::doctest)
set_target_properties(poise_baselines_test PROPERTIES
  CXX_STANDARD 17
  CXX_STANDARD_REQUIRED ON
  CXX_EXTENSIONS OFF)
poise_target_warnings(poise_baselines_test)
add_test(NAME baselines_equivalence COMMAND poise_baselines_test)
set_tests_properties(baselines_equivalence PROPERTIES LABELS benchmark TIMEOUT 600)
