// SPDX-License-Identifier: MIT
// Phase machine (Sections IV.B, IV.D, V.B): the whole transition table with scripted guard
// inputs at dt = 1 ms, each default guard at its edges, time keeping, configuration
// validation, and a user-written guard plugged in as a policy.
//
// Durations in the machine-level tests are chosen half a tick away from a tick boundary
// (e.g. 10.5 ms), so that the expected tick is independent of the rounding of the
// accumulated time in float and double: with dt = 1 ms, time_in_phase after k ticks is k ms
// (time is advanced before the guards look at it, so the first tick of a phase sees 1 ms).
#include <doctest/doctest.h>
#include <poise/control/phase_machine.hpp>

#include <cmath>
#include <initializer_list>
#include <limits>
#include <string>

using poise::GuardInput;
using poise::Phase;
using poise::Side;
using poise::Transition;

namespace {

template <typename T>
T dt_1ms() {
  return T(0.001);
}

// A healthy, loaded, upright reading with the CoP at the midpoint and no swing load.
template <typename T>
GuardInput<T> nominal() {
  GuardInput<T> in;
  in.cop = T(0);
  in.cop_valid = true;
  in.swing_load = T(0);
  in.total_load = T(100);
  in.input_valid = true;
  in.phi = T(0);
  return in;
}

template <typename T>
using Machine = poise::PhaseMachine<T>;

// Hand-derived timing of this configuration (dt = 1 ms):
//   balance:         start_stepping on tick 11 (10 ms < 10.5 ms <= 11 ms)
//   shift:           CoP beyond the threshold from the first tick: debounce reached on tick
//                    5, min_dwell reached on tick 11 -> cop_threshold on tick 11
//   single support:  swing load from the first tick: ticks 1..20 are before min_time
//                    (20.5 ms), ticks 21..24 count -> touchdown on tick 24
//   touchdown_hold:  hold_elapsed / steps_done on tick 16 (15 ms < 15.5 ms <= 16 ms)
//   timeout:         80 ms < 80.5 ms < 81 ms -> safe on tick 81 without contact
template <typename T>
typename Machine<T>::Config test_config() {
  typename Machine<T>::Config c;
  c.start_time = T(0.0105);
  c.hold_time = T(0.0155);
  c.single_support_timeout = T(0.0805);
  c.steps = -1;
  c.first_support = Side::left;
  c.shift.threshold = T(0.05);
  c.shift.hysteresis = T(0.01);
  c.shift.debounce_ticks = 5;
  c.shift.min_dwell = T(0.0105);
  c.touchdown.force_threshold = T(5);
  c.touchdown.ticks = 4;
  c.touchdown.min_time = T(0.0205);
  c.safety.invalid_ticks = 5;
  c.safety.min_total_load = T(2);
  c.safety.airborne_ticks = 7;
  c.safety.phi_limit = T(1.2);
  return c;
}

// The input a cooperative robot produces in each phase: CoP well past the threshold toward
// the support foot while shifting, swing foot loaded in single support (touchdown).
template <typename T>
GuardInput<T> cooperative_input(Phase p, Side support) {
  GuardInput<T> in = nominal<T>();
  const T s = support == Side::left ? T(1) : T(-1);
  if (p == Phase::shift_to_left || p == Phase::shift_to_right) in.cop = s * T(0.06);
  if (p == Phase::single_left || p == Phase::single_right) {
    in.cop = s * T(0.06);
    in.swing_load = T(10);
  }
  return in;
}

struct Event {
  int tick = 0;  // 1-based tick of the first transition, 0 if none within the budget
  Transition why = Transition::none;
};

// Feed the same input until the machine reports a transition (or max_ticks pass).
template <typename M, typename T>
Event run_until_transition(M& m, const GuardInput<T>& in, int max_ticks, T dt) {
  for (int i = 1; i <= max_ticks; ++i) {
    const Transition t = m.update(in, dt);
    if (t != Transition::none) return Event{i, t};
  }
  return Event{};
}

// Drive a machine with cooperative inputs until it is in `target`.
template <typename T>
bool drive_to(Machine<T>& m, Phase target, int max_ticks = 2000) {
  for (int i = 0; i < max_ticks && m.phase() != target; ++i)
    m.update(cooperative_input<T>(m.phase(), m.support()), dt_1ms<T>());
  return m.phase() == target;
}

template <typename T>
T above(T x) {
  return std::nextafter(x, std::numeric_limits<T>::infinity());
}

}  // namespace

// ---------------------------------------------------------------------------------------------
// Transition table
// ---------------------------------------------------------------------------------------------

TEST_CASE_TEMPLATE("phase machine: initial state", T, float, double) {
  Machine<T> m(test_config<T>());
  CHECK(m.phase() == Phase::balance);
  CHECK(m.support() == Side::left);
  CHECK(m.steps_completed() == 0);
  CHECK(double(m.time_in_phase()) == 0.0);

  auto c = test_config<T>();
  c.first_support = Side::right;
  Machine<T> r(c);
  CHECK(r.support() == Side::right);
}

TEST_CASE_TEMPLATE("phase machine: balance -> shift after start_time, not one tick earlier", T,
                   float, double) {
  SUBCASE("first support left") {
    Machine<T> m(test_config<T>());
    for (int i = 1; i <= 10; ++i) {
      CHECK(m.update(nominal<T>(), dt_1ms<T>()) == Transition::none);
      CHECK(m.phase() == Phase::balance);
    }
    CHECK(double(m.time_in_phase()) == doctest::Approx(0.010).epsilon(1e-4));
    CHECK(m.update(nominal<T>(), dt_1ms<T>()) == Transition::start_stepping);
    CHECK(m.phase() == Phase::shift_to_left);
    CHECK(m.support() == Side::left);
    CHECK(double(m.time_in_phase()) == 0.0);  // a new phase starts its clock at 0
  }
  SUBCASE("first support right is honoured") {
    auto c = test_config<T>();
    c.first_support = Side::right;
    Machine<T> m(c);
    const Event e = run_until_transition(m, nominal<T>(), 1000, dt_1ms<T>());
    CHECK(e.tick == 11);
    CHECK(e.why == Transition::start_stepping);
    CHECK(m.phase() == Phase::shift_to_right);
    CHECK(m.support() == Side::right);
  }
  SUBCASE("start_time = 0 starts on the first tick") {
    auto c = test_config<T>();
    c.start_time = T(0);
    Machine<T> m(c);
    CHECK(m.update(nominal<T>(), dt_1ms<T>()) == Transition::start_stepping);
  }
}

