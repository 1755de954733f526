# SPDX-License-Identifier: MIT
# Packaging tests: poise is used the two ways a consumer project can use it.
#
#   packaging_install           fresh configure of the source tree with POISE_INSTALL only,
#                               `cmake --install` into a prefix inside this build directory,
#                               then the consumer/ project finds it with
#                               find_package(poise 0.2 CONFIG REQUIRED), builds and runs.
#   packaging_version_mismatch  the installed poiseConfigVersion.cmake rejects another
#                               major version (and a newer minor one) and accepts 0.1.
#   packaging_add_subdirectory  subdir_consumer/ pulls the source tree in with
#                               add_subdirectory(); none of poise's own tests, examples,
#                               benchmarks or install rules may appear.
#
# Each test is a `cmake -P` script (run_*.cmake) that drives fresh CMake builds with the same
# generator, compiler, flags and configuration as this build.

set(POISE_PACKAGING_WORK_DIR ${CMAKE_CURRENT_BINARY_DIR})
set(POISE_PACKAGING_ARGS
  -DPOISE_SOURCE_DIR=${PROJECT_SOURCE_DIR}
  -DPOISE_PACKAGING_SOURCE_DIR=${CMAKE_CURRENT_SOURCE_DIR}
  -DPOISE_PACKAGING_WORK_DIR=${POISE_PACKAGING_WORK_DIR}
  "-DPOISE_GENERATOR=${CMAKE_GENERATOR}"
  "-DPOISE_GENERATOR_PLATFORM=${CMAKE_GENERATOR_PLATFORM}"
  "-DPOISE_GENERATOR_TOOLSET=${CMAKE_GENERATOR_TOOLSET}"
  "-DPOISE_MAKE_PROGRAM=${CMAKE_MAKE_PROGRAM}"
  "-DPOISE_CXX_COMPILER=${CMAKE_CXX_COMPILER}"
  "-DPOISE_CXX_FLAGS=${CMAKE_CXX_FLAGS}"
  "-DPOISE_EIGEN3_DIR=${Eigen3_DIR}"
  "-DPOISE_BUILD_TYPE=$<CONFIG>"
  "-DPOISE_CTEST_COMMAND=${CMAKE_CTEST_COMMAND}")

add_test(NAME packaging_install
  COMMAND ${CMAKE_COMMAND} ${POISE_PACKAGING_ARGS}
          -P ${CMAKE_CURRENT_SOURCE_DIR}/run_install_test.cmake)
add_test(NAME packaging_version_mismatch
  COMMAND ${CMAKE_COMMAND} ${POISE_PACKAGING_ARGS}
          -P ${CMAKE_CURRENT_SOURCE_DIR}/run_version_test.cmake)
add_test(NAME packaging_add_subdirectory
  COMMAND ${CMAKE_COMMAND} ${POISE_PACKAGING_ARGS}
          -P ${CMAKE_CURRENT_SOURCE_DIR}/run_subdir_test.cmake)

set_tests_properties(packaging_install PROPERTIES
  FIXTURES_SETUP poise_installed)
set_tests_properties(packaging_version_mismatch PROPERTIES
  FIXTURES_REQUIRED poise_installed)
set_tests_properties(packaging_install packaging_version_mismatch packaging_add_subdirectory
  PROPERTIES LABELS packaging TIMEOUT 300)
