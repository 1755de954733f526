#!/usr/bin/env python3
# SPDX-License-Identifier: MIT
"""Figures of one poise-lateral-stepping run, from the CSV it wrote (--csv).

Writes into OUT:
  NAME_cop.png        CoP reference and measured CoP vs time, single support shaded
                      (the paper's Fig. 4(a)/(b), 6(a)/(b)); whole run and a zoom
  NAME_com.png        horizontal CoM position vs time (Fig. 4(c))
  NAME_phi.png        sway angle phi vs time, with the slope alpha (Fig. 6(c))
  NAME_filmstrip.png  the robot on the tilted ground over one stepping cycle (or its fall)
  NAME_anim.gif       the same window animated (matplotlib PillowWriter), unless --no-gif

Exit codes: 0 done, 2 bad arguments or CSV, 3 matplotlib (or numpy) is not available.
Run it with an interpreter that has matplotlib (Debian: /usr/bin/python3 with
python3-matplotlib).
"""

import argparse
import csv
import math
import os
import sys

try:
    import numpy as np
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib import animation
    from matplotlib.lines import Line2D
    from matplotlib.patches import Patch, Polygon
except ImportError as e:  # pragma: no cover - depends on the machine
    sys.stderr.write(
        "plot_stepping.py: matplotlib/numpy not available for %s (%s); no figures written\n"
        % (sys.executable, e)
    )
    sys.exit(3)

SHADE = {
    "single_right": ("#1f77b4", 0.16, "single support, right foot"),
    "single_left": ("#ff7f0e", 0.16, "single support, left foot"),
    "touchdown_hold": ("#7f7f7f", 0.10, "touchdown hold"),
}
NUMERIC = [
    "t", "cop_ref", "cop", "phi", "com_x", "com_y", "tau_RA", "tau_RH", "tau_LH", "tau_LA",
    "F_RO", "F_RI", "F_LI", "F_LO", "slope", "phase_id", "steps", "fallen", "ankle_R_x",
    "ankle_R_y", "ankle_L_x", "ankle_L_y", "foot_R_angle", "foot_L_angle", "hip_R_x", "hip_R_y",
    "hip_L_x", "hip_L_y", "body_tilt", "contact_R", "contact_L", "half_foot_width",
    "foot_height",
]


def load(path):
    with open(path, newline="") as f:
        reader = csv.reader(f)
        header = next(reader)
        rows = list(reader)
    missing = [c for c in NUMERIC + ["phase"] if c not in header]
    if missing:
        raise ValueError("CSV lacks columns: " + ", ".join(missing))
    if not rows:
        raise ValueError("CSV has no data rows")
    idx = {c: i for i, c in enumerate(header)}
    d = {c: np.array([float(r[idx[c]]) for r in rows]) for c in NUMERIC}
    d["phase"] = [r[idx["phase"]] for r in rows]
    return d


def spans(d, phase):
    """(t0, t1) intervals where the phase column equals `phase`."""
    t, ph = d["t"], d["phase"]
    out, start = [], None
    for i, p in enumerate(ph):
        if p == phase and start is None:
            start = t[i]
        elif p != phase and start is not None:
            out.append((start, t[i]))
            start = None
    if start is not None:
        out.append((start, t[-1]))
    return out


def fall_time(d):
    i = np.nonzero(d["fallen"] > 0.5)[0]
    return float(d["t"][i[0]]) if len(i) else None


FALL_STYLE = dict(color="red", lw=1.4, ls="-.")  # dash-dot: not confused with the red CoP


