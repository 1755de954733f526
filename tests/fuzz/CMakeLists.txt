# SPDX-License-Identifier: MIT
# libFuzzer harnesses (POISE_BUILD_FUZZERS=ON, preset `fuzz`): clang only.
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR
    "POISE_BUILD_FUZZERS needs clang (libFuzzer, -fsanitize=fuzzer); the C++ compiler is "
    "${CMAKE_CXX_COMPILER_ID} (${CMAKE_CXX_COMPILER}). Configure with -DCMAKE_CXX_COMPILER=clang++ "
    "or use the `fuzz` preset.")
endif()

set(POISE_FUZZ_FLAGS -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer)

add_executable(poise_fuzz_controller fuzz_controller.cpp)
target_link_libraries(poise_fuzz_controller PRIVATE poise::poise)
set_target_properties(poise_fuzz_controller PROPERTIES CXX_STANDARD 17 CXX_STANDARD_REQUIRED ON CXX_EXTENSIONS OFF)
target_compile_options(poise_fuzz_controller PRIVATE ${POISE_FUZZ_FLAGS})
poise_target_warnings(poise_fuzz_controller)
target_link_options(poise_fuzz_controller PRIVATE ${POISE_FUZZ_FLAGS})

# Short campaign: the committed seed corpus is copied into a scratch directory under the build
# tree (the committed corpus is never written), then 10^6 executions; any crash, trap,
# sanitizer report or timeout fails the test. -max_len caps the frames per input (2 header
# bytes, up to 6 perturbation bytes, 16 bytes a frame) to keep the executions fast.
set(POISE_FUZZ_SHORT_RUNS 1000000 CACHE STRING "executions of the fuzz_controller_short test")
set(POISE_FUZZ_SHORT_MAX_LEN 72 CACHE STRING "-max_len of the fuzz_controller_short test")
set(POISE_FUZZ_SCRATCH ${CMAKE_CURRENT_BINARY_DIR}/fuzz_controller_short)
add_test(NAME fuzz_controller_short
  COMMAND ${CMAKE_COMMAND}
    -DFUZZER=$<TARGET_FILE:poise_fuzz_controller>
    -DCORPUS=${CMAKE_CURRENT_SOURCE_DIR}/corpus/controller
    -DSCRATCH=${POISE_FUZZ_SCRATCH}
    -DRUNS=${POISE_FUZZ_SHORT_RUNS}
    -DMAX_LEN=${POISE_FUZZ_SHORT_MAX_LEN}
    -P ${CMAKE_CURRENT_SOURCE_DIR}/run_short.cmake)
set_tests_properties(fuzz_controller_short PROPERTIES LABELS fuzz TIMEOUT 600)
