#!/usr/bin/env python3
"""Figure of the model-based contact sensing's CoP against the truth over an offset onset
(docs/robustness.md, "A stated model of the load cells").

    scripts/plot_sensing_calibration.py BIN OUT.png [FLAGS...]

Runs BIN (poise-lateral-stepping) with --sensing model, a full-rate CSV and FLAGS (default:
1 N of noise, -3 N on LO at 30 s), and plots from 2 s before the first fault's onset to 10 s
after it: the true CoP (the plant's edge forces), the model's CoP and its +-2 sigma band,
and the share of the double-support ticks inside the band. Needs matplotlib.
"""
import csv
import os
import subprocess
import sys
import tempfile

X = (-0.09, -0.05, 0.05, 0.09)  # the reference robot's cells [m]


def main():
    if len(sys.argv) < 3:
        print(__doc__)
        return 2
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    bin_, out = sys.argv[1], sys.argv[2]
    flags = sys.argv[3:] or ["--seed", "1", "--noise", "1", "--fault", "bias=-3:LO@30"]
    onset = 0.0
    for f in flags:
        if "@" in f:
            onset = float(f.split("@")[1].split(":")[0])
    with tempfile.TemporaryDirectory() as tmp:
        path = os.path.join(tmp, "run.csv")
        subprocess.run([bin_, "--sensing", "model", "--duration", "%g" % (onset + 10.5)] + flags +
                       ["--csv", path, "--summary", os.path.join(tmp, "s.json")], check=True, capture_output=True)
        t, truth, est, lo, hi, ds_in, ds_n = [], [], [], [], [], 0, 0
        for r in csv.DictReader(open(path)):
            tt = float(r["t"])
            if tt < onset - 2.0 or tt > onset + 10.0:
                continue
            f = [float(r["F_" + c]) for c in ("RO", "RI", "LI", "LO")]
            if sum(f) <= 0:
                continue
            c = sum(a * b for a, b in zip(f, X)) / sum(f)
            m, s = float(r["cop_model"]), float(r["cop_std"])
            t.append(tt)
            truth.append(1e3 * c)
            est.append(1e3 * m)
            lo.append(1e3 * (m - 2 * s))
            hi.append(1e3 * (m + 2 * s))
            if r["phase_id"] in ("0", "1", "2", "5") and tt >= onset:
                ds_n += 1
                ds_in += 1 if abs(c - m) <= 2 * s else 0
    fig, ax = plt.subplots(figsize=(9, 3.6))
    ax.fill_between(t, lo, hi, color="tab:blue", alpha=0.25, linewidth=0, label="model +-2 sigma")
    ax.plot(t, est, color="tab:blue", linewidth=0.6, label="model CoP")
    ax.plot(t, truth, color="black", linewidth=0.8, label="true CoP (plant)")
    ax.axvline(onset, color="tab:red", linestyle="--", linewidth=0.8, label="offset onset")
    ax.set_xlabel("t [s]")
    ax.set_ylabel("CoP x [mm]")
    share = 100.0 * ds_in / ds_n if ds_n else 0.0
    ax.set_title("%s: true CoP inside +-2 sigma on %.1f %% of the double-support ticks after the onset" %
                 (" ".join(flags), share), fontsize=9)
    ax.legend(loc="upper right", fontsize=8)
    fig.tight_layout()
    fig.savefig(out, dpi=110)
    print("%s: %.1f %% of %d double-support ticks inside +-2 sigma" % (out, share, ds_n))
    return 0


if __name__ == "__main__":
    sys.exit(main())
