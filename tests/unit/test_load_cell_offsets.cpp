// SPDX-License-Identifier: MIT
// LoadCellOffsets (estimation/load_cell_offsets.hpp): tare, in-swing re-zeroing, steps in
// the air and between swings. Inputs are hand-made force sequences; every expected offset
// is the value the sequence was built with.
#include <doctest/doctest.h>
#include <poise/poise.hpp>

#include <cmath>
#include <limits>
#include <random>
#include <utility>

#include "load_cell_offsets_support.hpp"

using poise_test::enabled;
using poise_test::F;
using poise_test::ms;
using poise_test::Offsets;


TEST_CASE("load-cell offsets: the estimation is on by default, off leaves the readings as they are") {
  CHECK(poise::LoadCellOffsetConfig<double>{}.enabled);
  Offsets<double> o;
  poise::LoadCellOffsetConfig<double> c;
  c.enabled = false;
  o.set_config(c);
  F<double> raw;
  raw << 24.0, 25.0, 0.0, 0.0;
  for (int k = 0; k < 600; ++k) {
    if (k == 400) raw(3) = 3.0;  // a step in the air that the sum follows: ignored when off
    o.update(raw, 0xCu, ms(k), ms(5000), 0.001, 49.0, true);
  }
  CHECK(o.offsets().isZero(0));
  CHECK(o.rezeroed() == 0);
}

TEST_CASE_TEMPLATE("load-cell offsets: the tare is the mean of the readings in the air", T, float, double) {
  auto o = enabled<T>();
  F<T> a, b;
  a << T(1.0), T(-0.5), T(2.0), T(0.25);
  b << T(3.0), T(-1.5), T(2.0), T(0.75);
  o.tare(a);
  o.tare(b);
  F<T> nan_reading = a;
  nan_reading(2) = std::numeric_limits<T>::quiet_NaN();  // skipped for that cell only
  o.tare(nan_reading);
  // cells 0, 1, 3: mean of a, b, a; cell 2: mean of a, b
  CHECK(double(o.offsets()(0)) == doctest::Approx((1.0 + 3.0 + 1.0) / 3.0));
  CHECK(double(o.offsets()(1)) == doctest::Approx((-0.5 - 1.5 - 0.5) / 3.0));
  CHECK(double(o.offsets()(2)) == doctest::Approx(2.0));
  CHECK(double(o.offsets()(3)) == doctest::Approx((0.25 + 0.75 + 0.25) / 3.0));
  F<T> raw, out;
  raw << T(10), T(10), std::numeric_limits<T>::quiet_NaN(), T(10);
  o.correct(raw, out);
  CHECK(double(out(0)) == doctest::Approx(10.0 - 5.0 / 3.0));
  CHECK(std::isnan(double(out(2))));  // non-finite passes through, for the monitor to flag
  o.reset();                           // keeps the tare
  CHECK(double(o.offsets()(2)) == doctest::Approx(2.0));
  o.clear_tare();
  CHECK(o.offsets().isZero(0));
}

TEST_CASE_TEMPLATE("load-cell offsets: active only when enabled or tared (else correct() is the identity)", T,
                   float, double) {
  Offsets<T> off;
  CHECK(off.active());  // default settings: the online estimation is on
  poise::LoadCellOffsetConfig<T> no_estimation;
  no_estimation.enabled = false;
  off.set_config(no_estimation);
  CHECK_FALSE(off.active());
  F<T> raw;
  raw << T(1.25), T(-0.5), std::numeric_limits<T>::quiet_NaN(), T(7.0);
  F<T> out;
  off.correct(raw, out);  // what the controller skips while inactive: the readings as they are
  CHECK(out(0) == raw(0));
  CHECK(out(1) == raw(1));
  CHECK(std::isnan(out(2)));
  CHECK(out(3) == raw(3));
  F<T> air;
  air << T(0.5), T(0.0), T(0.0), T(0.0);
  off.tare(air);
  CHECK(off.active());  // a tare offsets even with the estimation off
  off.correct(raw, out);
  CHECK(out(0) == T(0.75));
  off.clear_tare();
  CHECK_FALSE(off.active());
  CHECK(enabled<T>().active());
  poise::LoadCellOffsetConfig<T> bad;
  bad.enabled = true;
  bad.max_offset = T(-1);  // invalid: the estimation does nothing, so inactive
  Offsets<T> invalid;
  invalid.set_config(bad);
  CHECK_FALSE(bad.validate().ok());
  CHECK_FALSE(invalid.active());
}

TEST_CASE_TEMPLATE("load-cell offsets: the swing foot's cells are re-zeroed in mid-swing", T, float, double) {
  auto o = enabled<T>();
  const auto& c = o.config();
  const std::uint32_t right = 0x3u;  // RO, RI in the air
  const poise::Duration air_end = ms(1000);
  F<T> raw;
  raw << T(0.8), T(-0.6), T(24), T(25);  // the swing cells read their offsets
  const int settle = int(std::lround(double(c.swing_settle) * 1000)), window = int(std::lround(double(c.swing_window) * 1000));
  for (int k = 0; k <= settle + window + 1; ++k) o.update(raw, right, ms(k), air_end, T(0.001), T(49), true);
  CHECK(double(o.offsets()(0)) == doctest::Approx(0.8).epsilon(1e-5));
  CHECK(double(o.offsets()(1)) == doctest::Approx(-0.6).epsilon(1e-5));
  CHECK(o.offsets()(2) == T(0));  // the support foot's cells are not touched
  CHECK(o.offsets()(3) == T(0));
  CHECK(o.rezeroed() == 2);
  // A window in which a cell spreads more than swing_spread (a scuff) is dropped.
  auto p = enabled<T>();
  for (int k = 0; k <= settle + window + 1; ++k) {
    F<T> r = raw;
    if (k == settle + 10) r(0) += T(2) * c.swing_spread;
    p.update(r, right, ms(k), ms(settle + 2), T(0.001), T(49), true);  // air_end before the scuff
  }
  CHECK(p.offsets()(0) == T(0));
  CHECK(double(p.offsets()(1)) == doctest::Approx(-0.6).epsilon(1e-5));
}

