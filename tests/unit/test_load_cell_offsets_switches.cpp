// SPDX-License-Identifier: MIT
// LoadCellOffsets (estimation/load_cell_offsets.hpp) around the swing: the rules 8-13,
// 15-22, 24 and 25 of docs/robustness.md, "Contact transients at the switches", each traced
// on a Box2D run with a +-3 N offset appearing at a random time (rule 24: at a fixed one).
// Inputs are hand-made force sequences; every expected offset is the value the sequence was
// built with. Each case fails on the code before its rule (rule 23's case, and the
// controller's part of rule 25, are in test_stepping_controller.cpp).
#include <doctest/doctest.h>
#include <poise/poise.hpp>

#include <cmath>
#include <tuple>
#include <utility>

#include "load_cell_offsets_support.hpp"

using poise_test::F;
using poise_test::ms;
using poise_test::Offsets;
using poise_test::settled;

namespace {

constexpr std::uint32_t right_foot = 0x3u;  // RO, RI
constexpr std::uint32_t left_foot = 0xCu;   // LI, LO

/// Max |offset| over the cells other than `cell`.
template <typename T>
double others(const Offsets<T>& o, int cell) {
  double m = 0;
  for (int i = 0; i < 4; ++i)
    if (i != cell) m = std::fmax(m, std::fabs(double(o.offsets()(i))));
  return m;
}

/// One step learned: `value` on `cell`, nothing on the others.
template <typename T>
void check_only(const Offsets<T>& o, int cell, double value) {
  CHECK(double(o.offsets()(cell)) == doctest::Approx(value).epsilon(1e-4));
  CHECK(others(o, cell) < 1e-6);
  CHECK(o.steps_detected() == 1);
}

}  // namespace

TEST_CASE_TEMPLATE("load-cell offsets: a cell made a suspect by its own step is still judged (rule 8)", T, float,
                   double) {
  // Traced: -3 N on LI carrying 1.7 N in a touchdown hold; LI read -1.3 N, then its load rose
  // and its reading came into the 0.5 N zero band, LO loaded: the controller flagged LI a
  // suspect (maybe dead). The candidate waited on that flag and was dropped. By hand: LI -3 N
  // at tick 0; ticks 1-60 0.02 N a tick moving from RO to LI (the sum unchanged); the suspect
  // mask is what the controller passes (LI inside the band, LO loaded). Expected: -3 N on LI.
  const T w = T(50);
  F<T> load;
  load << T(20), T(20), T(1.7), T(8.3);
  auto o = settled<T>(load, w, ms(0));
  for (int k = 0; k < 400; ++k) {
    if (k >= 1 && k <= 60) {
      load(0) -= T(0.02);
      load(2) += T(0.02);
    }
    F<T> raw = load;
    raw(2) -= T(3);
    const std::uint32_t suspect = std::fabs(double(raw(2))) <= 0.5 ? 0x4u : 0u;
    o.update(raw, 0u, ms(0), ms(0), T(0.001), w, true, 0u, suspect);
  }
  check_only(o, 2, -3.0);

  // Traced: RO, in the air, read exactly 0 and was flagged stuck; that failure stopped every
  // verdict, and a real -3 N offset on the support foot's LI was not taken. By hand: the right
  // foot in the air from tick 0 (RO failed throughout), LI -3 N at 0.3 s into the swing (after
  // the lift), the sum clean. Expected: -3 N on LI, in the single support.
  F<T> raw;
  raw << T(20), T(20), T(5), T(5);
  auto p = settled<T>(raw, w, ms(0));
  raw << T(0), T(0), T(25), T(25);
  for (int k = 0; k < 600; ++k) {
    if (k == 300) raw(2) -= T(3);
    p.update(raw, right_foot, ms(k), ms(2000), T(0.001), w, true, 0x1u, 0u);
  }
  CHECK(double(p.offsets()(2)) == doctest::Approx(-3.0).epsilon(1e-4));
  CHECK(p.steps_detected() == 1);
}

