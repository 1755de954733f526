# SPDX-License-Identifier: MIT
# poise_program_properties(target output_name): the common settings of the project's example
# and demo programs: C++17 without extensions, warnings on, and the binary named
# output_name in ${CMAKE_BINARY_DIR}/examples for every configuration (multi-config
# generators included). Used by examples/ and examples/sim/ (which tests/ may add first).
function(poise_program_properties target output_name)
  set_target_properties(${target} PROPERTIES
    OUTPUT_NAME ${output_name}
    CXX_STANDARD 17
    CXX_STANDARD_REQUIRED ON
    CXX_EXTENSIONS OFF
    RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/examples)
  foreach(config IN LISTS CMAKE_CONFIGURATION_TYPES)
    string(TOUPPER ${config} config_upper)
    set_target_properties(${target} PROPERTIES
      RUNTIME_OUTPUT_DIRECTORY_${config_upper} ${CMAKE_BINARY_DIR}/examples)
  endforeach()
  poise_target_warnings(${target})
endfunction()
