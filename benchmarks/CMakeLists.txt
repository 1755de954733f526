# poise-bench: Google Benchmark microbenchmarks of every component and of the full controller
# tick, the hand-written and naive baselines (benchmarks/baselines), the worst-case trace mode
# and the closed-loop simulation speed (see docs/benchmarks.md).
find_package(benchmark REQUIRED)

if(NOT TARGET poise_box2d_sim)
  add_subdirectory(${PROJECT_SOURCE_DIR}/examples/box2d ${CMAKE_BINARY_DIR}/box2d_for_benchmarks)
endif()

file(GLOB POISE_BENCH_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
add_executable(poise_bench ${POISE_BENCH_SOURCES})
target_include_directories(poise_bench PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(poise_bench PRIVATE poise::poise poise::box2d_sim benchmark::benchmark)
set_target_properties(poise_bench PROPERTIES
  OUTPUT_NAME poise-bench
  CXX_STANDARD 17
  CXX_STANDARD_REQUIRED ON
  CXX_EXTENSIONS OFF
  RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/benchmarks)
if(CMAKE_CXX_COMPILER_ID MATCHES "GNU|Clang")
  target_compile_options(poise_bench PRIVATE -Wall -Wextra -Wpedantic
    # A Debug tree (the dev preset) builds the benchmarks only to prove they run: optimise
    # anyway so the smoke run is short. Figures come from the release preset.
    $<$<CONFIG:Debug>:-O2>)
endif()

if(POISE_BUILD_TESTS)
  # Smoke run: proves every benchmark and both extra modes run. No timing is asserted.
  add_test(NAME bench_smoke COMMAND poise_bench --benchmark_min_time=0.001)
  set_tests_properties(bench_smoke PROPERTIES LABELS benchmark)
endif()