TEST_CASE_TEMPLATE("phase machine: balance -> shift exactly at start_time (exact time)", T, float, double) {
  // Time is kept in whole nanoseconds and limits in whole microseconds (core/duration.hpp):
  // with dt = 0.5 ms and start_time = 5 ms the 10th tick reaches start_time exactly and
  // switches (balance lasts start_time); the 9th does not. In float too, where a running sum
  // of 0.0005f would not hit 0.005f exactly.
  auto c = test_config<T>();
  const T dt = T(0.0005);
  c.start_time = T(0.005);
  Machine<T> m(c);
  const Event e = run_until_transition(m, nominal<T>(), 1000, dt);
  CHECK(e.tick == 10);
  CHECK(e.why == Transition::start_stepping);
  // A dt that is not a whole nanosecond is rounded to the nearest one: 2^-10 s = 976562.5 ns
  // -> 976563 ns; 10 of them are 9.76563 ms, short of a limit of 9.766 ms (9765.625 us
  // rounded to the microsecond), so the 11th tick switches.
  auto c2 = test_config<T>();
  c2.start_time = T(10 * std::ldexp(1.0, -10));
  Machine<T> m2(c2);
  const Event e2 = run_until_transition(m2, nominal<T>(), 1000, T(std::ldexp(1.0, -10)));
  CHECK(e2.tick == 11);
}

TEST_CASE_TEMPLATE("phase machine: steps = 0 never leaves balance", T, float, double) {
  auto c = test_config<T>();
  c.steps = 0;
  Machine<T> m(c);
  // Even with inputs that would satisfy every guard.
  GuardInput<T> in = nominal<T>();
  in.cop = T(0.06);
  in.swing_load = T(10);
  const Event e = run_until_transition(m, in, 5000, dt_1ms<T>());
  CHECK(e.tick == 0);
  CHECK(m.phase() == Phase::balance);
  CHECK(m.steps_completed() == 0);
}

TEST_CASE_TEMPLATE("phase machine: one full cycle, tick by tick", T, float, double) {
  Machine<T> m(test_config<T>());
  const T dt = dt_1ms<T>();

  Event e = run_until_transition(m, nominal<T>(), 1000, dt);
  CHECK(e.tick == 11);
  CHECK(e.why == Transition::start_stepping);
  REQUIRE(m.phase() == Phase::shift_to_left);

  // Shift toward the left foot: CoP beyond the threshold from the first tick; the switch
  // waits for min_dwell (tick 11), although the debounce count is full on tick 5.
  e = run_until_transition(m, cooperative_input<T>(Phase::shift_to_left, Side::left), 1000, dt);
  CHECK(e.tick == 11);
  CHECK(e.why == Transition::cop_threshold);
  REQUIRE(m.phase() == Phase::single_left);
  CHECK(m.support() == Side::left);
  CHECK(m.steps_completed() == 0);

  // Single support on the left, right (swing) foot loaded from the first tick.
  e = run_until_transition(m, cooperative_input<T>(Phase::single_left, Side::left), 1000, dt);
  CHECK(e.tick == 24);
  CHECK(e.why == Transition::touchdown);
  REQUIRE(m.phase() == Phase::touchdown_hold);
  CHECK(m.steps_completed() == 1);

  // Hold, then shift toward the other foot.
  e = run_until_transition(m, nominal<T>(), 1000, dt);
  CHECK(e.tick == 16);
  CHECK(e.why == Transition::hold_elapsed);
  CHECK(m.phase() == Phase::shift_to_right);
  CHECK(m.support() == Side::right);
  CHECK(m.steps_completed() == 1);
}

TEST_CASE_TEMPLATE("phase machine: shift -> single needs the CoP guard, not time", T, float,
                   double) {
  Machine<T> m(test_config<T>());
  REQUIRE(drive_to(m, Phase::shift_to_left));
  // CoP at the midpoint: no amount of time in the shift switches to single support.
  const Event e = run_until_transition(m, nominal<T>(), 3000, dt_1ms<T>());
  CHECK(e.tick == 0);
  CHECK(m.phase() == Phase::shift_to_left);
  // CoP toward the wrong (right) foot does not either.
  GuardInput<T> wrong = nominal<T>();
  wrong.cop = T(-0.06);
  CHECK(run_until_transition(m, wrong, 1000, dt_1ms<T>()).tick == 0);
  CHECK(m.phase() == Phase::shift_to_left);
  // Now the CoP passes the threshold toward the left foot; min_dwell is long over, so the
  // debounce alone decides: 5 ticks.
  GuardInput<T> good = nominal<T>();
  good.cop = T(0.06);
  const Event e2 = run_until_transition(m, good, 1000, dt_1ms<T>());
  CHECK(e2.tick == 5);
  CHECK(e2.why == Transition::cop_threshold);
  CHECK(m.phase() == Phase::single_left);
}

TEST_CASE_TEMPLATE("phase machine: single -> touchdown_hold needs the touchdown guard", T, float,
                   double) {
  auto c = test_config<T>();
  c.single_support_timeout = T(10);
  Machine<T> m(c);
  REQUIRE(drive_to(m, Phase::single_left));
  // No swing load: stays in single support.
  CHECK(run_until_transition(m, nominal<T>(), 200, dt_1ms<T>()).tick == 0);
  CHECK(m.phase() == Phase::single_left);
  CHECK(m.steps_completed() == 0);
  // min_time is long past: 4 consecutive loaded ticks.
  GuardInput<T> in = nominal<T>();
  in.swing_load = T(10);
  const Event e = run_until_transition(m, in, 200, dt_1ms<T>());
  CHECK(e.tick == 4);
  CHECK(e.why == Transition::touchdown);
  CHECK(m.phase() == Phase::touchdown_hold);
  CHECK(m.steps_completed() == 1);
}

TEST_CASE_TEMPLATE("phase machine: support alternates L, R, L, R, L (steps < 0: forever)", T,
                   float, double) {
  SUBCASE("first support left") {
    Machine<T> m(test_config<T>());
    const Side expected[] = {Side::left, Side::right, Side::left, Side::right, Side::left};
    for (int k = 0; k < 5; ++k) {
      REQUIRE(drive_to(m, k % 2 == 0 ? Phase::single_left : Phase::single_right));
      CHECK(m.support() == expected[k]);
      CHECK(m.steps_completed() == k);
      REQUIRE(drive_to(m, Phase::touchdown_hold));
      CHECK(m.steps_completed() == k + 1);
    }
    // Still stepping after five steps.
    CHECK(drive_to(m, Phase::shift_to_right));
  }
  SUBCASE("first support right") {
    auto c = test_config<T>();
    c.first_support = Side::right;
    Machine<T> m(c);
    REQUIRE(drive_to(m, Phase::shift_to_right));
    REQUIRE(drive_to(m, Phase::single_right));
    CHECK(m.support() == Side::right);
    REQUIRE(drive_to(m, Phase::touchdown_hold));
    REQUIRE(drive_to(m, Phase::shift_to_left));
    CHECK(m.support() == Side::left);
    REQUIRE(drive_to(m, Phase::single_left));
    REQUIRE(drive_to(m, Phase::touchdown_hold));
    REQUIRE(drive_to(m, Phase::shift_to_right));
    CHECK(m.support() == Side::right);
  }
}

