# SPDX-License-Identifier: MIT
cmake_minimum_required(VERSION 3.16)

project(poise
  VERSION 0.2.0
  DESCRIPTION "Header-only ZMP/CoP feedback balance control for biped robots"
  LANGUAGES CXX)

if(CMAKE_CURRENT_SOURCE_DIR STREQUAL CMAKE_SOURCE_DIR)
  set(POISE_TOP_LEVEL ON)
else()
  set(POISE_TOP_LEVEL OFF)
endif()

option(POISE_BUILD_TESTS "Build the poise unit tests" ${POISE_TOP_LEVEL})
option(POISE_BUILD_EXAMPLES "Build the poise examples" ${POISE_TOP_LEVEL})
option(POISE_BUILD_BENCHMARKS "Build the poise benchmarks (needs Google Benchmark)" ${POISE_TOP_LEVEL})
option(POISE_INSTALL "Generate the install and export rules" ${POISE_TOP_LEVEL})
option(POISE_BUILD_FUZZERS "Build the libFuzzer harnesses (clang only; see tests/fuzz)" OFF)
option(POISE_BUILD_DOCS "Build the API reference with Doxygen (target poise_docs, CTest docs_doxygen)" OFF)
option(POISE_WARNINGS_AS_ERRORS "Treat warnings as errors in poise's own tests, examples and benchmarks (developers and CI)" OFF)

# Eigen 3.4 (Debian libeigen3-dev). Accept 3.4 up to, not including, 6.
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
if(Eigen3_VERSION VERSION_GREATER_EQUAL 6)
  message(FATAL_ERROR "poise supports Eigen 3.4 up to (not including) 6; found ${Eigen3_VERSION}")
endif()

include(GNUInstallDirs)

add_library(poise INTERFACE)
add_library(poise::poise ALIAS poise)
target_include_directories(poise INTERFACE
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_compile_features(poise INTERFACE cxx_std_17)
target_link_libraries(poise INTERFACE Eigen3::Eigen)

if(POISE_INSTALL)
  include(GNUInstallDirs)
  include(CMakePackageConfigHelpers)
  set(POISE_CMAKE_DIR ${CMAKE_INSTALL_DATADIR}/cmake/poise)
  install(TARGETS poise EXPORT poiseTargets)
  install(DIRECTORY include/poise DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
  install(EXPORT poiseTargets NAMESPACE poise:: DESTINATION ${POISE_CMAKE_DIR})
  configure_package_config_file(cmake/poiseConfig.cmake.in
    ${CMAKE_CURRENT_BINARY_DIR}/poiseConfig.cmake
    INSTALL_DESTINATION ${POISE_CMAKE_DIR})
  write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/poiseConfigVersion.cmake
    VERSION ${PROJECT_VERSION}
    COMPATIBILITY SameMinorVersion
    ARCH_INDEPENDENT)
  install(FILES
    ${CMAKE_CURRENT_BINARY_DIR}/poiseConfig.cmake
    ${CMAKE_CURRENT_BINARY_DIR}/poiseConfigVersion.cmake
    DESTINATION ${POISE_CMAKE_DIR})
endif()

include(${CMAKE_CURRENT_SOURCE_DIR}/cmake/PoiseWarnings.cmake)
include(${CMAKE_CURRENT_SOURCE_DIR}/cmake/PoiseProgram.cmake)
if(POISE_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(POISE_BUILD_EXAMPLES)
  add_subdirectory(examples)
endif()
if(POISE_BUILD_BENCHMARKS)
  add_subdirectory(benchmarks)
endif()
if(POISE_BUILD_FUZZERS)
  enable_testing()
  add_subdirectory(tests/fuzz)
endif()
if(POISE_BUILD_DOCS)
  include(${CMAKE_CURRENT_SOURCE_DIR}/cmake/PoiseDocs.cmake)
endif()
