# SPDX-License-Identifier: MIT
# <poise/runtime.hpp> carries what a 1 kHz loop needs and no offline analysis: the list of
# files the preprocessor includes for it (g++/clang++ -M) must name the controller, and must
# not name poise/analysis/ or Eigen's eigenvalue module; <poise/poise.hpp> must name both
# (so the check would see them if the runtime header pulled them in).
#   cmake -DCXX=<compiler> -DINCLUDES=<dir;dir> -P check_runtime_header.cmake
set(include_flags)
foreach(dir IN LISTS INCLUDES)
  list(APPEND include_flags "-I${dir}")
endforeach()

function(dependencies header out)
  execute_process(COMMAND ${CXX} -std=c++17 -M -x c++ ${include_flags} -
                  INPUT_FILE ${CMAKE_CURRENT_LIST_DIR}/includes/${header}
                  RESULT_VARIABLE result OUTPUT_VARIABLE output ERROR_VARIABLE error)
  if(NOT result EQUAL 0)
    message(FATAL_ERROR "${CXX} -M failed for ${header}:\n${error}")
  endif()
  set(${out} "${output}" PARENT_SCOPE)
endfunction()

dependencies(runtime.cpp runtime)
dependencies(umbrella.cpp umbrella)
foreach(wanted "poise/control/lateral_stepping_controller.hpp" "poise/estimation/sensor_monitor.hpp")
  foreach(deps runtime umbrella)
    string(FIND "${${deps}}" "${wanted}" at)
    if(at LESS 0)
      message(FATAL_ERROR "${deps} header does not include ${wanted}")
    endif()
  endforeach()
endforeach()
foreach(unwanted "poise/analysis/" "Eigen/Eigenvalues" "Eigen/src/Eigenvalues/")
  string(FIND "${runtime}" "${unwanted}" at)
  if(NOT at LESS 0)
    message(FATAL_ERROR "<poise/runtime.hpp> pulls in ${unwanted}")
  endif()
  string(FIND "${umbrella}" "${unwanted}" at)
  if(at LESS 0)
    message(FATAL_ERROR "<poise/poise.hpp> does not include ${unwanted}: the check has nothing to compare against")
  endif()
endforeach()
message(STATUS "runtime.hpp: no analysis headers, no eigenvalue solvers")