def shade(ax, d, t0=None, t1=None):
    """Shades the single-support (and touchdown-hold) phases in [t0, t1] and draws the fall
    line; returns legend proxies for exactly what was drawn."""
    handles = []
    for phase, (color, alpha, label) in SHADE.items():
        drawn = False
        for a, b in spans(d, phase):
            if t1 is not None and a > t1:
                continue
            if t0 is not None and b < t0:
                continue
            ax.axvspan(a, b, color=color, alpha=alpha, lw=0)
            drawn = True
        if drawn:
            # The proxy is filled like the span (colour and alpha) and outlined in the full
            # colour, so that the faint fill is still recognisable in the legend.
            rgb = matplotlib.colors.to_rgb(color)
            handles.append(Patch(facecolor=rgb + (alpha,), edgecolor=color, lw=0.8, label=label))
    tf = fall_time(d)
    if tf is not None and (t0 is None or tf >= t0) and (t1 is None or tf <= t1):
        ax.axvline(tf, **FALL_STYLE)
        handles.append(Line2D([], [], label="fall detected (t = %.2f s)" % tf, **FALL_STYLE))
    return handles


def merge_handles(*groups):
    """Legend handles of several groups, in order, without repeated labels."""
    out, seen = [], set()
    for group in groups:
        for h in group:
            label = h.get_label()
            if label in seen or label.startswith("_"):
                continue
            seen.add(label)
            out.append(h)
    return out


def legend_outside(ax, handles, **kw):
    """The legend to the right of ax, outside the axes, so it never covers the data
    (tight_layout makes room for it)."""
    return ax.legend(handles=handles, labels=[h.get_label() for h in handles], fontsize=7,
                     loc="upper left", bbox_to_anchor=(1.01, 1.0), borderaxespad=0.0,
                     frameon=False, **kw)


def zoom_title(a, b):
    return "zoom: %.1f-%.1f s" % (a, b)


def zoom_window(d):
    """First two full stepping cycles (4 steps), or up to the fall."""
    t = d["t"]
    tf = fall_time(d)
    if tf is not None:
        return max(t[0], tf - 12.0), min(t[-1], tf + 1.0)
    steps = d["steps"]
    done = np.nonzero(steps >= 4)[0]
    end = t[done[0]] + 1.0 if len(done) else min(t[-1], 30.0)
    return t[0], min(t[-1], end)


def cycle_window(d):
    """One full cycle (left step then right step) for the filmstrip, or the fall."""
    t = d["t"]
    tf = fall_time(d)
    if tf is not None:
        return max(t[0], tf - 5.0), min(t[-1], tf + 0.45)
    first_shift = [a for a, _ in spans(d, "shift_to_left") + spans(d, "shift_to_right")]
    start = min(first_shift) if first_shift else t[0]
    # Skip the very first cycle if the run is long enough: show a settled one.
    steps = d["steps"]
    s2 = np.nonzero(steps >= 2)[0]
    s4 = np.nonzero(steps >= 4)[0]
    if len(s2) and len(s4):
        start, end = t[s2[0]], t[s4[0]] + 0.3
    else:
        end = min(t[-1], start + 10.0)
    return start, min(t[-1], end)


def savefig(fig, out, name, suffix):
    path = os.path.join(out, "%s_%s.png" % (name, suffix))
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def fig_cop(d, out, name, title):
    t = d["t"]
    z0, z1 = zoom_window(d)
    fig, axes = plt.subplots(2, 1, figsize=(12, 6.4))
    groups = []
    for ax, (a, b) in zip(axes, [(t[0], t[-1]), (z0, z1)]):
        m = (t >= a) & (t <= b)
        shaded = shade(ax, d, a, b)
        ax.plot(t[m], 1e3 * d["cop_ref"][m], color="k", ls="--", lw=1.0, label="CoP reference $P_d$")
        ax.plot(t[m], 1e3 * d["cop"][m], color="#d62728", lw=0.8, label="measured CoP $P_{CoP}$")
        groups += [ax.get_legend_handles_labels()[0], shaded]
        ax.set_xlim(a, b)
        ax.set_ylabel("CoP x [mm]")
        ax.grid(alpha=0.3)
    axes[0].set_title("%s: CoP (+x toward the left foot)" % title)
    axes[1].set_xlabel("time [s]")
    axes[1].set_title(zoom_title(z0, z1), fontsize=9)
    # One legend for both panels (same styles), outside the data.
    legend_outside(axes[0], merge_handles(*groups))
    fig.tight_layout()
    return savefig(fig, out, name, "cop")