TEST_CASE_TEMPLATE("phase machine: steps = 2 takes exactly two steps, then balance for good", T,
                   float, double) {
  auto c = test_config<T>();
  c.steps = 2;
  Machine<T> m(c);
  const T dt = dt_1ms<T>();
  int touchdowns = 0, shifts = 0;
  Transition last = Transition::none;
  Phase phase_before_last = Phase::balance;
  // Script: every phase gets the cooperative input; record every transition.
  for (int i = 0; i < 3000; ++i) {
    const Phase before = m.phase();
    const Transition t = m.update(cooperative_input<T>(m.phase(), m.support()), dt);
    if (t == Transition::touchdown) ++touchdowns;
    if (t == Transition::start_stepping || t == Transition::hold_elapsed) ++shifts;
    if (t != Transition::none) {
      last = t;
      phase_before_last = before;
    }
  }
  CHECK(touchdowns == 2);
  CHECK(shifts == 2);  // balance -> shift_to_left, hold -> shift_to_right; never a third
  CHECK(last == Transition::steps_done);
  CHECK(phase_before_last == Phase::touchdown_hold);
  CHECK(m.phase() == Phase::balance);
  CHECK(m.steps_completed() == 2);
}

TEST_CASE_TEMPLATE("phase machine: the second touchdown's hold ends in balance (steps_done)", T,
                   float, double) {
  auto c = test_config<T>();
  c.steps = 2;
  Machine<T> m(c);
  REQUIRE(drive_to(m, Phase::single_right));  // second step
  REQUIRE(drive_to(m, Phase::touchdown_hold));
  CHECK(m.steps_completed() == 2);
  const Event e = run_until_transition(m, nominal<T>(), 1000, dt_1ms<T>());
  CHECK(e.tick == 16);  // after hold_time, like hold_elapsed
  CHECK(e.why == Transition::steps_done);
  CHECK(m.phase() == Phase::balance);
  // Balance is final: nothing happens any more, whatever the CoP does.
  GuardInput<T> in = nominal<T>();
  in.cop = T(0.06);
  in.swing_load = T(10);
  CHECK(run_until_transition(m, in, 5000, dt_1ms<T>()).tick == 0);
  CHECK(m.phase() == Phase::balance);
  CHECK(m.steps_completed() == 2);
}

TEST_CASE_TEMPLATE("phase machine: single support timeout -> safe", T, float, double) {
  for (Phase single : {Phase::single_left, Phase::single_right}) {
    CAPTURE(poise::phase_name(single));
    Machine<T> m(test_config<T>());
    REQUIRE(drive_to(m, single));
    // No touchdown: 80 ms < 80.5 ms < 81 ms.
    const Event e = run_until_transition(m, nominal<T>(), 1000, dt_1ms<T>());
    CHECK(e.tick == 81);
    CHECK(e.why == Transition::timeout);
    CHECK(m.phase() == Phase::safe);
  }
}

TEST_CASE_TEMPLATE("phase machine: any phase -> safe via the safety guard", T, float, double) {
  const Phase phases[] = {Phase::balance,      Phase::shift_to_left,  Phase::single_left,
                          Phase::touchdown_hold, Phase::shift_to_right, Phase::single_right};
  for (Phase p : phases) {
    CAPTURE(poise::phase_name(p));
    {  // invalid input for invalid_ticks (5) consecutive ticks
      Machine<T> m(test_config<T>());
      REQUIRE(drive_to(m, p));
      GuardInput<T> in = cooperative_input<T>(p, m.support());
      in.input_valid = false;
      for (int i = 1; i < 5; ++i) {
        CHECK(m.update(in, dt_1ms<T>()) == Transition::none);
        CHECK(m.phase() == p);
      }
      CHECK(m.update(in, dt_1ms<T>()) == Transition::safety);
      CHECK(m.phase() == Phase::safe);
    }
    {  // airborne (total load below 2 N) for airborne_ticks (7) consecutive ticks
      Machine<T> m(test_config<T>());
      REQUIRE(drive_to(m, p));
      GuardInput<T> in = nominal<T>();
      in.total_load = T(1);
      in.cop_valid = false;
      for (int i = 1; i < 7; ++i) {
        CHECK(m.update(in, dt_1ms<T>()) == Transition::none);
        CHECK(m.phase() == p);
      }
      CHECK(m.update(in, dt_1ms<T>()) == Transition::safety);
      CHECK(m.phase() == Phase::safe);
    }
    for (T phi : {T(1.3), T(-1.3)}) {  // |phi| beyond phi_limit (1.2 rad): immediately
      Machine<T> m(test_config<T>());
      REQUIRE(drive_to(m, p));
      GuardInput<T> in = cooperative_input<T>(p, m.support());
      in.phi = phi;
      CHECK(m.update(in, dt_1ms<T>()) == Transition::safety);
      CHECK(m.phase() == Phase::safe);
    }
  }
}

TEST_CASE_TEMPLATE("phase machine: invalid ticks are counted across a phase change", T, float,
                   double) {
  // invalid_ticks = 20; invalid input from the first tick. Balance still starts on time
  // (tick 11), and the run of invalid ticks is not forgiven by the new phase: safe on tick 20.
  auto c = test_config<T>();
  c.safety.invalid_ticks = 20;
  Machine<T> m(c);
  GuardInput<T> in = nominal<T>();
  in.input_valid = false;
  const Event e1 = run_until_transition(m, in, 100, dt_1ms<T>());
  CHECK(e1.tick == 11);
  CHECK(e1.why == Transition::start_stepping);
  const Event e2 = run_until_transition(m, in, 100, dt_1ms<T>());
  CHECK(e2.tick == 9);  // 11 + 9 = 20
  CHECK(e2.why == Transition::safety);
}

TEST_CASE_TEMPLATE("phase machine: safe is latched; reset() leaves it", T, float, double) {
  Machine<T> m(test_config<T>());
  REQUIRE(drive_to(m, Phase::single_right));
  m.update([] {
    GuardInput<T> in = nominal<T>();
    in.phi = T(2);
    return in;
  }(), dt_1ms<T>());
  REQUIRE(m.phase() == Phase::safe);
  const int steps_at_safe = m.steps_completed();

  // Nothing leaves safe (and no further transition is reported): healthy inputs, inputs that
  // satisfy every guard, faulty inputs, long times.
  GuardInput<T> inputs[4] = {nominal<T>(), nominal<T>(), nominal<T>(), nominal<T>()};
  inputs[1].cop = T(-0.06);
  inputs[1].swing_load = T(10);
  inputs[2].phi = T(2);
  inputs[3].input_valid = false;
  inputs[3].total_load = T(0);
  for (int i = 0; i < 3000; ++i) {
    CHECK(m.update(inputs[(i / 100) % 4], dt_1ms<T>()) == Transition::none);
    CHECK(m.phase() == Phase::safe);
  }
  CHECK(m.steps_completed() == steps_at_safe);

  // reset() is the only way out, back to the initial state.
  m.reset();
  CHECK(m.phase() == Phase::balance);
  CHECK(m.support() == Side::left);
  CHECK(m.steps_completed() == 0);
  CHECK(double(m.time_in_phase()) == 0.0);
  const Event e = run_until_transition(m, nominal<T>(), 1000, dt_1ms<T>());
  CHECK(e.tick == 11);
  CHECK(e.why == Transition::start_stepping);
}

