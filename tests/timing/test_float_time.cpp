// SPDX-License-Identifier: MIT
// Exact time for days of ticks (core/duration.hpp): float is what a microcontroller runs, and
// a float running sum of dt reads 119.946 s after 120 s and stops at 32768 s. Checked here:
//  - Duration: 10^9 steps of 1 ms from float and from double add up to exactly 10^6 s;
//    thresholds written in float and in double are the same Duration;
//  - PhaseMachine<float> and PhaseMachine<double> fed the same scripted guard inputs for
//    10^8 ticks (27.8 hours at 1 kHz) switch on the same ticks, every time, and the
//    time-triggered switches happen on the tick a hand calculation gives;
//  - LateralSteppingController<float> and <double> fed the same measurements (the scripted
//    plant of the double controller) take the same phase switches on the same ticks.
// Built optimised (-O2) even in Debug trees, like the Box2D runner: 2 x 10^8 machine updates.
#include <doctest/doctest.h>

#include <poise/runtime.hpp>

#include "scripted_plant.hpp"

#include <cstdint>

TEST_CASE("duration: 10^9 ticks of 1 ms from float and double are exactly 10^6 s") {
  const poise::Duration step_f = poise::Duration::from_seconds(0.001f);
  const poise::Duration step_d = poise::Duration::from_seconds(0.001);
  CHECK(step_f.ns() == 1000000);
  CHECK(step_d.ns() == 1000000);
  poise::Duration clock_f, clock_d;
  for (std::int64_t k = 0; k < 1000000000; ++k) {
    clock_f += step_f;
    clock_d += step_d;
  }
  CHECK(clock_f.ns() == 1000000000000000);
  CHECK(clock_d == clock_f);
  CHECK(clock_f.seconds<double>() == 1e6);
  CHECK(clock_f.seconds<float>() == 1e6f);
  // A float running sum of the same steps stops far short (the bug this replaces).
  float naive = 0.0f;
  for (int k = 0; k < 40000000; ++k) naive += 0.001f;  // 40000 s of ticks
  CHECK(naive < 33000.0f);
  // Thresholds: the float and double spellings of the same limit agree.
  for (const double limit : {0.3, 0.9, 1.0, 1.5, 2.0, 5.0, 0.0305, 12.345678}) {
    CAPTURE(limit);
    CHECK(poise::Duration::threshold(float(limit)) == poise::Duration::threshold(limit));
  }
  CHECK(poise::Duration::threshold(0.3).ns() == 300000000);
  // Bad input: zero, negative, non-finite, huge.
  CHECK(poise::Duration::from_seconds(-1.0).ns() == 0);
  CHECK(poise::Duration::from_seconds(std::nan("")).ns() == 0);
  CHECK(poise::Duration::from_seconds(1e300) == poise::Duration::max());
  CHECK((poise::Duration::max() + step_d) == poise::Duration::max());
  CHECK((step_d - clock_d).ns() == 0);
}

namespace {

/// One machine and the scripted inputs it sees: the CoP passes the shift threshold
/// `cop_after` ticks into a shift, the swing foot lands `land_after` ticks into single support.
template <typename T>
struct ScriptedMachine {
  poise::PhaseMachine<T> machine;
  std::int64_t ticks_in_phase = 0;

  poise::Transition step(std::int64_t cop_after, std::int64_t land_after) {
    poise::GuardInput<T> in;
    const poise::Phase ph = machine.phase();
    const bool shift = ph == poise::Phase::shift_to_left || ph == poise::Phase::shift_to_right;
    const T side = poise::side_sign<T>(machine.support());
    in.cop = shift && ticks_in_phase >= cop_after ? T(side * T(0.068)) : T(0);
    in.cop_valid = true;
    in.swing_load = poise::is_single_support(ph) && ticks_in_phase >= land_after ? T(5) : T(0);
    in.total_load = T(49);
    in.input_valid = true;
    in.phi = T(0);
    const poise::Transition tr = machine.update(in, T(0.001));
    ticks_in_phase = tr == poise::Transition::none ? ticks_in_phase + 1 : 0;
    return tr;
  }
};

}  // namespace