def fig_com(d, out, name, title):
    t = d["t"]
    z0, z1 = zoom_window(d)
    fig, axes = plt.subplots(2, 1, figsize=(12, 6.0))
    groups = []
    for ax, (a, b) in zip(axes, [(t[0], t[-1]), (z0, z1)]):
        m = (t >= a) & (t <= b)
        shaded = shade(ax, d, a, b)
        ax.plot(t[m], 1e3 * d["com_x"][m], color="#2ca02c", lw=1.0, label="CoM x (truth)")
        ax.plot(t[m], 1e3 * d["ankle_R_x"][m], color="#1f77b4", lw=0.6, ls=":", label="right ankle x")
        ax.plot(t[m], 1e3 * d["ankle_L_x"][m], color="#ff7f0e", lw=0.6, ls=":", label="left ankle x")
        groups += [ax.get_legend_handles_labels()[0], shaded]
        ax.set_xlim(a, b)
        ax.set_ylabel("x [mm]")
        ax.grid(alpha=0.3)
    axes[0].set_title("%s: horizontal CoM position (ground frame)" % title)
    legend_outside(axes[0], merge_handles(*groups))
    axes[1].set_xlabel("time [s]")
    axes[1].set_title(zoom_title(z0, z1), fontsize=9)
    fig.tight_layout()
    return savefig(fig, out, name, "com")


