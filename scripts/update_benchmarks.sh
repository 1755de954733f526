#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
# Measure everything docs/benchmarks.md reports, in one run, and regenerate it:
#   scripts/update_benchmarks.sh [BUILD_DIR] [OUT_DIR]
# BUILD_DIR: a Release tree with poise-bench (default build/release; built if missing).
# OUT_DIR: where the JSON files go (default BUILD_DIR/bench-results).
# Environment: POISE_BENCH_REPETITIONS (default 10), POISE_WORST_TICKS (default 1000000).
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
build="${1:-${root}/build/release}"
out="${2:-${build}/bench-results}"
reps="${POISE_BENCH_REPETITIONS:-10}"
ticks="${POISE_WORST_TICKS:-1000000}"
if [ ! -x "${build}/benchmarks/poise-bench" ]; then
  if [ "${build}" = "${root}/build/release" ]; then
    (cd "${root}" && cmake --preset release)
  elif [ ! -f "${build}/CMakeCache.txt" ]; then  # the release preset's settings, in BUILD_DIR
    cmake -S "${root}" -B "${build}" -DCMAKE_BUILD_TYPE=Release -DPOISE_BUILD_TESTS=ON \
      -DPOISE_BUILD_EXAMPLES=ON -DPOISE_BUILD_BENCHMARKS=ON
  fi
  cmake --build "${build}" --target poise_bench
fi
bench="${build}/benchmarks/poise-bench"
mkdir -p "${out}"

args="--benchmark_repetitions=${reps} --benchmark_report_aggregates_only=true --benchmark_min_time=0.2"
# shellcheck disable=SC2086  # args is a word list on purpose
"${bench}" ${args} --benchmark_format=json --benchmark_out="${out}/bench.json" --benchmark_out_format=json >/dev/null
"${bench}" --worst-case --ticks "${ticks}" --json "${out}/worst_case.json" >/dev/null
"${bench}" --sim-speed --json "${out}/sim_speed.json" >/dev/null
"${root}/scripts/callgrind_tick.sh" "${bench}" 20000 --json "${out}/callgrind.json"
"${root}/scripts/compile_cost.sh" 3 > "${out}/compile_cost.md"
if command -v arm-none-eabi-g++ >/dev/null; then
  "${root}/scripts/mcu_size.sh" "${build}/mcu" --json "${out}/mcu_size.json" >/dev/null
fi

cpu="$(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2- | sed 's/^ *//')"
compiler="$(grep -m1 '^CMAKE_CXX_COMPILER:' "${build}/CMakeCache.txt" | cut -d= -f2-)"
compiler_version="$("${compiler:-c++}" --version | head -1)"
eigen="$(dpkg-query -W -f='${Version}' libeigen3-dev 2>/dev/null || echo '?')"
gbench="$(dpkg-query -W -f='${Version}' libbenchmark-dev 2>/dev/null || echo '?')"
build_type="$(grep -m1 '^CMAKE_BUILD_TYPE:' "${build}/CMakeCache.txt" | cut -d= -f2-)"
commit="$(git -C "${root}" describe --always --dirty 2>/dev/null || echo unknown)"
# Hardware counters (cycles): "yes", "no" (perf present, counters not supported, as in many
# VMs) or "no perf".
if command -v perf >/dev/null; then
  if perf stat -x, -e cycles true 2>&1 >/dev/null | grep -q '^[0-9]'; then hw_counters=yes; else hw_counters=no; fi
else
  hw_counters="no perf"
fi
cat >"${out}/machine.json" <<JSON
{"cpu": "${cpu}", "kernel": "$(uname -sr)", "compiler": "${compiler_version}", "eigen": "${eigen}",
 "benchmark": "${gbench}", "build": "CMAKE_BUILD_TYPE=${build_type}", "date": "$(date -u +%Y-%m-%d)", "commit": "${commit}",
 "bench_args": "${args}", "hw_counters": "${hw_counters}"}
JSON
/usr/bin/env python3 "${root}/scripts/bench_report.py" "${out}" "${root}/docs/benchmarks.md"
