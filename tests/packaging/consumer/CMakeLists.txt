# SPDX-License-Identifier: MIT
# A downstream project using an installed poise (packaging_install).
cmake_minimum_required(VERSION 3.16)
project(poise_consumer LANGUAGES CXX)

find_package(poise 0.2 CONFIG REQUIRED)

# It must be the copy in the test prefix, not one installed elsewhere on the machine.
if(DEFINED POISE_EXPECTED_PREFIX)
  get_filename_component(found_dir "${poise_DIR}" REALPATH)
  get_filename_component(expected_dir "${POISE_EXPECTED_PREFIX}" REALPATH)
  string(FIND "${found_dir}/" "${expected_dir}/" at)
  if(NOT at EQUAL 0)
    message(FATAL_ERROR "poise found in ${poise_DIR}, expected under ${POISE_EXPECTED_PREFIX}")
  endif()
endif()
if(NOT TARGET poise::poise)
  message(FATAL_ERROR "find_package(poise) did not define poise::poise")
endif()
if(NOT poise_VERSION VERSION_GREATER_EQUAL 0.2 OR NOT poise_VERSION_MAJOR EQUAL 0)
  message(FATAL_ERROR "unexpected poise version ${poise_VERSION}")
endif()

add_executable(app main.cpp)
target_link_libraries(app PRIVATE poise::poise)
# The header's version macros must agree with the package version.
target_compile_definitions(app PRIVATE
  EXPECTED_VERSION_MAJOR=${poise_VERSION_MAJOR}
  EXPECTED_VERSION_MINOR=${poise_VERSION_MINOR}
  EXPECTED_VERSION_PATCH=${poise_VERSION_PATCH})

enable_testing()
add_test(NAME app COMMAND app)