TEST_CASE_TEMPLATE("load-cell offsets: a swing cell's step in the air is taken once it has lasted step_window ticks",
                   T, float, double) {
  auto o = enabled<T>();
  const int n = o.config().step_window;
  REQUIRE(n == 8);
  const std::uint32_t left = 0xCu;  // LI, LO in the air
  F<T> raw;
  raw << T(24), T(25), T(0), T(0);
  const int settle = int(std::lround(double(o.config().swing_settle) * 1000)) + 200;  // after the re-zero window
  for (int k = 0; k < settle; ++k) o.update(raw, left, ms(k), ms(5000), T(0.001), T(49), true);
  raw(3) = T(3);  // +3 N on LO in mid-air: the sum follows (49 -> 52 N)
  // The step tick and the next n - 2: not yet (the mean over fewer than n ticks).
  for (int k = 0; k < n - 1; ++k) {
    o.update(raw, left, ms(settle + k), ms(5000), T(0.001), T(49), true);
    CHECK(o.offsets()(3) == T(0));
  }
  o.update(raw, left, ms(settle + n - 1), ms(5000), T(0.001), T(49), true);  // the n-th tick
  CHECK(double(o.offsets()(3)) == doctest::Approx(3.0));
  CHECK(o.steps_detected() == 1);
  F<T> out;
  o.correct(raw, out);
  CHECK(std::fabs(double(out(3))) < 1e-6);  // the guard sees the foot unloaded
}

TEST_CASE_TEMPLATE("load-cell offsets: a touchdown's impact before the approach is not an offset", T, float, double) {
  // The readings of a Box2D run (1.5x the model's mass on 0.2 rad) where the swing foot came
  // down 75 ms before the approach: both swing cells and the force sum jump together for two
  // ticks. Taken at once, LI's +4.9 N became an offset and the robot fell 3 s later.
  auto o = enabled<T>();
  const std::uint32_t left = 0xCu;  // LI, LO in the air
  F<T> raw;
  raw << T(43.6), T(31.3), T(0.7), T(0);  // 74.9 N: the weight estimate
  const T w = raw.sum();
  const int settle = int(std::lround(double(o.config().swing_settle) * 1000)) + 200;
  int k = 0;
  for (; k < settle; ++k) o.update(raw, left, ms(k), ms(5000), T(0.001), w, true);
  const T impact[3][4] = {{T(42.2), T(31.1), T(5.6), T(15.3)},   // +4.9 and +15.3 N, the sum +20 N
                          {T(40.1), T(30.6), T(4.6), T(4.5)},
                          {T(38.3), T(29.7), T(0.7), T(0)}};
  for (const auto& r : impact) {
    F<T> f;
    f << r[0], r[1], r[2], r[3];
    o.update(f, left, ms(k), ms(5000), T(0.001), w, true);
    ++k;
  }
  for (int j = 0; j < 300; ++j, ++k) o.update(raw, left, ms(k), ms(5000), T(0.001), w, true);
  // LI read 0.7 N in the air over the re-zero window (0.25-0.40 s into the swing): that is
  // its offset; the impact's +4.9 N is not added, nor LO's +15.3 N.
  CHECK(double(o.offsets()(2)) == doctest::Approx(0.7).epsilon(1e-5));
  CHECK(o.offsets()(3) == T(0));
  CHECK(o.steps_detected() == 0);
}

TEST_CASE_TEMPLATE("load-cell offsets: a step between swings is taken only if the force sum follows it", T, float,
                   double) {
  const T w = T(49);
  auto run = [&](bool offset) {
    auto o = enabled<T>();
    F<T> raw;
    raw << T(12), T(12), T(12.5), T(12.5);  // double support, sum = W
    for (int k = 0; k < 100; ++k) o.update(raw, 0u, ms(0), ms(0), T(0.001), w, true);
    raw(1) += T(3);  // RI +3 N in one tick, the others unchanged
    for (int k = 0; k < 300; ++k) {
      if (!offset && k == 5) raw(1) -= T(3);  // a transient: gone after 5 ms
      o.update(raw, 0u, ms(0), ms(0), T(0.001), w, true);
    }
    return o;
  };
  const auto kept = run(true);
  CHECK(double(kept.offsets()(1)) == doctest::Approx(3.0));
  CHECK(kept.steps_detected() == 1);
  const auto transient = run(false);
  CHECK(transient.offsets()(1) == T(0));
  CHECK(transient.steps_detected() == 0);
  // A change shared by another cell (load moving from RI to LI) is not a step of one cell.
  auto o = enabled<T>();
  F<T> raw;
  raw << T(12), T(12), T(12.5), T(12.5);
  for (int k = 0; k < 100; ++k) o.update(raw, 0u, ms(0), ms(0), T(0.001), w, true);
  raw(1) += T(3);
  raw(2) -= T(3);
  for (int k = 0; k < 300; ++k) o.update(raw, 0u, ms(0), ms(0), T(0.001), w, true);
  CHECK(o.offsets().isZero(0));
}

