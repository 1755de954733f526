# SPDX-License-Identifier: MIT
# The layers of docs/architecture.md ("Layers"), from the list of files the preprocessor
# includes for each public header (g++/clang++ -M):
#  - core/, contact/, estimation/ and model/ include nothing from control/ or analysis/ (so the
#    double-support dynamics, model/double_support_dynamics.hpp, is plant modelling only);
#  - no header outside analysis/ (and the umbrella poise.hpp) includes poise/analysis/ or
#    Eigen's eigenvalue module.
#   cmake -DCXX=<compiler> -DINCLUDES=<dir;dir> -DPOISE_INCLUDE=<dir> -DWORK_DIR=<dir>
#         -P check_layers.cmake
set(include_flags)
foreach(dir IN LISTS INCLUDES)
  list(APPEND include_flags "-I${dir}")
endforeach()
file(MAKE_DIRECTORY ${WORK_DIR})
file(GLOB_RECURSE headers RELATIVE ${POISE_INCLUDE} ${POISE_INCLUDE}/poise/*.hpp)
list(SORT headers)

set(checked 0)
foreach(header IN LISTS headers)
  set(unwanted)
  if(header MATCHES "^poise/(core|contact|estimation|model)/")
    list(APPEND unwanted "poise/control/" "poise/analysis/")
  endif()
  if(NOT header MATCHES "^poise/analysis/" AND NOT header STREQUAL "poise/poise.hpp")
    list(APPEND unwanted "poise/analysis/" "Eigen/Eigenvalues" "Eigen/src/Eigenvalues/")
  endif()
  if(NOT unwanted)
    continue()
  endif()
  string(MAKE_C_IDENTIFIER "${header}" id)
  set(src ${WORK_DIR}/${id}.cpp)
  file(WRITE ${src} "#include <${header}>\n")
  execute_process(COMMAND ${CXX} -std=c++17 -M ${include_flags} ${src}
                  RESULT_VARIABLE result OUTPUT_VARIABLE output ERROR_VARIABLE error)
  if(NOT result EQUAL 0)
    message(FATAL_ERROR "${CXX} -M failed for ${header}:\n${error}")
  endif()
  list(REMOVE_DUPLICATES unwanted)
  foreach(pattern IN LISTS unwanted)
    string(FIND "${output}" "${pattern}" at)
    if(NOT at LESS 0)
      message(FATAL_ERROR "<${header}> pulls in ${pattern} (docs/architecture.md, \"Layers\")")
    endif()
  endforeach()
  math(EXPR checked "${checked} + 1")
endforeach()
if(checked LESS 10)
  message(FATAL_ERROR "only ${checked} headers checked: the glob of ${POISE_INCLUDE} found too few")
endif()
message(STATUS "${checked} headers: layers respected")
