# SPDX-License-Identifier: MIT
# The MuJoCo half of the simulation examples, added by examples/sim: poise_mjcf (the robot
# as MJCF text; plain C++, always built) and, with POISE_HAVE_MUJOCO, poise_mujoco_plant
# (MujocoRobot, linking MuJoCo 2.2).
add_library(poise_mjcf STATIC src/mjcf_model.cpp)
add_library(poise::mjcf ALIAS poise_mjcf)
target_include_directories(poise_mjcf PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(poise_mjcf PUBLIC poise::sim_plant)
poise_sim_library(poise_mjcf)

if(POISE_HAVE_MUJOCO)
  add_library(poise_mujoco_plant STATIC src/mujoco_robot.cpp)
  add_library(poise::mujoco_plant ALIAS poise_mujoco_plant)
  target_link_libraries(poise_mujoco_plant PUBLIC poise::mjcf PRIVATE mujoco::mujoco)
  poise_sim_library(poise_mujoco_plant)
endif()

# Example 03: poise driving a MuJoCo model from its mjData with MuJoCo's C API only (what a
# user with a model of their own writes; examples/mujoco/README.md, "Your own model").
if(POISE_HAVE_MUJOCO)
  add_executable(poise_example_mujoco 03_mujoco_own_model.cpp)
  target_link_libraries(poise_example_mujoco PRIVATE poise::poise mujoco::mujoco)
  poise_program_properties(poise_example_mujoco poise-example-mujoco)
endif()