TEST_CASE_TEMPLATE("load-cell offsets: the swing foot's lift does not confirm a step between swings", T, float,
                   double) {
  // Traced in Box2D: a contact glitch made a +3.3 N one-tick step on the support foot's LO that
  // the sum followed, 20 ms before a lift-off; the lift raised the force sum by 3-4 N (the
  // swing leg's upward acceleration) for the next 0.17 s, the step was confirmed on that rise,
  // and the robot fell at the next lift-off. Here the same sequence by hand: LO +3.3 N from
  // tick 0, the right foot lifted at tick 20 (its 8 N move to the left foot in one tick, the sum
  // unchanged), and LO back at tick 190 (the rise over) or never (a real offset).
  const T w = T(100);
  auto run = [&](bool offset) {
    auto o = enabled<T>();
    F<T> raw;
    raw << T(4), T(4), T(10), T(82);  // double support, near the end of a shift to the left
    for (int k = 0; k < 200; ++k) o.update(raw, 0u, ms(0), ms(2000), T(0.001), w, true);
    raw(3) += T(3.3);
    for (int k = 0; k < 600; ++k) {
      if (k == 20) {  // lift-off of the right foot
        raw(0) = raw(1) = T(0);
        raw(2) += T(4);
        raw(3) += T(4);
      }
      if (!offset && k == 190) raw(3) -= T(3.3);
      const bool swinging = k >= 20;
      o.update(raw, swinging ? 0x3u : 0u, swinging ? ms(k - 20) : ms(0), ms(2000), T(0.001), w, true);
      // Before the lift's transient is over (swing_settle, 0.25 s) nothing is taken.
      if (k == 20 + 249) CHECK(o.offsets().isZero(0));
    }
    return o;
  };
  const auto rise = run(false);
  CHECK(rise.offsets().isZero(0));
  CHECK(rise.steps_detected() == 0);
  const auto kept = run(true);  // judged on the sum after the transient: taken
  CHECK(double(kept.offsets()(3)) == doctest::Approx(3.3).epsilon(1e-4));
  CHECK(kept.steps_detected() == 1);
  CHECK(double(kept.offsets().template head<3>().cwiseAbs().maxCoeff()) < 1e-6);
  // A step of a cell of the foot that lifts: dropped at the lift, the re-zeroing measures the
  // cell in the air (a step judged after the lift's transient fell inside the re-zeroing's
  // window, 0.25-0.4 s into the swing, and the window mixed readings before and after it:
  // 1.3 + 1.3/3 here).
  // (The reference robot's weight, 50 N: the step threshold is then 1 N.)
  auto o = enabled<T>();
  F<T> raw;
  raw << T(2), T(2), T(5), T(41);
  for (int k = 0; k < 200; ++k) o.update(raw, 0u, ms(0), ms(2000), T(0.001), T(50), true);
  raw(0) += T(1.3);  // RO: +1.3 N, the sum follows
  for (int k = 0; k < 600; ++k) {
    if (k == 20) {  // lift-off: RO reads its offset in the air
      raw(0) = T(1.3);
      raw(1) = T(0);
      raw(2) += T(2);
      raw(3) += T(2);
    }
    const bool swinging = k >= 20;
    o.update(raw, swinging ? 0x3u : 0u, swinging ? ms(k - 20) : ms(0), ms(2000), T(0.001), T(50), true);
  }
  CHECK(double(o.offsets()(0)) == doctest::Approx(1.3).epsilon(1e-4));
  CHECK(o.steps_detected() == 0);
  CHECK(o.rezeroed() >= 1);
  // Nothing is confirmed in the swing from a step in the lift: a real step of a support cell
  // is held for the next double support (rule 12, test_load_cell_offsets_switches.cpp).
  auto p = enabled<T>();
  raw << T(2), T(2), T(5), T(41);
  for (int k = 0; k < 200; ++k) p.update(raw, 0u, ms(0), ms(2000), T(0.001), T(50), true);
  for (int k = 0; k < 600; ++k) {
    if (k == 20) {  // lift-off of the right foot
      raw(0) = raw(1) = T(0);
      raw(2) += T(2);
      raw(3) += T(2);
    }
    if (k == 120) raw(3) += T(3);  // LO +3 N for good, 0.1 s into the swing
    const bool swinging = k >= 20;
    p.update(raw, swinging ? 0x3u : 0u, swinging ? ms(k - 20) : ms(0), ms(2000), T(0.001), T(50), true);
  }
  CHECK(p.offsets().isZero(0));
  CHECK(p.steps_detected() == 0);
}

