# SPDX-License-Identifier: MIT
# The plant tests (tests/plant): the same sources, built once per engine with
# POISE_TEST_ENGINE naming it, check each plant against physics (statics, the torque and
# angle mapping, energy, the build pose, a PD hold, a fall, creep). CTest plant_box2d, and
# plant_mujoco when the MuJoCo plant is built.
set(POISE_PLANT_TEST_SOURCES
  test_build_pose.cpp
  test_torque_mapping.cpp
  test_statics.cpp
  test_hold_and_fall.cpp
  test_cost.cpp)
set(engines box2d)
if(TARGET poise_mujoco_plant)
  list(APPEND engines mujoco)
endif()
foreach(engine IN LISTS engines)
  set(target poise_plant_tests_${engine})
  add_executable(${target} ${POISE_PLANT_TEST_SOURCES})
  target_link_libraries(${target} PRIVATE poise_doctest_main_cxx17 poise::sim doctest::doctest)
  target_compile_definitions(${target} PRIVATE POISE_TEST_ENGINE=${engine})
  set_target_properties(${target} PROPERTIES CXX_STANDARD 17 CXX_STANDARD_REQUIRED ON CXX_EXTENSIONS OFF)
  poise_target_warnings(${target})
  add_test(NAME plant_${engine} COMMAND ${target})
  set_tests_properties(plant_${engine} PROPERTIES LABELS "${engine};plant" TIMEOUT 300)
endforeach()
