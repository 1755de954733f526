#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
#
# Regenerates the committed results: runs scripts/main_job.sh into OUTDIR (default
# out/docs), then copies OUTDIR/results.md to docs/results.md and the figures it links (the
# key runs') to docs/figures/. main_job.sh builds the demo (release preset) itself.
set -euo pipefail

here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
root="$(cd "${here}/.." && pwd)"
outdir="${1:-${root}/out/docs}"

"${here}/main_job.sh" "${outdir}"

mkdir -p "${root}/docs/figures"
cp "${outdir}/results.md" "${root}/docs/results.md"
# Every figure results.md links to (the key runs' PNGs and GIFs).
grep -o 'figures/[A-Za-z0-9_.+-]*\.\(png\|gif\)' "${outdir}/results.md" | sort -u |
  while read -r f; do
    cp "${outdir}/${f}" "${root}/docs/figures/"
  done
echo "update_docs.sh: wrote docs/results.md and docs/figures/"
