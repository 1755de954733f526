#!/usr/bin/env python3
# SPDX-License-Identifier: MIT
"""Where the feet drift: a per-event breakdown of one poise-lateral-stepping run, from the
CSV it wrote (--csv, every tick: --csv-every 1, the default).

Each foot's position is its "flat-equivalent" ankle: the x of its lower sole corner moved by
l_f toward the ankle, which does not change while the foot rolls on that corner without
slipping, and equals the ankle's x when the sole is flat. Its change between consecutive
contact ticks is slip; its change across a flight is the placement. Every change is booked
to an event of that foot's cycle:

  unload_shift  double support, the CoP moving to the other foot (this foot unloading)
  peel          single support, this foot the swing foot and still on the ground (lift-off)
  air_place     the flight: where it lands against where it left the ground
  land_impact   single support, this foot back on the ground (touchdown, before the guard)
  hold_new      touchdown hold after this foot landed
  load_shift    double support, the CoP moving onto this foot
  support       single support on this foot
  hold_old      touchdown hold after the other foot landed
  balance       the first and last balance phases

The peel slide is undone by the placement (the swing foot is placed relative to the support
ankle), so the net drift per cycle is the placement error against the nominal stance width
(also printed, at first contact and at the end of the hold) plus the slip after landing.

Usage: foot_drift.py RUN.csv [--half-stance 0.07], or foot_drift.py --run BIN [--engine
box2d|mujoco] [--half-stance 0.07] [-- FLAGS...]: run poise-lateral-stepping BIN with FLAGS
(e.g. --slope 0.15 --duration 600) in that engine into a temporary full-rate CSV and book
that. Standard library only.
"""

import argparse
import collections
import csv
import math
import os
import subprocess
import sys
import tempfile

FEET = (
    ("ankle_R_x", "ankle_R_y", "foot_R_angle", "contact_R", "H_R", "F_RO", "F_RI"),
    ("ankle_L_x", "ankle_L_y", "foot_L_angle", "contact_L", "H_L", "F_LI", "F_LO"),
)
EVENTS = ["balance", "unload_shift", "peel", "air_place", "land_impact", "hold_new", "load_shift",
          "support", "hold_old", "safe"]


