# SPDX-License-Identifier: MIT
# Smoke run of poise-stability-map: a handful of very short episodes and the quick sweeps,
# once on two threads and once on one; every CSV must be identical (results depend on the
# seeds only) and the report must have its sections. No figures, no python. Run as
# `cmake -DEXE=<poise-stability-map> -DWORK=<dir> -P test_stability_map_smoke.cmake`.
cmake_minimum_required(VERSION 3.19)

if(NOT EXE OR NOT WORK)
  message(FATAL_ERROR "usage: cmake -DEXE=<poise-stability-map> -DWORK=<dir> -P test_stability_map_smoke.cmake")
endif()
file(REMOVE_RECURSE "${WORK}")
file(MAKE_DIRECTORY "${WORK}")

foreach(threads 2 1)
  execute_process(COMMAND "${EXE}" --episodes 6 --duration 2 --sweeps quick --threads ${threads}
                          --seed 3 --out "${WORK}/t${threads}" --quiet
                  RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "--threads ${threads}: exit code ${rc}\n${out}\n${err}")
  endif()
endforeach()

foreach(f episodes.csv map_bins.csv slope_sweep.csv push_sweep.csv dead_cell_sweep.csv latency_sweep.csv family_sweep.csv report.md)
  if(NOT EXISTS "${WORK}/t2/${f}")
    message(FATAL_ERROR "missing output ${f}")
  endif()
endforeach()
foreach(f episodes.csv map_bins.csv slope_sweep.csv push_sweep.csv dead_cell_sweep.csv latency_sweep.csv family_sweep.csv)
  file(READ "${WORK}/t2/${f}" a)
  file(READ "${WORK}/t1/${f}" b)
  if(NOT a STREQUAL b)
    message(FATAL_ERROR "${f} differs between 2 threads and 1 thread")
  endif()
endforeach()

file(STRINGS "${WORK}/t2/episodes.csv" rows)
list(LENGTH rows n)
if(NOT n EQUAL 13)  # header + 6 episodes x 2 controllers
  message(FATAL_ERROR "episodes.csv: ${n} lines, expected 13")
endif()
list(GET rows 0 header)
string(FIND "${header}" "episode,seed,controller,slope,mass_scale,noise_n,fault_class,fault,push_ns" at)
if(NOT at EQUAL 0)
  message(FATAL_ERROR "episodes.csv header: ${header}")
endif()
# The quick family: the reference robot runs, the wide corner (x_f = 0.135 m on L = 0.30 m,
# l_B = 0.07 m: its CoG cannot reach the support ankle) is refused by validate().
file(STRINGS "${WORK}/t2/family_sweep.csv" family)
list(LENGTH family n)
if(NOT n EQUAL 3)
  message(FATAL_ERROR "family_sweep.csv: ${n} lines, expected 3")
endif()
list(GET family 1 reference)
list(GET family 2 corner)
if(NOT reference MATCHES "^0\\.350,0\\.07000,0\\.200,0\\.0200,1\\.00,0\\.000,0,stepping,0,")
  message(FATAL_ERROR "family_sweep.csv, the reference robot: ${reference}")
endif()
if(NOT corner MATCHES "^0\\.450,0\\.13500,0\\.300,0\\.0200,1\\.00,0\\.000,1,refused,")
  message(FATAL_ERROR "family_sweep.csv, the wide corner: ${corner}")
endif()
file(READ "${WORK}/t2/report.md" report)
foreach(section "## Headline figures" "## Fall rate per condition" "## Stability map" "## Slope sweep"
                "## Push sweep" "## One dead load cell" "## Latency sweep" "## Robot family")
  string(FIND "${report}" "${section}" at)
  if(at LESS 0)
    message(FATAL_ERROR "report.md lacks '${section}'")
  endif()
endforeach()

# Invalid arguments exit 2 with a message.
foreach(bad "--episodes|x" "--sweeps|some" "--controllers|pid" "--duration|0" "--bogus")
  string(REPLACE "|" ";" args "${bad}")
  execute_process(COMMAND "${EXE}" ${args} RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
  if(NOT rc EQUAL 2 OR err STREQUAL "")
    message(FATAL_ERROR "'${args}': exit code ${rc}, expected 2 with a message\n${err}")
  endif()
endforeach()
