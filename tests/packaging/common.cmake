# SPDX-License-Identifier: MIT
# Helpers shared by the run_*.cmake packaging scripts (run with `cmake -P`).
#
# Inputs (-D before -P, set by CMakeLists.txt):
#   POISE_SOURCE_DIR            poise's source tree
#   POISE_PACKAGING_SOURCE_DIR  tests/packaging in the source tree
#   POISE_PACKAGING_WORK_DIR    scratch directory (inside the build tree)
#   POISE_GENERATOR, POISE_GENERATOR_PLATFORM, POISE_GENERATOR_TOOLSET, POISE_MAKE_PROGRAM
#   POISE_CXX_COMPILER, POISE_CXX_FLAGS, POISE_BUILD_TYPE, POISE_EIGEN3_DIR
#   POISE_CTEST_COMMAND         the ctest of the enclosing build

foreach(var POISE_SOURCE_DIR POISE_PACKAGING_SOURCE_DIR POISE_PACKAGING_WORK_DIR
            POISE_GENERATOR POISE_CXX_COMPILER POISE_CTEST_COMMAND)
  if(NOT DEFINED ${var} OR "${${var}}" STREQUAL "")
    message(FATAL_ERROR "packaging test: ${var} is not set")
  endif()
endforeach()

# Arguments every fresh configure gets: same generator, compiler, flags and configuration as
# the enclosing build; no package registries (only the paths given explicitly are searched).
set(POISE_COMMON_CONFIGURE_ARGS
  -G "${POISE_GENERATOR}"
  "-DCMAKE_CXX_COMPILER=${POISE_CXX_COMPILER}"
  "-DCMAKE_CXX_FLAGS=${POISE_CXX_FLAGS}"
  "-DCMAKE_BUILD_TYPE=${POISE_BUILD_TYPE}"
  -DCMAKE_FIND_USE_PACKAGE_REGISTRY=OFF
  -DCMAKE_FIND_USE_SYSTEM_PACKAGE_REGISTRY=OFF)
if(NOT "${POISE_GENERATOR_PLATFORM}" STREQUAL "")
  list(APPEND POISE_COMMON_CONFIGURE_ARGS -A "${POISE_GENERATOR_PLATFORM}")
endif()
if(NOT "${POISE_GENERATOR_TOOLSET}" STREQUAL "")
  list(APPEND POISE_COMMON_CONFIGURE_ARGS -T "${POISE_GENERATOR_TOOLSET}")
endif()
if(NOT "${POISE_MAKE_PROGRAM}" STREQUAL "")
  list(APPEND POISE_COMMON_CONFIGURE_ARGS "-DCMAKE_MAKE_PROGRAM=${POISE_MAKE_PROGRAM}")
endif()
# Eigen comes from the system; pass the directory the enclosing build found it in.
if(NOT "${POISE_EIGEN3_DIR}" STREQUAL "" AND NOT POISE_EIGEN3_DIR MATCHES "NOTFOUND$")
  list(APPEND POISE_COMMON_CONFIGURE_ARGS "-DEigen3_DIR:PATH=${POISE_EIGEN3_DIR}")
endif()

set(POISE_CONFIG_ARGS)
if(NOT "${POISE_BUILD_TYPE}" STREQUAL "")
  set(POISE_CONFIG_ARGS --config "${POISE_BUILD_TYPE}")
endif()

# poise_step(<description> COMMAND <command...> [WORKING_DIRECTORY <dir>])
# Runs the command, echoes its output, stops the script with an error if it fails.
function(poise_step description)
  cmake_parse_arguments(PARSE_ARGV 1 arg "" "WORKING_DIRECTORY" "COMMAND")
  if(NOT arg_WORKING_DIRECTORY)
    set(arg_WORKING_DIRECTORY "${POISE_PACKAGING_WORK_DIR}")
  endif()
  message(STATUS "[packaging] ${description}")
  string(TIMESTAMP start "%s")
  execute_process(COMMAND ${arg_COMMAND}
    WORKING_DIRECTORY "${arg_WORKING_DIRECTORY}"
    RESULT_VARIABLE result
    OUTPUT_VARIABLE output
    ERROR_VARIABLE output)
  string(TIMESTAMP stop "%s")
  math(EXPR seconds "${stop} - ${start}")
  if(NOT result EQUAL 0)
    string(REPLACE ";" " " command_line "${arg_COMMAND}")
    message(FATAL_ERROR "[packaging] FAILED (${result}): ${description}\n"
      "command: ${command_line}\n${output}")
  endif()
  message(STATUS "[packaging]   ok (${seconds} s)")
endfunction()

# poise_configure_build_run(<name> <source dir> <binary dir> [extra configure args...])
# Configures, builds and runs the consumer project's tests (ctest) in a fresh binary dir.
function(poise_configure_build_run name source_dir binary_dir)
  file(REMOVE_RECURSE "${binary_dir}")
  poise_step("${name}: configure"
    COMMAND "${CMAKE_COMMAND}" -S "${source_dir}" -B "${binary_dir}"
            ${POISE_COMMON_CONFIGURE_ARGS} ${ARGN})
  poise_step("${name}: build"
    COMMAND "${CMAKE_COMMAND}" --build "${binary_dir}" ${POISE_CONFIG_ARGS})
  set(ctest_config)
  if(NOT "${POISE_BUILD_TYPE}" STREQUAL "")
    set(ctest_config -C "${POISE_BUILD_TYPE}")
  endif()
  poise_step("${name}: run"
    COMMAND "${POISE_CTEST_COMMAND}" --output-on-failure --no-tests=error ${ctest_config}
    WORKING_DIRECTORY "${binary_dir}")
endfunction()