TEST_CASE_TEMPLATE("phase machine: enter_safe() latches too", T, float, double) {
  Machine<T> m(test_config<T>());
  REQUIRE(drive_to(m, Phase::shift_to_left));
  m.enter_safe();
  CHECK(m.phase() == Phase::safe);
  CHECK(run_until_transition(m, cooperative_input<T>(Phase::shift_to_left, Side::left), 1000,
                             dt_1ms<T>())
            .tick == 0);
  CHECK(m.phase() == Phase::safe);
}

TEST_CASE_TEMPLATE("phase machine: the safety guard's count is reset by reset()", T, float,
                   double) {
  // 4 invalid ticks (one short of invalid_ticks = 5), reset, then 4 more: not safe.
  Machine<T> m(test_config<T>());
  GuardInput<T> bad = nominal<T>();
  bad.input_valid = false;
  for (int i = 0; i < 4; ++i) CHECK(m.update(bad, dt_1ms<T>()) == Transition::none);
  m.reset();
  for (int i = 0; i < 4; ++i) CHECK(m.update(bad, dt_1ms<T>()) == Transition::none);
  CHECK(m.phase() == Phase::balance);
  CHECK(m.update(bad, dt_1ms<T>()) == Transition::safety);
}

// ---------------------------------------------------------------------------------------------
// Time
// ---------------------------------------------------------------------------------------------

TEST_CASE_TEMPLATE("phase machine: non-finite or non-positive dt does not advance time", T,
                   float, double) {
  Machine<T> m(test_config<T>());
  for (int i = 0; i < 5; ++i) m.update(nominal<T>(), dt_1ms<T>());
  const double t5 = double(m.time_in_phase());
  CHECK(t5 == doctest::Approx(0.005).epsilon(1e-4));
  const T bad[] = {T(0), T(-0.001), -std::numeric_limits<T>::infinity(),
                   std::numeric_limits<T>::infinity(), std::numeric_limits<T>::quiet_NaN()};
  for (T dt : bad) {
    CAPTURE(double(dt));
    // Far more ticks than start_time would need: balance must not start.
    for (int i = 0; i < 100; ++i) CHECK(m.update(nominal<T>(), dt) == Transition::none);
    CHECK(double(m.time_in_phase()) == t5);
    CHECK(m.phase() == Phase::balance);
  }
  // Good ticks resume where time stopped: 5 + 6 = 11 ms -> start on the 6th.
  const Event e = run_until_transition(m, nominal<T>(), 100, dt_1ms<T>());
  CHECK(e.tick == 6);
  CHECK(e.why == Transition::start_stepping);
}

TEST_CASE_TEMPLATE("phase machine: GuardInput time and support are the machine's own", T, float,
                   double) {
  // A caller-supplied time_in_phase / support must be ignored (overwritten).
  Machine<T> m(test_config<T>());
  REQUIRE(drive_to(m, Phase::shift_to_left));
  GuardInput<T> in = nominal<T>();
  in.cop = T(0.06);            // toward the left foot, the machine's support side
  in.support = Side::right;    // lie: would make the CoP count as "wrong way"
  in.time_in_phase = T(100);   // lie: would satisfy min_dwell at once
  const Event e = run_until_transition(m, in, 100, dt_1ms<T>());
  CHECK(e.tick == 11);  // min_dwell from the machine's own clock
  CHECK(e.why == Transition::cop_threshold);
  CHECK(m.phase() == Phase::single_left);
}

// ---------------------------------------------------------------------------------------------
// CopThresholdGuard
// ---------------------------------------------------------------------------------------------

namespace {
template <typename T>
typename poise::CopThresholdGuard<T>::Config cop_config() {
  typename poise::CopThresholdGuard<T>::Config c;
  c.threshold = T(0.05);
  c.hysteresis = T(0.01);
  c.debounce_ticks = 5;
  c.min_dwell = T(0);
  return c;
}
template <typename T>
GuardInput<T> cop_input(T cop, Side support = Side::left, T time = T(1)) {
  GuardInput<T> in = nominal<T>();
  in.cop = cop;
  in.support = support;
  in.time_in_phase = time;
  in.phase_time = poise::Duration::from_seconds(time);
  return in;
}
}  // namespace

TEST_CASE_TEMPLATE("phase machine / CopThresholdGuard: exactly at the threshold does not count",
                   T, float, double) {
  poise::CopThresholdGuard<T> g;
  const auto c = cop_config<T>();
  for (int i = 0; i < 50; ++i) CHECK_FALSE(g.update(cop_input<T>(c.threshold), c));
  CHECK(g.count() == 0);
  // Just above (next representable value) counts.
  CHECK_FALSE(g.update(cop_input<T>(above(c.threshold)), c));
  CHECK(g.count() == 1);
}

TEST_CASE_TEMPLATE("phase machine / CopThresholdGuard: debounce_ticks - 1 do not switch", T,
                   float, double) {
  poise::CopThresholdGuard<T> g;
  const auto c = cop_config<T>();
  for (int i = 1; i <= 4; ++i) {
    CHECK_FALSE(g.update(cop_input<T>(T(0.051)), c));
    CHECK(g.count() == i);
  }
  CHECK(g.update(cop_input<T>(T(0.051)), c));
  // Stays switched while it holds.
  CHECK(g.update(cop_input<T>(T(0.051)), c));
  CHECK(g.count() == 5);
  g.reset();
  CHECK(g.count() == 0);
  CHECK_FALSE(g.update(cop_input<T>(T(0.051)), c));
}

TEST_CASE_TEMPLATE("phase machine / CopThresholdGuard: min_dwell", T, float, double) {
  // CoP beyond the threshold from the start: the debounce is full on tick 5, but the guard
  // only fires once time_in_phase >= min_dwell = 30.5 ms, i.e. on tick 31.
  poise::CopThresholdGuard<T> g;
  auto c = cop_config<T>();
  c.min_dwell = T(0.0305);
  int fired_at = 0;
  for (int i = 1; i <= 100 && fired_at == 0; ++i) {
    if (g.update(cop_input<T>(T(0.06), Side::left, T(i) * T(0.001)), c)) fired_at = i;
  }
  CHECK(fired_at == 31);
  // At exactly min_dwell (as a Duration: rounded to the microsecond, 30.5 ms in float and
  // double) it fires; one nanosecond before, it does not.
  poise::CopThresholdGuard<T> h;
  for (int i = 0; i < 5; ++i) h.update(cop_input<T>(T(0.06), Side::left, T(0)), c);
  const poise::Duration dwell = poise::Duration::threshold(c.min_dwell);
  CHECK(dwell.ns() == 30500000);
  GuardInput<T> before = cop_input<T>(T(0.06), Side::left, T(0));
  before.phase_time = poise::Duration::from_ns(dwell.ns() - 1);
  CHECK_FALSE(h.update(before, c));
  GuardInput<T> at = cop_input<T>(T(0.06), Side::left, T(0));
  at.phase_time = dwell;
  CHECK(h.update(at, c));
}

