#!/usr/bin/env bash
# Deterministic cost of one full controller tick: instructions (Ir) per
# LateralSteppingController<double>::update, counted by valgrind's callgrind inside
# poise_bench::counted_tick only (the trace recording and set-up are not counted).
#
#   scripts/callgrind_tick.sh [POISE_BENCH] [TICKS] [--json FILE]
#
# POISE_BENCH defaults to build/release/benchmarks/poise-bench, TICKS to 20000. Prints, for
# the balance trace (FullTick's inputs) and the stepping trace (every phase), the total
# instructions and instructions per tick. Same binary + same inputs = same count, whatever
# else the machine is doing.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
bench="${1:-${root}/build/release/benchmarks/poise-bench}"
ticks="${2:-20000}"
json=""
if [ "${3:-}" = "--json" ]; then json="${4:?--json needs a file}"; fi
command -v valgrind >/dev/null || { echo "callgrind_tick.sh: valgrind not found (apt-get install valgrind)" >&2; exit 2; }
[ -x "${bench}" ] || { echo "callgrind_tick.sh: ${bench} is not an executable (build the release preset)" >&2; exit 2; }
work="$(mktemp -d)"
trap 'rm -rf "${work}"' EXIT
results=()
for trace in balance stepping; do
  out="${work}/callgrind.${trace}.out"
  valgrind --tool=callgrind --callgrind-out-file="${out}" \
    --toggle-collect='poise_bench::counted_tick*' \
    "${bench}" --count-ticks "${ticks}" --trace "${trace}" >"${work}/${trace}.log" 2>&1
  total="$(grep -E '^(summary|totals):' "${out}" | head -1 | awk '{print $2}')"
  per="$(awk -v t="${total}" -v n="${ticks}" 'BEGIN { printf "%.1f", t / n }')"
  echo "${trace}: ${total} instructions in ${ticks} ticks = ${per} per tick"
  results+=("\"${trace}\": {\"instructions\": ${total}, \"ticks\": ${ticks}, \"per_tick\": ${per}}")
done
if [ -n "${json}" ]; then
  vg="$(valgrind --version)"
  (IFS=,; echo "{\"tool\": \"${vg}\", ${results[*]}}") >"${json}"
fi
