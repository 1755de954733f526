# SPDX-License-Identifier: MIT
# poise-bench: Google Benchmark microbenchmarks of every component and of the full controller
# tick, the hand-written and naive baselines (benchmarks/baselines), the worst-case trace mode
# and the closed-loop simulation speed (see docs/benchmarks.md).
find_package(benchmark REQUIRED)

if(NOT TARGET poise_sim)
  add_subdirectory(${PROJECT_SOURCE_DIR}/examples/sim ${CMAKE_BINARY_DIR}/sim_for_benchmarks)
endif()

file(GLOB POISE_BENCH_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
add_executable(poise_bench ${POISE_BENCH_SOURCES})
target_include_directories(poise_bench PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(poise_bench PRIVATE poise::poise poise::sim benchmark::benchmark)
set_target_properties(poise_bench PROPERTIES
  OUTPUT_NAME poise-bench
  CXX_STANDARD 17
  CXX_STANDARD_REQUIRED ON
  CXX_EXTENSIONS OFF
  RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/benchmarks)
# A Debug tree (the dev preset) builds the benchmarks only to prove they run: optimise
# anyway so the smoke run is short. Figures come from the release preset.
poise_target_warnings(poise_bench $<$<CONFIG:Debug>:-O2>)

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
    # Passes only if the script exits 0 and prints a non-zero count for both traces and for
    # the hand-written baseline on the balance trace (a PASS_REGULAR_EXPRESSION alone would
    # ignore the exit status and the other runs).
    set(POISE_CALLGRIND_CHECK ${CMAKE_CURRENT_BINARY_DIR}/callgrind_check.cmake)
    file(WRITE ${POISE_CALLGRIND_CHECK} [=[
execute_process(COMMAND "${SCRIPT}" "${BENCH}" "${TICKS}"
  RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
message("${out}${err}")
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "callgrind_tick.sh exited with status ${rc}")
endif()
foreach(trace balance stepping)
  if(NOT out MATCHES "(^|\n)${trace}: [1-9][0-9]* instructions in ${TICKS} ticks = ")
    message(FATAL_ERROR "callgrind_tick.sh printed no non-zero instruction count for the ${trace} trace")
  endif()
endforeach()
if(NOT out MATCHES "(^|\n)balance hand-written: [1-9][0-9]* instructions in ${TICKS} ticks = ")
  message(FATAL_ERROR "callgrind_tick.sh printed no non-zero instruction count for the hand-written tick")
endif()
]=])
    add_test(NAME bench_callgrind_instructions
      COMMAND ${CMAKE_COMMAND} -DSCRIPT=${PROJECT_SOURCE_DIR}/scripts/callgrind_tick.sh
        -DBENCH=$<TARGET_FILE:poise_bench> -DTICKS=2000 -P ${POISE_CALLGRIND_CHECK})
    set_tests_properties(bench_callgrind_instructions PROPERTIES LABELS benchmark)
  endif()
endif()