TEST_CASE_TEMPLATE("phase machine / CopThresholdGuard: hysteresis band", T, float, double) {
  const auto c = cop_config<T>();  // threshold 0.05, hysteresis 0.01: band (0.04, 0.05]
  SUBCASE("a dip inside the band neither counts nor resets") {
    poise::CopThresholdGuard<T> g;
    for (int i = 0; i < 3; ++i) g.update(cop_input<T>(T(0.06)), c);
    REQUIRE(g.count() == 3);
    CHECK_FALSE(g.update(cop_input<T>(T(0.045)), c));
    CHECK(g.count() == 3);
    CHECK_FALSE(g.update(cop_input<T>(T(0.0401)), c));
    CHECK(g.count() == 3);
    CHECK_FALSE(g.update(cop_input<T>(T(0.06)), c));  // 4
    CHECK(g.update(cop_input<T>(T(0.06)), c));        // 5: fires
  }
  SUBCASE("a dip below the band resets the count") {
    poise::CopThresholdGuard<T> g;
    for (int i = 0; i < 3; ++i) g.update(cop_input<T>(T(0.06)), c);
    REQUIRE(g.count() == 3);
    CHECK_FALSE(g.update(cop_input<T>(T(0.039)), c));
    CHECK(g.count() == 0);
    for (int i = 1; i <= 4; ++i) CHECK_FALSE(g.update(cop_input<T>(T(0.06)), c));
    CHECK(g.update(cop_input<T>(T(0.06)), c));
  }
}

TEST_CASE_TEMPLATE("phase machine / CopThresholdGuard: invalid ticks neither count nor reset", T,
                   float, double) {
  const auto c = cop_config<T>();
  for (int which = 0; which < 2; ++which) {
    CAPTURE(which);  // 0: cop_valid false, 1: input_valid false
    poise::CopThresholdGuard<T> g;
    for (int i = 0; i < 3; ++i) g.update(cop_input<T>(T(0.06)), c);
    REQUIRE(g.count() == 3);
    for (T cop : {T(0.06), T(0), T(-0.06), std::numeric_limits<T>::quiet_NaN()}) {
      GuardInput<T> in = cop_input<T>(cop);
      (which == 0 ? in.cop_valid : in.input_valid) = false;
      for (int i = 0; i < 10; ++i) CHECK_FALSE(g.update(in, c));
      CHECK(g.count() == 3);
    }
    CHECK_FALSE(g.update(cop_input<T>(T(0.06)), c));
    CHECK(g.update(cop_input<T>(T(0.06)), c));
  }
}

TEST_CASE_TEMPLATE("phase machine / CopThresholdGuard: a contact transient's ticks neither count nor reset", T,
                   float, double) {
  // The Box2D trace of docs/robustness.md ("Contact transients at the switches", 3): the count at
  // debounce - 1, then the force sum at 6 %, 173 % and 130 % of the weight for three ticks
  // (deviations 0.94, 0.73, 0.30 against max_load_deviation 0.25), then back near the weight.
  auto c = cop_config<T>();
  CHECK(c.max_load_deviation == T(0.25));  // the default
  poise::CopThresholdGuard<T> g;
  for (int i = 0; i < c.debounce_ticks - 1; ++i) CHECK_FALSE(g.update(cop_input<T>(T(0.06)), c));
  for (T dev : {T(0.94), T(0.73), T(0.30)}) {
    GuardInput<T> in = cop_input<T>(T(0.06));
    in.load_deviation = dev;
    CHECK_FALSE(g.update(in, c));  // would have switched on the first of them
    in.cop = T(0);                 // nor reset, whatever the CoP then
    CHECK_FALSE(g.update(in, c));
    CHECK(g.count() == c.debounce_ticks - 1);
  }
  GuardInput<T> in = cop_input<T>(T(0.06));
  in.load_deviation = T(0.25);  // at the limit: a tick like any other
  CHECK(g.update(in, c));
  // The limit is validated.
  for (T bad : {T(0), T(-0.1), std::numeric_limits<T>::quiet_NaN(), std::numeric_limits<T>::infinity()}) {
    c.max_load_deviation = bad;
    CHECK_FALSE(c.validate().ok());
  }
}

TEST_CASE_TEMPLATE("phase machine / CopThresholdGuard: sign of the support side", T, float,
                   double) {
  const auto c = cop_config<T>();
  SUBCASE("support right: P must be < -threshold") {
    poise::CopThresholdGuard<T> g;
    for (int i = 0; i < 50; ++i) CHECK_FALSE(g.update(cop_input<T>(T(0.06), Side::right), c));
    CHECK(g.count() == 0);
    for (int i = 0; i < 50; ++i) CHECK_FALSE(g.update(cop_input<T>(-c.threshold, Side::right), c));
    CHECK(g.count() == 0);
    for (int i = 1; i <= 4; ++i) CHECK_FALSE(g.update(cop_input<T>(T(-0.06), Side::right), c));
    CHECK(g.update(cop_input<T>(T(-0.06), Side::right), c));
    // A CoP back toward the left foot (below the band for right support) resets.
    CHECK_FALSE(g.update(cop_input<T>(T(0.0), Side::right), c));
    CHECK(g.count() == 0);
  }
  SUBCASE("support left: a CoP toward the right foot does not count") {
    poise::CopThresholdGuard<T> g;
    for (int i = 0; i < 50; ++i) CHECK_FALSE(g.update(cop_input<T>(T(-0.06), Side::left), c));
    CHECK(g.count() == 0);
  }
}

// ---------------------------------------------------------------------------------------------
// DebouncedTouchdownGuard
// ---------------------------------------------------------------------------------------------

namespace {
template <typename T>
typename poise::DebouncedTouchdownGuard<T>::Config td_config() {
  typename poise::DebouncedTouchdownGuard<T>::Config c;
  c.force_threshold = T(5);
  c.ticks = 4;
  c.min_time = T(0.0505);  // ticks 1..50 (1..50 ms) are before min_time
  return c;
}
template <typename T>
GuardInput<T> td_input(T load, int tick) {
  GuardInput<T> in = nominal<T>();
  in.swing_load = load;
  in.time_in_phase = T(tick) * T(0.001);
  in.phase_time = poise::Duration::from_ns(std::int64_t(tick) * 1000000);
  return in;
}
}  // namespace

