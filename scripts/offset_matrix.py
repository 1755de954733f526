#!/usr/bin/env python3
# SPDX-License-Identifier: MIT
"""The +-3 N one-cell offset matrices of docs/robustness.md (issue 13's first target: one
cell offset of +-3 N appearing at any time from 0 to 60 s, every cell, both signs, slopes 0
and +-0.15 rad), run with poise-lateral-stepping (120 s each, noise-free).

    scripts/offset_matrix.py BIN OUTDIR [--set fixed|random] [--draw N] [--jobs N]
                             [--engine box2d|mujoco] [--extra "FLAGS"]
    scripts/offset_matrix.py --list [--set fixed|random] [--draw N]

`fixed` (1440 runs): every cell x both signs x the onsets 0 s (with the start-up tare),
7.3, 13.9, 21.1, 33.7 and 47.2 s x the slopes x seeds 1-10. Every fall that these runs
showed was traced and fixed against them, so they are no longer an independent measure.
`random` (480 runs): every cell x both signs x the slopes x 20 onsets drawn uniformly from
[0.5, 60] s, each with a seed drawn from 1-10 (Python's random.Random(N), N = --draw,
20261222 by default: the same runs every time). docs/robustness.md also reports --draw 7,
--draw 11, --draw 13, --draw 17 and --draw 19; the falls of 20261222 and 7 were traced for
the estimator's rules 8-13, 11 was kept aside until rules 8-13 were in, 13 from all of them;
the falls of all four were traced for rules 14-19, and 17 was kept aside from those; the
falls of 17, 7 and 13 were traced for rules 20-25, and 19 was kept aside from those. Prints
the falls (each run's flags, fall time, the estimated offsets) and a count; writes
OUTDIR/I.summary.json for run I of the list.
"""
import argparse
import concurrent.futures
import json
import os
import random
import subprocess
import sys

CELLS = ("RO", "RI", "LI", "LO")
SIGNS = ("+3", "-3")
SLOPES = ("0", "0.15", "-0.15")
ONSETS = ("tare", "7.3", "13.9", "21.1", "33.7", "47.2")


def runs(which, draw=20261222):
    out = []
    if which == "fixed":
        for c in CELLS:
            for v in SIGNS:
                for on in ONSETS:
                    for a in SLOPES:
                        for s in range(1, 11):
                            fault = ["--tare", "--fault", "bias=%s:%s@0" % (v, c)] if on == "tare" else \
                                    ["--fault", "bias=%s:%s@%s" % (v, c, on)]
                            out.append(["--slope", a, "--seed", str(s)] + fault)
    else:
        rng = random.Random(draw)
        for c in CELLS:
            for v in SIGNS:
                for a in SLOPES:
                    for _ in range(20):
                        t = round(rng.uniform(0.5, 60.0), 3)
                        s = rng.randint(1, 10)
                        out.append(["--slope", a, "--seed", str(s), "--fault", "bias=%s:%s@%g" % (v, c, t)])
    return out


def run(bin_, outdir, i, flags, extra):
    path = os.path.join(outdir, "%d.summary.json" % i)
    p = subprocess.run([bin_] + flags + extra + ["--summary", path], capture_output=True, text=True)
    if p.returncode != 0:
        lines = (p.stderr or p.stdout).strip().splitlines()
        return dict(error=lines[0] if lines else "exit status %d" % p.returncode)
    with open(path) as f:
        return json.load(f)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("bin", nargs="?")
    ap.add_argument("outdir", nargs="?")
    ap.add_argument("--list", action="store_true", help="print the runs' flags and exit")
    ap.add_argument("--set", default="random", choices=("fixed", "random"))
    ap.add_argument("--draw", type=int, default=20261222, help="generator seed of --set random")
    ap.add_argument("--jobs", type=int, default=1)
    ap.add_argument("--engine", default="box2d", choices=("box2d", "mujoco"),
                    help="the plant's engine (poise-lateral-stepping --engine)")
    ap.add_argument("--extra", default="")
    a = ap.parse_args()
    rs = runs(a.set, a.draw)
    if a.list:
        for flags in rs:
            print(" ".join(flags))
        return 0
    if a.bin is None or a.outdir is None:
        ap.error("BIN and OUTDIR are required (or --list)")
    os.makedirs(a.outdir, exist_ok=True)
    extra = ["--engine", a.engine] + a.extra.split()
    with concurrent.futures.ThreadPoolExecutor(max_workers=a.jobs) as ex:
        res = list(ex.map(lambda j: run(a.bin, a.outdir, j[0], j[1], extra), enumerate(rs)))
    errors = [(f, r) for f, r in zip(rs, res) if r.get("error")]
    falls = [(f, r) for f, r in zip(rs, res) if not r.get("error") and r["fell"]]
    for f, r in falls:
        print("fell: %s at %.3f s (%s), estimated offsets %s" % (
            " ".join(f), r["fall_time_s"], r["fall_phase"],
            " ".join("%.2f" % x for x in r["estimated_offsets_n"])))
    for f, r in errors:
        print("error: %s: %s" % (" ".join(f), r["error"]))
    print("%s: %d falls of %d runs (%d errors)" % (a.set, len(falls), len(rs), len(errors)))
    return 1 if errors else 0


if __name__ == "__main__":
    sys.exit(main())
