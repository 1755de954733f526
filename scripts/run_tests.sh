#!/usr/bin/env bash
# The test command of README.md (and what .ci/run runs after installing the packages):
#   1. dev:  Debug build; unit and closed-loop tests (C++17 and C++20), zero-allocation tests,
#            header and packaging checks, Box2D plant, stepping and fault scenarios, the
#            examples, the baselines' equivalence test, smoke runs of poise-bench (no timing
#            asserted) with the callgrind count, and the Cortex-M4F cross build;
#   2. asan: the same suite under AddressSanitizer + UndefinedBehaviorSanitizer;
#   3. fuzz: the libFuzzer harness (clang), 10^6 executions from the committed seed corpus.
# Each step builds in build/<preset>. Any failure stops the script with a non-zero status.
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
for preset in dev asan fuzz; do
  echo "=== cmake --workflow --preset ${preset}"
  start=$(date +%s)
  cmake --workflow --preset "${preset}"
  echo "=== ${preset}: $(( $(date +%s) - start )) s"
done