TEST_CASE_TEMPLATE("load-cell offsets: the swing foot's re-zeroing keeps a support cell's candidate (rule 9)", T,
                   float, double) {
  // Traced: -3 N on the support foot's RO 67 ms before the swing foot's re-zeroing ended,
  // which changed nothing; the re-zeroing cleared every candidate, and RO was never learned.
  // By hand: the right foot in the air, LO -3 N at 0.38 s into the swing, 20 ms before the
  // re-zeroing window (0.25-0.4 s) ends. The swing cells read 0 (the re-zeroing changes
  // nothing): LO -3 N is taken.
  // A re-zeroing that moves the corrected sum by more than half a candidate's tolerance
  // (0.35 x 3 / 2 N) drops it, as before the rule: the sum it would be judged on is no longer
  // the one its step was seen in. By hand: RO reads -3 N in the air (an offset; the sum 47 N,
  // the monitor's weight with it); LO +3 N at 0.38 s with the sum, then back over 30 ticks
  // (0.1 N a tick: no step back, not even over the step window); the re-zeroing learns RO's -3 N, which raises the corrected
  // sum by 3 N, to the candidate's sum before plus its step. Kept, the candidate would be
  // confirmed: a false +3 N on LO. Expected: RO -3 N, nothing else.
  auto run = [](T ro, bool back) {
    const T w = T(50) + ro;
    F<T> raw;
    raw << T(20), T(20), T(5), T(5);
    auto o = settled<T>(raw, T(50), ms(0));
    raw << ro, T(0), T(25), T(25);
    for (int k = 0; k < 700; ++k) {
      if (k == 380) raw(3) += back ? T(3) : T(-3);
      if (back && k > 380 && k <= 410) raw(3) -= T(0.1);
      o.update(raw, right_foot, ms(k), ms(2000), T(0.001), w, true);
    }
    return o;
  };
  const auto kept = run(T(0), false);
  check_only(kept, 3, -3.0);
  CHECK(kept.rezeroed() == 2);
  const auto dropped = run(T(-3), true);
  CHECK(double(dropped.offsets()(0)) == doctest::Approx(-3.0).epsilon(1e-4));
  CHECK(others(dropped, 0) < 1e-6);
  CHECK(dropped.steps_detected() == 0);
}

TEST_CASE_TEMPLATE("load-cell offsets: a step that fails in single support is judged again in double support (rule 10)",
                   T, float, double) {
  // Traced: the single support's force sum swung 46.3-52.5 N about 50.7 N right after a real
  // -3 N offset on the support foot's RO; no tick confirmed it and it was dropped. By hand:
  // the right foot in the air; at 0.3 s LO -3 N (the sum follows in its tick); the swing leg
  // moves the sum by 2 N (period 40 ticks) from then on; touchdown at 0.6 s. An offset: LO
  // stays 3 N low, taken after the touchdown. A transient: LO back at tick 303 with LI taking
  // it (shared, no step back), the sum back at the weight: nothing.
  const T w = T(50);
  auto run = [&](bool offset) {
    F<T> raw;
    raw << T(10), T(10), T(15), T(15);
    auto o = settled<T>(raw, w, ms(2000));
    raw << T(0), T(0), T(25), T(25);
    bool in_single = false;
    for (int k = 0; k < 900; ++k) {
      if (k == 300) raw(3) -= T(3);
      if (!offset && k == 303) {
        raw(3) += T(3);
        raw(2) -= T(3);
      }
      if (k == 600) raw << T(10), T(10), T(15), T(offset ? 12 : 15);  // touchdown
      const bool swinging = k < 600;
      F<T> read = raw;
      if (swinging && k >= 300) read(2) += T(2) * T(std::sin(2.0 * 3.14159265358979 * (k - 300) / 40.0));
      o.update(read, swinging ? right_foot : 0u, swinging ? ms(k) : ms(0), ms(2000), T(0.001), w, true);
      if (k == 599) in_single = !o.offsets().isZero(0);
    }
    return std::make_pair(o, in_single);
  };
  const auto kept = run(true);
  CHECK_FALSE(kept.second);
  check_only(kept.first, 3, -3.0);
  const auto transient = run(false);
  CHECK(transient.first.offsets().isZero(0));
  CHECK(transient.first.steps_detected() == 0);
}

