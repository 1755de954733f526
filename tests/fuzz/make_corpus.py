#!/usr/bin/env python3
# SPDX-License-Identifier: MIT
"""Writes the seed corpus of poise_fuzz_controller (tests/fuzz/corpus/controller/).

Byte layout: see tests/fuzz/fuzz_core.hpp. Every seed stays within the -max_len of the short
campaign (POISE_FUZZ_SHORT_MAX_LEN in tests/fuzz/CMakeLists.txt), so none is truncated.

Usage: tests/fuzz/make_corpus.py [OUTPUT_DIR]   (default: the corpus next to this script)
"""
import os
import sys

MAX_LEN = 72

# Header byte 0.
DOUBLE, FLOAT = 0x00, 0x01
CONTROLLER, COMPONENTS = 0x00, 0x06
BASE_DEFAULT, BASE_PAPER, BASE_EXPERIMENT, BASE_FAST = 0x00, 0x08, 0x10, 0x18
START = {"fresh": 0, "balance": 1, "shift": 2, "single": 3, "touchdown": 4, "shift2": 5,
         "single2": 6, "safe": 7}

# Frame byte 0.
TH_POSTURE, TH_OFFSET, TH_STUCK, TH_RAW = 0, 1, 2, 3
F_SPLIT, F_CORNERS, F_STUCK, F_ZERO = 0 << 2, 1 << 2, 2 << 2, 3 << 2
DT_1MS, DT_20MS, DT_QUANT, DT_SPECIAL = 0 << 4, 1 << 4, 2 << 4, 3 << 4
STALE, MASK = 0x40, 0x80

# Special value bytes (0xF0 + index, see special_value()).
NAN, INF, NINF, DENORM, NDENORM, MAX, LOWEST, HUGE, NHUGE, ZERO = range(0xF0, 0xFA)


def centered(value, span):
    """Inverse of centered(): the byte closest to `value` in [-span, span]."""
    k = max(-0x77, min(0x77, round(value / span * 0x77)))
    return k if k >= 0 else 0x77 - k


def frame(flags=0, phi=0.0, offsets=(0, 0, 0, 0), theta_dot=(0, 0, 0, 0), forces=None,
          cop=0.0, weight=1.0, mask=0x0F, dt=0):
    """One 16-byte frame. `cop` [m] and `weight` (x 49.05 N) for the load split; `forces`
    (four raw bytes) for per-corner mode; raw bytes elsewhere."""
    b = [flags, centered(phi, 0.4) if isinstance(phi, float) else phi]
    b += list(offsets) + list(theta_dot)
    if forces is None:
        b += [centered(cop, 0.09), centered(weight * 49.05 - 49.05, 49.05), 0, 0]
    else:
        b += list(forces)
    b += [mask, dt]
    assert len(b) == 16 and all(0 <= x <= 255 for x in b), b
    return bytes(b)


def seed(header, frames, perturbations=(), feedforward_off=False, sensing_model=False):
    extra = len(perturbations) | (4 if feedforward_off else 0) | (8 if sensing_model else 0)
    data = bytes([header, extra])
    for field, value in perturbations:
        data += bytes([field, value])
    data += b"".join(frames)
    assert len(data) <= MAX_LEN, (len(data), header)
    return data


