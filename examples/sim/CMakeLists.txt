# SPDX-License-Identifier: MIT
# The simulation examples of the paper's robot in the frontal plane. Libraries (all static,
# SI and docs/conventions.md throughout):
#   poise_sim_plant   (poise::sim_plant)   the robot description and the plant interface
#                                          (robot_model.hpp, plant.hpp);
#   poise_box2d_plant (poise::box2d_plant) the Box2D plant (examples/box2d);
#   poise_mjcf        (poise::mjcf)        the robot as MJCF text (examples/mujoco; no MuJoCo
#                                          library needed);
#   poise_mujoco_plant (poise::mujoco_plant) the MuJoCo plant (examples/mujoco), when
#                                          POISE_HAVE_MUJOCO (cmake/PoiseMujoco.cmake);
#   poise_sim         (poise::sim)         everything a scenario needs over any plant: the
#                                          scenario runner, the CLI, disturbances, the PD
#                                          hold, the Monte Carlo map, make_plant.
# Programs: poise-lateral-stepping (the demo, --engine box2d|mujoco) and poise-stability-map.
# Safe to add more than once (tests/ and benchmarks/ add it when the examples are off).
if(TARGET poise_sim)
  return()
endif()
if(NOT TARGET poise::poise)
  message(FATAL_ERROR "examples/sim needs the poise::poise target (add the poise project first)")
endif()
include(${PROJECT_SOURCE_DIR}/cmake/PoiseMujoco.cmake)
poise_detect_mujoco()

# poise_sim_library(target): the common settings of the simulation libraries.
function(poise_sim_library target)
  target_compile_features(${target} PUBLIC cxx_std_17)
  set_target_properties(${target} PROPERTIES
    CXX_STANDARD 17
    CXX_STANDARD_REQUIRED ON
    CXX_EXTENSIONS OFF
    POSITION_INDEPENDENT_CODE ON)
  poise_target_warnings(${target})
endfunction()

add_library(poise_sim_plant STATIC src/robot_model.cpp src/plant.cpp)
add_library(poise::sim_plant ALIAS poise_sim_plant)
target_include_directories(poise_sim_plant PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(poise_sim_plant PUBLIC poise::poise)
poise_sim_library(poise_sim_plant)

add_subdirectory(${CMAKE_CURRENT_SOURCE_DIR}/../box2d ${CMAKE_CURRENT_BINARY_DIR}/box2d)
add_subdirectory(${CMAKE_CURRENT_SOURCE_DIR}/../mujoco ${CMAKE_CURRENT_BINARY_DIR}/mujoco)

add_library(poise_sim STATIC
  src/engines.cpp
  src/scenario.cpp
  src/disturbances.cpp
  src/stepping_runner.cpp
  src/stepping_cli.cpp
  src/stability_map.cpp)
add_library(poise::sim ALIAS poise_sim)
find_package(Threads REQUIRED)
target_link_libraries(poise_sim PUBLIC poise::sim_plant poise::box2d_plant poise::mjcf Threads::Threads)
if(POISE_HAVE_MUJOCO)
  target_link_libraries(poise_sim PUBLIC poise::mujoco_plant)
  target_compile_definitions(poise_sim PRIVATE POISE_SIM_HAVE_MUJOCO=1)
else()
  target_compile_definitions(poise_sim PRIVATE POISE_SIM_HAVE_MUJOCO=0)
endif()
poise_sim_library(poise_sim)

# The closed-loop runner inlines the whole header-only controller. Unoptimised, one update
# costs about 40 us instead of 0.5 us and a 120 s scenario about 6 s instead of 2 s (the
# engines are prebuilt and optimised either way), which would make the Debug simulation
# suites several times slower; so this one file is optimised in Debug builds too (the
# controller itself is tested unoptimised by tests/unit and tests/closed_loop).
if(CMAKE_CXX_COMPILER_ID MATCHES "GNU|Clang")
  set_source_files_properties(src/stepping_runner.cpp PROPERTIES
    COMPILE_OPTIONS "$<$<CONFIG:Debug>:-O2>")
endif()

# The demo: closed-loop lateral stepping (src/lateral_stepping_main.cpp), next to the other
# example programs in ${CMAKE_BINARY_DIR}/examples. POISE_SOURCE_DIR (this build's source
# tree, set at configure time) locates scripts/plot_stepping.py for --plot.
add_executable(poise_lateral_stepping src/lateral_stepping_main.cpp)
target_link_libraries(poise_lateral_stepping PRIVATE poise::sim)
get_filename_component(POISE_SIM_SOURCE_ROOT "${CMAKE_CURRENT_SOURCE_DIR}/../.." ABSOLUTE)
target_compile_definitions(poise_lateral_stepping PRIVATE
  "POISE_SOURCE_DIR=\"${POISE_SIM_SOURCE_ROOT}\"")
poise_program_properties(poise_lateral_stepping poise-lateral-stepping)

# The Monte Carlo stability map (src/stability_map_main.cpp; library code in
# src/stability_map.cpp): scripts/update_stability_map.sh runs it and draws the figure.
add_executable(poise_stability_map src/stability_map_main.cpp)
target_link_libraries(poise_stability_map PRIVATE poise::sim)
poise_program_properties(poise_stability_map poise-stability-map)
