# SPDX-License-Identifier: MIT
# Box2D 2.4 simulation of the paper's robot in the frontal plane: static library
# poise_box2d_sim (alias poise::box2d_sim) linked by the Box2D example, tests and benchmarks.
# Safe to add more than once (tests/box2d adds it itself when the examples are off).
if(TARGET poise_box2d_sim)
  return()
endif()

if(NOT TARGET poise::poise)
  message(FATAL_ERROR "examples/box2d needs the poise::poise target (add the poise project first)")
endif()

# Box2D 2.4: the CMake package (Debian libbox2d-dev ships box2dConfig.cmake), else
# pkg-config, else a plain library search.
set(POISE_BOX2D_LINK "")
if(TARGET box2d::box2d)
  set(POISE_BOX2D_LINK box2d::box2d)
else()
  find_package(box2d 2.4 CONFIG QUIET)
  if(TARGET box2d::box2d)
    set(POISE_BOX2D_LINK box2d::box2d)
  else()
    find_package(PkgConfig QUIET)
    if(PkgConfig_FOUND)
      pkg_check_modules(POISE_BOX2D_PC QUIET IMPORTED_TARGET box2d>=2.4)
    endif()
    if(TARGET PkgConfig::POISE_BOX2D_PC)
      set(POISE_BOX2D_LINK PkgConfig::POISE_BOX2D_PC)
    else()
      find_path(POISE_BOX2D_INCLUDE_DIR box2d/box2d.h)
      find_library(POISE_BOX2D_LIBRARY NAMES box2d)
      if(NOT POISE_BOX2D_INCLUDE_DIR OR NOT POISE_BOX2D_LIBRARY)
        message(FATAL_ERROR "Box2D 2.4 not found (Debian: apt-get install libbox2d-dev)")
      endif()
      add_library(poise_box2d_found INTERFACE)
      target_include_directories(poise_box2d_found SYSTEM INTERFACE ${POISE_BOX2D_INCLUDE_DIR})
      target_link_libraries(poise_box2d_found INTERFACE ${POISE_BOX2D_LIBRARY})
      set(POISE_BOX2D_LINK poise_box2d_found)
    endif()
  endif()
endif()

add_library(poise_box2d_sim STATIC
  src/robot_model.cpp
  src/box2d_robot.cpp
  src/scenario.cpp
  src/disturbances.cpp
  src/stepping_runner.cpp
  src/stepping_cli.cpp
  src/stability_map.cpp)
add_library(poise::box2d_sim ALIAS poise_box2d_sim)
find_package(Threads REQUIRED)
target_include_directories(poise_box2d_sim PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(poise_box2d_sim PUBLIC poise::poise ${POISE_BOX2D_LINK} Threads::Threads)
target_compile_features(poise_box2d_sim PUBLIC cxx_std_17)
set_target_properties(poise_box2d_sim PROPERTIES
  CXX_STANDARD 17
  CXX_STANDARD_REQUIRED ON
  CXX_EXTENSIONS OFF
  POSITION_INDEPENDENT_CODE ON)
poise_target_warnings(poise_box2d_sim)

# The closed-loop runner inlines the whole header-only controller. Unoptimised, one update
# costs about 40 us instead of 0.5 us and a 120 s scenario about 6 s instead of 2 s (Box2D
# is prebuilt and optimised either way), which would make the Debug box2d suite several
# times slower; so this one file is optimised in Debug builds too (the controller itself is
# tested unoptimised by tests/unit and tests/closed_loop).
if(CMAKE_CXX_COMPILER_ID MATCHES "GNU|Clang")
  set_source_files_properties(src/stepping_runner.cpp PROPERTIES
    COMPILE_OPTIONS "$<$<CONFIG:Debug>:-O2>")
endif()

# The Box2D demo: closed-loop lateral stepping (src/lateral_stepping_main.cpp), next to the
# other example programs in ${CMAKE_BINARY_DIR}/examples. POISE_SOURCE_DIR (this build's
# source tree, set at configure time) locates scripts/plot_stepping.py for --plot.
add_executable(poise_lateral_stepping src/lateral_stepping_main.cpp)
target_link_libraries(poise_lateral_stepping PRIVATE poise::box2d_sim)
get_filename_component(POISE_BOX2D_SOURCE_ROOT "${CMAKE_CURRENT_SOURCE_DIR}/../.." ABSOLUTE)
target_compile_definitions(poise_lateral_stepping PRIVATE
  "POISE_SOURCE_DIR=\"${POISE_BOX2D_SOURCE_ROOT}\"")
poise_program_properties(poise_lateral_stepping poise-lateral-stepping)

# The Monte Carlo stability map (src/stability_map_main.cpp; library code in
# src/stability_map.cpp): scripts/update_stability_map.sh runs it and draws the figure.
add_executable(poise_stability_map src/stability_map_main.cpp)
target_link_libraries(poise_stability_map PRIVATE poise::box2d_sim)
poise_program_properties(poise_stability_map poise-stability-map)