def corpus():
    ds = DOUBLE | CONTROLLER
    out = {}
    out["standing_double"] = seed(ds, [frame(), frame(cop=0.01), frame(cop=-0.01), frame()])
    out["standing_float"] = seed(FLOAT | CONTROLLER, [frame(dt=0), frame(cop=0.005), frame(), frame()])
    # Load shifts toward the left foot (fast-stepping base: the shift and single support are
    # reached within these few 20 ms ticks).
    out["shift_left_fast"] = seed(ds | BASE_FAST, [frame(DT_20MS, cop=c) for c in (0.0, 0.04, 0.075, 0.085)])
    out["shift_right_fast_float"] = seed(FLOAT | BASE_FAST, [frame(DT_20MS, cop=c) for c in (0.0, -0.04, -0.075, -0.085)])
    # Warm starts: in single support (swing foot lands), in the touchdown hold, in the second shift.
    out["single_support_touchdown"] = seed(ds | (START["single"] << 5), [
        frame(DT_20MS, phi=0.05, cop=0.07), frame(DT_20MS, phi=0.05, cop=0.06),
        frame(DT_20MS, phi=0.04, cop=0.03), frame(DT_20MS, phi=0.02, cop=0.0)])
    out["touchdown_hold_paper"] = seed(ds | BASE_PAPER | (START["touchdown"] << 5), [
        frame(DT_20MS, cop=0.03), frame(DT_20MS, cop=0.02), frame(DT_20MS, cop=0.0), frame()])
    out["single2_experiment"] = seed(FLOAT | BASE_EXPERIMENT | (START["single2"] << 5), [
        frame(DT_20MS, phi=-0.05, cop=-0.07), frame(TH_OFFSET | DT_20MS, offsets=(5, 0x80, 3, 0), cop=-0.06),
        frame(DT_20MS, cop=-0.02), frame()])
    # Special values in the joints, the rates and the forces.
    out["nan_inf_theta"] = seed(ds | (START["shift"] << 5), [
        frame(TH_RAW, offsets=(NAN, 0x3C, 0x3C, 0)), frame(TH_RAW, offsets=(0, INF, NINF, 0)),
        frame(TH_OFFSET, theta_dot=(NAN, 0, INF, 0)), frame()])
    out["special_forces"] = seed(ds | (START["single"] << 5), [
        frame(F_CORNERS, forces=(NAN, 0, 0, 0)), frame(F_CORNERS, forces=(INF, NINF, 0, 0)),
        frame(F_CORNERS, forces=(DENORM, NDENORM, MAX, LOWEST)), frame(F_CORNERS, forces=(HUGE, NHUGE, 0, 0))])
    out["huge_denormal_rates_float"] = seed(FLOAT | (START["single"] << 5), [
        frame(TH_OFFSET, theta_dot=(MAX, LOWEST, HUGE, NHUGE)), frame(theta_dot=(DENORM, NDENORM, 0, 0)),
        frame(TH_RAW, offsets=(0x70, 0xE0, 0x70, 0xE0)), frame(theta_dot=(MAX, 0, 0, 0))])
    # Negative forces: clipped (-0.43 N) and excluded (-1.44 N, -28 N); all-zero (airborne).
    out["negative_and_zero_forces"] = seed(ds | BASE_FAST, [
        frame(F_CORNERS, forces=(0x77 + 37, 0, 0, 0)), frame(F_CORNERS, forces=(0x77 + 40, 0xEF, 0, 0)),
        frame(F_ZERO | DT_20MS), frame(F_ZERO | DT_20MS)])
    # Stuck readings, stale frames and masked-out points.
    out["stuck_stale_masked"] = seed(ds | (START["touchdown"] << 5), [
        frame(DT_20MS, cop=0.02), frame(TH_STUCK | F_STUCK | STALE), frame(TH_STUCK | F_STUCK | MASK, mask=0x05),
        frame(MASK | STALE, mask=0x00)])
    # Every special dt, then the quantized range up to 60 ms (> max_dt).
    out["bad_dt"] = seed(FLOAT | CONTROLLER, [
        frame(DT_SPECIAL, dt=0), frame(DT_SPECIAL, dt=1), frame(DT_SPECIAL, dt=4), frame(DT_QUANT, dt=0xEF)])
    # Invalid configurations: a negative gain and a zero leg length; a NaN torque limit.
    out["invalid_config"] = seed(ds, [frame(), frame(F_CORNERS, forces=(NAN, 0, 0, 0))],
                                 perturbations=((14, 16 + 14), (3, 9)))
    out["invalid_config_float_nan_limit"] = seed(FLOAT, [frame(), frame()], perturbations=((75, 0),))
    # A valid perturbation: the double-support law's kp x 10 (field 13, value class 26:
    # factor 10), feedforward on.
    out["perturbed_valid"] = seed(ds, [frame(cop=0.02), frame(cop=0.03), frame()], perturbations=((13, 16 + 10),))
    # The model-based contact sensing: special forces, stuck and masked cells, in single support.
    out["sensing_model_special_forces"] = seed(ds | (START["single"] << 5), [
        frame(F_CORNERS, forces=(NAN, 0, 0, 0)), frame(F_CORNERS, forces=(INF, NINF, 0, 0)),
        frame(TH_STUCK | F_STUCK | MASK, mask=0x05), frame(F_CORNERS, forces=(HUGE, NHUGE, 0, 0))],
        sensing_model=True)
    out["sensing_model_float_fast"] = seed(FLOAT | BASE_FAST, [frame(DT_20MS, cop=c) for c in (0.0, 0.04, 0.075, 0.085)],
                                           sensing_model=True)
    # Safe state, then more input.
    out["safe_state"] = seed(ds | (START["safe"] << 5), [frame(), frame(TH_RAW, offsets=(NAN, 0, 0, 0))])
    # The components directly, both scalars.
    out["components_double"] = seed(DOUBLE | COMPONENTS, [
        frame(), frame(TH_RAW, offsets=(0, 0, 0xF9, 0)), frame(F_CORNERS, forces=(NAN, INF, 0x80, 0)),
        frame(DT_SPECIAL, dt=4)])
    out["components_float_singular"] = seed(FLOAT | COMPONENTS, [
        frame(TH_RAW, offsets=(0, 0, 0, 0)), frame(TH_RAW, offsets=(0, 0x77, 0, 0)),
        frame(TH_RAW, offsets=(0x10, 0x77, 0x77, 0x10)), frame(F_CORNERS, forces=(MAX, MAX, MAX, MAX))])
    return out


def main():
    here = os.path.dirname(os.path.abspath(__file__))
    target = sys.argv[1] if len(sys.argv) > 1 else os.path.join(here, "corpus", "controller")
    os.makedirs(target, exist_ok=True)
    for name, data in sorted(corpus().items()):
        with open(os.path.join(target, name), "wb") as f:
            f.write(data)
    print(f"wrote {len(corpus())} seeds to {target}")


if __name__ == "__main__":
    main()