def fig_phi(d, out, name, title):
    t = d["t"]
    fig, ax = plt.subplots(1, 1, figsize=(12, 3.6))
    shaded = shade(ax, d)
    ax.plot(t, d["phi"], color="#9467bd", lw=0.8, label=r"sway angle $\phi$")
    # Mean over one stepping cycle (about 10 s: two steps), i.e. the lean.
    if len(t) > 2 and t[-1] - t[0] > 12.0:
        dt = float(np.median(np.diff(t)))
        n = max(1, int(round(10.0 / dt)))
        kernel = np.ones(n) / n
        mean = np.convolve(d["phi"], kernel, mode="valid")
        tm = t[n // 2: n // 2 + len(mean)]
        ax.plot(tm, mean, color="#2ca02c", lw=1.6, label=r"$\phi$ averaged over 10 s (lean)")
    ax.plot(t, d["slope"], color="k", lw=1.0, ls="--", label=r"slope $\alpha$ (expected lean)")
    ax.set_xlim(t[0], t[-1])
    ax.set_xlabel("time [s]")
    ax.set_ylabel("[rad]")
    ax.grid(alpha=0.3)
    ax.set_title("%s: sway angle" % title)
    legend_outside(ax, merge_handles(ax.get_legend_handles_labels()[0], shaded))
    fig.tight_layout()
    return savefig(fig, out, name, "phi")


class RobotDrawer:
    """Draws the five bodies in a world frame with gravity pointing down: the ground frame
    (x along the slope) is rotated by +alpha."""

    def __init__(self, ax, d):
        self.ax = ax
        self.d = d
        self.lf = float(d["half_foot_width"][0])
        self.hf = float(d["foot_height"][0])
        self.artists = []

    def clear(self):
        for a in self.artists:
            a.remove()
        self.artists = []

    def draw(self, i):
        d, ax = self.d, self.ax
        alpha = float(d["slope"][i])
        c, s = math.cos(alpha), math.sin(alpha)

        def w(x, y):
            return (c * x - s * y, s * x + c * y)

        art = self.artists
        # Ground: the line y = 0 of the ground frame, hatched below.
        g0, g1 = w(-0.3, 0.0), w(0.3, 0.0)
        b0, b1 = w(0.3, -0.04), w(-0.3, -0.04)
        art.append(ax.add_patch(Polygon([g0, g1, b0, b1], closed=True, color="#d9c7a7", lw=0)))
        art += ax.plot([g0[0], g1[0]], [g0[1], g1[1]], color="#7a5c2e", lw=1.5)
        # Feet (sole at the ankle, rotated by the foot angle).
        for side, color in (("R", "#1f77b4"), ("L", "#ff7f0e")):
            ax_, ay_ = d["ankle_%s_x" % side][i], d["ankle_%s_y" % side][i]
            fa = d["foot_%s_angle" % side][i]
            cf, sf = math.cos(fa), math.sin(fa)
            pts = []
            for px, py in ((-self.lf, 0.0), (self.lf, 0.0), (self.lf, self.hf), (-self.lf, self.hf)):
                pts.append(w(ax_ + cf * px - sf * py, ay_ + sf * px + cf * py))
            art.append(ax.add_patch(Polygon(pts, closed=True, color=color, lw=0)))
            hx, hy = d["hip_%s_x" % side][i], d["hip_%s_y" % side][i]
            p0, p1 = w(ax_, ay_), w(hx, hy)
            art += ax.plot([p0[0], p1[0]], [p0[1], p1[1]], color=color, lw=4, solid_capstyle="round")
        h0 = w(d["hip_R_x"][i], d["hip_R_y"][i])
        h1 = w(d["hip_L_x"][i], d["hip_L_y"][i])
        art += ax.plot([h0[0], h1[0]], [h0[1], h1[1]], color="#444444", lw=7, solid_capstyle="butt")
        # CoM and its plumb line (gravity is straight down in this frame).
        cm = w(d["com_x"][i], d["com_y"][i])
        art += ax.plot([cm[0]], [cm[1]], "o", color="#d62728", ms=5)
        art += ax.plot([cm[0], cm[0]], [cm[1], cm[1] - 0.25], color="#d62728", lw=0.6, ls=":")
        return art


def robot_legend_handles():
    """Proxies for what RobotDrawer draws (same colours and styles)."""
    return [
        Patch(facecolor="#d9c7a7", edgecolor="#7a5c2e", label="ground (tilted by the slope)"),
        Line2D([], [], color="#1f77b4", lw=4, solid_capstyle="round", label="right foot and leg"),
        Line2D([], [], color="#ff7f0e", lw=4, solid_capstyle="round", label="left foot and leg"),
        Line2D([], [], color="#444444", lw=7, solid_capstyle="butt", label="pelvis (hip to hip)"),
        Line2D([], [], color="#d62728", marker="o", ms=5, ls="none", label="CoM"),
        Line2D([], [], color="#d62728", lw=0.6, ls=":", label="CoM plumb line (gravity)"),
    ]


def frame_axes(ax):
    ax.set_xlim(-0.22, 0.22)
    ax.set_ylim(-0.08, 0.30)
    ax.set_aspect("equal")
    ax.set_xticks([])
    ax.set_yticks([])


def filmstrip_times(d, a, b, frames):
    """Phase-aware snapshots in [a, b]: the middle of each double-support phase and two
    instants of each single support (mid-lift); uniform if the robot fell."""
    if fall_time(d) is not None:
        return np.linspace(a, b, frames)
    times = []
    for phase in ("shift_to_left", "shift_to_right", "touchdown_hold", "single_left", "single_right"):
        for s0, s1 in spans(d, phase):
            if s0 < a - 1e-9 or s1 > b + 1e-9:
                continue
            if phase.startswith("single"):
                times += [s0 + 0.3 * (s1 - s0), s0 + 0.6 * (s1 - s0)]
            else:
                times.append(0.5 * (s0 + s1))
    times = sorted(times)
    if len(times) < 3:
        return np.linspace(a, b, frames)
    if len(times) > frames:
        keep = np.round(np.linspace(0, len(times) - 1, frames)).astype(int)
        times = [times[k] for k in keep]
    return np.array(times)


def fig_filmstrip(d, out, name, title, frames=8):
    t = d["t"]
    a, b = cycle_window(d)
    times = filmstrip_times(d, a, b, frames)
    frames = len(times)
    width = 2.0 * frames
    handles = robot_legend_handles()
    # Legend rows below the frames: one row if the figure is wide enough (about 1.75 in per
    # entry at this font size), else two or three.
    ncol = max(1, min(len(handles), int(width // 1.75)))
    rows = -(-len(handles) // ncol)
    height = 2.6 + 0.2 * rows
    fig, axes = plt.subplots(1, frames, figsize=(width, height))
    for ax, tt in zip(np.atleast_1d(axes), times):
        i = int(np.clip(np.searchsorted(t, tt), 0, len(t) - 1))
        RobotDrawer(ax, d).draw(i)
        frame_axes(ax)
        fallen = " (fallen)" if d["fallen"][i] > 0.5 else ""
        ax.set_title("t=%.1f s\n%s%s" % (t[i], d["phase"][i], fallen), fontsize=7)
    fig.suptitle("%s: robot on the slope (gravity down), %.1f-%.1f s" % (title, a, b), fontsize=9)
    # Legend below the frames, outside every axes (tight_layout leaves its strip free).
    fig.legend(handles=handles, labels=[h.get_label() for h in handles], loc="lower center",
               ncol=ncol, fontsize=7, frameon=False, bbox_to_anchor=(0.5, 0.0))
    fig.tight_layout(rect=(0.0, (0.05 + 0.2 * rows) / height, 1.0, 1.0))
    return savefig(fig, out, name, "filmstrip")


def gif(d, out, name, title, fps=12, max_frames=90):
    t = d["t"]
    a, b = cycle_window(d)
    n = int(min(max_frames, max(2, (b - a) * fps)))
    times = np.linspace(a, b, n)
    fig, ax = plt.subplots(1, 1, figsize=(3.6, 3.4))
    frame_axes(ax)
    drawer = RobotDrawer(ax, d)
    label = ax.text(0.02, 0.97, "", transform=ax.transAxes, va="top", fontsize=7)
    ax.set_title(title, fontsize=8)

    def update(k):
        i = int(np.clip(np.searchsorted(t, times[k]), 0, len(t) - 1))
        drawer.clear()
        drawer.draw(i)
        label.set_text("t = %.2f s  %s  slope %.3f rad" % (t[i], d["phase"][i], d["slope"][i]))
        return drawer.artists + [label]

    anim = animation.FuncAnimation(fig, update, frames=n, blit=False)
    path = os.path.join(out, "%s_anim.gif" % name)
    anim.save(path, writer=animation.PillowWriter(fps=fps), dpi=80)
    plt.close(fig)
    return path


def main(argv):
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--csv", required=True, help="CSV written by poise-lateral-stepping --csv")
    p.add_argument("--out", required=True, help="output directory")
    p.add_argument("--name", default="stepping", help="file name prefix")
    p.add_argument("--title", default="", help="figure title prefix")
    p.add_argument("--no-gif", action="store_true", help="skip the animated GIF")
    args = p.parse_args(argv)
    try:
        d = load(args.csv)
    except (OSError, ValueError, StopIteration) as e:
        sys.stderr.write("plot_stepping.py: cannot read %s: %s\n" % (args.csv, e))
        return 2
    os.makedirs(args.out, exist_ok=True)
    title = args.title or args.name
    written = [
        fig_cop(d, args.out, args.name, title),
        fig_com(d, args.out, args.name, title),
        fig_phi(d, args.out, args.name, title),
        fig_filmstrip(d, args.out, args.name, title),
    ]
    if not args.no_gif:
        written.append(gif(d, args.out, args.name, title))
    for w in written:
        print("wrote " + w)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