TEST_CASE_TEMPLATE("load-cell offsets: pending() names a step being followed, for the lift-off's wait (rule 11)", T,
                   float, double) {
  // The controller's lift-off waits while a step of a cell of the lifting foot is being
  // followed: from the step's tick until its judgement at confirm_time (0.1 s).
  const T w = T(50);
  F<T> raw;
  raw << T(5), T(5), T(20), T(20);
  auto o = settled<T>(raw, w, ms(0));
  CHECK_FALSE(o.pending(right_foot));
  CHECK_FALSE(o.pending(left_foot));
  raw(1) -= T(3);  // RI -3 N, the sum follows
  o.update(raw, 0u, ms(0), ms(0), T(0.001), w, true);
  CHECK(o.pending(right_foot));
  CHECK(o.pending(0x2u));
  CHECK_FALSE(o.pending(left_foot));
  CHECK_FALSE(o.pending(0x1u));
  int judged = -1;
  for (int k = 1; k < 200 && judged < 0; ++k) {
    o.update(raw, 0u, ms(0), ms(0), T(0.001), w, true);
    if (!o.pending(right_foot)) judged = k;
  }
  CHECK(judged >= 99);
  CHECK(judged <= 101);
  CHECK(double(o.offsets()(1)) == doctest::Approx(-3.0).epsilon(1e-4));
}

TEST_CASE_TEMPLATE("load-cell offsets: a support cell's step in the lift is held, and a step is seen against a roll "
                   "(rule 12)",
                   T, float, double) {
  // Traced: -3 N on the support foot's LI 0.1-0.2 s into a swing, while the foot was being
  // lifted: no candidate was taken then, and LI was never learned. By hand: the right foot
  // lifted at tick 0, LO +3 N for good at tick 100 (in the lift, before swing_settle), the
  // touchdown at tick 600. Expected: nothing in the swing (held), LO +3 N after the touchdown.
  const T w = T(50);
  F<T> raw;
  raw << T(2), T(2), T(5), T(41);
  auto o = settled<T>(raw, w, ms(2000));
  raw << T(0), T(0), T(7), T(43);
  for (int k = 0; k < 900; ++k) {
    if (k == 100) raw(3) += T(3);
    if (k == 600) raw << T(2), T(2), T(5), T(44);  // touchdown, LO still 3 N high
    const bool swinging = k < 600;
    o.update(raw, swinging ? right_foot : 0u, swinging ? ms(k) : ms(0), ms(2000), T(0.001), w, true);
    if (k == 599) CHECK(o.offsets().isZero(0));
  }
  check_only(o, 3, 3.0);

  // Traced: in that lift LI's load rose 0.6 N a tick, so the -3 N step changed LI by -2.4 N
  // and the sum by -3.0 N: off the 25 % share. By hand (double support): 0.8 N a tick rolling
  // from LO to LI for 60 ticks, LI -3 N at the 30th: LI's one-tick change -2.2 N, the sum's
  // -3 N; over the window LI rises. Against LI's trend the step is -3 N. Expected: LI -3 N.
  raw << T(5), T(5), T(5), T(35);
  auto p = settled<T>(raw, w, ms(0));
  for (int k = 0; k < 400; ++k) {
    if (k < 60) {
      raw(2) += T(0.8);
      raw(3) -= T(0.8);
    }
    if (k == 30) raw(2) -= T(3);
    p.update(raw, 0u, ms(0), ms(0), T(0.001), w, true);
  }
  check_only(p, 2, -3.0);
  // The same roll without the step: nothing (its start and end are no steps).
  raw << T(5), T(5), T(5), T(35);
  auto q = settled<T>(raw, w, ms(0));
  for (int k = 0; k < 400; ++k) {
    if (k < 60) {
      raw(2) += T(0.8);
      raw(3) -= T(0.8);
    }
    q.update(raw, 0u, ms(0), ms(0), T(0.001), w, true);
  }
  CHECK(q.offsets().isZero(0));
  CHECK(q.steps_detected() == 0);
}

