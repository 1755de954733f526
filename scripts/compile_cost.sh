#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
# Compile cost of poise for a user's translation unit (docs/benchmarks.md, "Compile cost"):
# compiles benchmarks/compile_cost/tu.cpp once including <poise/poise.hpp> and once
# <poise/runtime.hpp> (POISE_COMPILE_COST_HEADER), each instantiating the stepping
# controller in double and float,
# with the Release flags (-O3 -DNDEBUG, C++17) RUNS times each (default 3), once as written
# and once with only the header parsed (POISE_COMPILE_COST_INCLUDE_ONLY), and prints a
# markdown table of the median wall time and peak memory (GNU time's maximum resident set
# size of the compiler) per TU. Needs /usr/bin/time (Debian package time).
#   scripts/compile_cost.sh [RUNS]   environment: CXX (default g++), EIGEN_INCLUDE
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
runs="${1:-3}"
cxx="${CXX:-g++}"
eigen="${EIGEN_INCLUDE:-/usr/include/eigen3}"
if [[ ! -x /usr/bin/time ]]; then
  echo "compile_cost.sh: /usr/bin/time not found (apt-get install time)" >&2
  exit 1
fi
work="$(mktemp -d)"
trap 'rm -rf "${work}"' EXIT
echo "| header (benchmarks/compile_cost/tu.cpp) | what it compiles | wall time [s] (median of ${runs}) | peak memory [MiB] (median) |"
echo "|---|---|---|---|"
for variant in poise:instantiate runtime:instantiate poise:include runtime:include; do
  tu="${variant%%:*}"
  what="${variant#*:}"
  defines=()
  [[ "${what}" == include ]] && defines=(-DPOISE_COMPILE_COST_INCLUDE_ONLY)
  times=()
  mems=()
  for ((i = 0; i < runs; ++i)); do
    /usr/bin/time -f "%e %M" -o "${work}/time.txt" \
      "${cxx}" -std=c++17 -O3 -DNDEBUG -I"${root}/include" -isystem "${eigen}" \
      "-DPOISE_COMPILE_COST_HEADER=<poise/${tu}.hpp>" "${defines[@]}" \
      -c "${root}/benchmarks/compile_cost/tu.cpp" -o "${work}/tu.o"
    read -r t m < "${work}/time.txt"
    times+=("${t}")
    mems+=("${m}")
  done
  t_med=$(printf '%s\n' "${times[@]}" | sort -g | sed -n "$(( (runs + 1) / 2 ))p")
  m_med=$(printf '%s\n' "${mems[@]}" | sort -g | sed -n "$(( (runs + 1) / 2 ))p")
  if [[ "${what}" == include ]]; then
    what="the header only (POISE_COMPILE_COST_INCLUDE_ONLY)"
  else
    what="the header + LateralSteppingController<double> and <float>: construction and one update()"
  fi
  printf '| `<poise/%s.hpp>` | %s | %s | %.0f |\n' "${tu}" "${what}" "${t_med}" "$(awk -v k="${m_med}" 'BEGIN { print k / 1024 }')"
done
echo
echo "Compiler: $("${cxx}" --version | head -n 1); $(nproc) cores; $(date -u +%Y-%m-%d)."
