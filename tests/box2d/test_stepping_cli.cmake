# SPDX-License-Identifier: MIT
# Process-level checks of poise-lateral-stepping (exit codes, --summary JSON, CSV header,
# --plot without python, outputs that cannot be written), run as `cmake -DEXE=<binary>
# -DMODE=<mode> -DWORK=<dir> -P test_stepping_cli.cmake`. Needs CMake >= 3.19 (string(JSON),
# file(CHMOD)); no python.
cmake_minimum_required(VERSION 3.19)

if(NOT EXE OR NOT MODE)
  message(FATAL_ERROR "usage: cmake -DEXE=<poise-lateral-stepping> -DMODE=help|bad|summary|plot_missing|outputs [-DWORK=<dir>] -P test_stepping_cli.cmake")
endif()
if(NOT WORK)
  set(WORK "${CMAKE_CURRENT_BINARY_DIR}/stepping_cli_work")
endif()
file(MAKE_DIRECTORY "${WORK}")

# run(<expected exit code> <args...>): runs EXE, fails unless the exit code matches; leaves
# the output in OUT / ERR.
macro(run expected)
  execute_process(COMMAND "${EXE}" ${ARGN}
                  RESULT_VARIABLE rc OUTPUT_VARIABLE OUT ERROR_VARIABLE ERR)
  if(NOT "${rc}" STREQUAL "${expected}")
    message(FATAL_ERROR "'${ARGN}': exit code ${rc}, expected ${expected}\nstdout: ${OUT}\nstderr: ${ERR}")
  endif()
endmacro()

if(MODE STREQUAL "help")
  run(0 --help)
  foreach(flag --slope --slope-schedule --duration --controller --mass-scale --body-mass
               --leg-mass --foot-half-width --stance --seed --csv --csv-every --summary --plot
               --noise --force-noise --fault --latency --dropout --push --torque-limit
               --experiment-ankle --replay-feedforward --name --scalar --ideal-sensors --real-robot
               --engine --mujoco --write-mjcf)
    string(FIND "${OUT}" "${flag}" at)
    if(at LESS 0)
      message(FATAL_ERROR "--help does not mention ${flag}")
    endif()
  endforeach()
  string(FIND "${OUT}" "except --fault and --push, which are repeatable" at)
  if(at LESS 0)
    message(FATAL_ERROR "--help does not say which flags are repeatable\n${OUT}")
  endif()
  # The experiment profile's default is printed from the code; STEPPING.md must agree.
  if(NOT OUT MATCHES "experiment: support-ankle offset profile[^(]*\\(default ([-+0-9.eE:]+); the paper's robot: ([-+0-9.eE:]+)\\)")
    message(FATAL_ERROR "--help does not state the --experiment-ankle default\n${OUT}")
  endif()
  set(ankle_default "${CMAKE_MATCH_1}")
  set(ankle_paper "${CMAKE_MATCH_2}")
  if(ankle_default STREQUAL ankle_paper)
    message(FATAL_ERROR "--experiment-ankle: default and paper profile both ${ankle_default}")
  endif()
  set(stepping_md "${CMAKE_CURRENT_LIST_DIR}/../../examples/sim/STEPPING.md")
  if(NOT EXISTS "${stepping_md}")
    message(FATAL_ERROR "${stepping_md} is missing (the demo's documentation moved?)")
  endif()
  file(READ "${stepping_md}" md)
  string(REGEX REPLACE "[ \n]+" " " md "${md}")
  string(FIND "${md}" "default support-ankle profile of `LateralSteppingConfig::single_support.experiment.ankle`, `${ankle_default}`" at)
  string(FIND "${md}" "The paper's profile, `${ankle_paper}`" at_paper)
  if(at LESS 0 OR at_paper LESS 0)
    message(FATAL_ERROR "examples/sim/STEPPING.md does not give the --experiment-ankle default ${ankle_default} (paper ${ankle_paper}) that --help prints")
  endif()

