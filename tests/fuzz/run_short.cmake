# SPDX-License-Identifier: MIT
# Runs the short fuzz campaign of the fuzz_controller_short test (see CMakeLists.txt):
# cmake -DFUZZER=... -DCORPUS=... -DSCRATCH=... -DRUNS=... -DMAX_LEN=... -P run_short.cmake
foreach(var FUZZER CORPUS SCRATCH RUNS MAX_LEN)
  if(NOT DEFINED ${var})
    message(FATAL_ERROR "run_short.cmake: ${var} is not set")
  endif()
endforeach()

file(REMOVE_RECURSE ${SCRATCH})
file(MAKE_DIRECTORY ${SCRATCH}/corpus ${SCRATCH}/artifacts)
file(GLOB seeds ${CORPUS}/*)
list(LENGTH seeds n_seeds)
if(n_seeds EQUAL 0)
  message(FATAL_ERROR "run_short.cmake: no seed inputs in ${CORPUS}")
endif()
file(COPY ${seeds} DESTINATION ${SCRATCH}/corpus)

string(TIMESTAMP t0 "%s")
execute_process(
  COMMAND ${FUZZER} -runs=${RUNS} -max_len=${MAX_LEN} -seed=1 -timeout=10 -rss_limit_mb=2048
          -print_final_stats=1 -artifact_prefix=${SCRATCH}/artifacts/ ${SCRATCH}/corpus
  WORKING_DIRECTORY ${SCRATCH}
  RESULT_VARIABLE rc)
string(TIMESTAMP t1 "%s")
math(EXPR elapsed "${t1} - ${t0}")
message(STATUS "fuzz_controller_short: ${RUNS} runs, exit code ${rc}, ${elapsed} s wall")
if(NOT rc EQUAL 0)
  file(GLOB crashes ${SCRATCH}/artifacts/*)
  message(FATAL_ERROR "fuzz_controller_short failed (exit code ${rc}); reproducer(s): ${crashes}\n"
                      "replay with: ${FUZZER} <reproducer>")
endif()
