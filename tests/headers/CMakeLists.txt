# SPDX-License-Identifier: MIT
# Every public header compiles on its own (it includes what it uses): one translation unit
# per header, each including only that header, twice (to catch a missing include guard).
file(GLOB_RECURSE POISE_PUBLIC_HEADERS CONFIGURE_DEPENDS
  RELATIVE ${PROJECT_SOURCE_DIR}/include ${PROJECT_SOURCE_DIR}/include/poise/*.hpp)
set(sources)
foreach(header IN LISTS POISE_PUBLIC_HEADERS)
  string(MAKE_C_IDENTIFIER ${header} id)
  set(src ${CMAKE_CURRENT_BINARY_DIR}/${id}.cpp)
  file(CONFIGURE OUTPUT ${src} CONTENT "#include <${header}>\n#include <${header}>\n")
  list(APPEND sources ${src})
endforeach()
# As C++17 (the minimum standard) and as C++20 (the default build's C++20 coverage of the
# headers; see tests/CMakeLists.txt).
foreach(std 17 20)
  add_library(poise_header_check_cxx${std} OBJECT ${sources})
  target_link_libraries(poise_header_check_cxx${std} PRIVATE poise::poise)
  set_target_properties(poise_header_check_cxx${std} PROPERTIES CXX_STANDARD ${std} CXX_STANDARD_REQUIRED ON CXX_EXTENSIONS OFF)
  poise_target_warnings(poise_header_check_cxx${std})
  # The check is the build itself; this test makes it visible in CTest and fails when a
  # header stops compiling on its own.
  add_test(NAME headers_self_contained_cxx${std}
    COMMAND ${CMAKE_COMMAND} --build ${CMAKE_BINARY_DIR} --target poise_header_check_cxx${std})
  # It runs ninja in this build tree, as docs_doxygen does: never two at once.
  set_tests_properties(headers_self_contained_cxx${std} PROPERTIES RESOURCE_LOCK poise_build_tree)
endforeach()

# The runtime header (<poise/runtime.hpp>, for the 1 kHz loop) must not pull in the offline
# analysis or Eigen's eigenvalue solvers: the preprocessor's list of included files is checked.
add_test(NAME headers_runtime_is_light
  COMMAND ${CMAKE_COMMAND}
    -DCXX=${CMAKE_CXX_COMPILER}
    "-DINCLUDES=${PROJECT_SOURCE_DIR}/include;$<TARGET_PROPERTY:Eigen3::Eigen,INTERFACE_INCLUDE_DIRECTORIES>"
    -P ${CMAKE_CURRENT_SOURCE_DIR}/check_runtime_header.cmake)

# The layers of docs/architecture.md: the model and the layers below it include nothing from
# control/ or analysis/, and only analysis/ uses Eigen's eigenvalue solvers.
add_test(NAME headers_layers
  COMMAND ${CMAKE_COMMAND}
    -DCXX=${CMAKE_CXX_COMPILER}
    "-DINCLUDES=${PROJECT_SOURCE_DIR}/include;$<TARGET_PROPERTY:Eigen3::Eigen,INTERFACE_INCLUDE_DIRECTORIES>"
    -DPOISE_INCLUDE=${PROJECT_SOURCE_DIR}/include
    -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/layers
    -P ${CMAKE_CURRENT_SOURCE_DIR}/check_layers.cmake)

# -ffast-math would delete the NaN/Inf guards: the headers must refuse it (docs/robustness.md,
# "The invariant").
add_test(NAME headers_refuse_fast_math
  COMMAND ${CMAKE_COMMAND}
    -DCXX=${CMAKE_CXX_COMPILER}
    "-DINCLUDES=${PROJECT_SOURCE_DIR}/include;$<TARGET_PROPERTY:Eigen3::Eigen,INTERFACE_INCLUDE_DIRECTORIES>"
    -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/fast_math
    -P ${CMAKE_CURRENT_SOURCE_DIR}/check_fast_math.cmake)

# A broken policy plugged into the stepping controller is refused with poise's readable
# message (stepping_policies.hpp, guard_concepts.hpp, allocator_concepts.hpp).
add_test(NAME headers_policy_messages
  COMMAND ${CMAKE_COMMAND}
    -DCXX=${CMAKE_CXX_COMPILER}
    "-DINCLUDES=${PROJECT_SOURCE_DIR}/include;$<TARGET_PROPERTY:Eigen3::Eigen,INTERFACE_INCLUDE_DIRECTORIES>"
    -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/policy_messages
    -P ${CMAKE_CURRENT_SOURCE_DIR}/check_policy_messages.cmake)