TEST_CASE_TEMPLATE("phase machine / DebouncedTouchdownGuard: contact before min_time", T, float,
                   double) {
  // Contact from the very first tick: ignored until min_time, and it does not pre-load the
  // count, so the guard fires on the 4th tick after min_time (tick 54), not on tick 51.
  poise::DebouncedTouchdownGuard<T> g;
  const auto c = td_config<T>();
  int fired_at = 0;
  for (int i = 1; i <= 100 && fired_at == 0; ++i) {
    const bool f = g.update(td_input<T>(T(10), i), c);
    if (i <= 50) {
      CHECK_FALSE(g.first_contact());
      CHECK(g.count() == 0);
    }
    if (f) fired_at = i;
  }
  CHECK(fired_at == 54);
}

TEST_CASE_TEMPLATE("phase machine / DebouncedTouchdownGuard: ticks and first_contact()", T,
                   float, double) {
  poise::DebouncedTouchdownGuard<T> g;
  const auto c = td_config<T>();
  int t = 60;  // past min_time
  // No contact: first_contact false.
  CHECK_FALSE(g.update(td_input<T>(T(0), t++), c));
  CHECK_FALSE(g.first_contact());
  // Exactly at the force threshold is not contact.
  CHECK_FALSE(g.update(td_input<T>(c.force_threshold, t++), c));
  CHECK_FALSE(g.first_contact());
  CHECK(g.count() == 0);
  // A run: first_contact on its first tick only; fires on the 4th.
  CHECK_FALSE(g.update(td_input<T>(T(10), t++), c));
  CHECK(g.first_contact());
  CHECK_FALSE(g.update(td_input<T>(T(10), t++), c));
  CHECK_FALSE(g.first_contact());
  CHECK_FALSE(g.update(td_input<T>(T(10), t++), c));
  CHECK_FALSE(g.first_contact());
  CHECK(g.update(td_input<T>(T(10), t++), c));
  CHECK_FALSE(g.first_contact());
}

TEST_CASE_TEMPLATE("phase machine / DebouncedTouchdownGuard: spikes and interrupted runs", T,
                   float, double) {
  const auto c = td_config<T>();
  SUBCASE("spikes shorter than ticks never trigger") {
    poise::DebouncedTouchdownGuard<T> g;
    int t = 60;
    for (int rep = 0; rep < 20; ++rep) {
      for (int k = 0; k < 3; ++k) CHECK_FALSE(g.update(td_input<T>(T(50), t++), c));
      CHECK_FALSE(g.update(td_input<T>(T(1), t++), c));
    }
  }
  SUBCASE("one tick below the threshold restarts the run") {
    poise::DebouncedTouchdownGuard<T> g;
    int t = 60;
    for (int k = 0; k < 3; ++k) CHECK_FALSE(g.update(td_input<T>(T(10), t++), c));
    CHECK(g.count() == 3);
    CHECK_FALSE(g.update(td_input<T>(T(4.9), t++), c));
    CHECK(g.count() == 0);
    CHECK_FALSE(g.update(td_input<T>(T(10), t++), c));
    CHECK(g.first_contact());  // a new run starts
    for (int k = 0; k < 2; ++k) CHECK_FALSE(g.update(td_input<T>(T(10), t++), c));
    CHECK(g.update(td_input<T>(T(10), t++), c));
  }
}

TEST_CASE_TEMPLATE("phase machine / DebouncedTouchdownGuard: the threshold rises with the load's noise", T,
                   float, double) {
  // td_config: force_threshold 5 N, 4 ticks; noise_sigmas 3 (the default). With a noise of
  // 0.5 N the threshold is 5 + 3 * 0.5 = 6.5 N: 6.4 N never fires, 6.6 N fires on the 4th
  // tick. A noise of 0 (the approach), negative or non-finite counts as none: 5 N.
  auto c = td_config<T>();
  REQUIRE(c.noise_sigmas == T(3));
  auto run = [&](T load, T noise) {
    poise::DebouncedTouchdownGuard<T> g;
    for (int t = 60; t < 70; ++t) {
      GuardInput<T> in = td_input<T>(load, t);
      in.swing_load_noise = noise;
      if (g.update(in, c)) return t - 59;
    }
    return 0;
  };
  CHECK(run(T(6.4), T(0.5)) == 0);
  CHECK(run(T(6.6), T(0.5)) == 4);
  CHECK(run(T(5.1), T(0)) == 4);
  CHECK(run(T(5.1), T(-1)) == 4);
  CHECK(run(T(5.1), std::numeric_limits<T>::quiet_NaN()) == 4);
  CHECK(run(T(5.1), std::numeric_limits<T>::infinity()) == 4);
  c.noise_sigmas = T(0);  // off: the plain threshold whatever the noise
  CHECK(run(T(5.1), T(0.5)) == 4);
  c.noise_sigmas = T(-1);
  CHECK(c.validate().to_string().find("touchdown_guard.noise_sigmas") != std::string::npos);
  c.noise_sigmas = std::numeric_limits<T>::infinity();
  CHECK_FALSE(c.validate().ok());
}

TEST_CASE_TEMPLATE("phase machine: touchdown timing inside the machine (min_time, ticks)", T,
                   float, double) {
  // Swing foot loaded in short bursts early, then continuously from tick 30 of single support.
  auto c = test_config<T>();  // min_time 20.5 ms, ticks 4
  Machine<T> m(c);
  REQUIRE(drive_to(m, Phase::single_left));
  int fired_at = 0;
  for (int i = 1; i <= 100 && fired_at == 0; ++i) {
    GuardInput<T> in = nominal<T>();
    // Ticks 1..20: loaded (before min_time). 21..29: bursts of 3 loaded + 1 unloaded.
    const bool loaded = i <= 20 || (i < 30 && (i - 21) % 4 != 3) || i >= 30;
    in.swing_load = loaded ? T(10) : T(0);
    if (m.update(in, dt_1ms<T>()) == Transition::touchdown) fired_at = i;
  }
  // 21,22,23 loaded, 24 not; 25,26,27 loaded, 28 not; 29 loaded, 30, 31, 32 -> fires on 32.
  CHECK(fired_at == 32);
  CHECK(m.phase() == Phase::touchdown_hold);
}

// ---------------------------------------------------------------------------------------------
// DefaultSafetyGuard
// ---------------------------------------------------------------------------------------------

namespace {
template <typename T>
typename poise::DefaultSafetyGuard<T>::Config safety_config() {
  typename poise::DefaultSafetyGuard<T>::Config c;
  c.invalid_ticks = 5;
  c.min_total_load = T(2);
  c.airborne_ticks = 7;
  c.phi_limit = T(1.2);
  return c;
}
}  // namespace

TEST_CASE_TEMPLATE("phase machine / DefaultSafetyGuard: invalid input", T, float, double) {
  poise::DefaultSafetyGuard<T> g;
  const auto c = safety_config<T>();
  GuardInput<T> bad = nominal<T>();
  bad.input_valid = false;
  // invalid_ticks - 1 invalid ticks, then a valid one resets the run.
  for (int rep = 0; rep < 3; ++rep) {
    for (int i = 0; i < 4; ++i) CHECK_FALSE(g.update(bad, c));
    CHECK_FALSE(g.update(nominal<T>(), c));
  }
  // Exactly invalid_ticks consecutive ticks latch.
  for (int i = 0; i < 4; ++i) CHECK_FALSE(g.update(bad, c));
  CHECK(g.update(bad, c));
  CHECK(g.update(bad, c));
}

