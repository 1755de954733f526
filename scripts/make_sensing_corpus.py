#!/usr/bin/env python3
"""Writes the contact-sensing corpus of tests/data/contact_sensing/ (docs/robustness.md,
"A stated model of the load cells").

    scripts/make_sensing_corpus.py BIN [OUTDIR]

BIN is poise-lateral-stepping (built with MuJoCo for the MuJoCo cases; they are skipped
otherwise). Each case is one deterministic run with a +-3 N offset on one cell: the traced
falls of the rule-based offset estimation (docs/robustness.md, "Contact transients at the
switches"), the MuJoCo cases of the two-engine comparison, and offset-with-noise runs. The
run is made with the model-based sensing (--sensing model; the data are the plant's, whatever
estimator closed the loop) and the window from the start of
the phase segment 4 s before the onset to 10 s after it (two single supports of each foot)
is kept, up to a fall: per tick the time [ms], the phase id, the four readings (2 decimals,
N) and the true CoP of the plant's edge forces (mm, 3 decimals). The header gives the
fault, the noise, and the mean true force sum over the window's double-support ticks.
Standard library only.
"""
import csv
import os
import subprocess
import sys
import tempfile

CELLS = ("RO", "RI", "LI", "LO")
X = (-0.09, -0.05, 0.05, 0.09)  # the reference robot's cells [m] (x_f 0.07, l_f 0.02)

# (name, engine, flags); each has exactly one bias fault.
CASES = [
    # Traced falls of the rule-based estimation (Box2D).
    ("rules_li_p3_10.322", "box2d", "--slope 0.15 --seed 9 --fault bias=+3:LI@10.322"),
    ("rules_li_p3_39.728", "box2d", "--slope 0.15 --seed 2 --fault bias=+3:LI@39.728"),
    ("rules_li_p3_49.579", "box2d", "--slope 0 --seed 9 --fault bias=+3:LI@49.579"),
    ("rules_lo_p3_59.465", "box2d", "--slope -0.15 --seed 7 --fault bias=+3:LO@59.465"),
    ("rules_ro_p3_54.489", "box2d", "--slope -0.15 --seed 1 --fault bias=+3:RO@54.489"),
    ("rules_li_m3_23.279", "box2d", "--slope -0.15 --seed 9 --fault bias=-3:LI@23.279"),
    ("rules_lo_m3_17.865", "box2d", "--slope -0.15 --seed 1 --fault bias=-3:LO@17.865"),
    ("rules_lo_m3_21.1", "box2d", "--slope -0.15 --seed 6 --fault bias=-3:LO@21.1"),
    ("rules_ri_m3_3.192", "box2d", "--slope -0.15 --seed 3 --fault bias=-3:RI@3.192"),
    ("rules_ri_m3_38.109", "box2d", "--slope 0.15 --seed 3 --fault bias=-3:RI@38.109"),
    ("rules_ri_m3_57.931", "box2d", "--slope 0.15 --seed 5 --fault bias=-3:RI@57.931"),
    ("rules_ri_m3_8.858", "box2d", "--slope 0.15 --seed 4 --fault bias=-3:RI@8.858"),
    ("rules_lo_p3_10.977", "box2d", "--slope 0 --seed 5 --fault bias=+3:LO@10.977"),
    # Offsets with noise that fell with the rule-based estimation.
    ("noise1_lo_m3_30", "box2d", "--seed 1 --noise 1 --fault bias=-3:LO@30"),
    ("noise05_ro_m3_9.612", "box2d", "--slope -0.1 --seed 779 --noise 0.5 --fault bias=-3:RO@9.612"),
    ("noise2_ri_p3_40", "box2d", "--seed 2 --noise 2 --fault bias=3:RI@40"),
    ("noise1_ro_p3_54.723", "box2d", "--slope 0.1 --seed 294 --noise 1 --fault bias=+3:RO@54.723"),
    # The MuJoCo cases (docs/robustness.md, "Two engines").
    ("mujoco_ro_p3_34.808", "mujoco", "--slope 0.15 --seed 2 --fault bias=+3:RO@34.808"),
    ("mujoco_ri_p3_34.871", "mujoco", "--slope 0 --seed 1 --fault bias=+3:RI@34.871"),
    ("mujoco_li_p3_29.893", "mujoco", "--slope 0.15 --seed 6 --fault bias=+3:LI@29.893"),
    ("mujoco_ro_m3_8.685", "mujoco", "--slope -0.15 --seed 8 --fault bias=-3:RO@8.685"),
    ("mujoco_li_m3_33.178", "mujoco", "--slope 0.15 --seed 1 --fault bias=-3:LI@33.178"),
    ("mujoco_lo_m3_42.744", "mujoco", "--slope 0.15 --seed 3 --fault bias=-3:LO@42.744"),
    ("mujoco_ri_p3_10.244", "mujoco", "--slope 0 --seed 9 --fault bias=+3:RI@10.244"),
    ("mujoco_lo_m3_20.062", "mujoco", "--slope 0 --seed 9 --fault bias=-3:LO@20.062"),
]


