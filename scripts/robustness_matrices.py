#!/usr/bin/env python3
# SPDX-License-Identifier: MIT
"""The robustness matrices of docs/robustness.md, in either engine or both side by side, run
with poise-lateral-stepping (noise-free and 120 s unless a matrix says otherwise).

    scripts/robustness_matrices.py BIN OUTDIR [--engine box2d|mujoco|both] [--jobs N]
                                   [--matrix NAME ...] [--extra "FLAGS"]
    scripts/robustness_matrices.py --list [--matrix NAME ...]

Matrices (NAME: what, runs):
  nominal     the reference robot on 0, +-0.1, +-0.15, +-0.2 rad and the slope schedule
              0:0,30:0.2,60:-0.2,120:0 (7)
  offsets     +-3 N on one cell at a random onset in [0.5, 60] s, every cell, both signs,
              0 / +-0.15 rad, seeds drawn in 1-10: scripts/offset_matrix.py --set random
              --draw 19, the draw kept aside (480)
  latency     0-5 ticks told, 1-3 ticks untold, on 0 / +-0.2 rad, seeds 1-10 (270)
  all_four    +-2 N on all four cells, with the start-up tare from 0 s or appearing at 20 s
              without it, on 0 / +-0.15 rad, seeds 1-10 (120)
  drift       +-0.05 N/s on one cell from 0 s, every cell, 0 / +-0.15 rad, seeds 1-3 (72)
  noise       1 N and 2 N load-cell noise, on 0, +-0.15, +-0.2 rad, seeds 1-5 (50)
  stance      the plant's stance 0.06 / 0.08 m, the model's 0.07 m, on 0, +-0.15, +-0.2 rad,
              seeds 1-3 (30)
  wide        --stance 0.09 (x_f / L = 0.45) on +-0.15 rad, seeds 1-50 (100)
  stance08    --stance 0.08 (x_f / L = 0.40) on 0 / +-0.15 rad, seeds 1-5 (15)
  family      scripts/robot_family.py --set all on 0 / +-0.15 rad (75; the 4 robots whose
              settings validate() refuses are not run)
  mass_noise  +-3 N at 5 s on every cell x plant mass x0.7 / x1 / x1.5 (the model x1) x
              noise 0 / 1 N, flat, seeds 1-2, 30 s (96)
  drift600    the reference robot for 600 s on +0.15 / -0.15 rad: the feet's largest drift (2)
  mass        plant mass x0.7 / x1.5 (the model x1) on 0, +-0.1, +-0.2 rad, seeds 0-2 (30)

A run is the same flags in either engine (--engine is added), so "both" pairs each run with
its twin: the table gives each engine's falls and the runs that fall in one engine only.
Prints a Markdown table per matrix and writes OUTDIR/ENGINE/MATRIX/I.summary.json. With
--trace-falls, every run that falls is run again with a full-rate CSV (every tick: the true
edge forces, what the cells read, the joint angles and rates the controller got; runs are
deterministic) into OUTDIR/ENGINE/MATRIX/I.csv. Standard library only.
"""
import argparse
import random
import concurrent.futures
import json
import os
import subprocess
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import offset_matrix  # noqa: E402  (the +-3 N run list)
import robot_family  # noqa: E402  (the family's robots)

CELLS = ("RO", "RI", "LI", "LO")
ENGINES = ("box2d", "mujoco")


