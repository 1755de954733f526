# SPDX-License-Identifier: MIT
# The Box2D plant of the simulation examples, added by examples/sim: poise_box2d_plant
# (alias poise::box2d_plant), Box2DRobot over Box2D 2.4.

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

add_library(poise_box2d_plant STATIC src/box2d_robot.cpp)
add_library(poise::box2d_plant ALIAS poise_box2d_plant)
target_include_directories(poise_box2d_plant PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(poise_box2d_plant PUBLIC poise::sim_plant ${POISE_BOX2D_LINK})
poise_sim_library(poise_box2d_plant)
