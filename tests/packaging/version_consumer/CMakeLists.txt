# SPDX-License-Identifier: MIT
# The installed poiseConfigVersion.cmake (SameMinorVersion: while the version is 0.x a minor
# release may change the API) must reject another major version, a newer minor version and
# an older minor version of the same major (0.1: SameMajorVersion would accept it), and
# accept 0.2 (packaging_version_mismatch).
cmake_minimum_required(VERSION 3.16)
project(poise_version_consumer LANGUAGES NONE)

get_filename_component(expected_dir "${POISE_EXPECTED_PREFIX}" REALPATH)
foreach(requested 1.0 0.3 0.1)
  find_package(poise ${requested} CONFIG QUIET)
  if(poise_FOUND)
    message(FATAL_ERROR "find_package(poise ${requested}) accepted poise ${poise_VERSION}")
  endif()
  # It must have been rejected for its version, not merely missing from the prefix.
  if(NOT poise_CONSIDERED_VERSIONS)
    message(FATAL_ERROR "find_package(poise ${requested}) found no poise config at all")
  endif()
  foreach(config IN LISTS poise_CONSIDERED_CONFIGS)
    get_filename_component(config "${config}" REALPATH)
    string(FIND "${config}" "${expected_dir}/" at)
    if(NOT at EQUAL 0)
      message(FATAL_ERROR "considered a poise config outside the test prefix: ${config}")
    endif()
  endforeach()
  message(STATUS "find_package(poise ${requested}): rejected (considered ${poise_CONSIDERED_VERSIONS})")
  unset(poise_DIR CACHE)
endforeach()

find_package(poise 0.2 CONFIG QUIET)
if(NOT poise_FOUND)
  message(FATAL_ERROR "find_package(poise 0.2) failed")
endif()
message(STATUS "find_package(poise 0.2): found ${poise_VERSION}")