def matrix(name):
    """The runs of matrix `name`: a list of (flags, expectation) with flags a list."""
    out = []
    if name == "nominal":
        for a in ("0", "0.1", "-0.1", "0.15", "-0.15", "0.2", "-0.2"):
            out.append(["--slope", a])
        out.append(["--slope-schedule", "0:0,30:0.2,60:-0.2,120:0"])
    elif name == "offsets":
        out = offset_matrix.runs("random", 19)
    elif name == "latency":
        cases = [(k, k) for k in range(6)] + [(k, 0) for k in (1, 2, 3)]
        for lat, told in cases:
            for a in ("0", "0.2", "-0.2"):
                for s in range(1, 11):
                    out.append(["--latency", str(lat), "--model-latency", str(told), "--slope", a, "--seed", str(s)])
    elif name == "all_four":
        for v in ("+2", "-2"):
            for when in ("tare", "20"):
                for a in ("0", "0.15", "-0.15"):
                    for s in range(1, 11):
                        t = "0" if when == "tare" else "20"
                        f = ["--tare"] if when == "tare" else []
                        for c in CELLS:
                            f += ["--fault", "bias=%s:%s@%s" % (v, c, t)]
                        out.append(["--slope", a, "--seed", str(s)] + f)
    elif name == "drift":
        for c in CELLS:
            for v in ("0.05", "-0.05"):
                for a in ("0", "0.15", "-0.15"):
                    for s in (1, 2, 3):
                        out.append(["--slope", a, "--seed", str(s), "--fault", "drift=%s:%s@0" % (v, c)])
    elif name == "noise":
        for n in ("1", "2"):
            for a in ("0", "0.15", "-0.15", "0.2", "-0.2"):
                for s in range(1, 6):
                    out.append(["--noise", n, "--slope", a, "--seed", str(s)])
    elif name == "stance":
        for x in ("0.06", "0.08"):
            for a in ("0", "0.15", "-0.15", "0.2", "-0.2"):
                for s in (1, 2, 3):
                    out.append(["--stance", x, "--model-stance", "0.07", "--slope", a, "--seed", str(s)])
    elif name == "wide":
        for a in ("0.15", "-0.15"):
            for s in range(1, 51):
                out.append(["--stance", "0.09", "--slope", a, "--seed", str(s)])
    elif name == "stance08":
        for a in ("0", "0.15", "-0.15"):
            for s in range(1, 6):
                out.append(["--stance", "0.08", "--slope", a, "--seed", str(s)])
    elif name == "family":
        for r in robot_family.robots("all"):
            for a in robot_family.SLOPES:
                out.append(robot_family.flags(r) + ["--slope", "%g" % a])
    elif name == "mass_noise":
        for c in CELLS:
            for v in ("+3", "-3"):
                for m in ("0.7", "1", "1.5"):
                    for n in ("0", "1"):
                        for s in (1, 2):
                            out.append(["--duration", "30", "--mass-scale", m, "--model-mass-scale", "1",
                                        "--noise", n, "--seed", str(s), "--fault", "bias=%s:%s@5" % (v, c)])
    elif name == "offset_noise":
        # +-3 N on one cell at a random onset (5-60 s) with 0.5, 1 or 2 N of noise on every
        # cell: every cell and sign, 0 / +-0.1 / +-0.15 rad; a draw kept aside (20261225).
        rng = random.Random(20261225)
        for c in CELLS:
            for v in ("+3", "-3"):
                for a in ("0", "0.1", "-0.1", "0.15", "-0.15"):
                    for n in ("0.5", "1", "2"):
                        for _ in range(4):
                            t = round(rng.uniform(5.0, 60.0), 3)
                            out.append(["--slope", a, "--seed", str(rng.randint(1, 1000)), "--noise", n,
                                        "--fault", "bias=%s:%s@%g" % (v, c, t)])
    elif name == "offset_noise_mass":
        rng = random.Random(20261226)
        for c in CELLS:
            for v in ("+3", "-3"):
                for m in ("0.6", "1.6"):
                    for n in ("0.5", "1", "2"):
                        for _ in range(5):
                            a = rng.choice(("0", "0.1", "-0.1", "0.15", "-0.15"))
                            t = round(rng.uniform(5.0, 60.0), 3)
                            out.append(["--slope", a, "--seed", str(rng.randint(1, 1000)), "--noise", n,
                                        "--mass-scale", m, "--model-mass-scale", "1",
                                        "--fault", "bias=%s:%s@%g" % (v, c, t)])
    elif name == "drift600":
        for a in ("0.15", "-0.15"):
            out.append(["--duration", "600", "--slope", a])
    elif name == "mass":
        for m in ("0.7", "1.5"):
            for a in ("0", "0.1", "-0.1", "0.2", "-0.2"):
                for s in (0, 1, 2):
                    out.append(["--mass-scale", m, "--model-mass-scale", "1", "--slope", a, "--seed", str(s)])
    else:
        raise ValueError("unknown matrix " + name)
    return out


MATRICES = ("nominal", "offsets", "latency", "all_four", "drift", "noise", "stance", "wide", "stance08",
            "family", "mass_noise", "drift600", "mass", "offset_noise", "offset_noise_mass")


def run(bin_, path, flags, engine, extra):
    os.makedirs(os.path.dirname(path), exist_ok=True)
    cmd = [bin_, "--engine", engine] + flags + extra + ["--summary", path]
    p = subprocess.run(cmd, capture_output=True, text=True)
    if p.returncode != 0:
        lines = (p.stderr or p.stdout).strip().splitlines()
        return dict(error=lines[0].split(": ", 1)[-1] if lines else "exit status %d" % p.returncode)
    with open(path) as f:
        return json.load(f)