TEST_CASE_TEMPLATE("load-cell offsets: a step that passed in single support is judged again in double support", T,
                   float, double) {
  // Traced in Box2D: 0.25 s into a swing a contact glitch left a +2-3 N candidate on the
  // support foot's LO; the single support's force sum, which swings with the swing leg (50.1
  // to 56.2 N about 53.2 N), was off the weight by about the step on 40 of 51 ticks, the false
  // offset was taken, and the robot fell at the next lift-off. By hand: the right foot lifted
  // at tick 0; at tick 260 LO +2 N with the sum, at tick 263 LO back with LI taking it (no step
  // back: shared); the sum 2 N above the weight until the touchdown at tick 600, then at it,
  // and in the single support a swing of 0.73 N amplitude on LI (period 40 ticks: off the
  // step by more than the tolerance, 0.35 x 2 N, on 18 % of the ticks, arcsin(0.7 / 0.73)).
  // Expected: no offset. The same step kept (an offset on LO): taken after the touchdown; and
  // kept without the swing (every tick good): taken at once, in the single support.
  const T w = T(50);
  auto run = [&](bool offset, T amplitude) {
    auto o = enabled<T>();
    F<T> raw;
    raw << T(10), T(10), T(15), T(15);
    for (int k = 0; k < 200; ++k) o.update(raw, 0u, ms(0), ms(2000), T(0.001), w, true);
    raw << T(0), T(0), T(25), T(25);  // lift-off of the right foot
    bool in_single = false;
    for (int k = 0; k < 900; ++k) {
      if (k == 260) raw(3) += T(2);
      if (!offset && k == 263) {
        raw(3) -= T(2);
        raw(2) += T(2);
      }
      if (k == 600) {  // touchdown: the sum back at the weight (plus the offset, if one)
        raw(0) = raw(1) = T(10);
        raw(2) = T(15);
        raw(3) = T(offset ? 17 : 15);
      }
      const bool swinging = k < 600;
      F<T> read = raw;
      if (swinging && k >= 260) read(2) += amplitude * T(std::sin(2.0 * 3.14159265358979 * k / 40.0));
      o.update(read, swinging ? 0x3u : 0u, swinging ? ms(k) : ms(0), ms(2000), T(0.001), w, true);
      if (k == 599) in_single = !o.offsets().isZero(0);
    }
    return std::make_pair(o, in_single);
  };
  const auto swing = run(false, T(0.73));
  CHECK(swing.first.offsets().isZero(0));
  CHECK(swing.first.steps_detected() == 0);
  const auto kept = run(true, T(0.73));
  CHECK_FALSE(kept.second);  // held through the single support
  CHECK(double(kept.first.offsets()(3)) == doctest::Approx(2.0).epsilon(1e-4));
  CHECK(double(kept.first.offsets().template head<3>().cwiseAbs().maxCoeff()) < 1e-6);
  CHECK(kept.first.steps_detected() == 1);
  const auto clean = run(true, T(0));
  CHECK(clean.second);  // taken in the single support
  CHECK(double(clean.first.offsets()(3)) == doctest::Approx(2.0).epsilon(1e-4));
  CHECK(clean.first.steps_detected() == 1);
}

TEST_CASE_TEMPLATE("load-cell offsets: of two rival candidates the sum's record tells which is the step", T, float,
                   double) {
  // Two candidates of about the same size on two cells, the sum following one change: each
  // would be confirmed by the sum, and the first confirmed clears the other.
  const T w = T(50);
  auto run = [&](F<T> raw, auto&& script) {
    auto o = enabled<T>();
    for (int k = 0; k < 200; ++k) o.update(raw, 0u, ms(0), ms(0), T(0.001), w, true);
    for (int k = 0; k < 400; ++k) {
      script(k, raw);
      o.update(raw, 0u, ms(0), ms(0), T(0.001), w, true);
    }
    return o;
  };
  F<T> start;
  // Traced in Box2D: a contact transient left a +3.1 N candidate on LO (its return shared with
  // other cells, so not taken as a step back); 24 ms later a real +3 N offset appeared on RO.
  // LO's confirmation saw the sum off by RO's step, took the false offset, and cleared RO's
  // candidate. By hand: LO +3 N at tick 0, back at tick 20 with 1.6 N moving from RI to LI,
  // RO +3 N for good at tick 24. The earlier one's cell stepped back: it waits.
  start << T(12), T(12), T(13), T(13);
  const auto transient_first = run(start, [](int k, F<T>& raw) {
    if (k == 0) raw(3) += T(3);
    if (k == 20) {
      raw(3) -= T(3);
      raw(2) += T(1.6);
      raw(1) -= T(1.6);
    }
    if (k == 24) raw(0) += T(3);
  });
  CHECK(double(transient_first.offsets()(0)) == doctest::Approx(3.0).epsilon(1e-4));
  CHECK(double(transient_first.offsets().template tail<3>().cwiseAbs().maxCoeff()) < 1e-6);
  CHECK(transient_first.steps_detected() == 1);
  // Traced in Box2D: a real -3 N offset on LO, and 73 ms later a contact spike on RO whose
  // return, seen over the step window, looked like a -3 N step of RO that the sum followed.
  // LO waited on that later candidate, RO's was confirmed by LO's change of the sum, and RO
  // took LO's offset. By hand: LO -3 N for good at tick 0; RO +3 N at tick 60, back at tick 63
  // (the window test sees RO -3 N and the sum -3 N at tick 68). The sum held LO's step until
  // RO's candidate came, so RO's waits: LO takes the 3 N, RO none.
  start << T(20), T(20), T(5), T(5);
  const auto step_first = run(start, [](int k, F<T>& raw) {
    if (k == 0) raw(3) -= T(3);
    if (k == 60) raw(0) += T(3);
    if (k == 63) raw(0) -= T(3);
  });
  CHECK(double(step_first.offsets()(3)) == doctest::Approx(-3.0).epsilon(1e-4));
  CHECK(double(step_first.offsets().template head<3>().cwiseAbs().maxCoeff()) < 1e-6);
  CHECK(step_first.steps_detected() == 1);
}

