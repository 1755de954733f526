# SPDX-License-Identifier: MIT
# MuJoCo for the simulation examples (examples/mujoco): POISE_BUILD_MUJOCO is AUTO (default:
# built when MuJoCo 2.2 is found and usable), ON (required: configuring fails without it) or
# OFF. Sets POISE_HAVE_MUJOCO (ON/OFF) for the rest of the build.
#
# "Usable": Debian's libmujoco-dev 2.2.2 config lists /usr/include/libqhull_r/ in
# mujoco::mujoco's INTERFACE_INCLUDE_DIRECTORIES without depending on libqhull-dev, and CMake
# refuses to generate a target that links an imported target with a non-existent include
# directory. mujoco.h does not include qhull, so non-existent directories are dropped from
# the imported target; then a program that includes mujoco.h and calls mj_version() must
# compile and link.
include_guard(GLOBAL)

set(POISE_BUILD_MUJOCO "AUTO" CACHE STRING
    "Build the MuJoCo plant and its tests: AUTO (when MuJoCo 2.2 is found and usable), ON (required), OFF")
set_property(CACHE POISE_BUILD_MUJOCO PROPERTY STRINGS AUTO ON OFF)

function(poise_detect_mujoco)
  string(TOUPPER "${POISE_BUILD_MUJOCO}" mode)
  if(mode MATCHES "^(OFF|FALSE|NO|N|0)$")
    set(POISE_HAVE_MUJOCO OFF PARENT_SCOPE)
    message(STATUS "poise: MuJoCo plant off (POISE_BUILD_MUJOCO=${POISE_BUILD_MUJOCO})")
    return()
  endif()
  set(required OFF)
  if(NOT mode STREQUAL "AUTO")
    set(required ON)
  endif()
  set(reason "")
  if(NOT TARGET mujoco::mujoco)
    find_package(mujoco 2.2 CONFIG QUIET)
  endif()
  if(NOT TARGET mujoco::mujoco)
    set(reason "MuJoCo 2.2 not found (Debian: apt-get install libmujoco-dev libqhull-dev)")
  else()
    get_target_property(imported_global mujoco::mujoco IMPORTED_GLOBAL)
    if(NOT imported_global)
      set_target_properties(mujoco::mujoco PROPERTIES IMPORTED_GLOBAL TRUE)
    endif()
    get_target_property(dirs mujoco::mujoco INTERFACE_INCLUDE_DIRECTORIES)
    set(kept "")
    foreach(dir IN LISTS dirs)
      if(EXISTS "${dir}")
        list(APPEND kept "${dir}")
      else()
        message(STATUS "poise: dropping the non-existent include directory ${dir} from mujoco::mujoco "
                       "(Debian's config names libqhull-dev's headers; mujoco.h does not need them)")
      endif()
    endforeach()
    set_target_properties(mujoco::mujoco PROPERTIES INTERFACE_INCLUDE_DIRECTORIES "${kept}")
    include(CheckCXXSourceCompiles)
    set(CMAKE_REQUIRED_LIBRARIES mujoco::mujoco)
    set(CMAKE_REQUIRED_QUIET ON)
    unset(POISE_MUJOCO_LINKS CACHE)  # checked again at every configure (MuJoCo may have changed)
    check_cxx_source_compiles("#include <mujoco/mujoco.h>
int main() { return mj_version() >= 220 ? 0 : 1; }" POISE_MUJOCO_LINKS)
    if(NOT POISE_MUJOCO_LINKS)
      set(reason "MuJoCo found but a program including mujoco/mujoco.h does not build with mujoco::mujoco")
    endif()
  endif()
  if(reason STREQUAL "")
    set(POISE_HAVE_MUJOCO ON PARENT_SCOPE)
    message(STATUS "poise: MuJoCo ${mujoco_VERSION} plant on")
  elseif(required)
    message(FATAL_ERROR "POISE_BUILD_MUJOCO=${POISE_BUILD_MUJOCO}: ${reason}")
  else()
    set(POISE_HAVE_MUJOCO OFF PARENT_SCOPE)
    message(STATUS "poise: MuJoCo plant off: ${reason}")
  endif()
endfunction()