TEST_CASE_TEMPLATE("load-cell offsets: a swing cell's step in the air stands against a rival in the touchdown "
                   "(rule 13)",
                   T, float, double) {
  // Traced: +3 N on the swing foot's LI 37 ms before its touchdown (after the approach began,
  // so not the in-air test's); the touchdown's impact spoiled the sum's record of it, and 27 ms
  // after the step, in the touchdown, a contact transient on RO (+2.8 N with the sum, back with other cells
  // sharing) made a rival that the sum, off by LI's offset, confirmed. By hand: the right foot
  // in its approach (after air_end), RO +3 N at tick 0 (RI, reading 0 beside it, is what the
  // controller flags a suspect: no suspect in the air, rule 8); touchdown at tick 37 with a
  // 6 N impact on the sum for 20 ticks (so the sum held RO's step on fewer than 3 of 4 ticks
  // until the rival); at tick 64 LO +2.8 N with the sum, at tick 66 LO back with 1.5 N moving
  // from LI to RI. Expected: RO +3 N, nothing on the others.
  const T w = T(50);
  F<T> raw;
  raw << T(10), T(10), T(15), T(15);
  auto o = settled<T>(raw, w, ms(2000));
  raw << T(0), T(0), T(25), T(25);
  for (int k = 0; k < 1000; ++k) o.update(raw, right_foot, ms(k), ms(2000), T(0.001), w, true);  // to the approach
  F<T> load = raw;
  for (int k = 0; k < 400; ++k) {
    if (k == 37) load << T(10), T(10), T(15), T(15);  // touchdown
    if (k == 64) load(3) += T(2.8);
    if (k == 66) {
      load(3) -= T(2.8);
      load(2) -= T(1.5);
      load(1) += T(1.5);
    }
    F<T> read = load;
    read(0) += T(3);  // the offset on RO from tick 0
    if (k >= 37 && k < 57) read(1) += T(6);  // the impact
    const bool swinging = k < 37;
    o.update(read, swinging ? right_foot : 0u, swinging ? ms(1000 + k) : ms(0), ms(900), T(0.001), w, true, 0u,
             swinging ? 0x2u : 0u);
  }
  check_only(o, 0, 3.0);

  // A swing cell the monitor failed in the air (there it read a constant: stuck) is alive
  // once it steps: its own step is taken (rule 8). By hand: the same approach, RO failed
  // until the touchdown, no rival. Expected: RO +3 N.
  raw << T(10), T(10), T(15), T(15);
  auto p = settled<T>(raw, w, ms(2000));
  raw << T(0), T(0), T(25), T(25);
  for (int k = 0; k < 1000; ++k) p.update(raw, right_foot, ms(k), ms(2000), T(0.001), w, true, 0x1u);
  load = raw;
  for (int k = 0; k < 400; ++k) {
    if (k == 37) load << T(10), T(10), T(15), T(15);
    F<T> read = load;
    read(0) += T(3);
    const bool swinging = k < 37;
    p.update(read, swinging ? right_foot : 0u, swinging ? ms(1000 + k) : ms(0), ms(900), T(0.001), w, true,
             swinging ? 0x1u : 0u, swinging ? 0x2u : 0u);
  }
  check_only(p, 0, 3.0);
}

