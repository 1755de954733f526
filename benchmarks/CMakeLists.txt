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
  # Smoke runs: prove every benchmark and every mode runs. No timing is asserted anywhere.
  add_test(NAME bench_smoke COMMAND poise_bench --benchmark_min_time=0.001)
  add_test(NAME bench_worst_case_smoke COMMAND poise_bench --worst-case --ticks 20000)
  add_test(NAME bench_sim_speed_smoke COMMAND poise_bench --sim-speed --seconds 5)
  set_tests_properties(bench_smoke bench_worst_case_smoke bench_sim_speed_smoke PROPERTIES LABELS benchmark)
  set_tests_properties(bench_worst_case_smoke PROPERTIES PASS_REGULAR_EXPRESSION "\"p999_ns\"")
  set_tests_properties(bench_sim_speed_smoke PROPERTIES PASS_REGULAR_EXPRESSION "\"realtime_factor\"")
  # The deterministic cost figure (instructions per tick under callgrind), when valgrind is
  # installed (.ci/run installs it).
  find_program(POISE_VALGRIND valgrind)
  if(POISE_VALGRIND)
    add_test(NAME bench_callgrind_instructions
      COMMAND ${PROJECT_SOURCE_DIR}/scripts/callgrind_tick.sh $<TARGET_FILE:poise_bench> 2000)
    set_tests_properties(bench_callgrind_instructions PROPERTIES LABELS benchmark
      PASS_REGULAR_EXPRESSION "balance: [0-9]+ instructions in 2000 ticks")
  endif()
endif()