elseif(MODE STREQUAL "bad")
  # Each case: arguments separated by '|'; every one must exit 2 with a message on stderr.
  set(cases
    "--bogus"
    "--slope|abc"
    "--slope|1.5"
    "--slope|-1.6"
    "--slope|0.1|--slope-schedule|0:0,1:0.1"
    "--slope-schedule|0:0,1:x"
    "--duration|-1"
    "--duration|ten"
    "--mass-scale|-1"
    "--body-mass|0"
    "--leg-mass|-3"
    "--controller|pid"
    "--scalar|half"
    "--scalar"
    "--scalar|float|--scalar|double"
    "--scalar|float|--controller|replay"
    "--csv-every|0"
    "--seed|x"
    "--stance|0.3"
    "--stance"
    "--noise|1"
    "--dropout|0.2"
    "--fault|dead:XX@1"
    "--fault|melt:RO@1"
    "--push|1"
    "--latency|x"
    "--torque-limit|0")
  # Refusals of what the run would silently ignore: "FLAG=>args"; stderr must name FLAG.
  set(named_cases
    # slope schedule: negative, decreasing, three points at one time, a step at t = 0
    "--slope-schedule=>--slope-schedule|-1:0,5:0.1"
    "--slope-schedule=>--slope-schedule|0:0,-2:0.1"
    "--slope-schedule=>--slope-schedule|0:0,5:0.1,4:0"
    "--slope-schedule=>--slope-schedule|0:0,2:0,2:0.1,2:0.2"
    "--slope-schedule=>--slope-schedule|0:0,0:0.1"
    # a flag given twice (only --fault and --push are repeatable)
    "--duration=>--duration|3|--duration|4"
    "--noise=>--seed|1|--noise|1|--noise|2"
    "--force-noise=>--seed|1|--noise|1|--force-noise|2"
    "--slope=>--slope|0.1|--slope|0.2"
    "--slope-schedule=>--slope-schedule|0:0|--slope-schedule|0:0.1"
    "--controller=>--controller|cop|--controller=replay"
    "--experiment-ankle=>--experiment-ankle|-0.2:3:2:3|--experiment-ankle=-0.2:3:2:3"
    "--replay-feedforward=>--replay-feedforward|--replay-feedforward"
    "--seed=>--seed|1|--seed|2"
    "--latency=>--latency|1|--latency|2"
    "--dropout=>--seed|1|--dropout|0.1|--dropout|0.2"
    "--torque-limit=>--torque-limit|5|--torque-limit|6"
    "--mass-scale=>--mass-scale|1|--mass-scale|1.1"
    "--body-mass=>--body-mass|2.5|--body-mass|2.5"
    "--leg-mass=>--leg-mass|1|--leg-mass|1.2"
    "--foot-half-width=>--foot-half-width|0.02|--foot-half-width|0.02"
    "--stance=>--stance|0.07|--stance|0.08"
    "--csv=>--csv|a.csv|--csv|b.csv"
    "--csv-every=>--csv-every|1|--csv-every|2"
    "--summary=>--summary|a.json|--summary|b.json"
    "--plot=>--plot|a|--plot|b"
    "--name=>--name|a|--name|b"
    "--help=>--help|-h"
    "--ideal-sensors=>--ideal-sensors|--ideal-sensors"
    # --real-robot is the default now (accepted, no effect): not with --ideal-sensors
    "--ideal-sensors=>--real-robot|--ideal-sensors"
    # a --fault or --push at or after the end (also of the default 120 s)
    "--fault=>--fault|dead:RO@120"
    "--fault=>--duration|5|--fault|dead:RO@5"
    "--fault=>--fault|dead:RO@1|--fault|stuck:LI@9|--duration|8"
    "--push=>--push|0.6@130"
    "--push=>--duration|10|--push|0.6@10.5"
    # a missing value: the next argument is an option
    "--stance=>--stance|--duration|3"
    "--slope=>--slope|--duration|3"
    "--csv=>--csv|--summary|s.json"
    "--summary=>--summary|--csv|a.csv"
    "--plot=>--plot|--name|x"
    "--name=>--name|-h"
    "--fault=>--fault|--push|1@2"
    "--experiment-ankle=>--experiment-ankle|--controller|experiment"
    # engines and MuJoCo's settings
    "--engine=>--engine|ode"
    "--engine=>--engine"
    "--mujoco=>--mujoco|speed=3"
    "--mujoco=>--mujoco|solref=0.0001:1"
    "--mujoco=>--mujoco|substeps"
    "--write-mjcf=>--write-mjcf|--duration|3")
  foreach(case IN LISTS cases named_cases)
    set(flag "")
    string(FIND "${case}" "=>" sep)
    if(sep GREATER 0)
      string(SUBSTRING "${case}" 0 ${sep} flag)
      math(EXPR sep "${sep} + 2")
      string(SUBSTRING "${case}" ${sep} -1 case)
    endif()
    string(REPLACE "|" ";" args "${case}")
    run(2 ${args})
    if(ERR STREQUAL "")
      message(FATAL_ERROR "'${args}': exit code 2 but no message on stderr")
    endif()
    if(NOT OUT STREQUAL "")
      message(FATAL_ERROR "'${args}': unexpected stdout: ${OUT}")
    endif()
    if(flag)
      string(FIND "${ERR}" "${flag}" at)
      if(at LESS 0)
        message(FATAL_ERROR "'${args}': the message does not name ${flag}: ${ERR}")
      endif()
    endif()
  endforeach()