TEST_CASE_TEMPLATE("load-cell offsets: followed_step() gives only a step the sum has held (rule 17)", T, float,
                   double) {
  // The controller's zero-cell scan discounts a followed step (a cell that reads only such a
  // step carries no load). By hand (double support): LI -5 N at tick 0 with the sum, and over
  // ticks 1-5 the sum back, RO, RI and LO taking 1/3 N a tick each (no cell's window change a
  // step the sum follows): followed at first, then no longer (while still a candidate:
  // pending). A step the sum holds: RO +3 N, followed.
  const T w = T(50);
  F<T> raw;
  raw << T(5), T(5), T(20), T(20);
  auto o = settled<T>(raw, w, ms(0));
  raw(2) -= T(5);
  o.update(raw, 0u, ms(0), ms(0), T(0.001), w, true);
  CHECK(double(o.followed_step(2)) == doctest::Approx(-5.0).epsilon(1e-4));
  for (int k = 1; k < 30; ++k) {
    if (k <= 5) {
      raw(0) += T(5) / T(15);
      raw(1) += T(5) / T(15);
      raw(3) += T(5) / T(15);
    }
    o.update(raw, 0u, ms(0), ms(0), T(0.001), w, true);
  }
  CHECK(o.pending(left_foot));
  CHECK(double(o.followed_step(2)) == 0.0);
  for (int k = 0; k < 300; ++k) o.update(raw, 0u, ms(0), ms(0), T(0.001), w, true);
  CHECK(o.offsets().isZero(0));
  CHECK(o.steps_detected() == 0);

  raw << T(5), T(5), T(20), T(20);
  auto p = settled<T>(raw, w, ms(0));
  raw(0) += T(3);
  for (int k = 0; k < 30; ++k) p.update(raw, 0u, ms(0), ms(0), T(0.001), w, true);
  CHECK(double(p.followed_step(0)) == doctest::Approx(3.0).epsilon(1e-4));
  CHECK(double(p.followed_step(1)) == 0.0);
  CHECK(double(p.followed_step(2)) == 0.0);
  CHECK(double(p.followed_step(3)) == 0.0);
}

TEST_CASE_TEMPLATE("load-cell offsets: the swing foot's re-zeroing keeps an in-air step and the history (rules 15, 16)",
                   T, float, double) {
  // Traced (15): -3 N on the swing foot's LI on the last tick of its re-zeroing window; the
  // window's spread refused LI's re-zeroing, and clearing the history dropped the in-air test's
  // record of the step: LI was learned only at its next swing. By hand: the right foot in the
  // air from tick 0 (window 0.25-0.4 s), RO +3 N at tick 399. Expected: RO +3 N by the in-air
  // test, step_window ticks later (the between-swings test, rule 16, would take 0.1 s).
  const T w = T(50);
  F<T> raw;
  raw << T(10), T(10), T(15), T(15);
  auto o = settled<T>(raw, w, ms(2000));
  raw << T(0), T(0), T(25), T(25);
  for (int k = 0; k < 420; ++k) {
    if (k == 399) raw(0) += T(3);
    o.update(raw, right_foot, ms(k), ms(2000), T(0.001), w, true);
  }
  check_only(o, 0, 3.0);

  // Traced (16): -3 N on the support foot's RI in the very tick the swing foot's re-zeroing
  // ended; the history started anew from the stepped reading, so no step was seen. By hand:
  // the right foot in the air, RO reading +2 N there (an offset, re-zeroed at tick 400: the
  // history is moved by it, so no step of RO appears either), LI -3 N at tick 400, the sum
  // steady. Expected: RO +2 N (the re-zeroing), LI -3 N (a step), in the single support.
  raw << T(10), T(10), T(15), T(15);
  auto p = settled<T>(raw, w, ms(2000));
  raw << T(2), T(0), T(25), T(25);
  for (int k = 0; k < 700; ++k) {
    if (k == 400) raw(2) -= T(3);
    p.update(raw, right_foot, ms(k), ms(2000), T(0.001), w, true);
  }
  CHECK(double(p.offsets()(0)) == doctest::Approx(2.0).epsilon(1e-4));
  CHECK(double(p.offsets()(1)) == doctest::Approx(0.0).epsilon(1e-4));
  CHECK(double(p.offsets()(2)) == doctest::Approx(-3.0).epsilon(1e-4));
  CHECK(double(p.offsets()(3)) == doctest::Approx(0.0).epsilon(1e-4));
  CHECK(p.steps_detected() == 1);
}