def fault_of(flags):
    f = flags.split("--fault ")[1].split()[0]  # bias=+3:LO@30
    size, rest = f.split("=")[1].split(":")
    cell, onset = rest.split("@")
    return CELLS.index(cell), float(size), float(onset)


def noise_of(flags):
    parts = flags.split()
    return float(parts[parts.index("--noise") + 1]) if "--noise" in parts else 0.0


def write_case(bin_, outdir, name, engine, flags):
    cell, size, onset = fault_of(flags)
    with tempfile.TemporaryDirectory() as tmp:
        path = os.path.join(tmp, "run.csv")
        cmd = [bin_, "--engine", engine, "--duration", "%g" % (onset + 10.5), "--sensing", "model"] + \
            flags.split() + ["--csv", path, "--summary", os.path.join(tmp, "s.json")]
        p = subprocess.run(cmd, capture_output=True, text=True)
        if p.returncode != 0:
            return "skipped (%s)" % ((p.stderr or p.stdout).strip().splitlines() or ["exit %d" % p.returncode])[0]
        rows = list(csv.DictReader(open(path)))
    # The window: from the start of the phase segment that holds onset - 4 s.
    start = 0
    for i, r in enumerate(rows):
        if float(r["t"]) >= onset - 4.0:
            start = i
            break
    while start > 0 and rows[start - 1]["phase_id"] == rows[start]["phase_id"]:
        start -= 1
    out, sums = [], []
    for r in rows[start:]:
        t = float(r["t"])
        if t > onset + 10.0 or r["fallen"] == "1":
            break
        f = [float(r["F_" + c]) for c in CELLS]
        total = sum(f)
        cop = 1e3 * sum(a * b for a, b in zip(f, X)) / total if total > 1e-6 else 0.0
        if r["phase_id"] in ("0", "1", "2", "5"):
            sums.append(total)
        out.append("%d %s %.2f %.2f %.2f %.2f %.3f" % (round(1e3 * t), r["phase_id"],
                                                     *[float(r["meas_" + c]) for c in CELLS], cop))
    os.makedirs(outdir, exist_ok=True)
    with open(os.path.join(outdir, name + ".txt"), "w") as f:
        f.write("# poise contact-sensing corpus, one case (scripts/make_sensing_corpus.py)\n")
        f.write("# engine %s\n# flags %s\n" % (engine, flags))
        f.write("# fault %d %g %g\n# noise %g\n" % (cell, size, onset, noise_of(flags)))
        f.write("# load %.3f\n" % (sum(sums) / max(1, len(sums))))
        f.write("# columns: t_ms phase_id meas_RO meas_RI meas_LI meas_LO true_cop_mm\n")
        f.write("\n".join(out) + "\n")
    return "%d ticks" % len(out)


def main():
    if len(sys.argv) < 2:
        print(__doc__)
        return 2
    bin_ = sys.argv[1]
    here = os.path.dirname(os.path.abspath(__file__))
    outdir = sys.argv[2] if len(sys.argv) > 2 else os.path.join(here, "..", "tests", "data", "contact_sensing")
    for name, engine, flags in CASES:
        print("%s: %s" % (name, write_case(bin_, outdir, name, engine, flags)))
    return 0


if __name__ == "__main__":
    sys.exit(main())
