# SPDX-License-Identifier: MIT
# The robot family of the stability map's sweep (`poise-stability-map --list-family`) and of
# scripts/robot_family.py (`--list --set all`) must be the same 25 robots in the same order.
# Run as `cmake -DEXE=<poise-stability-map> -DPYTHON=<python3> -DSCRIPT=<robot_family.py>
# -P test_family_lists.cmake`.
cmake_minimum_required(VERSION 3.19)

if(NOT EXE OR NOT PYTHON OR NOT SCRIPT)
  message(FATAL_ERROR "usage: cmake -DEXE=<poise-stability-map> -DPYTHON=<python3> -DSCRIPT=<robot_family.py> -P test_family_lists.cmake")
endif()
execute_process(COMMAND "${EXE}" --list-family RESULT_VARIABLE rc_map OUTPUT_VARIABLE map ERROR_VARIABLE err_map)
if(NOT rc_map EQUAL 0)
  message(FATAL_ERROR "poise-stability-map --list-family: exit code ${rc_map}\n${err_map}")
endif()
execute_process(COMMAND "${PYTHON}" "${SCRIPT}" --list --set all
                RESULT_VARIABLE rc_py OUTPUT_VARIABLE py ERROR_VARIABLE err_py)
if(NOT rc_py EQUAL 0)
  message(FATAL_ERROR "robot_family.py --list: exit code ${rc_py}\n${err_py}")
endif()
string(REGEX MATCHALL "[^\n]+" map_lines "${map}")
list(LENGTH map_lines n)
# The reference robot, 2 ends of each of the 4 dimensions, 2^4 corners.
if(NOT n EQUAL 25)
  message(FATAL_ERROR "the map's family has ${n} robots, not 25:\n${map}")
endif()
if(NOT map STREQUAL py)
  message(FATAL_ERROR "the two family lists differ\npoise-stability-map --list-family:\n${map}\nrobot_family.py --list:\n${py}")
endif()
message(STATUS "the two family lists agree (${n} robots)")
