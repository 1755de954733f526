# SPDX-License-Identifier: MIT
# Box2D's own plant tests (examples/box2d; the engine-generic ones are tests/plant) and the
# closed-loop scenarios in Box2D: executables poise_box2d_tests (CTest box2d_plant) and
# poise_box2d_stepping_tests.
if(NOT TARGET doctest::doctest)
  find_package(doctest REQUIRED)
endif()
if(NOT TARGET poise_sim)
  # The examples are off (or added later): build the simulation libraries here. Their
  # CMakeLists returns early when the target already exists.
  add_subdirectory(${CMAKE_CURRENT_SOURCE_DIR}/../../examples/sim ${CMAKE_CURRENT_BINARY_DIR}/poise_sim)
endif()

add_executable(poise_box2d_tests
  test_box2d_bodies.cpp
  test_slope_schedule.cpp)
target_link_libraries(poise_box2d_tests PRIVATE poise_doctest_main_cxx17 poise::sim doctest::doctest)
set_target_properties(poise_box2d_tests PROPERTIES
  CXX_STANDARD 17
  CXX_STANDARD_REQUIRED ON
  CXX_EXTENSIONS OFF)
poise_target_warnings(poise_box2d_tests)
add_test(NAME box2d_plant COMMAND poise_box2d_tests)
set_tests_properties(box2d_plant PROPERTIES LABELS box2d TIMEOUT 300)

# Closed-loop stepping scenarios (poise_sim::run_stepping) and the poise-lateral-stepping
# CLI: executable poise_box2d_stepping_tests, one CTest test per doctest suite so that
# `ctest -j` runs the 120 s scenarios in parallel.
add_executable(poise_box2d_stepping_tests
  test_stepping.cpp
  test_stepping_cli.cpp
  test_faults.cpp
  test_robot_family.cpp)
target_link_libraries(poise_box2d_stepping_tests PRIVATE poise_doctest_main_cxx17 poise::sim doctest::doctest)
set_target_properties(poise_box2d_stepping_tests PROPERTIES
  CXX_STANDARD 17
  CXX_STANDARD_REQUIRED ON
  CXX_EXTENSIONS OFF)
poise_target_warnings(poise_box2d_stepping_tests)
foreach(suite stepping_slopes stepping_robustness stepping_runner fault_injection faults_flat
              faults_slope disturbances)
  add_test(NAME box2d_${suite} COMMAND poise_box2d_stepping_tests --test-suite=${suite})
  set_tests_properties(box2d_${suite} PROPERTIES LABELS box2d TIMEOUT 300)
endforeach()
# The robot family (docs/robustness.md): one CTest test per robot, 120 s each.
foreach(robot wide_stance wide_feet heavy small short_wide short_narrow long_narrow)
  add_test(NAME box2d_family_${robot}
           COMMAND poise_box2d_stepping_tests --test-suite=robot_family "--test-case=family ${robot}:*")
  # Exactly one test case must have run and passed (a filter that matches nothing passes).
  set_tests_properties(box2d_family_${robot} PROPERTIES LABELS box2d TIMEOUT 300
                       PASS_REGULAR_EXPRESSION "test cases: +1 \\| +1 passed \\| +0 failed")
endforeach()
# Fault scenarios that still fall go into a doctest suite faults_known_falls as should_fail
# cases, with an entry here (LABELS "box2d;known_failure"; it passes while they fall and
# fails once one stands). None at present: the four +5 N bias scenarios stand since the
# load-cell offset estimation became the default and are in faults_flat / faults_slope.

if(TARGET poise_lateral_stepping)
  foreach(mode help bad summary plot_missing outputs engines)
    add_test(NAME box2d_stepping_cli_${mode}
             COMMAND ${CMAKE_COMMAND} -DEXE=$<TARGET_FILE:poise_lateral_stepping> -DMODE=${mode}
                     -DWORK=${CMAKE_CURRENT_BINARY_DIR}/stepping_cli_${mode}
                     -P ${CMAKE_CURRENT_SOURCE_DIR}/test_stepping_cli.cmake)
    set_tests_properties(box2d_stepping_cli_${mode} PROPERTIES LABELS "box2d;example" TIMEOUT 120)
  endforeach()
endif()

# Smoke run of the Monte Carlo program (a few 2 s episodes, quick sweeps, 1 vs 2 threads).
if(TARGET poise_stability_map)
  add_test(NAME box2d_stability_map_smoke
           COMMAND ${CMAKE_COMMAND} -DEXE=$<TARGET_FILE:poise_stability_map>
                   -DWORK=${CMAKE_CURRENT_BINARY_DIR}/stability_map_smoke
                   -P ${CMAKE_CURRENT_SOURCE_DIR}/test_stability_map_smoke.cmake)
  set_tests_properties(box2d_stability_map_smoke PROPERTIES LABELS "box2d;example" TIMEOUT 120)
endif()

# The robot family is listed twice: in the map's sweep (poise_sim::family_robots) and in
# scripts/robot_family.py, which makes the tables of docs/robustness.md. The two lists must
# be the same robots in the same order.
find_package(Python3 COMPONENTS Interpreter QUIET)
if(TARGET poise_stability_map AND Python3_Interpreter_FOUND)
  add_test(NAME box2d_family_lists_agree
           COMMAND ${CMAKE_COMMAND} -DEXE=$<TARGET_FILE:poise_stability_map> -DPYTHON=${Python3_EXECUTABLE}
                   -DSCRIPT=${PROJECT_SOURCE_DIR}/scripts/robot_family.py
                   -P ${CMAKE_CURRENT_SOURCE_DIR}/test_family_lists.cmake)
  set_tests_properties(box2d_family_lists_agree PROPERTIES LABELS "box2d;example" TIMEOUT 60)
endif()
