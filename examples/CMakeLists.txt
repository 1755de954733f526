# SPDX-License-Identifier: MIT
# Example programs. Each builds one executable into ${CMAKE_BINARY_DIR}/examples, named
# poise-example-<topic>, and (with POISE_BUILD_TESTS) runs as a CTest test.

function(poise_add_example target output_name source)
  add_executable(${target} ${source})
  target_link_libraries(${target} PRIVATE poise::poise)
  poise_program_properties(${target} ${output_name})
endfunction()

add_subdirectory(sim)

poise_add_example(poise_example_cop_torque poise-example-cop-torque 01_cop_and_torque.cpp)
poise_add_example(poise_example_phase_timeline poise-example-phase-timeline 02_phase_timeline.cpp)
target_include_directories(poise_example_phase_timeline PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})

if(POISE_BUILD_TESTS)
  add_test(NAME example_cop_torque COMMAND poise_example_cop_torque)
  set_tests_properties(example_cop_torque PROPERTIES LABELS example)
  add_test(NAME example_phase_timeline COMMAND poise_example_phase_timeline)
  set_tests_properties(example_phase_timeline PROPERTIES LABELS example)
endif()