TEST_CASE_TEMPLATE("load-cell offsets: a step held through a single support hides no later rival (rule 18)", T, float,
                   double) {
  // Traced: a lift-off transient's +4.6 N on the support foot's RO, held (rule 12) and so not
  // ageing in the single support, made LI's real +3 N, 1.6 s later, look like its rival seen
  // within step_window ticks: LI's step was not followed. By hand: the right foot lifted at
  // tick 0; in the lift, LO +4.5 N at tick 100 with the sum (held), back at tick 103 (not a
  // step back: held in single support); in the approach (after air_end), the swing foot's RO
  // +3 N at tick 1200 with the sum. Expected: RO's step followed (pending, followed_step).
  const T w = T(50);
  F<T> raw;
  raw << T(10), T(10), T(15), T(15);
  auto o = settled<T>(raw, w, ms(900));
  raw << T(0), T(0), T(25), T(25);
  for (int k = 0; k < 1210; ++k) {
    if (k == 100) raw(3) += T(4.5);
    if (k == 103) raw(3) -= T(4.5);
    if (k == 1200) raw(0) += T(3);
    o.update(raw, right_foot, ms(k), ms(900), T(0.001), w, true);
  }
  CHECK(o.pending(right_foot));
  CHECK(double(o.followed_step(0)) == doctest::Approx(3.0).epsilon(1e-4));
}

TEST_CASE_TEMPLATE("load-cell offsets: a held step that fails in the touchdown's bounce is judged once more (rule 19)",
                   T, float, double) {
  // Traced: +3 N on the swing foot's LI 112 ms before its touchdown; held for double support
  // (the single support's sum swung), judged in the touchdown, where the foot bounced and the
  // sum fell 2-3 N for most of the judgement: refused, and the robot fell in the next shift.
  // By hand: the right foot in its approach (after air_end), RO +3 N at tick 1000, the sum
  // 2 N low on 5 ticks of the second half of its confirm time (held: not every tick good);
  // touchdown at tick 1200; ticks 1240-1310 the sum 3 N low (the bounce), then steady.
  // Expected: RO +3 N, on the second judgement. A transient's step held over (RO back at the
  // touchdown), judged twice too if it had been good on half: nothing.
  const T w = T(50);
  auto run = [&](bool offset) {
    F<T> raw;
    raw << T(10), T(10), T(15), T(15);
    auto o = settled<T>(raw, w, ms(900));
    F<T> load;
    load << T(0), T(0), T(25), T(25);
    for (int k = 0; k < 1600; ++k) {
      if (k == 1200) load << T(10), T(10), T(15), T(15);  // touchdown
      F<T> read = load;
      if (k >= 1000 && (offset || k < 1200)) read(0) += T(3);
      if (k >= 1070 && k < 1075) read(3) -= T(2);
      if (k >= 1240 && k < 1310) read(3) -= T(3);
      const bool swinging = k < 1200;
      o.update(read, swinging ? right_foot : 0u, swinging ? ms(k) : ms(0), ms(900), T(0.001), w, true);
      if (k == 1199) CHECK(o.offsets().isZero(0));
    }
    return o;
  };
  const auto o = run(true);
  check_only(o, 0, 3.0);
  const auto t = run(false);
  CHECK(t.offsets().isZero(0));
  CHECK(t.steps_detected() == 0);
}

