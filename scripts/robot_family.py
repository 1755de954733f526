#!/usr/bin/env python3
# SPDX-License-Identifier: MIT
"""The robot family of docs/robustness.md ("Any robot from its dimensions"): every robot is
described to poise-lateral-stepping by its dimensions (plant and controller alike, the
controller's settings built by make_stepping_config) and run on 0 and +-0.15 rad.

    scripts/robot_family.py BIN OUTDIR [--duration S] [--jobs N] [--set corners|axes|all]
                            [--engine box2d|mujoco] [--extra "FLAGS"]
    scripts/robot_family.py --list [--set corners|axes|all]

Family: x_f/L in {0.25, 0.35, 0.45}, L in {0.15, 0.20, 0.30} m, l_f in {0.012, 0.02,
0.035} m, masses x{0.5, 1, 2}; l = L / 2, l_B = 0.07 m. `axes`: the reference robot and
one dimension at a time at its ends (9 robots); `corners`: the 16 corners of the box;
`all`: both. Prints a Markdown table (falls of 3 slopes, steps per slope, CoP RMS, drift)
and writes OUTDIR/NAME_SLOPE.summary.json. `--list` prints the robots only, one a line
(x_f/L L l_f mass_scale), as `poise-stability-map --list-family` prints the map's sweep:
the CTest box2d_family_lists_agree compares the two (`--set all`).
"""
import argparse
import concurrent.futures
import itertools
import json
import os
import subprocess
import sys

REF = dict(xr=0.35, L=0.20, lf=0.02, mu=1.0)
ENDS = dict(xr=(0.25, 0.45), L=(0.15, 0.30), lf=(0.012, 0.035), mu=(0.5, 2.0))
SLOPES = (0.0, 0.15, -0.15)


def robots(which):
    out = []
    if which in ("axes", "all"):
        out.append(dict(REF))
        for key, ends in ENDS.items():
            for v in ends:
                r = dict(REF)
                r[key] = v
                out.append(r)
    if which in ("corners", "all"):
        for combo in itertools.product(*ENDS.values()):
            out.append(dict(zip(ENDS.keys(), combo)))
    return out


def name(r):
    return "xr%.2f_L%.2f_lf%.3f_mu%.1f" % (r["xr"], r["L"], r["lf"], r["mu"])


def flags(r):
    xf = r["xr"] * r["L"]
    return ["--stance", "%.6g" % xf, "--leg-length", "%.6g" % r["L"], "--foot-half-width",
            "%.6g" % r["lf"], "--mass-scale", "%.6g" % r["mu"]]


def run(bin_, outdir, r, slope, duration, extra):
    path = os.path.join(outdir, "%s_%+.2f.summary.json" % (name(r), slope))
    cmd = [bin_] + flags(r) + ["--slope", "%g" % slope, "--duration", "%g" % duration,
                               "--summary", path] + extra
    p = subprocess.run(cmd, capture_output=True, text=True)
    if p.returncode != 0:  # the first line says why (e.g. the settings validate() refuses)
        lines = (p.stderr or p.stdout).strip().splitlines()
        return dict(error=lines[0].split(": ", 1)[-1] if lines else "exit status %d" % p.returncode)
    with open(path) as f:
        return json.load(f)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("bin", nargs="?")
    ap.add_argument("outdir", nargs="?")
    ap.add_argument("--list", action="store_true", help="print the robots and exit")
    ap.add_argument("--duration", type=float, default=120.0)
    ap.add_argument("--jobs", type=int, default=1)
    ap.add_argument("--set", default="all", choices=("axes", "corners", "all"))
    ap.add_argument("--engine", default="box2d", choices=("box2d", "mujoco"),
                    help="the plant's engine (poise-lateral-stepping --engine)")
    ap.add_argument("--extra", default="")
    a = ap.parse_args()
    if a.list:
        for r in robots(a.set):
            print("%.6g %.6g %.6g %.6g" % (r["xr"], r["L"], r["lf"], r["mu"]))
        return 0
    if a.bin is None or a.outdir is None:
        ap.error("BIN and OUTDIR are required (or --list)")
    os.makedirs(a.outdir, exist_ok=True)
    extra = ["--engine", a.engine] + a.extra.split()
    rs = robots(a.set)
    jobs = [(r, s) for r in rs for s in SLOPES]
    with concurrent.futures.ThreadPoolExecutor(max_workers=a.jobs) as ex:
        res = list(ex.map(lambda j: run(a.bin, a.outdir, j[0], j[1], a.duration, extra), jobs))
    table = {}
    for (r, s), out in zip(jobs, res):
        table.setdefault(name(r), (r, {}))[1][s] = out
    print("| x_f/L | x_f [m] | L [m] | l_f [m] | mass | falls (of 3) | steps 0 / +0.15 / -0.15 | CoP RMS [mm] 0 / +0.15 / -0.15 | max foot drift [mm] | shift threshold [mm] |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    for key, (r, per) in table.items():
        cells = [per[s] for s in SLOPES]
        if any(c.get("error") for c in cells):
            err = next(c["error"] for c in cells if c.get("error"))
            print("| %.2f | %.4f | %.2f | %.3f | x%g | not run: %s | | | | |" % (r["xr"], r["xr"] * r["L"], r["L"], r["lf"], r["mu"], err))
            continue
        falls = sum(1 for c in cells if c["fell"])
        steps = " / ".join(("%d" % c["steps_completed"]) + ("F%.0f" % c["fall_time_s"] if c["fell"] else "") for c in cells)
        rms = " / ".join("%.2f" % c["cop_tracking_rms_mm"] for c in cells)
        drift = max(c.get("max_foot_drift_mm", 0.0) for c in cells)
        thr = 1e3 * cells[0]["model"]["shift_threshold"]
        print("| %.2f | %.4f | %.2f | %.3f | x%g | %d | %s | %s | %.1f | %.1f |" % (
            r["xr"], r["xr"] * r["L"], r["L"], r["lf"], r["mu"], falls, steps, rms, drift, thr))
    return 0


if __name__ == "__main__":
    sys.exit(main())