def flat_equivalent(row, f, lf):
    ax, ay, ang = FEET[f][0], FEET[f][1], FEET[f][2]
    x, y, a = float(row[ax]), float(row[ay]), float(row[ang])
    plus = (x + lf * math.cos(a), y + lf * math.sin(a))
    minus = (x - lf * math.cos(a), y - lf * math.sin(a))
    return plus[0] - lf if plus[1] < minus[1] else minus[0] + lf


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("csv", nargs="?")
    ap.add_argument("--half-stance", type=float, default=0.07, help="x_f [m] of the run's robot")
    ap.add_argument("--run", metavar="BIN", help="run poise-lateral-stepping BIN first (flags after --)")
    ap.add_argument("--engine", default="box2d", choices=("box2d", "mujoco"), help="with --run: the engine")
    argv = sys.argv[1:]
    run_flags = argv[argv.index("--") + 1:] if "--" in argv else []
    args = ap.parse_args(argv[:argv.index("--")] if "--" in argv else argv)
    args.flags = run_flags
    if args.run:
        flags = args.flags
        tmp = tempfile.NamedTemporaryFile(suffix=".csv", delete=False)
        tmp.close()
        cmd = [args.run, "--engine", args.engine] + flags + ["--csv", tmp.name, "--csv-every", "1",
                                                             "--summary", os.devnull]
        p = subprocess.run(cmd, capture_output=True, text=True)
        if p.returncode != 0:
            print("foot_drift.py: the run failed: %s" % (p.stderr.strip() or p.returncode), file=sys.stderr)
            os.unlink(tmp.name)
            return 2
        args.csv = tmp.name
    elif args.csv is None:
        ap.error("RUN.csv or --run BIN is required")
    try:
        rows = csv.DictReader(open(args.csv, newline=""))
    except OSError as e:
        print(e, file=sys.stderr)
        return 2
    xf = args.half_stance
    lf = None
    slip = [collections.defaultdict(float) for _ in range(2)]
    hv_max = [collections.defaultdict(float) for _ in range(2)]
    first = [None, None]
    last = [None, None]
    prev_fe = [None, None]
    prev_contact = [False, False]
    last_contact_fe = [None, None]
    landed = [False, False]
    last_single = None
    prev_phase = None
    pending = None  # the foot that landed, until its hold ends
    width_first = [[], []]
    width_hold = [[], []]
    steps = 0
    for row in rows:
        if lf is None:
            lf = float(row["half_foot_width"])
        phase = row["phase"]
        contact = [int(row[FEET[f][3]]) > 0 for f in range(2)]
        fe = [flat_equivalent(row, f, lf) for f in range(2)]
        for f in range(2):
            if first[f] is None:
                first[f] = fe[f]
            last[f] = fe[f]
            if not contact[f]:
                continue
            right = f == 0
            if phase in ("shift_to_left", "shift_to_right"):
                event = "load_shift" if (phase == "shift_to_right") == right else "unload_shift"
            elif phase in ("single_left", "single_right"):
                if (phase == "single_right") == right:
                    event = "support"
                else:
                    event = "land_impact" if landed[f] else "peel"
            elif phase == "touchdown_hold":
                swing = 1 if last_single == "single_right" else 0
                event = "hold_new" if swing == f else "hold_old"
            else:
                event = phase
            if prev_contact[f]:
                slip[f][event] += fe[f] - prev_fe[f]
            elif last_contact_fe[f] is not None:
                slip[f]["air_place"] += fe[f] - last_contact_fe[f]
                landed[f] = True
            load = float(row[FEET[f][5]]) + float(row[FEET[f][6]])
            if "H_R" in row and load > 1.0:
                hv_max[f][event] = max(hv_max[f][event], abs(float(row[FEET[f][4]])) / load)
            last_contact_fe[f] = fe[f]
        if phase in ("single_left", "single_right"):
            swing = 0 if phase == "single_left" else 1
            if contact[swing] and not prev_contact[swing]:
                nominal = -2 * xf if swing == 0 else 2 * xf
                width_first[swing].append(fe[swing] - fe[1 - swing] - nominal)
                pending = swing
            last_single = phase
        if prev_phase == "touchdown_hold" and phase != "touchdown_hold" and pending is not None:
            nominal = -2 * xf if pending == 0 else 2 * xf
            width_hold[pending].append(fe[pending] - fe[1 - pending] - nominal)
            pending = None
        if phase in ("shift_to_left", "shift_to_right", "balance"):
            landed = [False, False]
        prev_contact = contact
        prev_fe = fe
        prev_phase = phase
        steps = int(row["steps"])
    cycles = max(1.0, steps / 2.0)
    label = " ".join([args.engine] + args.flags) if args.run else args.csv
    print(f"{label}: {steps} steps ({cycles:g} cycles)")
    print(f"{'event':<13} {'right [mm]':>11} {'left [mm]':>11} {'per cycle R, L [um]':>22}   max |H|/V R, L")
    for e in EVENTS:
        if e in slip[0] or e in slip[1]:
            print(f"{e:<13} {1e3 * slip[0][e]:11.3f} {1e3 * slip[1][e]:11.3f} "
                  f"{1e6 * slip[0][e] / cycles:11.2f} {1e6 * slip[1][e] / cycles:10.2f}   "
                  f"{hv_max[0][e]:.2f} {hv_max[1][e]:.2f}")
    print(f"net change    {1e3 * (last[0] - first[0]):11.3f} {1e3 * (last[1] - first[1]):11.3f}")
    for f, name in ((0, "right"), (1, "left")):
        n = len(width_first[f])
        if n:
            m1 = 1e6 * sum(width_first[f]) / n
            m2 = 1e6 * sum(width_hold[f]) / max(1, len(width_hold[f]))
            print(f"{name} landings {n}: placement error (landed foot minus support foot minus the"
                  f" nominal 2 x_f, +x) {m1:.1f} um at first contact, {m2:.1f} um after the hold")
    if args.run:
        os.unlink(args.csv)
    return 0


if __name__ == "__main__":
    sys.exit(main())
