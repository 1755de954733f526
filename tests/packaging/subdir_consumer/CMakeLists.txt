# SPDX-License-Identifier: MIT
# A downstream project embedding the poise source tree (packaging_add_subdirectory).
cmake_minimum_required(VERSION 3.16)
project(poise_subdir_consumer LANGUAGES CXX)

# As README.md shows it (tests/packaging/run_subdir_test.cmake lays out external/poise).
add_subdirectory(external/poise)
set(POISE_SOURCE_DIR "${CMAKE_CURRENT_SOURCE_DIR}/external/poise")

if(NOT TARGET poise::poise)
  message(FATAL_ERROR "add_subdirectory(poise) did not define poise::poise")
endif()

# Not the top-level project: poise's options default to OFF and nothing of its own is added.
foreach(option POISE_BUILD_TESTS POISE_BUILD_EXAMPLES POISE_BUILD_BENCHMARKS POISE_INSTALL)
  if(${option})
    message(FATAL_ERROR "${option} is ON although poise is not the top-level project")
  endif()
endforeach()
foreach(target poise_tests_cxx17 poise_tests_cxx20 poise_header_check_cxx17 poise_example_cop_torque)
  if(TARGET ${target})
    message(FATAL_ERROR "poise target ${target} exists in a consumer build")
  endif()
endforeach()
get_directory_property(poise_subdirs DIRECTORY "${POISE_SOURCE_DIR}" SUBDIRECTORIES)
if(poise_subdirs)
  message(FATAL_ERROR "poise added its own subdirectories in a consumer build: ${poise_subdirs}")
endif()
get_directory_property(poise_tests DIRECTORY "${POISE_SOURCE_DIR}" TESTS)
if(poise_tests)
  message(FATAL_ERROR "poise added its own tests in a consumer build: ${poise_tests}")
endif()
if(EXISTS "${CMAKE_CURRENT_BINARY_DIR}/external/poise/poiseConfigVersion.cmake")
  message(FATAL_ERROR "poise generated its package files although POISE_INSTALL is OFF")
endif()

add_executable(app main.cpp)
target_link_libraries(app PRIVATE poise::poise)

enable_testing()
add_test(NAME app COMMAND app)
