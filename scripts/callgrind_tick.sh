#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
# Deterministic cost of one full controller tick: instructions (Ir) per
# LateralSteppingController<double>::update, counted by valgrind's callgrind inside
# poise_bench::counted_tick only (the trace recording and set-up are not counted), and the
# same for the hand-written baseline (benchmarks/baselines/hand_written_tick.hpp) inside
# poise_bench::counted_hand_written_tick, on the same trace values.
#
#   scripts/callgrind_tick.sh [POISE_BENCH] [TICKS] [--json FILE]
#
# POISE_BENCH defaults to build/release/benchmarks/poise-bench, TICKS to 20000. Prints, for
# the balance trace (FullTick's inputs) and the stepping trace (every phase), the library's
# total instructions and instructions per tick; for the balance trace also the hand-written
# tick's and the ratio library / hand-written. The stepping trace has no hand-written figure:
# the baseline implements the balance configuration only (phase.steps = 0, no stepping
# phases). Same binary + same inputs = same count, whatever else the machine is doing.
# The two implementations' torque checksums are compared (they must agree to rounding,
# relative 1e-12: tests/baselines);
# a mismatch is reported on stderr and in the JSON ("checksums_equal": false).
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

# count TRACE IMPL PATTERN: runs poise-bench under callgrind, collecting inside PATTERN only;
# sets total, per, top (JSON list of the largest self costs) and checksum.
count() {
  local trace="$1" impl="$2" pattern="$3"
  local out="${work}/callgrind.${trace}.${impl}.out" log="${work}/${trace}.${impl}.log"
  valgrind --tool=callgrind --callgrind-out-file="${out}" --toggle-collect="${pattern}" \
    "${bench}" --count-ticks "${ticks}" --trace "${trace}" --impl "${impl}" >"${log}" 2>&1 ||
    { cat "${log}" >&2; echo "callgrind_tick.sh: poise-bench failed (${trace}, ${impl})" >&2; exit 1; }
  total="$(grep -E '^(summary|totals):' "${out}" | head -1 | awk '{print $2}')"
  per="$(awk -v t="${total}" -v n="${ticks}" 'BEGIN { printf "%.1f", t / n }')"
  checksum="$(sed -n 's/.*"checksum": \([^}]*\)}.*/\1/p' "${log}" | tail -1)"
  # Where the instructions go: the functions with the largest self cost (inlined code counts
  # in the function it was inlined into).
  top="$(callgrind_annotate --threshold=95 "${out}" 2>/dev/null | /usr/bin/env python3 -c '
import json, re, sys
n = int(sys.argv[1])
rows = []
for line in sys.stdin:
    m = re.match(r"^\s*([0-9,]+) \(\s*[0-9.]+%\)\s+(\S.*?:.*?)(?: \[.*\])?$", line)
    if not m or "PROGRAM TOTALS" in line:
        continue
    ir = int(m.group(1).replace(",", ""))
    fn = m.group(2).split(":", 1)[1]
    fn = re.sub(r"\(.*", "", fn) if not fn.startswith("(") else fn
    rows.append({"function": fn.replace("poise::", "")[:110], "per_tick": round(ir / n, 1)})
print(json.dumps(rows[:10]))
' "${ticks}")"
  top="${top:-[]}"
}

results=()
for trace in balance stepping; do
  count "${trace}" library 'poise_bench::counted_tick*'
  lib_total="${total}" lib_per="${per}" lib_top="${top}" lib_sum="${checksum}"
  echo "${trace}: ${lib_total} instructions in ${ticks} ticks = ${lib_per} per tick"
  if [ "${trace}" = balance ]; then
    count "${trace}" hand-written 'poise_bench::counted_hand_written_tick*'
    ratio="$(awk -v a="${lib_total}" -v b="${total}" 'BEGIN { printf "%.3f", a / b }')"
    # Equal to rounding: the library solves the split in closed form, the baseline by LDL^T
    # (tests/baselines allows 1e-9 N m per torque); a relative 1e-12 on the sum.
    same=true
    if [ -z "${lib_sum}" ] || ! awk -v a="${lib_sum}" -v b="${checksum}" \
        'BEGIN { d = a - b; if (d < 0) d = -d; m = (a < 0 ? -a : a); exit !(d <= 1e-12 * (m > 1 ? m : 1)) }'; then
      same=false
      echo "callgrind_tick.sh: warning: the torque checksums differ (library ${lib_sum}, hand-written" \
        "${checksum}): the baseline no longer computes the library's tick (see tests/baselines)" >&2
    fi
    echo "${trace} hand-written: ${total} instructions in ${ticks} ticks = ${per} per tick"
    echo "${trace} ratio library / hand-written: ${ratio}"
    hw="{\"instructions\": ${total}, \"ticks\": ${ticks}, \"per_tick\": ${per}, \"top\": ${top}}"
    extra="\"hand_written\": ${hw}, \"ratio_to_hand_written\": ${ratio}, \"checksums_equal\": ${same}"
  else
    echo "${trace} hand-written: not measured (the baseline implements the balance configuration only)"
    extra="\"hand_written\": null, \"ratio_to_hand_written\": null"
  fi
  results+=("\"${trace}\": {\"instructions\": ${lib_total}, \"ticks\": ${ticks}, \"per_tick\": ${lib_per}, \"top\": ${lib_top}, ${extra}}")
done
if [ -n "${json}" ]; then
  vg="$(valgrind --version)"
  (IFS=,; echo "{\"tool\": \"${vg}\", ${results[*]}}") >"${json}"
fi
