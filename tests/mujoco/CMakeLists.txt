# SPDX-License-Identifier: MIT
# MuJoCo's own tests (examples/mujoco): the generated MJCF (poise_mjcf, built without MuJoCo
# too) and, with the MuJoCo plant, the model MuJoCo compiles from it and the closed-loop
# scenarios of tests/box2d/test_stepping.cpp in MuJoCo. The engine-generic plant tests:
# tests/plant (plant_mujoco).
add_executable(poise_mjcf_tests test_mjcf.cpp)
target_link_libraries(poise_mjcf_tests PRIVATE poise_doctest_main_cxx17 poise::sim doctest::doctest)
if(TARGET poise_mujoco_plant)
  target_sources(poise_mjcf_tests PRIVATE test_mujoco_model.cpp)
  target_link_libraries(poise_mjcf_tests PRIVATE mujoco::mujoco)
endif()
set_target_properties(poise_mjcf_tests PROPERTIES CXX_STANDARD 17 CXX_STANDARD_REQUIRED ON CXX_EXTENSIONS OFF)
poise_target_warnings(poise_mjcf_tests)
add_test(NAME mujoco_model COMMAND poise_mjcf_tests)
set_tests_properties(mujoco_model PROPERTIES LABELS mujoco TIMEOUT 120)

if(TARGET poise_mujoco_plant)
  add_executable(poise_mujoco_stepping_tests ${PROJECT_SOURCE_DIR}/tests/box2d/test_stepping.cpp)
  target_link_libraries(poise_mujoco_stepping_tests PRIVATE poise_doctest_main_cxx17 poise::sim doctest::doctest)
  target_compile_definitions(poise_mujoco_stepping_tests PRIVATE POISE_TEST_ENGINE=mujoco)
  set_target_properties(poise_mujoco_stepping_tests PROPERTIES CXX_STANDARD 17 CXX_STANDARD_REQUIRED ON CXX_EXTENSIONS OFF)
  poise_target_warnings(poise_mujoco_stepping_tests)
  foreach(suite stepping_slopes stepping_robustness)
    add_test(NAME mujoco_${suite} COMMAND poise_mujoco_stepping_tests --test-suite=${suite})
    set_tests_properties(mujoco_${suite} PROPERTIES LABELS mujoco TIMEOUT 300)
  endforeach()
  # Scenarios that fall in MuJoCo and stand in Box2D (docs/robustness.md, "Two engines"): the
  # test passes while they fall, and fails once one stands (then move it to the suites above).
  add_test(NAME mujoco_known_falls COMMAND poise_mujoco_stepping_tests --test-suite=stepping_known_falls)
  set_tests_properties(mujoco_known_falls PROPERTIES LABELS "mujoco;known_failure" TIMEOUT 300)
endif()

# Example 03 on the model that poise-lateral-stepping --write-mjcf writes: it must step.
if(TARGET poise_example_mujoco AND TARGET poise_lateral_stepping)
  add_test(NAME example_mujoco_own_model
           COMMAND ${CMAKE_COMMAND} -DSTEPPING=$<TARGET_FILE:poise_lateral_stepping>
                   -DEXAMPLE=$<TARGET_FILE:poise_example_mujoco> -DWORK=${CMAKE_CURRENT_BINARY_DIR}/own_model
                   -P ${CMAKE_CURRENT_SOURCE_DIR}/run_own_model.cmake)
  set_tests_properties(example_mujoco_own_model PROPERTIES LABELS "mujoco;example" TIMEOUT 120)
endif()
