# SPDX-License-Identifier: MIT
# Unit and closed-loop tests (doctest from Debian's doctest-dev).
find_package(doctest REQUIRED)

# Every tests/unit/*.cpp and tests/closed_loop/*.cpp is a test file; they are linked into one
# runner per C++ standard, so the suite is built and run as C++17 and as C++20.
file(GLOB POISE_TEST_SOURCES CONFIGURE_DEPENDS
  ${CMAKE_CURRENT_SOURCE_DIR}/unit/*.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/closed_loop/*.cpp)

# The allocator's no-malloc test needs its own executable: linked with the other files, the
# linker may keep the Eigen allocation helpers compiled without the check.
list(REMOVE_ITEM POISE_TEST_SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/unit/test_allocator_no_malloc.cpp)

# The doctest main, compiled once per standard and linked into every doctest runner.
foreach(std 17 20)
  add_library(poise_doctest_main_cxx${std} OBJECT main.cpp)
  target_link_libraries(poise_doctest_main_cxx${std} PUBLIC doctest::doctest)
  set_target_properties(poise_doctest_main_cxx${std} PROPERTIES
    CXX_STANDARD ${std} CXX_STANDARD_REQUIRED ON CXX_EXTENSIONS OFF)
endforeach()

# poise_add_doctest_runner(target std sources...): a doctest runner built as C++<std>.
function(poise_add_doctest_runner target std)
  add_executable(${target} ${ARGN})
  target_link_libraries(${target} PRIVATE poise_doctest_main_cxx${std} poise::poise doctest::doctest)
  target_include_directories(${target} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_compile_definitions(${target} PRIVATE POISE_TEST_DATA_DIR="${CMAKE_CURRENT_SOURCE_DIR}/data")
  set_target_properties(${target} PROPERTIES CXX_STANDARD ${std} CXX_STANDARD_REQUIRED ON CXX_EXTENSIONS OFF)
  poise_target_warnings(${target} -Wno-deprecated-copy)
endfunction()

# C++17 is the minimum standard: the whole suite is built and run as C++17. As C++20 (where
# a header-only library can break: deprecated conversions, new keywords, changed overload and
# aggregate rules, stricter library headers) the default build compiles every public header
# on its own (tests/headers) and the two zero-allocation tests, which instantiate the whole
# float and double controller stack and run it; POISE_FULL_CXX20_TESTS (ON in the ci-release
# preset, that is in `scripts/run_tests.sh --full`) builds and runs the whole unit suite as
# C++20 as well. Building the suite twice took a third of the default test command's time.
option(POISE_FULL_CXX20_TESTS "Also build and run the whole unit suite as C++20" OFF)
set(POISE_TEST_STANDARDS 17)
if(POISE_FULL_CXX20_TESTS)
  list(APPEND POISE_TEST_STANDARDS 20)
endif()
foreach(std IN LISTS POISE_TEST_STANDARDS)
  poise_add_doctest_runner(poise_tests_cxx${std} ${std} ${POISE_TEST_SOURCES})
  add_test(NAME unit_cxx${std} COMMAND poise_tests_cxx${std})
endforeach()

foreach(std 17 20)
  poise_add_doctest_runner(poise_no_malloc_cxx${std} ${std} unit/test_allocator_no_malloc.cpp)
  target_compile_definitions(poise_no_malloc_cxx${std} PRIVATE POISE_STRICT_NO_MALLOC_TEST)
  add_test(NAME allocator_no_malloc_cxx${std} COMMAND poise_no_malloc_cxx${std})

  # The full controller's zero-allocation test: its own executable (it replaces the global
  # allocation functions and arms EIGEN_RUNTIME_NO_MALLOC for every Eigen helper it contains).
  set(target poise_no_alloc_cxx${std})
  add_executable(${target} no_alloc/test_controller_no_alloc.cpp)
  target_link_libraries(${target} PRIVATE poise::poise)
  target_include_directories(${target} PRIVATE ${PROJECT_SOURCE_DIR}/examples)
  set_target_properties(${target} PROPERTIES CXX_STANDARD ${std} CXX_STANDARD_REQUIRED ON CXX_EXTENSIONS OFF)
  poise_target_warnings(${target})
  add_test(NAME controller_no_alloc_cxx${std} COMMAND ${target})
endforeach()

add_subdirectory(headers)
add_subdirectory(readme)
add_subdirectory(box2d)
add_subdirectory(plant)
add_subdirectory(mujoco)
add_subdirectory(packaging)
# Optional parts that live in their own folders (each adds its CTest entries).
foreach(part baselines mcu)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${part}/CMakeLists.txt)
    add_subdirectory(${part})
  endif()
endforeach()

# Exact time for days of ticks (tests/timing): float and double phase schedules over 10^8
# ticks; ContactSensing's covariance in float over 10^7 ticks. Optimised in every configuration (2 x 10^8 machine updates; unoptimised they take
# minutes), like the Box2D runner.
poise_add_doctest_runner(poise_float_time_tests 17 timing/test_float_time.cpp timing/test_contact_sensing_float.cpp)
target_include_directories(poise_float_time_tests PRIVATE ${PROJECT_SOURCE_DIR}/examples)
if(CMAKE_CXX_COMPILER_ID MATCHES "GNU|Clang")
  target_compile_options(poise_float_time_tests PRIVATE $<$<CONFIG:Debug>:-O2>)
endif()
add_test(NAME float_time_1e8_ticks COMMAND poise_float_time_tests)
set_tests_properties(float_time_1e8_ticks PROPERTIES TIMEOUT 600)