def describe(results):
    """Falls, the fewest steps of the standing runs, the worst CoP RMS and foot drift."""
    ok = [r for r in results if not r.get("error")]
    refused = len(results) - len(ok)
    falls = [r for r in ok if r["fell"]]
    standing = [r for r in ok if not r["fell"]]
    steps = min((r["steps_completed"] for r in standing), default=0)
    rms = max((r["cop_tracking_rms_mm"] for r in standing), default=0.0)
    drift = max((r["max_foot_drift_mm"] for r in standing), default=0.0)
    return dict(runs=len(ok), refused=refused, falls=len(falls), min_steps=steps, max_rms=rms, max_drift=drift)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("bin", nargs="?")
    ap.add_argument("outdir", nargs="?")
    ap.add_argument("--engine", default="both", choices=ENGINES + ("both",))
    ap.add_argument("--matrix", nargs="*", default=None, help="default: all but drift600")
    ap.add_argument("--jobs", type=int, default=os.cpu_count() or 1)
    ap.add_argument("--extra", default="")
    ap.add_argument("--list", action="store_true", help="print the runs' flags and exit")
    ap.add_argument("--trace-falls", action="store_true", help="rerun each fall with a full-rate CSV")
    a = ap.parse_args()
    names = a.matrix or [m for m in MATRICES if m != "drift600"]
    for n in names:
        if n not in MATRICES:
            ap.error("unknown matrix %s (one of %s)" % (n, ", ".join(MATRICES)))
    if a.list:
        for n in names:
            for flags in matrix(n):
                print("%s: %s" % (n, " ".join(flags)))
        return 0
    if a.bin is None or a.outdir is None:
        ap.error("BIN and OUTDIR are required (or --list)")
    engines = ENGINES if a.engine == "both" else (a.engine,)
    extra = a.extra.split()
    jobs = []
    for n in names:
        for i, flags in enumerate(matrix(n)):
            for e in engines:
                jobs.append((n, i, e, flags))
    with concurrent.futures.ThreadPoolExecutor(max_workers=a.jobs) as ex:
        res = list(ex.map(lambda j: run(a.bin, os.path.join(a.outdir, j[2], j[0], "%d.summary.json" % j[1]),
                                        j[3], j[2], extra), jobs))
    by = {}
    for (n, i, e, flags), r in zip(jobs, res):
        by.setdefault(n, {}).setdefault(i, {"flags": flags})[e] = r
    if a.trace_falls:
        falls = [(n, i, e, flags) for (n, i, e, flags), r in zip(jobs, res) if not r.get("error") and r["fell"]]
        with concurrent.futures.ThreadPoolExecutor(max_workers=a.jobs) as ex:
            list(ex.map(lambda j: run(a.bin, os.path.join(a.outdir, j[2], j[0], "%d.summary.json" % j[1]),
                                      j[3] + ["--csv", os.path.join(a.outdir, j[2], j[0], "%d.csv" % j[1])],
                                      j[2], extra), falls))
    status = 0
    for n in names:
        rows = by[n]
        print("### %s (%d runs per engine)" % (n, len(rows)))
        print()
        print("| engine | runs | falls | fewest steps (standing) | worst CoP RMS [mm] | largest foot drift [mm] |")
        print("|---|---:|---:|---:|---:|---:|")
        for e in engines:
            d = describe([rows[i][e] for i in sorted(rows)])
            refused = " (%d refused)" % d["refused"] if d["refused"] else ""
            print("| %s | %d%s | %d | %d | %.2f | %.2f |" % (e, d["runs"], refused, d["falls"], d["min_steps"],
                                                             d["max_rms"], d["max_drift"]))
        print()
        for i in sorted(rows):
            row = rows[i]
            fell = {e: (not row[e].get("error")) and row[e]["fell"] for e in engines}
            errors = [e for e in engines if row[e].get("error") and "refuses" not in row[e]["error"]
                      and "configuration" not in row[e]["error"]]
            for e in errors:
                print("- error (%s): %s: %s" % (e, " ".join(row["flags"]), row[e]["error"]))
                status = 1
            if any(fell.values()):
                where = ", ".join("%s at %.2f s (%s, %d steps)" % (e, row[e]["fall_time_s"], row[e]["fall_phase"],
                                                                   row[e]["steps_completed"])
                                  for e in engines if fell[e])
                only = " **(%s only)**" % next(e for e in engines if fell[e]) if len(engines) == 2 and sum(fell.values()) == 1 else ""
                print("- fell: `%s`: %s%s" % (" ".join(row["flags"]), where, only))
        print()
    return status


if __name__ == "__main__":
    sys.exit(main())
