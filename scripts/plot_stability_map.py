#!/usr/bin/env python3
# SPDX-License-Identifier: MIT
"""Figures of a poise-stability-map run, from the CSV files it wrote (--out DIR).

Writes:
  OUT/stability_map.png         fall rate per slope x mass-scale bin, one panel per
                                controller (cop and replay side by side), from map_bins.csv
  OUT/stability_map_sweeps.png  the slope sweep (outcome per slope and controller) and the
                                largest push survived per slope, phase and direction, from
                                slope_sweep.csv and push_sweep.csv (skipped if they are empty)

Usage: plot_stability_map.py --data DIR --out DIR [--title TEXT]
Exit codes: 0 done, 2 bad arguments or CSV, 3 matplotlib (or numpy) is not available.
Run it with an interpreter that has matplotlib (Debian: /usr/bin/python3 with
python3-matplotlib).
"""

import argparse
import csv
import os
import sys

try:
    import numpy as np
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
except ImportError as e:  # pragma: no cover - depends on the machine
    sys.stderr.write(
        "plot_stability_map.py: matplotlib/numpy not available for %s (%s); no figures written\n"
        % (sys.executable, e)
    )
    sys.exit(3)


def read_csv(path):
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def map_figure(rows, out, title):
    controllers = []
    for r in rows:
        if r["controller"] not in controllers:
            controllers.append(r["controller"])
    if not controllers:
        raise ValueError("map_bins.csv has no rows")
    slope_edges = sorted({float(r["slope_lo"]) for r in rows} | {float(r["slope_hi"]) for r in rows})
    mass_edges = sorted({float(r["mass_lo"]) for r in rows} | {float(r["mass_hi"]) for r in rows})
    ns, nm = len(slope_edges) - 1, len(mass_edges) - 1
    fig, axes = plt.subplots(1, len(controllers), figsize=(5.2 * len(controllers) + 1.0, 4.6),
                             squeeze=False, constrained_layout=True)
    cmap = plt.get_cmap("RdYlGn_r").copy()
    cmap.set_bad("#dddddd")
    image = None
    for ax, name in zip(axes[0], controllers):
        rate = np.full((nm, ns), np.nan)
        count = np.zeros((nm, ns), dtype=int)
        for r in rows:
            if r["controller"] != name:
                continue
            i = slope_edges.index(float(r["slope_lo"]))
            j = mass_edges.index(float(r["mass_lo"]))
            n = int(r["episodes"])
            count[j, i] = n
            if n > 0:
                rate[j, i] = float(r["fell"]) / n
        image = ax.pcolormesh(slope_edges, mass_edges, np.ma.masked_invalid(rate), cmap=cmap,
                              vmin=0.0, vmax=1.0, edgecolors="white", linewidth=0.8)
        for i in range(ns):
            for j in range(nm):
                x = 0.5 * (slope_edges[i] + slope_edges[i + 1])
                y = 0.5 * (mass_edges[j] + mass_edges[j + 1])
                if count[j, i] == 0:
                    text = "n=0"
                else:
                    text = "%.0f %%\nn=%d" % (100.0 * rate[j, i], count[j, i])
                dark = count[j, i] > 0 and (rate[j, i] > 0.75 or rate[j, i] < 0.15)
                ax.text(x, y, text, ha="center", va="center", fontsize=7.5,
                        color="white" if dark else "black")
        total = int(count.sum())
        falls = int(sum(int(r["fell"]) for r in rows if r["controller"] == name))
        ax.set_title("%s: %d of %d episodes fell" % (name, falls, total))
        ax.set_xlabel("slope alpha [rad] (> 0: ground rises toward the left foot)")
        ax.set_ylabel("plant mass scale (controller: nominal)")
        ax.set_xticks(slope_edges)
        ax.set_yticks(mass_edges)
    cbar = fig.colorbar(image, ax=axes[0].tolist(), shrink=0.9)
    cbar.set_label("fall rate")
    fig.suptitle(title, fontsize=10)
    fig.savefig(out, dpi=120)
    plt.close(fig)