TEST_CASE_TEMPLATE("load-cell offsets: a rival within the step window does not take the step's change of the sum",
                   T, float, double) {
  // Traced in Box2D (docs/robustness.md, "Contact transients at the switches", 7): +3 N on LO
  // in a shift while the right foot's load rolled from RO to RI (RI +3.2 N over the next 2
  // ticks); the window test saw RI's rise with the sum's +3 N, in the same 8 ticks as LO's
  // step, and took RI for the step. By hand: LO +3 N for good at tick 0; for ticks 1-4 RO
  // -0.65 N, RI +0.75 N and LO -0.1 N a tick (the sum unchanged). In the window RI then rises
  // 3.0 N and LO 2.6 N: RI matches the sum's +3 N better than LO. Expected: LO takes the 3 N,
  // RI none.
  const T w = T(50);
  auto o = enabled<T>();
  F<T> raw;
  raw << T(28), T(18), T(2), T(2);
  for (int k = 0; k < 200; ++k) o.update(raw, 0u, ms(0), ms(0), T(0.001), w, true);
  for (int k = 0; k < 300; ++k) {
    if (k == 0) raw(3) += T(3);
    if (k >= 1 && k <= 4) {
      raw(0) -= T(0.65);
      raw(1) += T(0.75);
      raw(3) -= T(0.1);
    }
    o.update(raw, 0u, ms(0), ms(0), T(0.001), w, true);
  }
  CHECK(double(o.offsets()(3)) == doctest::Approx(3.0).epsilon(1e-4));
  CHECK(double(o.offsets().template head<3>().cwiseAbs().maxCoeff()) < 1e-6);
  CHECK(o.steps_detected() == 1);
}

TEST_CASE_TEMPLATE("load-cell offsets: a step that returns is no offset, whatever the sum does after it", T,
                   float, double) {
  // LO +2.44 N in one tick with the sum (a candidate), back 3 ticks later with the sum; from
  // then RO's load ramps up by 2.2 N over 40 ticks (0.055 N a tick: no step), so at the
  // confirmation 0.1 s later the sum is still off the weight by about the step. Expected: no
  // offset (the step returned). Without the return test this took +2.44 N on LO.
  const T w = T(49);
  auto o = enabled<T>();
  F<T> raw;
  raw << T(12), T(12), T(12.5), T(12.5);
  for (int k = 0; k < 100; ++k) o.update(raw, 0u, ms(0), ms(0), T(0.001), w, true);
  raw(3) += T(2.44);
  for (int k = 0; k < 300; ++k) {
    if (k == 3) raw(3) -= T(2.44);
    if (k >= 4 && k < 44) raw(0) += T(0.055);
    o.update(raw, 0u, ms(0), ms(0), T(0.001), w, true);
  }
  CHECK(o.steps_detected() == 0);
  for (int i = 0; i < 4; ++i) CHECK(double(o.offsets()(i)) == 0.0);
  // The same step kept (not returned), with the same ramp after it, is an offset.
  auto kept = enabled<T>();
  raw << T(12), T(12), T(12.5), T(12.5);
  for (int k = 0; k < 100; ++k) kept.update(raw, 0u, ms(0), ms(0), T(0.001), w, true);
  raw(3) += T(2.44);
  for (int k = 0; k < 300; ++k) kept.update(raw, 0u, ms(0), ms(0), T(0.001), w, true);
  CHECK(kept.steps_detected() == 1);
  CHECK(double(kept.offsets()(3)) == doctest::Approx(2.44).epsilon(1e-5));
}

TEST_CASE_TEMPLATE("load-cell offsets: invalid settings are named; beyond max_offset nothing is applied", T, float,
                   double) {
  poise::LoadCellOffsetConfig<T> c;
  c.confirm_time = T(0);
  c.step_share = T(1.5);
  const auto r = c.validate();
  CHECK(r.mentions("offsets.confirm_time"));
  CHECK(r.mentions("offsets.step_share"));
  auto o = enabled<T>();
  F<T> big;
  big << T(20), T(0), T(0), T(0);  // a 20 N "offset" is a fault, not an offset
  o.tare(big);
  o.reset();
  F<T> raw;
  raw << T(12), T(12), T(12.5), T(12.5);
  for (int k = 0; k < 100; ++k) o.update(raw, 0u, ms(0), ms(0), T(0.001), T(49), true);
  raw(0) += T(15);
  for (int k = 0; k < 300; ++k) o.update(raw, 0u, ms(0), ms(0), T(0.001), T(49), true);
  CHECK(double(o.offsets()(0)) == doctest::Approx(20.0));  // the tare, and the 15 N step refused (|35| > 10)
}

namespace {

// Gaussian noise of standard deviation sigma from mt19937 (Box-Muller: the same numbers with
// every standard library).
struct Noise {
  explicit Noise(unsigned seed) : rng(seed) {}
  double operator()(double sigma) {
    const double u1 = (double(rng()) + 1.0) / 4294967297.0, u2 = double(rng()) / 4294967296.0;
    return sigma * std::sqrt(-2.0 * std::log(u1)) * std::cos(6.283185307179586 * u2);
  }
  std::mt19937 rng;
};

// Double support with 1 N of noise on every cell for 2 s (the noise estimate settles), then
// `event(k, loads)` shapes the true loads for 1.5 s more; returns the estimator.
template <typename T, typename Event>
Offsets<T> noisy_run(int block_ticks, Event event, T block_confirm_time = T(0.5)) {
  Offsets<T> o;
  poise::LoadCellOffsetConfig<T> c;
  c.block_ticks = block_ticks;
  c.block_confirm_time = block_confirm_time;
  o.set_config(c);
  Noise noise(20261215u);
  const T w = T(49);
  for (int k = 0; k < 3500; ++k) {
    double loads[4] = {12, 12, 12.5, 12.5};  // sum = W
    if (k >= 2000) event(k - 2000, loads);
    F<T> raw;
    for (int i = 0; i < 4; ++i) raw(i) = T(loads[i] + noise(1.0));
    o.update(raw, 0u, ms(0), ms(0), T(0.001), w, true);
  }
  return o;
}

}  // namespace

