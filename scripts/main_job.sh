#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
#
# The main job's Box2D demo: runs the default lateral-stepping scenarios (120 s each) with
# poise-lateral-stepping into one folder, draws the figures of the key runs and writes the
# results table.
#
#   cmake --workflow --preset release && scripts/main_job.sh [OUTDIR]
#
# OUTDIR (default: out) receives <name>.summary.json and <name>.csv (every 10th tick) per
# run, figures/ (PNG and GIF of the key runs), results.md and main_job.log. Nothing outside
# OUTDIR is written (scripts/update_docs.sh copies results.md and the key figures into
# docs/). Environment: POISE_STEPPING_BIN (default build/release/examples/
# poise-lateral-stepping), POISE_PYTHON (default /usr/bin/python3 if present, else python3),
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

if [[ ! -x "${bin}" ]]; then
  echo "main_job.sh: ${bin} not found; build first: cmake --workflow --preset release" >&2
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
  "experiment_flat|0|--controller experiment --slope 0"
  "experiment_slope_0.2|0|--controller experiment --slope 0.2"
  "experiment_paper_profile_flat|0|--controller experiment --experiment-ankle=-0.2:3:2:3 --slope 0"
  "replay_flat|0|--controller replay --slope 0"
  "replay_slope_0.1|0|--controller replay --slope 0.1"
  "replay_slope_0.2|1|--controller replay --slope 0.2"
  "replay_slope_-0.2|0|--controller replay --slope -0.2"
  "cop_mass0.7_slope_0.2|0|--controller cop --mass-scale 0.7 --slope 0.2"
  "cop_mass1.5_slope_0.2|0|--controller cop --mass-scale 1.5 --slope 0.2"
  "cop_stance0.065_slope_0.2|0|--controller cop --stance 0.065 --slope 0.2"
  "cop_stance0.075_slope_0.2|0|--controller cop --stance 0.075 --slope 0.2"
  "cop_foot0.015_slope_0.2|0|--controller cop --foot-half-width 0.015 --slope 0.2"
  "cop_noise0.5_slope_0.2|0|--controller cop --seed 1 --force-noise 0.5 --slope 0.2"
  "cop_schedule|1|--controller cop --slope-schedule 0:0,30:0.2,60:-0.2,120:0"
)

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
echo "main_job.sh: wrote ${outdir}/results.md and ${outdir}/figures/" | tee -a "${log}"
