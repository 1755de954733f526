#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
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
  results+=("\"${trace}\": {\"instructions\": ${total}, \"ticks\": ${ticks}, \"per_tick\": ${per}, \"top\": ${top:-[]}}")
done
if [ -n "${json}" ]; then
  vg="$(valgrind --version)"
  (IFS=,; echo "{\"tool\": \"${vg}\", ${results[*]}}") >"${json}"
fi
