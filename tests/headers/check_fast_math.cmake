# SPDX-License-Identifier: MIT
# Checks that the headers refuse -ffast-math / -ffinite-math-only with their #error
# (include/poise/core/config.hpp), that the same command line without the flag compiles (so a
# refusal cannot come from a broken command line), and that the documented override
# POISE_ALLOW_FAST_MATH lets it compile.
#   cmake -DCXX=<compiler> -DINCLUDES=<dir;dir> -DWORK_DIR=<dir> -P check_fast_math.cmake
set(message "removes the NaN/Inf input guards")
set(include_flags)
foreach(dir IN LISTS INCLUDES)
  list(APPEND include_flags "-I${dir}")
endforeach()
file(MAKE_DIRECTORY ${WORK_DIR})

# compile(header "flag;flag" result output): -fsyntax-only of a file including the header.
function(compile header flags out_result out_output)
  string(MAKE_C_IDENTIFIER "${header}${flags}" id)
  set(src ${WORK_DIR}/${id}.cpp)
  file(WRITE ${src} "#include <${header}>\nint main() { return 0; }\n")
  execute_process(COMMAND ${CXX} -std=c++17 -fsyntax-only ${flags} ${include_flags} ${src}
                  RESULT_VARIABLE result OUTPUT_VARIABLE output ERROR_VARIABLE output)
  set(${out_result} ${result} PARENT_SCOPE)
  set(${out_output} "${output}" PARENT_SCOPE)
endfunction()

foreach(header poise/poise.hpp poise/estimation/cop_estimator.hpp)
  compile(${header} "" result output)
  if(NOT result EQUAL 0)
    message(FATAL_ERROR "${header} does not compile without -ffast-math:\n${output}")
  endif()
  foreach(flag -ffast-math -ffinite-math-only)
    compile(${header} ${flag} result output)
    if(result EQUAL 0)
      message(FATAL_ERROR "${header} compiled with ${flag}: the #error is gone")
    endif()
    string(FIND "${output}" "${message}" at)
    if(at EQUAL -1)
      message(FATAL_ERROR "${header} with ${flag} failed without poise's message:\n${output}")
    endif()
    message(STATUS "${header} refused with ${flag}")
    compile(${header} "${flag};-DPOISE_ALLOW_FAST_MATH" result output)
    if(NOT result EQUAL 0)
      message(FATAL_ERROR "${header} with ${flag} -DPOISE_ALLOW_FAST_MATH does not compile:\n${output}")
    endif()
  endforeach()
endforeach()