TEST_CASE_TEMPLATE("load-cell offsets: under 1 N of noise a 3 N step is taken from block means", T, float, double) {
  // A one-tick change of a cell with 1 N of noise has standard deviation sqrt(2) N and mean
  // absolute value 2/sqrt(pi) = 1.128 N, so the one-tick threshold is 6 * 1.25 * 1.128 =
  // 8.5 N: a 3 N step is invisible to it. Means of 16 ticks carry 1/4 of that noise (2.1 N).
  const auto step = [](int, double* loads) { loads[1] += 3.0; };  // RI +3 N, the sum follows
  const auto without_blocks = noisy_run<T>(0, step);
  CHECK(without_blocks.steps_detected() == 0);
  CHECK(without_blocks.offsets().isZero(0));
  const auto with_blocks = noisy_run<T>(16, step);
  CHECK(with_blocks.steps_detected() == 1);
  // The step's estimate is a difference of two 16-tick means: noise sqrt(2/16) = 0.35 N.
  CHECK(std::abs(double(with_blocks.offsets()(1)) - 3.0) < 1.0);
  CHECK(with_blocks.offsets()(0) == T(0));
  CHECK(with_blocks.offsets()(2) == T(0));
  CHECK(with_blocks.offsets()(3) == T(0));
}

TEST_CASE_TEMPLATE("load-cell offsets: slow load changes under noise are not steps", T, float, double) {
  // 3 N moving from RO to RI over 0.2 s (the sum stays): no cell step the sum follows.
  const auto moving = noisy_run<T>(16, [](int k, double* loads) {
    const double f = k < 200 ? k / 200.0 : 1.0;
    loads[0] -= 3.0 * f;
    loads[1] += 3.0 * f;
  });
  CHECK(moving.steps_detected() == 0);
  // RI and the sum ramping up by 3 N over 0.2 s and staying (a load the sum follows, as on a
  // stuck neighbour): the block means change by 0.48 N per 32 ms, below the 2.1 N threshold.
  const auto ramp = noisy_run<T>(16, [](int k, double* loads) { loads[1] += 3.0 * (k < 200 ? k / 200.0 : 1.0); });
  CHECK(ramp.steps_detected() == 0);
  // RI and the sum 3 N lower in one tick for 0.3 s, then back (a dip of the sum in a heavier
  // robot's single support): not there after block_confirm_time (0.5 s).
  const auto dip = noisy_run<T>(16, [](int k, double* loads) {
    if (k < 300) loads[1] -= 3.0;
  });
  CHECK(dip.steps_detected() == 0);
  CHECK(dip.offsets().isZero(0));
  // The same dip with the short confirm time of one-tick steps (0.1 s) is taken (and its end
  // again, as a step back): the length of the confirmation is what rejects it.
  const auto short_confirm = noisy_run<T>(16, [](int k, double* loads) {
    if (k < 300) loads[1] -= 3.0;
  }, T(0.1));
  CHECK(short_confirm.steps_detected() >= 1);
}

TEST_CASE_TEMPLATE("load-cell offsets: a re-zeroed cell's correction is not taken back as a step", T, float, double) {
  // LO carries a +3 N offset the estimator has not seen, and the caller's weight estimate has
  // absorbed it (53 N for 50 N). The left foot swings for 2 s: the re-zeroing takes LO's
  // +3 N at the end of its window. The reading of that tick must be corrected with the new
  // offset: corrected with the old one it reads 3 N and the sum 53 N, the next tick 0 N and
  // 50 N, a step of -3 N that the sum follows, which the step detection took as an offset
  // of -3 N (back to 0; one step detected).
  auto o = enabled<T>();
  const auto& c = o.config();
  const std::uint32_t left = 0xCu;  // LI, LO in the air
  const poise::Duration air_end = ms(1900);
  F<T> ds, ss;
  ds << T(12.5), T(12.5), T(12.5), T(15.5);
  ss << T(25), T(25), T(0), T(3);
  for (int k = 0; k < 1000; ++k) o.update(ds, 0u, poise::Duration(), air_end, T(0.001), T(53), true);
  CHECK(o.offsets() == F<T>::Zero());
  for (int k = 0; k < 2000; ++k) o.update(ss, left, ms(k), air_end, T(0.001), T(53), true);
  CHECK(o.rezeroed() == 2);  // LI (0 N) and LO
  CHECK(double(o.offsets()(3)) == doctest::Approx(3.0).epsilon(1e-6));
  CHECK(o.offsets()(2) == T(0));
  CHECK(o.steps_detected() == 0);
  CHECK(double(c.swing_settle + c.swing_window) < 1.0);  // the window ends well inside the swing
}