TEST_CASE("phase machine: float and double switch on the same ticks for 10^8 ticks") {
  ScriptedMachine<float> f;
  ScriptedMachine<double> d;
  // The CoP passes the threshold from the 1001st tick of a shift (after min_dwell = 0.9 s),
  // the swing foot carries 5 N from the 1201st tick of single support.
  const std::int64_t cop_after = 1000, land_after = 1200;
  const std::int64_t ticks = 100000000;
  std::int64_t switches = 0, mismatches = 0, first_mismatch = -1;
  std::int64_t first_start = -1, hold_ticks = -1, hold_began = -1, last_switch = -1;
  std::int64_t shift_ticks = -1, single_ticks = -1, shift_began = -1, single_began = -1;
  for (std::int64_t k = 1; k <= ticks; ++k) {
    const poise::Transition tf = f.step(cop_after, land_after);
    const poise::Transition td = d.step(cop_after, land_after);
    if (tf != td || f.machine.phase() != d.machine.phase()) {
      if (first_mismatch < 0) first_mismatch = k;
      ++mismatches;
    }
    if (td == poise::Transition::none) continue;
    ++switches;
    last_switch = k;
    if (td == poise::Transition::start_stepping && first_start < 0) first_start = k;
    if (td == poise::Transition::touchdown) {
      hold_began = k;
      if (single_began > 0 && single_ticks < 0) single_ticks = k - single_began;
    }
    if (td == poise::Transition::hold_elapsed) {
      if (hold_began > 0 && hold_ticks < 0) hold_ticks = k - hold_began;
      shift_began = k;
    }
    if (td == poise::Transition::cop_threshold) {
      if (shift_began > 0 && shift_ticks < 0) shift_ticks = k - shift_began;
      single_began = k;
    }
  }
  MESSAGE(switches, " switches in ", ticks, " ticks; last at tick ", last_switch);
  CHECK(mismatches == 0);
  CHECK(first_mismatch == -1);
  // Hand calculation (defaults: start_time 1 s, hold_time 0.3 s, debounce 20 ticks,
  // touchdown 10 ticks after min_time 0.5 s, dt = 1 ms): the first shift starts on tick
  // 1000; a shift lasts 1000 + 20 ticks (the 20th tick over the threshold switches); single
  // support 1200 + 10 ticks; the hold exactly 300 ticks.
  CHECK(first_start == 1000);
  CHECK(shift_ticks == 1000 + 20);
  CHECK(single_ticks == 1200 + 10);
  CHECK(hold_ticks == 300);
  // Every cycle the same length, to the last one 27.8 hours in: 3 switches per step.
  const std::int64_t cycle = shift_ticks + single_ticks + hold_ticks;
  CHECK(switches == 1 + 3 * ((ticks - first_start) / cycle) +
                        ((ticks - first_start) % cycle >= shift_ticks) +
                        ((ticks - first_start) % cycle >= shift_ticks + single_ticks));
  CHECK(f.machine.phase_time() == d.machine.phase_time());
  CHECK(f.machine.steps_completed() == d.machine.steps_completed());
}

TEST_CASE("controller: float and double take the same phase switches on the same ticks") {
  poise::LateralSteppingConfig<double> cd;
  poise::LateralSteppingConfig<float> cf;
  poise::LateralSteppingController<double> ctl_d(cd);
  poise::LateralSteppingController<float> ctl_f(cf);
  REQUIRE(ctl_d.valid());
  REQUIRE(ctl_f.valid());
  poise_examples::ScriptedPlant<double> plant(cd);
  poise::SteppingCommand<double> cmd_d;
  poise::SteppingCommand<float> cmd_f;
  std::int64_t switches = 0, mismatches = 0;
  const std::int64_t ticks = 2000000;  // 33 minutes at 1 kHz
  for (std::int64_t k = 0; k < ticks; ++k) {
    const auto m = plant.measure(cmd_d, 0.001);
    poise::LateralSteppingController<float>::Measurement mf;
    mf.theta = m.theta.cast<float>();
    mf.theta_dot = m.theta_dot.cast<float>();
    mf.forces = m.forces.cast<float>();
    mf.dt = 0.001f;
    cmd_d = ctl_d.update(m);
    cmd_f = ctl_f.update(mf);
    if (cmd_d.transition != cmd_f.transition || cmd_d.phase != cmd_f.phase) ++mismatches;
    if (cmd_d.transition != poise::Transition::none) ++switches;
  }
  MESSAGE(switches, " switches, ", cmd_d.steps_completed, " steps in ", ticks, " ticks");
  CHECK(mismatches == 0);
  CHECK(cmd_d.steps_completed > 300);
  CHECK(cmd_f.steps_completed == cmd_d.steps_completed);
  CHECK(cmd_f.elapsed == cmd_d.elapsed);
  CHECK(cmd_d.elapsed.ns() == ticks * 1000000);
  CHECK(cmd_f.time == doctest::Approx(2000.0).epsilon(1e-7));
}
