#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
#
# A long fuzz campaign of poise_fuzz_controller (tests/fuzz): builds the `fuzz` preset (clang,
# libFuzzer, ASan + UBSan, in build/fuzz), then fuzzes for SECONDS with JOBS worker processes.
#
#   scripts/fuzz.sh [SECONDS] [JOBS]        (defaults: 600 s, 1 job)
#
# New inputs go to a working corpus outside the committed seed corpus (which is only read):
# POISE_FUZZ_CORPUS, default build/fuzz/campaign/corpus. Crashes and invariant violations are
# written to build/fuzz/campaign/artifacts/<date-time>/ (replay one with
# build/fuzz/tests/fuzz/poise_fuzz_controller <file>). Environment: POISE_FUZZ_MAX_LEN
# (default 1024 bytes: up to 63 frames per input; the CTest smoke run uses 72),
# POISE_FUZZ_SEED (default 0: libFuzzer picks one). Exit status: non-zero when the fuzzer
# found a failure (or the build failed).
set -euo pipefail

here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
root="$(cd "${here}/.." && pwd)"
seconds="${1:-600}"
jobs="${2:-1}"
max_len="${POISE_FUZZ_MAX_LEN:-1024}"
seed="${POISE_FUZZ_SEED:-0}"
campaign="${root}/build/fuzz/campaign"
corpus="${POISE_FUZZ_CORPUS:-${campaign}/corpus}"
artifacts="${campaign}/artifacts/$(date +%Y%m%d-%H%M%S)"
seeds="${root}/tests/fuzz/corpus/controller"
fuzzer="${root}/build/fuzz/tests/fuzz/poise_fuzz_controller"

if ! [[ "${seconds}" =~ ^[0-9]+$ && "${jobs}" =~ ^[1-9][0-9]*$ ]]; then
  echo "usage: $0 [SECONDS] [JOBS]" >&2
  exit 2
fi
case "$(cd "$(dirname "${corpus}")" 2>/dev/null && pwd)/$(basename "${corpus}")" in
  "${seeds}"|"${seeds}/"*)
    echo "$0: POISE_FUZZ_CORPUS must not be the committed seed corpus (${seeds})" >&2
    exit 2 ;;
esac

cd "${root}"
cmake --preset fuzz
cmake --build --preset fuzz --target poise_fuzz_controller

mkdir -p "${corpus}" "${artifacts}"
args=(-max_total_time="${seconds}" -max_len="${max_len}" -seed="${seed}" -timeout=10
      -rss_limit_mb=2048 -print_final_stats=1 -artifact_prefix="${artifacts}/")
if [[ "${jobs}" -gt 1 ]]; then
  args+=(-fork="${jobs}")  # worker processes; -max_total_time bounds the whole campaign
fi

export ASAN_OPTIONS="${ASAN_OPTIONS:-detect_leaks=1:abort_on_error=1}"
export UBSAN_OPTIONS="${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}"
start=$(date +%s)
status=0
# The first corpus directory receives the new inputs; the seeds are only read.
"${fuzzer}" "${args[@]}" "${corpus}" "${seeds}" || status=$?
end=$(date +%s)

echo "fuzz.sh: $((end - start)) s, corpus ${corpus}: $(find "${corpus}" -type f | wc -l) inputs"
found=$(find "${artifacts}" -type f | wc -l)
if [[ "${status}" -ne 0 || "${found}" -ne 0 ]]; then
  echo "fuzz.sh: FAILED (exit ${status}); artifacts in ${artifacts}:" >&2
  find "${artifacts}" -type f >&2
  exit "$(( status != 0 ? status : 1 ))"
fi
echo "fuzz.sh: no failure found"