def sweeps_figure(slope_rows, push_rows, out, title):
    if not slope_rows and not push_rows:
        return False
    fig, axes = plt.subplots(1, 2, figsize=(12.0, 4.4), constrained_layout=True)
    ax = axes[0]
    controllers = []
    for r in slope_rows:
        if r["controller"] not in controllers:
            controllers.append(r["controller"])
    colours = {"stepping": "#2ca02c", "safe": "#ff7f0e", "fell": "#d62728"}
    for k, name in enumerate(controllers):
        for outcome, colour in colours.items():
            xs = [float(r["slope"]) for r in slope_rows if r["controller"] == name and r["outcome"] == outcome]
            ax.scatter(xs, [k] * len(xs), s=22, marker="s", color=colour,
                       label=outcome if k == 0 else None)
    ax.set_yticks(range(len(controllers)))
    ax.set_yticklabels(controllers)
    ax.set_ylim(-0.7, len(controllers) - 0.3)
    ax.set_xlabel("slope alpha [rad]")
    ax.set_title("slope sweep: outcome per slope (nominal robot, no faults)")
    handles = [plt.Line2D([], [], marker="s", ls="", color=c, label=o) for o, c in colours.items()]
    ax.legend(handles=handles, loc="upper center", ncol=3, fontsize=8)
    ax.grid(axis="x", alpha=0.3)

    ax = axes[1]
    labels, values, bar_colours = [], [], []
    for r in push_rows:
        if r["survived_ns"] == "":
            value = 0.0
        else:
            value = float(r["survived_ns"])
        labels.append("%s a=%s %s %s" % (r["controller"], r["slope"].rstrip("0").rstrip("."), r["phase"], r["direction"]))
        values.append(value)
        bar_colours.append("#1f77b4" if r["controller"] == "cop" else "#9467bd")
    y = np.arange(len(values))
    ax.barh(y, values, color=bar_colours)
    for yi, r in zip(y, push_rows):
        if r["note"]:
            ax.text(0.02, yi, r["note"], va="center", fontsize=7)
    ax.set_yticks(y)
    ax.set_yticklabels(labels, fontsize=7)
    ax.invert_yaxis()
    ax.set_xlabel("largest lateral push survived [N s]")
    ax.set_title("push sweep (bisection)")
    ax.grid(axis="x", alpha=0.3)
    fig.suptitle(title, fontsize=10)
    fig.savefig(out, dpi=120)
    plt.close(fig)
    return True


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--data", required=True, help="directory written by poise-stability-map --out")
    p.add_argument("--out", required=True, help="directory for the PNG files")
    p.add_argument("--title", default="poise stability map (Box2D)")
    a = p.parse_args()
    try:
        bins = read_csv(os.path.join(a.data, "map_bins.csv"))
        slope_path = os.path.join(a.data, "slope_sweep.csv")
        push_path = os.path.join(a.data, "push_sweep.csv")
        slope_rows = read_csv(slope_path) if os.path.exists(slope_path) else []
        push_rows = read_csv(push_path) if os.path.exists(push_path) else []
    except (OSError, KeyError, ValueError) as e:
        sys.stderr.write("plot_stability_map.py: %s\n" % e)
        return 2
    os.makedirs(a.out, exist_ok=True)
    try:
        map_figure(bins, os.path.join(a.out, "stability_map.png"), a.title)
        wrote = sweeps_figure(slope_rows, push_rows, os.path.join(a.out, "stability_map_sweeps.png"), a.title)
    except (KeyError, ValueError) as e:
        sys.stderr.write("plot_stability_map.py: bad CSV: %s\n" % e)
        return 2
    print("plot_stability_map.py: wrote %s%s" % (
        os.path.join(a.out, "stability_map.png"),
        " and stability_map_sweeps.png" if wrote else ""))
    return 0


if __name__ == "__main__":
    sys.exit(main())
