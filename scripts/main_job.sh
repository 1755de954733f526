#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
#
# The main job: builds the stepping demo (Release, the `release` preset, only the
# poise-lateral-stepping target and what it links: about 15 objects), runs the default
# lateral-stepping scenarios (120 s each) into one folder, in Box2D and, for the flat,
# +-0.2 rad and slope-schedule cop runs, also in MuJoCo (skipped, with a note in the log,
# when the binary was built without MuJoCo), draws the figures of the key runs and writes
# the results table.
#
#   scripts/main_job.sh [OUTDIR]
#
# OUTDIR (default: out) receives <name>.summary.json and <name>.csv (every 10th tick) per
# run, figures/ (PNG and GIF of the key runs), results.md and main_job.log. Nothing outside
# OUTDIR and build/release is written (scripts/update_docs.sh copies results.md and the key
# figures into docs/). It fails (non-zero status) when the build, a run, a figure or the
# table fails. Environment: POISE_STEPPING_BIN (a prebuilt poise-lateral-stepping: then
# nothing is built), POISE_PYTHON (default /usr/bin/python3 if present, else python3),
# POISE_DURATION (default 120 s; shorter only for a quick look).
set -euo pipefail

here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
root="$(cd "${here}/.." && pwd)"
outdir="${1:-out}"
bin="${POISE_STEPPING_BIN:-${root}/build/release/examples/poise-lateral-stepping}"
duration="${POISE_DURATION:-120}"
if [[ -n "${POISE_PYTHON:-}" ]]; then
  python="${POISE_PYTHON}"
elif [[ -x /usr/bin/python3 ]]; then
  python=/usr/bin/python3
else
  python=python3
fi

if [[ -z "${POISE_STEPPING_BIN:-}" ]]; then
  echo "main_job.sh: building poise-lateral-stepping (cmake --preset release, then only its target)"
  (cd "${root}" && cmake --preset release > /dev/null && \
    cmake --build --preset release --target poise_lateral_stepping)
fi
if [[ ! -x "${bin}" ]]; then
  echo "main_job.sh: ${bin} not found" >&2
  exit 1
fi
mkdir -p "${outdir}/figures"
log="${outdir}/main_job.log"
: > "${log}"

# name | figures (1: yes) | arguments
scenarios=(
  "cop_flat|1|--controller cop --slope 0"
  "cop_slope_-0.2|0|--controller cop --slope -0.2"
  "cop_slope_-0.1|0|--controller cop --slope -0.1"
  "cop_slope_0.1|0|--controller cop --slope 0.1"
  "cop_slope_0.2|1|--controller cop --slope 0.2"
  "cop_float_flat|0|--controller cop --scalar float --slope 0"
  "cop_float_slope_0.2|0|--controller cop --scalar float --slope 0.2"
  "cop_float_slope_-0.2|0|--controller cop --scalar float --slope -0.2"
  "experiment_flat|0|--controller experiment --slope 0"
  "experiment_slope_0.2|0|--controller experiment --slope 0.2"
  "experiment_paper_profile_flat|0|--controller experiment --experiment-ankle=-0.2:3:2:3 --slope 0"
  "replay_flat|0|--controller replay --slope 0"
  "replay_slope_0.1|0|--controller replay --slope 0.1"
  "replay_slope_0.2|1|--controller replay --slope 0.2"
  "replay_slope_-0.2|0|--controller replay --slope -0.2"
  "cop_mass0.7_slope_0.2|0|--controller cop --mass-scale 0.7 --model-mass-scale 1 --slope 0.2"
  "cop_mass1.5_slope_0.2|0|--controller cop --mass-scale 1.5 --model-mass-scale 1 --slope 0.2"
  "cop_stance0.065_slope_0.2|0|--controller cop --stance 0.065 --model-stance 0.07 --slope 0.2"
  "cop_stance0.075_slope_0.2|0|--controller cop --stance 0.075 --model-stance 0.07 --slope 0.2"
  "cop_foot0.015_slope_0.2|0|--controller cop --foot-half-width 0.015 --slope 0.2"
  "cop_noise0.5_slope_0.2|0|--controller cop --seed 1 --force-noise 0.5 --slope 0.2"
  "cop_schedule|1|--controller cop --slope-schedule 0:0,30:0.2,60:-0.2,120:0"
  "mujoco_cop_flat|0|--engine mujoco --controller cop --slope 0"
  "mujoco_cop_slope_-0.2|0|--engine mujoco --controller cop --slope -0.2"
  "mujoco_cop_slope_0.2|1|--engine mujoco --controller cop --slope 0.2"
  "mujoco_cop_schedule|0|--engine mujoco --controller cop --slope-schedule 0:0,30:0.2,60:-0.2,120:0"
)

# A build without MuJoCo (POISE_BUILD_MUJOCO off or not found) runs the Box2D scenarios only.
if "${bin}" --help | grep -q "mujoco (not in this build)"; then
  kept=()
  for entry in "${scenarios[@]}"; do
    [[ "${entry}" == *"--engine mujoco"* ]] || kept+=("${entry}")
  done
  echo "main_job.sh: this poise-lateral-stepping has no MuJoCo: its $(( ${#scenarios[@]} - ${#kept[@]} )) MuJoCo scenarios are skipped" | tee -a "${log}"
  scenarios=("${kept[@]}")
fi
echo "main_job.sh: ${#scenarios[@]} scenarios, ${duration} s each, into ${outdir}" | tee -a "${log}"
for entry in "${scenarios[@]}"; do
  IFS='|' read -r name figures args <<< "${entry}"
  # shellcheck disable=SC2206  # the arguments are plain words
  argv=(${args})
  plot=()
  if [[ "${figures}" == 1 ]]; then
    plot=(--plot "${outdir}/figures" --name "${name}")
  fi
  echo "== ${name}: ${args}" | tee -a "${log}"
  POISE_PYTHON="${python}" "${bin}" "${argv[@]}" --duration "${duration}" \
    --csv "${outdir}/${name}.csv" --csv-every 10 \
    --summary "${outdir}/${name}.summary.json" "${plot[@]}" 2>&1 | tee -a "${log}"
done

"${python}" "${here}/results_table.py" "${outdir}" > "${outdir}/results.md"
# Every scenario marked for figures must have drawn them (a missing matplotlib, a broken
# plot script or a run that stopped early must not pass as a main job that worked).
missing=0
for entry in "${scenarios[@]}"; do
  IFS='|' read -r name figures args <<< "${entry}"
  [[ "${figures}" == 1 ]] || continue
  if ! compgen -G "${outdir}/figures/${name}_*.png" > /dev/null; then
    echo "main_job.sh: no figure written for ${name}" | tee -a "${log}" >&2
    missing=1
  fi
done
if [[ ! -s "${outdir}/results.md" || ${missing} != 0 ]]; then
  echo "main_job.sh: FAILED (figures or results table missing)" | tee -a "${log}" >&2
  exit 1
fi
count=$(find "${outdir}/figures" -name '*.png' | wc -l)
echo "main_job.sh: wrote ${outdir}/results.md and ${count} figures in ${outdir}/figures/" | tee -a "${log}"