TEST_CASE_TEMPLATE("load-cell offsets: noise_std estimates each cell's reading noise", T, float, double) {
  // Seeded Gaussian noise of standard deviation 0.5, 1, 2 and 0 N on constant loads, 5 s at
  // 1 kHz (ten time constants of the tracker). For white noise of standard deviation s the
  // one-tick change has s sqrt 2, and its mean absolute value s sqrt 2 sqrt(2 / pi); the
  // estimate, 1.25 / sqrt 2 of that mean, is 1.25 sqrt(2 / pi) s = 0.9974 s. Its own
  // scatter with a 0.5 s time constant (about 1000 independent ticks) is a few per cent.
  auto o = enabled<T>();
  const double sd[4] = {0.5, 1.0, 2.0, 0.0};
  std::mt19937_64 rng(7);
  std::normal_distribution<double> n(0.0, 1.0);
  for (int k = 0; k < 5000; ++k) {
    F<T> raw;
    for (int i = 0; i < 4; ++i) raw(i) = T(12.5 + sd[i] * n(rng));
    o.update(raw, 0u, poise::Duration(), ms(1000), T(0.001), T(50), true);
  }
  CHECK(o.offsets() == F<T>::Zero());  // noise is no step
  for (int i = 0; i < 3; ++i) {
    CAPTURE(i);
    CHECK(double(o.noise_std(i)) == doctest::Approx(0.9974 * sd[i]).epsilon(0.08));
  }
  CHECK(o.noise_std(3) == T(0));
}

TEST_CASE_TEMPLATE("load-cell offsets: a step onto zero is an offset only once the cell reads a load again", T,
                   float, double) {
  // Double support, W = 50 N; LI carries 3.3 N. In one tick its reading drops by 3.3 N
  // and the force sum with it. Then the load moves from the right foot onto LI (0.005 N a
  // tick, the sum unchanged). The suspect mask is what the controller
  // passes: LI while its reading is inside the 0.5 N zero band and LO (12.4 N) is loaded.
  // - An offset of -3 N: LI reads 0.3 N, then its load less 3 N; the sum stays 3 N below
  //   W. Expected: offset -3 N, taken once LI reads 1 N (min_step) again: 0.3 + 0.005 k = 1
  //   at k = 140. The candidate is judged at its confirm time (k = 100) and, while its cell
  //   still reads zero, again every half confirm time (50 ticks): at k = 150 (float sums of
  //   the 1 ms steps may make it a tick later).
  // - A dead cell: LI reads 0 whatever its load; the sum stays below W. Expected: nothing.
  // Before this rule every step onto a zero reading was refused as a dead cell: the -3 N
  // offset was never learned, and 59 of 1440 Box2D runs with a one-cell offset fell.
  const T w = T(50);
  auto run = [&](bool dead) {
    auto o = enabled<T>();
    F<T> load;
    load << T(17.15), T(17.15), T(3.3), T(12.4);
    for (int k = 0; k < 200; ++k) o.update(load, 0u, poise::Duration(), ms(0), T(0.001), w, true);
    int taken_at = -1;
    for (int k = 0; k < 1000; ++k) {
      if (k > 0) {
        load(0) -= T(0.0025);
        load(1) -= T(0.0025);
        load(2) += T(0.005);
      }
      F<T> raw = load;
      raw(2) = dead ? T(0) : T(load(2) - T(3));
      const std::uint32_t suspect = std::abs(double(raw(2))) <= 0.5 ? 0x4u : 0u;
      o.update(raw, 0u, poise::Duration(), ms(0), T(0.001), w, true, 0u, suspect);
      if (taken_at < 0 && o.steps_detected() > 0) taken_at = k;
    }
    return std::make_pair(o, taken_at);
  };
  const auto offset = run(false);
  CHECK(offset.first.steps_detected() == 1);
  CHECK(double(offset.first.offsets()(2)) == doctest::Approx(-3.0).epsilon(1e-4));
  CHECK(offset.second >= 150);  // not at the confirm time: LI still reads zero then
  CHECK(offset.second <= 152);
  const auto dead = run(true);
  CHECK(dead.first.steps_detected() == 0);
  CHECK(dead.first.offsets() == F<T>::Zero());
}

TEST_CASE_TEMPLATE("load-cell offsets: a contact transient at the confirmation or across the cells does not hide a step",
                   T, float, double) {
  // Double support, W = 50 N. LO steps +3 N in one tick and the sum with it (an offset).
  const T w = T(50);
  F<T> base;
  base << T(12.5), T(12.5), T(12.5), T(12.5);
  auto start = [&]() {
    auto o = enabled<T>();
    for (int k = 0; k < 200; ++k) o.update(base, 0u, poise::Duration(), ms(0), T(0.001), w, true);
    return o;
  };
  F<T> stepped = base;
  stepped(3) += T(3);
  // (a) Ticks 95-104, around the confirm time (0.1 s): every cell 1.25 N up (the sum 5 N
  // above W + 3). A test of the sum at the confirm time alone refused the step (the 8-tick
  // mean was 5 N off there); over the second half of the confirm time (ticks 50-100) 45 of
  // 51 ticks (ticks 95-100 are not) have the sum off by the step: more than three in four. Expected: +3 N.
  {
    auto o = start();
    for (int k = 0; k < 300; ++k) {
      F<T> raw = stepped;
      if (k >= 95 && k < 105) raw.array() += T(1.25);
      o.update(raw, 0u, poise::Duration(), ms(0), T(0.001), w, true);
    }
    CHECK(o.steps_detected() == 1);
    CHECK(double(o.offsets()(3)) == doctest::Approx(3.0).epsilon(1e-4));
  }
  // (b) Ticks 50-51: a transient in which LO drops 3.2 N while the others jump by +2.4,
  // +2.2 and -4.5 N (the sum -3.1 N, as a step back of LO would give), then everything
  // returns to where it was. Measured in Box2D so; it was taken for LO's step returning
  // and the offset was dropped. A step back must be the cell's alone. Expected: +3 N.
  {
    auto o = start();
    for (int k = 0; k < 300; ++k) {
      F<T> raw = stepped;
      if (k == 50 || k == 51) {
        const T f = k == 50 ? T(1) : T(0.5);
        raw(0) += f * T(2.4);
        raw(1) += f * T(2.2);
        raw(2) -= f * T(4.5);
        raw(3) -= f * T(3.2);
      }
      o.update(raw, 0u, poise::Duration(), ms(0), T(0.001), w, true);
    }
    CHECK(o.steps_detected() == 1);
    CHECK(double(o.offsets()(3)) == doctest::Approx(3.0).epsilon(1e-4));
  }
}