elseif(MODE STREQUAL "summary")
  set(json_file "${WORK}/cli.summary.json")
  set(csv_file "${WORK}/cli.csv")
  file(REMOVE "${json_file}" "${csv_file}")
  run(0 --slope 0.1 --duration 3 --summary "${json_file}" --csv "${csv_file}" --csv-every 100)
  if(NOT EXISTS "${json_file}")
    message(FATAL_ERROR "--summary did not write ${json_file}")
  endif()
  file(READ "${json_file}" json)
  foreach(key fell fall_time_s steps_completed sim_time_s wall_time_s realtime_factor
              cop_tracking_rms_mm mean_phi_rad max_abs_phi_rad controller slope
              controller_update_ns_median)
    string(JSON type ERROR_VARIABLE jerr TYPE "${json}" ${key})
    if(jerr)
      message(FATAL_ERROR "summary JSON lacks \"${key}\": ${jerr}\n${json}")
    endif()
  endforeach()
  string(JSON v GET "${json}" controller)
  string(JSON fell TYPE "${json}" fell)
  string(JSON fall TYPE "${json}" fall_time_s)
  string(JSON slope_type TYPE "${json}" slope)
  string(JSON slope GET "${json}" slope)
  string(JSON sim GET "${json}" sim_time_s)
  if(NOT v STREQUAL "cop" OR NOT fell STREQUAL "BOOLEAN" OR NOT fall STREQUAL "NULL"
     OR NOT slope_type STREQUAL "NUMBER" OR slope LESS 0.0999 OR slope GREATER 0.1001
     OR sim LESS 2.999 OR sim GREATER 3.001)
    message(FATAL_ERROR "unexpected summary values: controller ${v}, fell ${fell}, fall_time_s ${fall}, slope ${slope_type} ${slope}, sim_time_s ${sim}\n${json}")
  endif()
  file(STRINGS "${csv_file}" lines)
  list(LENGTH lines n)
  if(NOT n EQUAL 31)  # header + 3000 ticks / 100
    message(FATAL_ERROR "CSV: ${n} lines, expected 31")
  endif()
  list(GET lines 0 header)
  string(FIND "${header}" "t,phase,cop_ref,cop,phi,com_x,com_y,tau_RA,tau_RH,tau_LH,tau_LA,F_RO,F_RI,F_LI,F_LO,slope" at)
  if(NOT at EQUAL 0)
    message(FATAL_ERROR "CSV header: ${header}")
  endif()

  # Without --summary the JSON goes to stdout; a schedule is reported as its string.
  run(0 --slope-schedule "0:0,1:0.1" --duration 1)
  string(JSON slope_type TYPE "${OUT}" slope)
  string(JSON slope GET "${OUT}" slope)
  if(NOT slope_type STREQUAL "STRING" OR NOT slope STREQUAL "0:0,1:0.1")
    message(FATAL_ERROR "schedule summary on stdout: slope ${slope_type} '${slope}'\n${OUT}")
  endif()

  # Command lines that must still be accepted (negative values, --flag=VALUE, a schedule
  # with a step, repeatable --fault and --push).
  foreach(valid "--slope|-0.2|--duration|0.2"
                "--controller|experiment|--experiment-ankle=-0.2:3:2:3|--duration|0.2"
                "--slope-schedule|0:0,30:0.2,60:-0.2,120:0|--duration|0.2"
                "--slope-schedule|0:0,0.1:0,0.1:0.05|--duration|0.2"
                "--fault|dead:RO@5|--push|0.6@9.4|--duration|10"
                "--fault|dead:RO@0.1|--fault|bias=-2:LI@0.2|--push|0.1@0.1|--push=-0.1@0.3|--duration|0.5")
    string(REPLACE "|" ";" args "${valid}")
    run(0 ${args})
  endforeach()

  # Faults, pushes and the rest are recorded in the summary.
  run(0 --duration 2 --seed 2 --noise 0.3 --fault dead:RO@1 --fault "spike=+150:LI@1.5"
        --push "0.2@1.2" --latency 1 --dropout 0.05 --torque-limit 9)
  foreach(key reached_safe_state safe_state_time_s first_fault_time_s steps_before_first_fault
              steps_after_first_fault faults pushes latency_ticks dropout dropped_frames torque_limit_nm
              outcome status_seen)
    string(JSON type ERROR_VARIABLE jerr TYPE "${OUT}" ${key})
    if(jerr)
      message(FATAL_ERROR "summary JSON lacks \"${key}\": ${jerr}\n${OUT}")
    endif()
  endforeach()
  string(JSON nf LENGTH "${OUT}" faults)
  string(JSON np LENGTH "${OUT}" pushes)
  string(JSON spec GET "${OUT}" faults 1 spec)
  string(JSON lat GET "${OUT}" latency_ticks)
  string(JSON first GET "${OUT}" first_fault_time_s)
  string(JSON safe TYPE "${OUT}" reached_safe_state)
  if(NOT nf EQUAL 2 OR NOT np EQUAL 1 OR NOT spec STREQUAL "spike=+150:LI@1.5:0.005" OR NOT lat EQUAL 1
     OR NOT first EQUAL 1 OR NOT safe STREQUAL "BOOLEAN")
    message(FATAL_ERROR "fault summary: ${nf} faults, ${np} pushes, spec '${spec}', latency ${lat}, first ${first}, safe ${safe}\n${OUT}")
  endif()

