# SPDX-License-Identifier: MIT
# Example 03 (examples/mujoco/03_mujoco_own_model.cpp) on the generated model: the MJCF that
# poise-lateral-stepping --write-mjcf writes, loaded from the file by MuJoCo's own loader and
# driven by the controller from mjData alone. It must step for 20 s without a fall.
file(MAKE_DIRECTORY "${WORK}")
set(model "${WORK}/robot.xml")
execute_process(COMMAND "${STEPPING}" --write-mjcf "${model}" RESULT_VARIABLE rc ERROR_VARIABLE err)
if(NOT rc EQUAL 0 OR NOT EXISTS "${model}")
  message(FATAL_ERROR "--write-mjcf failed (${rc}): ${err}")
endif()
execute_process(COMMAND "${EXAMPLE}" "${model}" 20 RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
message(STATUS "${out}")
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "the example did not step (exit ${rc}):\n${out}\n${err}")
endif()
string(REGEX MATCH "no fall after 20.0 s: ([0-9]+) steps" found "${out}")
if(NOT found OR CMAKE_MATCH_1 LESS 3)
  message(FATAL_ERROR "expected no fall and at least 3 steps in 20 s:\n${out}")
endif()
