# SPDX-License-Identifier: MIT
# Process-level checks of poise-lateral-stepping (exit codes, --summary JSON, CSV header,
# --plot without python), run as `cmake -DEXE=<binary> -DMODE=<mode> -DWORK=<dir> -P
# test_stepping_cli.cmake`. Needs CMake >= 3.19 (string(JSON)); no python.
cmake_minimum_required(VERSION 3.19)

if(NOT EXE OR NOT MODE)
  message(FATAL_ERROR "usage: cmake -DEXE=<poise-lateral-stepping> -DMODE=help|bad|summary|plot_missing [-DWORK=<dir>] -P test_stepping_cli.cmake")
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
               --noise --force-noise --fault --latency --dropout --push --torque-limit)
    string(FIND "${OUT}" "${flag}" at)
    if(at LESS 0)
      message(FATAL_ERROR "--help does not mention ${flag}")
    endif()
  endforeach()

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
  foreach(case IN LISTS cases)
    string(REPLACE "|" ";" args "${case}")
    run(2 ${args})
    if(ERR STREQUAL "")
      message(FATAL_ERROR "'${args}': exit code 2 but no message on stderr")
    endif()
    if(NOT OUT STREQUAL "")
      message(FATAL_ERROR "'${args}': unexpected stdout: ${OUT}")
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

else()
  message(FATAL_ERROR "unknown MODE ${MODE}")
endif()
