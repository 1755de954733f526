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

set(POISE_TEST_STANDARDS 17 20)
foreach(std IN LISTS POISE_TEST_STANDARDS)
  set(target poise_tests_cxx${std})
  add_executable(${target} main.cpp ${POISE_TEST_SOURCES})
  target_link_libraries(${target} PRIVATE poise::poise doctest::doctest)
  target_include_directories(${target} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  set_target_properties(${target} PROPERTIES CXX_STANDARD ${std} CXX_STANDARD_REQUIRED ON CXX_EXTENSIONS OFF)
  if(CMAKE_CXX_COMPILER_ID MATCHES "GNU|Clang")
    target_compile_options(${target} PRIVATE -Wall -Wextra -Wpedantic -Werror -Wno-deprecated-copy $<$<CXX_COMPILER_ID:GNU>:-Wno-maybe-uninitialized>)
  endif()
  add_test(NAME unit_cxx${std} COMMAND ${target})

  set(target poise_no_malloc_cxx${std})
  add_executable(${target} main.cpp unit/test_allocator_no_malloc.cpp)
  target_link_libraries(${target} PRIVATE poise::poise doctest::doctest)
  target_compile_definitions(${target} PRIVATE POISE_STRICT_NO_MALLOC_TEST)
  set_target_properties(${target} PROPERTIES CXX_STANDARD ${std} CXX_STANDARD_REQUIRED ON CXX_EXTENSIONS OFF)
  if(CMAKE_CXX_COMPILER_ID MATCHES "GNU|Clang")
    target_compile_options(${target} PRIVATE -Wall -Wextra -Wpedantic -Werror -Wno-deprecated-copy $<$<CXX_COMPILER_ID:GNU>:-Wno-maybe-uninitialized>)
  endif()
  add_test(NAME allocator_no_malloc_cxx${std} COMMAND ${target})
endforeach()

# The full controller's zero-allocation test: its own executable (it replaces the global
# allocation functions and arms EIGEN_RUNTIME_NO_MALLOC for every Eigen helper it contains).
foreach(std IN LISTS POISE_TEST_STANDARDS)
  set(target poise_no_alloc_cxx${std})
  add_executable(${target} no_alloc/test_controller_no_alloc.cpp)
  target_link_libraries(${target} PRIVATE poise::poise)
  target_include_directories(${target} PRIVATE ${PROJECT_SOURCE_DIR}/examples)
  set_target_properties(${target} PROPERTIES CXX_STANDARD ${std} CXX_STANDARD_REQUIRED ON CXX_EXTENSIONS OFF)
  if(CMAKE_CXX_COMPILER_ID MATCHES "GNU|Clang")
    target_compile_options(${target} PRIVATE -Wall -Wextra -Wpedantic -Werror $<$<CXX_COMPILER_ID:GNU>:-Wno-maybe-uninitialized>)
  endif()
  add_test(NAME controller_no_alloc_cxx${std} COMMAND ${target})
endforeach()

add_subdirectory(headers)
add_subdirectory(box2d)
add_subdirectory(packaging)
# Optional parts that live in their own folders (each adds its CTest entries).
foreach(part baselines mcu)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${part}/CMakeLists.txt)
    add_subdirectory(${part})
  endif()
endforeach()