TEST_CASE_TEMPLATE("load-cell offsets: a step soon after a contact transient is not lost to the transient's candidates",
                   T, float, double) {
  // A contact transient recorded in Box2D (+0.15 rad, in a shift, W = 50.07 N: the readings
  // of six ticks), then the readings as before it; 87 ticks after its start RO steps +3 N and
  // the sum with it (an offset). In Box2D the transient made five candidates (45 N and 23 N on
  // RI, -7.5 N on RO, -3.9 N on LI, a common step); none can be confirmed, but held to their
  // confirm time (0.1 s) they filled every slot and the step was not followed (the run fell
  // at the next lift-off). Replayed here on a constant base, the code before the change
  // learned nothing either. What passes it is the early drop of hopeless candidates: with the
  // max_offset rule alone it fails, with the early drop alone it passes (measured on copies
  // of the header, with four candidate slots, before rule 21 of "Contact transients at the
  // switches" made them eight). Expected: +3 N on RO, nothing else.
  const T w = T(50.07);
  F<T> base;
  base << T(22.05), T(21.99), T(3.02), T(3.01);  // sum 50.07
  const T transient[6][4] = {{T(16.826), T(0.000), T(1.174), T(1.158)},   {T(28.687), T(45.359), T(0.000), T(0.042)},
                             {T(27.563), T(27.515), T(0.000), T(3.288)},  {T(20.082), T(20.027), T(7.565), T(4.093)},
                             {T(20.791), T(20.729), T(3.628), T(3.592)},  {T(21.745), T(21.685), T(2.853), T(2.815)}};
  auto o = enabled<T>();
  for (int k = 0; k < 300; ++k) o.update(base, 0u, poise::Duration(), ms(0), T(0.001), w, true);
  for (int k = 0; k < 400; ++k) {
    F<T> raw = base;
    if (k < 6) raw << transient[k][0], transient[k][1], transient[k][2], transient[k][3];
    if (k >= 87) raw(0) += T(3);
    o.update(raw, 0u, poise::Duration(), ms(0), T(0.001), w, true);
  }
  CHECK(o.steps_detected() == 1);
  CHECK(double(o.offsets()(0)) == doctest::Approx(3.0).epsilon(1e-4));
  CHECK(o.offsets()(1) == T(0));
  CHECK(o.offsets()(2) == T(0));
  CHECK(o.offsets()(3) == T(0));
}

TEST_CASE_TEMPLATE("load-cell offsets: a step of every cell at once that the sum follows is an offset of each", T,
                   float, double) {
  // A shift of every cell's zero (a shared amplifier or reference): all four +2 N in one tick,
  // the sum +8 N, for good. Expected: 2 N on each. Not a shift of zeros: the same change for
  // 5 ticks only (an impact), or cells changing in opposite directions with the sum.
  const T w = T(49);
  auto run = [&](const F<T>& step, int lasting) {
    auto o = enabled<T>();
    F<T> raw;
    raw << T(12), T(12), T(12.5), T(12.5);
    for (int k = 0; k < 100; ++k) o.update(raw, 0u, ms(0), ms(0), T(0.001), w, true);
    raw += step;
    for (int k = 0; k < 300; ++k) {
      if (k == lasting) raw -= step;
      o.update(raw, 0u, ms(0), ms(0), T(0.001), w, true);
    }
    return o;
  };
  F<T> all;
  all << T(2), T(2), T(2), T(2);
  const auto kept = run(all, 1000);
  CHECK(kept.steps_detected() == 1);
  for (int i = 0; i < 4; ++i) CHECK(double(kept.offsets()(i)) == doctest::Approx(2.0).epsilon(1e-5));
  const auto minus = run(-all, 1000);
  for (int i = 0; i < 4; ++i) CHECK(double(minus.offsets()(i)) == doctest::Approx(-2.0).epsilon(1e-5));
  const auto impact = run(all, 5);
  CHECK(impact.steps_detected() == 0);
  CHECK(impact.offsets().isZero(0));
  F<T> mixed;  // sum +2 N, but RO and LI down while RI and LO go up
  mixed << T(-2), T(3), T(-2), T(3);
  const auto moved = run(mixed, 1000);
  CHECK(moved.steps_detected() == 0);
  CHECK(moved.offsets().isZero(0));
}