elseif(MODE STREQUAL "outputs")
  # Outputs that cannot be written are refused before the simulation starts (exit 2, the
  # flag named, nothing written). --duration 100000 would take minutes to simulate: the
  # TIMEOUT catches a run that starts anyway.
  set(d "${WORK}/out")
  file(REMOVE_RECURSE "${d}")
  file(MAKE_DIRECTORY "${d}/sub")
  file(WRITE "${d}/afile" "keep")
  set(cases
    "--summary=>--summary|${d}/missing/s.json"
    "--csv=>--csv|${d}/missing/c.csv"
    "--summary=>--summary|${d}/sub"
    "--csv=>--csv|${d}/sub"
    "--summary=>--summary|${d}/afile/s.json"
    "--plot=>--plot|${d}/afile"
    "--plot=>--plot|${d}/afile/figs"
    "--plot=>--plot|${d}/sub|--name|sub2"  # DIR/NAME.csv is a directory (made below)
    "--summary=>--csv|${d}/c.csv|--summary|${d}/c.csv"
    "--summary=>--plot|${d}/figs|--summary|${d}/figs/stepping.csv"
    "--summary=>--plot|${d}/figs/inner|--summary|${d}/figs"
    "--summary=>--plot|${d}/figs|--summary|${d}/other/s.json")
  # DIR/NAME.csv of --plot without --csv must not be a directory either.
  file(MAKE_DIRECTORY "${d}/sub/sub2.csv")
  # A read-only directory (only checkable when not running as root).
  file(MAKE_DIRECTORY "${d}/ro")
  file(CHMOD "${d}/ro" PERMISSIONS OWNER_READ OWNER_EXECUTE GROUP_READ GROUP_EXECUTE)
  execute_process(COMMAND "${CMAKE_COMMAND}" -E touch "${d}/ro/probe" RESULT_VARIABLE ro_rc
                  OUTPUT_QUIET ERROR_QUIET)
  if(ro_rc EQUAL 0)
    file(REMOVE "${d}/ro/probe")
    message(STATUS "running as a user who can write into a read-only directory (root?): read-only cases skipped")
  else()
    list(APPEND cases "--summary=>--summary|${d}/ro/s.json" "--csv=>--csv|${d}/ro/c.csv"
                      "--plot=>--plot|${d}/ro" "--plot=>--plot|${d}/ro/figs")
  endif()
  file(GLOB_RECURSE before LIST_DIRECTORIES true "${d}/*")
  foreach(case IN LISTS cases)
    string(FIND "${case}" "=>" sep)
    string(SUBSTRING "${case}" 0 ${sep} flag)
    math(EXPR sep "${sep} + 2")
    string(SUBSTRING "${case}" ${sep} -1 case)
    string(REPLACE "|" ";" args "${case}")
    execute_process(COMMAND "${EXE}" --duration 100000 ${args} TIMEOUT 60
                    RESULT_VARIABLE rc OUTPUT_VARIABLE OUT ERROR_VARIABLE ERR)
    if(NOT rc STREQUAL "2")
      message(FATAL_ERROR "'${args}': exit code ${rc}, expected 2 before any simulation\nstdout: ${OUT}\nstderr: ${ERR}")
    endif()
    string(FIND "${ERR}" "${flag}" at)
    if(NOT OUT STREQUAL "" OR at LESS 0)
      message(FATAL_ERROR "'${args}': stdout '${OUT}', stderr does not name ${flag}: ${ERR}")
    endif()
    file(GLOB_RECURSE after LIST_DIRECTORIES true "${d}/*")
    if(NOT after STREQUAL before)
      message(FATAL_ERROR "'${args}': files were written or removed\nbefore: ${before}\nafter: ${after}")
    endif()
  endforeach()
  file(READ "${d}/afile" kept)
  if(NOT kept STREQUAL "keep")
    message(FATAL_ERROR "an existing file was changed: '${kept}'")
  endif()
  file(CHMOD "${d}/ro" PERMISSIONS OWNER_READ OWNER_WRITE OWNER_EXECUTE)

  # Still fine: a summary inside the directory that --plot creates, then writes into.
  execute_process(COMMAND "${CMAKE_COMMAND}" -E env POISE_PYTHON=poise-no-such-python-3
                          "${EXE}" --duration 0.5 --csv-every 100 --plot "${d}/new/figs"
                          --summary "${d}/new/figs/run.json"
                  RESULT_VARIABLE rc OUTPUT_VARIABLE OUT ERROR_VARIABLE ERR)
  if(NOT rc EQUAL 0 OR NOT EXISTS "${d}/new/figs/run.json" OR NOT EXISTS "${d}/new/figs/stepping.csv")
    message(FATAL_ERROR "--plot DIR --summary DIR/run.json: exit code ${rc}, or outputs missing\n${ERR}")
  endif()
  file(GLOB_RECURSE probes "${d}/*write-test*")
  if(probes)
    message(FATAL_ERROR "probe files left behind: ${probes}")
  endif()