TEST_CASE_TEMPLATE("load-cell offsets: a swing cell's step just before its touchdown is judged once more (rule 20)",
                   T, float, double) {
  // Traced: +3 N on the swing foot's RO 23 ms before its touchdown, in the approach (after
  // air_end: not the in-air test's), too late to be judged in the air: judged in the
  // touchdown, whose bounce took the sum off it (14 of 27 ticks good), and dropped; the robot
  // fell in the next shift. By hand: the right foot in its approach, RO +3 N at tick 1177,
  // touchdown at tick 1200, the sum 3 N low on ticks 1227-1240 (the bounce, at the start of
  // the judgement), then steady. Expected: RO +3 N, on the second judgement. A transient's
  // step (RO back at the touchdown): nothing.
  const T w = T(50);
  auto run = [&](bool offset) {
    F<T> raw;
    raw << T(10), T(10), T(15), T(15);
    auto o = settled<T>(raw, w, ms(900));
    F<T> load;
    load << T(0), T(0), T(25), T(25);
    for (int k = 0; k < 1600; ++k) {
      if (k == 1200) load << T(10), T(10), T(15), T(15);  // touchdown
      F<T> read = load;
      if (k >= 1177 && (offset || k < 1200)) read(0) += T(3);
      if (k >= 1227 && k <= 1240) read(3) -= T(3);
      const bool swinging = k < 1200;
      o.update(read, swinging ? right_foot : 0u, swinging ? ms(k) : ms(0), ms(900), T(0.001), w, true);
      if (k == 1199) CHECK(o.pending(right_foot));  // followed, not held
    }
    return o;
  };
  const auto o = run(true);
  check_only(o, 0, 3.0);
  const auto t = run(false);
  CHECK(t.offsets().isZero(0));
  CHECK(t.steps_detected() == 0);
}

TEST_CASE_TEMPLATE("load-cell offsets: a lift's held transients and a touchdown's leave a held real step its slot "
                   "(rule 21)",
                   T, float, double) {
  // Traced: a lift's contact transient on the support foot's RO left three held candidates
  // (rule 12) through a 1.9 s single support; a real -3 N offset of RI there failed in the
  // single support's swinging sum and was held too (doubtful); the touchdown's transient then
  // took the last of four slots from it, and the robot fell at RI's next lift-off. By hand:
  // the right foot in the air from tick 0, its lift until 0.25 s; in the lift, support-cell
  // steps the sum follows that stay through the single support: LO +4.5 N (tick 50), LI +8 N
  // (tick 90), LO -6 N (tick 130), all gone at the touchdown (tick 1500); LI -3 N at tick 600
  // (the sum, 6.5 N above the weight from the lift's steps, fails it: held, doubtful); in
  // double support, a transient RO +5 N with the sum at tick 1510, back at 1513. Expected:
  // LI -3 N, nothing else.
  const T w = T(50);
  F<T> raw;
  raw << T(10), T(10), T(15), T(15);
  auto o = settled<T>(raw, w, ms(900));
  F<T> load;
  load << T(0), T(0), T(25), T(25);
  for (int k = 0; k < 2000; ++k) {
    if (k == 1500) load << T(10), T(10), T(15), T(15);  // touchdown
    F<T> read = load;
    if (k < 1500) {
      if (k >= 50) read(3) += T(4.5);
      if (k >= 90) read(2) += T(8);
      if (k >= 130) read(3) -= T(6);
    }
    if (k >= 600) read(2) -= T(3);
    if (k >= 1510 && k < 1513) read(0) += T(5);
    const bool swinging = k < 1500;
    o.update(read, swinging ? right_foot : 0u, swinging ? ms(k) : ms(0), ms(900), T(0.001), w, true);
  }
  check_only(o, 2, -3.0);
}