TEST_CASE_TEMPLATE("phase machine / DefaultSafetyGuard: airborne", T, float, double) {
  poise::DefaultSafetyGuard<T> g;
  const auto c = safety_config<T>();
  GuardInput<T> air = nominal<T>();
  air.total_load = T(1.9);
  GuardInput<T> at_limit = nominal<T>();
  at_limit.total_load = c.min_total_load;  // not below: loaded
  for (int i = 0; i < 100; ++i) CHECK_FALSE(g.update(at_limit, c));
  for (int rep = 0; rep < 3; ++rep) {
    for (int i = 0; i < 6; ++i) CHECK_FALSE(g.update(air, c));
    CHECK_FALSE(g.update(nominal<T>(), c));  // one loaded tick resets
  }
  for (int i = 0; i < 6; ++i) CHECK_FALSE(g.update(air, c));
  CHECK(g.update(air, c));
}

TEST_CASE_TEMPLATE("phase machine / DefaultSafetyGuard: fall (|phi| > phi_limit)", T, float,
                   double) {
  const auto c = safety_config<T>();
  auto with_phi = [](T phi) {
    GuardInput<T> in = nominal<T>();
    in.phi = phi;
    return in;
  };
  {
    poise::DefaultSafetyGuard<T> g;
    for (int i = 0; i < 100; ++i) {
      CHECK_FALSE(g.update(with_phi(c.phi_limit), c));
      CHECK_FALSE(g.update(with_phi(-c.phi_limit), c));
    }
  }
  {
    poise::DefaultSafetyGuard<T> g;
    CHECK(g.update(with_phi(above(c.phi_limit)), c));
  }
  {
    poise::DefaultSafetyGuard<T> g;
    CHECK(g.update(with_phi(-above(c.phi_limit)), c));
  }
  {
    // A garbage phi on an invalid tick is the invalid-input rule's business, not a fall.
    poise::DefaultSafetyGuard<T> g;
    GuardInput<T> in = with_phi(T(3));
    in.input_valid = false;
    CHECK_FALSE(g.update(in, c));
  }
}

// ---------------------------------------------------------------------------------------------
// Configuration
// ---------------------------------------------------------------------------------------------

TEST_CASE_TEMPLATE("phase machine: Config validate() names each bad field", T, float, double) {
  using Config = typename Machine<T>::Config;
  const T nan = std::numeric_limits<T>::quiet_NaN();
  const T inf = std::numeric_limits<T>::infinity();

  CHECK(Config().validate().ok());
  CHECK(test_config<T>().validate().ok());

  struct Case {
    const char* field;
    void (*spoil)(Config&);
  };
  // Each case spoils exactly one field; the report must name exactly that one.
  const Case cases[] = {
      {"phase.start_time", [](Config& c) { c.start_time = T(-0.001); }},
      {"phase.start_time", [](Config& c) { c.start_time = std::numeric_limits<T>::quiet_NaN(); }},
      {"phase.hold_time", [](Config& c) { c.hold_time = T(-1); }},
      {"phase.hold_time", [](Config& c) { c.hold_time = std::numeric_limits<T>::infinity(); }},
      {"phase.single_support_timeout", [](Config& c) { c.single_support_timeout = T(0); }},
      {"phase.single_support_timeout",
       [](Config& c) { c.single_support_timeout = std::numeric_limits<T>::quiet_NaN(); }},
      {"shift_guard.threshold", [](Config& c) { c.shift.threshold = T(0); }},
      {"shift_guard.threshold", [](Config& c) { c.shift.threshold = std::numeric_limits<T>::infinity(); }},
      {"shift_guard.hysteresis", [](Config& c) { c.shift.hysteresis = T(-0.001); }},
      {"shift_guard.hysteresis", [](Config& c) { c.shift.hysteresis = std::numeric_limits<T>::quiet_NaN(); }},
      {"shift_guard.debounce_ticks", [](Config& c) { c.shift.debounce_ticks = 0; }},
      {"shift_guard.min_dwell", [](Config& c) { c.shift.min_dwell = T(-0.1); }},
      {"shift_guard.min_dwell", [](Config& c) { c.shift.min_dwell = std::numeric_limits<T>::infinity(); }},
      {"touchdown_guard.force_threshold", [](Config& c) { c.touchdown.force_threshold = T(0); }},
      {"touchdown_guard.force_threshold",
       [](Config& c) { c.touchdown.force_threshold = std::numeric_limits<T>::quiet_NaN(); }},
      {"touchdown_guard.ticks", [](Config& c) { c.touchdown.ticks = 0; }},
      {"touchdown_guard.min_time", [](Config& c) { c.touchdown.min_time = T(-0.1); }},
      {"safety_guard.invalid_ticks", [](Config& c) { c.safety.invalid_ticks = 0; }},
      {"safety_guard.min_total_load", [](Config& c) { c.safety.min_total_load = T(-1); }},
      {"safety_guard.min_total_load",
       [](Config& c) { c.safety.min_total_load = std::numeric_limits<T>::quiet_NaN(); }},
      {"safety_guard.airborne_ticks", [](Config& c) { c.safety.airborne_ticks = -3; }},
      {"safety_guard.phi_limit", [](Config& c) { c.safety.phi_limit = T(0); }},
      {"safety_guard.phi_limit", [](Config& c) { c.safety.phi_limit = std::numeric_limits<T>::infinity(); }},
  };
  for (const Case& k : cases) {
    CAPTURE(k.field);
    Config c = test_config<T>();
    k.spoil(c);
    const poise::ValidationReport r = c.validate();
    CHECK_FALSE(r.ok());
    CHECK(r.size() == 1);
    CHECK(r.mentions(k.field));
  }

  // The documented inclusive bounds are accepted.
  Config edge = test_config<T>();
  edge.start_time = T(0);
  edge.hold_time = T(0);
  edge.shift.hysteresis = T(0);
  edge.shift.min_dwell = T(0);
  edge.shift.debounce_ticks = 1;
  edge.touchdown.ticks = 1;
  edge.touchdown.min_time = T(0);
  edge.safety.invalid_ticks = 1;
  edge.safety.airborne_ticks = 1;
  edge.safety.min_total_load = T(0);
  CHECK(edge.validate().ok());

  // Everything wrong at once: all 14 fields, each named.
  Config all = test_config<T>();
  all.start_time = nan;
  all.hold_time = -inf;
  all.single_support_timeout = T(-1);
  all.shift.threshold = T(-0.05);
  all.shift.hysteresis = T(-1);
  all.shift.debounce_ticks = 0;
  all.shift.min_dwell = nan;
  all.touchdown.force_threshold = T(-5);
  all.touchdown.ticks = -1;
  all.touchdown.min_time = inf;
  all.safety.invalid_ticks = 0;
  all.safety.min_total_load = inf;
  all.safety.airborne_ticks = 0;
  all.safety.phi_limit = nan;
  const poise::ValidationReport r = all.validate();
  CHECK(r.size() == 14);
  for (const char* f :
       {"phase.start_time", "phase.hold_time", "phase.single_support_timeout",
        "shift_guard.threshold", "shift_guard.hysteresis", "shift_guard.debounce_ticks",
        "shift_guard.min_dwell", "touchdown_guard.force_threshold", "touchdown_guard.ticks",
        "touchdown_guard.min_time", "safety_guard.invalid_ticks", "safety_guard.min_total_load",
        "safety_guard.airborne_ticks", "safety_guard.phi_limit"}) {
    CAPTURE(f);
    CHECK(r.mentions(f));
  }
  CHECK_FALSE(r.mentions("phase"));  // exact names only
}