elseif(MODE STREQUAL "plot_missing")
  # No usable python: the run still succeeds (exit 0) and says why there are no figures.
  execute_process(COMMAND "${CMAKE_COMMAND}" -E env POISE_PYTHON=poise-no-such-python-3
                          "${EXE}" --duration 1 --plot "${WORK}/figs" --summary "${WORK}/p.json"
                  RESULT_VARIABLE rc OUTPUT_VARIABLE OUT ERROR_VARIABLE ERR)
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "--plot without python: exit code ${rc}\n${ERR}")
  endif()
  string(FIND "${ERR}" "figures skipped" at)
  if(at LESS 0 OR NOT EXISTS "${WORK}/p.json" OR NOT EXISTS "${WORK}/figs/stepping.csv")
    message(FATAL_ERROR "--plot without python: no 'figures skipped' message or missing outputs\n${ERR}")
  endif()

elseif(MODE STREQUAL "engines")
  # --write-mjcf works in every build: the model of the robot the flags describe, no run.
  set(mjcf "${WORK}/robot.xml")
  file(REMOVE "${mjcf}")
  run(0 --write-mjcf "${mjcf}" --stance 0.08 --slope 0.1)
  file(READ "${mjcf}" xml)
  foreach(text "<mujoco model=\"poise_lateral_robot\">" "name=\"edge_LO\"" "stance 2 x_f = 0.16 m")
    string(FIND "${xml}" "${text}" at)
    if(at LESS 0)
      message(FATAL_ERROR "--write-mjcf: the model lacks '${text}'\n${xml}")
    endif()
  endforeach()
  if(NOT OUT STREQUAL "")
    message(FATAL_ERROR "--write-mjcf ran a scenario: ${OUT}")
  endif()
  # The summary names the engine; MuJoCo, when this build has it, also its settings.
  run(0 --duration 0.5)
  string(JSON engine GET "${OUT}" engine)
  if(NOT engine STREQUAL "box2d")
    message(FATAL_ERROR "default engine ${engine}, expected box2d")
  endif()
  run(0 --help)
  string(FIND "${OUT}" "mujoco (not in this build)" absent)
  if(absent LESS 0)
    run(0 --engine mujoco --mujoco substeps=2,armature=body --duration 0.5)
    string(JSON engine GET "${OUT}" engine)
    string(JSON settings GET "${OUT}" mujoco)
    string(FIND "${settings}" "substeps=2" s1)
    string(FIND "${settings}" "armature=body" s2)
    if(NOT engine STREQUAL "mujoco" OR s1 LESS 0 OR s2 LESS 0)
      message(FATAL_ERROR "--engine mujoco: engine ${engine}, settings ${settings}\n${OUT}")
    endif()
  else()
    run(2 --engine mujoco)
    string(FIND "${ERR}" "not in this build" at)
    if(at LESS 0)
      message(FATAL_ERROR "--engine mujoco without MuJoCo: ${ERR}")
    endif()
  endif()

else()
  message(FATAL_ERROR "unknown MODE ${MODE}")
endif()