TEST_CASE_TEMPLATE("load-cell offsets: pending_followed() names a step the sum holds, from step_window ticks (rule 22)",
                   T, float, double) {
  // The lift-off's second wait (LateralSteppingController) is on a step the sum has held on
  // three ticks in four, at least step_window (8) ticks old, until its judgement at
  // confirm_time (0.1 s). By hand, in double support: RI -3 N with the sum at tick 0, staying
  // (an offset); or RI -3 N with the sum and, 3 ticks later, RO and LI 1.5 N up each (the load
  // moving back, the sum at the weight again: RI's candidate stays pending, the sum does not
  // hold it).
  const T w = T(50);
  auto run = [&](bool offset) {
    F<T> raw;
    raw << T(5), T(5), T(20), T(20);
    auto o = settled<T>(raw, w, ms(0));
    raw(1) -= T(3);
    int first = -1, last = -1, pending = 0;
    for (int k = 0; k < 200; ++k) {
      if (!offset && k == 3) {
        raw(0) += T(1.5);
        raw(2) += T(1.5);
      }
      o.update(raw, 0u, ms(0), ms(0), T(0.001), w, true);
      if (o.pending(right_foot)) ++pending;
      CHECK_FALSE(o.pending_followed(left_foot));
      if (o.pending_followed(right_foot)) {
        if (first < 0) first = k;
        last = k;
      }
    }
    return std::make_tuple(first, last, pending, o);
  };
  const auto [first, last, pending, o] = run(true);
  CHECK(first == 8);  // life_ticks counts from the tick after the step's: 8 at tick 8
  CHECK(last >= 98);
  CHECK(last <= 100);
  CHECK(pending >= 99);
  CHECK(double(o.offsets()(1)) == doctest::Approx(-3.0).epsilon(1e-4));
  const auto [first_t, last_t, pending_t, t] = run(false);
  CHECK(first_t == -1);
  // pending() still names it (the first wait), past step_window ticks, until it is dropped
  // as beyond saving (no tick good in the second half of its confirm time).
  CHECK(pending_t > 50);
  CHECK(t.offsets().isZero(0));
}

TEST_CASE_TEMPLATE("load-cell offsets: an older candidate about as large does not absorb a new step (rule 24)", T,
                   float, double) {
  // Traced: in a shift, a contact transient dipped LO (2.1 N) to zero for one tick: a step
  // onto zero, followed until LO is judged alive (it read its load again at once); 78 ms
  // later a real -3 N offset of LO was taken for that step, seen again ("followed already"),
  // so it was not followed, and the robot fell at LO's next lift-off. By hand, in double
  // support: LO 2.5 N dips to 0 at tick 0, back at tick 1 (the sum follows both); from tick
  // 10 to 69 the load rolls from RO to LO (0.1 N a tick, the sum flat); at tick 78 LO -3 N
  // with the sum, for good. Expected: LO -3 N, nothing else.
  const T w = T(50);
  F<T> raw;
  raw << T(25), T(12.5), T(10), T(2.5);
  auto o = settled<T>(raw, w, ms(0), 300);
  for (int k = 0; k < 400; ++k) {
    F<T> read = raw;
    if (k >= 10 && k < 70) {
      raw(0) -= T(0.1);
      raw(3) += T(0.1);
      read = raw;
    }
    if (k == 0) read(3) = T(0);
    if (k >= 78) read(3) -= T(3);
    o.update(read, 0u, ms(0), ms(0), T(0.001), w, true);
  }
  check_only(o, 3, -3.0);
}

TEST_CASE_TEMPLATE("load-cell offsets: step_applied() and weight_at_step() name a step's weight (rule 25)", T, float,
                   double) {
  // The controller puts its weight estimate back to the one of the tick a learned step was
  // seen. By hand, in double support: RI -3 N with the sum at tick 0, the weight passed 50 N
  // until then and 49 N after (an estimate drawn toward the offset). Expected: on the one tick
  // the step is applied (its confirm time, 0.1 s), step_applied() and weight_at_step() = 50 N;
  // on no other tick step_applied().
  F<T> raw;
  raw << T(5), T(5), T(20), T(20);
  auto o = settled<T>(raw, T(50), ms(0));
  CHECK_FALSE(o.step_applied());
  raw(1) -= T(3);
  o.update(raw, 0u, ms(0), ms(0), T(0.001), T(50), true);
  int applied = 0, at = -1;
  for (int k = 1; k < 300; ++k) {
    o.update(raw, 0u, ms(0), ms(0), T(0.001), T(49.5), true);
    if (o.step_applied()) {
      ++applied;
      at = k;
      CHECK(double(o.weight_at_step()) == 50.0);
    }
  }
  CHECK(applied == 1);
  CHECK(at >= 99);
  CHECK(at <= 101);
  CHECK(double(o.offsets()(1)) == doctest::Approx(-3.0).epsilon(1e-4));
}