// ---------------------------------------------------------------------------------------------
// A user-written guard as a policy
// ---------------------------------------------------------------------------------------------

namespace {
// Shift on time only: ignores the CoP completely.
template <typename S>
struct TimedShiftGuard {
  struct Config {
    S after = S(0.0255);  // [s]
    poise::ValidationReport validate() const noexcept {
      poise::ValidationReport r;
      r.require(poise::is_finite(after) && !(after < S(0)), "timed_shift.after",
                "must be finite and >= 0");
      return r;
    }
  };
  void reset() noexcept { ++resets; }
  bool update(const GuardInput<S>& in, const Config& c) noexcept {
    ++calls;
    return !(in.time_in_phase < c.after);
  }
  int resets = 0;
  int calls = 0;
};
}  // namespace

TEST_CASE_TEMPLATE("phase machine: a user-written shift guard plugs in as a policy", T, float,
                   double) {
  using M = poise::PhaseMachine<T, TimedShiftGuard<T>>;
  typename M::Config c;
  c.start_time = T(0.0105);
  c.hold_time = T(0.0155);
  c.touchdown.force_threshold = T(5);
  c.touchdown.ticks = 4;
  c.touchdown.min_time = T(0.0205);
  c.shift.after = T(0.0255);  // 25 ms < 25.5 ms <= 26 ms: tick 26
  CHECK(c.validate().ok());
  c.shift.after = T(-1);
  CHECK(c.validate().mentions("timed_shift.after"));
  c.shift.after = T(0.0255);

  M m(c);
  // Feed a CoP that the default guard would never accept (invalid and at the midpoint).
  GuardInput<T> in = nominal<T>();
  in.cop_valid = false;
  Event e = run_until_transition(m, in, 1000, dt_1ms<T>());
  CHECK(e.tick == 11);
  CHECK(e.why == Transition::start_stepping);
  CHECK(m.phase() == Phase::shift_to_left);
  e = run_until_transition(m, in, 1000, dt_1ms<T>());
  CHECK(e.tick == 26);
  CHECK(e.why == Transition::cop_threshold);
  CHECK(m.phase() == Phase::single_left);
  CHECK(m.shift_guard().calls == 26);  // consulted only during the shift
  CHECK(m.shift_guard().resets >= 1);  // reset on entering a phase
  // The rest of the cycle runs with the default touchdown guard.
  in.swing_load = T(10);
  e = run_until_transition(m, in, 1000, dt_1ms<T>());
  CHECK(e.tick == 24);
  CHECK(e.why == Transition::touchdown);
  in.swing_load = T(0);
  e = run_until_transition(m, in, 1000, dt_1ms<T>());
  CHECK(e.tick == 16);
  CHECK(m.phase() == Phase::shift_to_right);
  e = run_until_transition(m, in, 1000, dt_1ms<T>());
  CHECK(e.tick == 26);
  CHECK(m.phase() == Phase::single_right);
}

TEST_CASE("phase machine: phase names and predicates") {
  CHECK(std::string(poise::phase_name(Phase::balance)) == "balance");
  CHECK(std::string(poise::phase_name(Phase::shift_to_right)) == "shift_to_right");
  CHECK(std::string(poise::phase_name(Phase::shift_to_left)) == "shift_to_left");
  CHECK(std::string(poise::phase_name(Phase::single_right)) == "single_right");
  CHECK(std::string(poise::phase_name(Phase::single_left)) == "single_left");
  CHECK(std::string(poise::phase_name(Phase::touchdown_hold)) == "touchdown_hold");
  CHECK(std::string(poise::phase_name(Phase::safe)) == "safe");
  for (Phase p : {Phase::balance, Phase::shift_to_right, Phase::shift_to_left,
                  Phase::touchdown_hold})
    CHECK((poise::is_double_support(p) && !poise::is_single_support(p)));
  for (Phase p : {Phase::single_right, Phase::single_left})
    CHECK((poise::is_single_support(p) && !poise::is_double_support(p)));
  CHECK_FALSE(poise::is_double_support(Phase::safe));
  CHECK_FALSE(poise::is_single_support(Phase::safe));
  CHECK(poise::other(Side::left) == Side::right);
  CHECK(poise::other(Side::right) == Side::left);
  CHECK(poise::side_sign<double>(Side::left) == 1.0);   // +x toward the left foot
  CHECK(poise::side_sign<double>(Side::right) == -1.0);
  CHECK(poise::foot_index(Side::right) == 0);
  CHECK(poise::foot_index(Side::left) == 1);
}

TEST_CASE("phase machine: first_contact survives a one-tick touchdown (ticks = 1)") {
  // With ticks = 1 the first contact tick is also the touchdown tick; the machine must still
  // report it so the controller can keep the last sample before contact.
  poise::PhaseMachine<double>::Config c;
  c.start_time = 0.0;
  c.shift.debounce_ticks = 1;
  c.shift.min_dwell = 0.0;
  c.touchdown.ticks = 1;
  c.touchdown.min_time = 0.0;
  poise::PhaseMachine<double> m(c);
  poise::GuardInput<double> in;
  in.cop_valid = true;
  in.total_load = 50.0;
  in.cop = 0.0;
  CHECK(m.update(in, 0.001) == poise::Transition::start_stepping);
  in.cop = 0.07;  // beyond the threshold toward the left foot (first support)
  CHECK(m.update(in, 0.001) == poise::Transition::cop_threshold);
  CHECK(m.phase() == poise::Phase::single_left);
  in.swing_load = 0.0;
  CHECK(m.update(in, 0.001) == poise::Transition::none);
  CHECK_FALSE(m.first_contact());
  in.swing_load = 5.0;
  CHECK(m.update(in, 0.001) == poise::Transition::touchdown);
  CHECK(m.first_contact());
  CHECK(m.update(in, 0.001) == poise::Transition::none);  // touchdown_hold
  CHECK_FALSE(m.first_contact());
}
