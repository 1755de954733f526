#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
# The test command of README.md (.ci/run runs it, then the main job, then --extended):
#
#   scripts/run_tests.sh             the default suite, about 9 minutes on 2 cores from a clean
#                                    clone (build included): the `dev` workflow. Debug build
#                                    with warnings as errors; unit and closed-loop tests (C++17),
#                                    every public header compiled alone as C++17 and C++20, the
#                                    zero-allocation tests (C++17 and C++20), the runtime
#                                    header's include check, the README's code blocks, packaging,
#                                    the two plants (Box2D, MuJoCo), the stepping and fault
#                                    scenarios (the stepping ones in both engines), the demo's
#                                    command line, the examples, the baselines' equivalence,
#                                    smoke runs of poise-bench, the callgrind count, the
#                                    Cortex-M4F cross build and the API reference (Doxygen,
#                                    warnings as errors).
#   scripts/run_tests.sh --full      the default suite, then the extended one;
#   scripts/run_tests.sh --extended  the extended suite alone (what --full adds; CI runs it
#                                    after the default suite): `ci-release` (Release with
#                                    warnings as errors, the unit suite also as C++20), `asan`
#                                    (the suite under AddressSanitizer + UBSan) and `fuzz`
#                                    (10^6 libFuzzer executions). About 27 minutes here.
#
# Each workflow builds in build/<preset>. Any failure stops the script with a non-zero status.
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."

default=(dev)
extended=(ci-release asan fuzz)
case "${1:-}" in
  "") presets=("${default[@]}") ;;
  --full) presets=("${default[@]}" "${extended[@]}") ;;
  --extended) presets=("${extended[@]}") ;;
  -h|--help)
    sed -n '3,24p' "${BASH_SOURCE[0]}" | sed 's/^# \{0,1\}//'
    exit 0 ;;
  *)
    echo "run_tests.sh: unknown argument '$1' (use --full, --extended or nothing)" >&2
    exit 2 ;;
esac

total_start=$(date +%s)
for preset in "${presets[@]}"; do
  echo "=== cmake --workflow --preset ${preset}"
  start=$(date +%s)
  cmake --workflow --preset "${preset}"
  echo "=== ${preset}: $(( $(date +%s) - start )) s"
done
echo "=== run_tests.sh ${1:-}: all passed in $(( $(date +%s) - total_start )) s (${presets[*]})"
