// SPDX-License-Identifier: MIT
// The safe state (stepping_phases.hpp, SafeState): entered in single support it puts the
// swing foot down along the lift profile's descent and then holds the robot in double
// support with law (26); entered in double support it holds at once. Expected values are
// computed here from the lift profile's definition (a cosine blend from the entry height to
// touch_height over lower_time, then landing_speed down to the ground), not by the code.
#include <doctest/doctest.h>
#include <poise/poise.hpp>

#include "../../examples/scripted_plant.hpp"

#include <cmath>
#include <limits>
#include <type_traits>
#include <variant>

namespace {

using poise::Phase;
using poise::SafeState;
using poise::StepState;

template <typename T>
using Ctl = poise::LateralSteppingController<T>;

/// Runs the scripted plant until `ticks` ticks into the first single support (left).
template <typename T>
void run_into_single_support(Ctl<T>& ctl, poise_examples::ScriptedPlant<T>& plant, typename Ctl<T>::Command& cmd,
                             typename Ctl<T>::Measurement& last, int ticks) {
  int in_ss = 0;
  for (int k = 0; k < 20000 && in_ss < ticks; ++k) {
    last = plant.measure(cmd);
    cmd = ctl.update(last);
    if (poise::is_single_support(cmd.phase)) ++in_ss;
  }
  REQUIRE(cmd.phase == Phase::single_left);
}

}  // namespace

TEST_CASE_TEMPLATE("safe state entered in single support: the swing foot is put down, then law (26) holds",
                   T, float, double) {
  typename Ctl<T>::Config c;
  // The contact below is counted, and the CoP calculated, on the readings as given: no
  // low-pass lag (20 Hz by default).
  c.sensing.force_filter_hz = T(0);
  Ctl<T> ctl(c);
  REQUIRE(ctl.valid());
  poise_examples::ScriptedPlant<T> plant(c, /*swing_time=*/100.0);  // the foot never lands by itself
  typename Ctl<T>::Command cmd;
  typename Ctl<T>::Measurement m;
  run_into_single_support(ctl, plant, cmd, m, 300);
  const auto* step = std::get_if<StepState<T>>(&ctl.phase_state());
  REQUIRE(step != nullptr);
  const T ground = step->swing_start(1);

  // The swing foot in the air: the right hip bent by 0.06 rad lifts the right ankle.
  typename Ctl<T>::Measurement air = m;
  air.theta(1) += T(0.06);
  air.forces << T(0), T(0), T(24.5), T(24.5);  // everything on the left foot
  // Bad joint input for the safety guard's invalid_ticks latches the safe state.
  for (int k = 0; k < c.phases.safety.invalid_ticks; ++k) {
    typename Ctl<T>::Measurement bad = air;
    bad.theta(2) = std::numeric_limits<T>::quiet_NaN();
    cmd = ctl.update(bad);
  }
  REQUIRE(cmd.phase == Phase::safe);
  cmd = ctl.update(air);  // the first good tick runs the entry action
  const auto* f = std::get_if<SafeState<T>>(&ctl.phase_state());
  REQUIRE(f != nullptr);
  CHECK(f->landing);
  CHECK(f->support == poise::Side::left);
  CHECK(f->ground == ground);
  const double h0 = double(f->swing_start(1) - ground);
  REQUIRE(h0 > 0.004);  // really in the air (the test is not trivial)
  const auto& lift = c.single_support.swing.lift;
  const double lower = double(lift.lower_time), touch = double(lift.touch_height), speed = double(lift.landing_speed);
  // Expected height above the ground at time t after entry (the entry tick is t = 0).
  auto expected = [&](double t) {
    const double s = t / lower;
    if (s < 1.0) return h0 + (touch - h0) * 0.5 * (1.0 - std::cos(3.14159265358979323846 * s));
    return std::fmax(0.0, touch - speed * (t - lower));
  };
  const double tol = std::is_same<T, float>::value ? 2e-5 : 1e-9;
  CHECK(std::fabs(double(cmd.swing_target(1) - ground) - h0) < tol);
  const int ticks_to_ground = int(std::ceil((lower + touch / speed) / 0.001)) + 50;
  for (int k = 1; k <= ticks_to_ground; ++k) {
    cmd = ctl.update(air);
    if (k == 300 || k == 600 || k == 700 || k == ticks_to_ground) {
      INFO("tick " << k);
      CHECK(std::fabs(double(cmd.swing_target(1) - ground) - expected(0.001 * k)) < tol);
    }
    CHECK(cmd.phase == Phase::safe);
    CHECK(poise::all_finite(cmd.tau));
  }
  // Sideways: back at the nominal stance width 2 x_f (after lower_time the blend is complete).
  CHECK(double(cmd.swing_target(0)) == doctest::Approx(2.0 * double(c.robot.chain.half_stance)).epsilon(1e-6));
  f = std::get_if<SafeState<T>>(&ctl.phase_state());
  REQUIRE(f != nullptr);
  CHECK(f->landing);  // the swing foot's cells read nothing yet: not down

  // Contact: the right foot takes 5 N (> 5 % of the weight, 2.45 N) for 10 ticks.
  typename Ctl<T>::Measurement contact = air;
  contact.forces << T(2.5), T(2.5), T(22), T(22);
  typename Ctl<T>::Command before;
  for (int k = 0; k < 9; ++k) before = cmd = ctl.update(contact);
  f = std::get_if<SafeState<T>>(&ctl.phase_state());
  REQUIRE(f != nullptr);
  CHECK(f->landing);
  CHECK_FALSE(f->down);
  cmd = ctl.update(contact);  // 10th tick: down, the CoP is valid: the double-support hold
  f = std::get_if<SafeState<T>>(&ctl.phase_state());
  REQUIRE(f != nullptr);
  CHECK_FALSE(f->landing);
  CHECK(f->down);
  // Bumpless: the first tick of the hold repeats the last landing torque (blend offset).
  CHECK((cmd.tau - before.tau).cwiseAbs().maxCoeff() <= T(1e-6) * (T(1) + before.tau.cwiseAbs().maxCoeff()));
  // Law (26) now acts: a generalized force, and the reference starts at the measured CoP
  // (hand calculation: (44 N * x_f - 5 N * x_f) / 49 N with both foot CoPs at the ankles)
  // and ramps to the midpoint.
  const double x_f = double(c.robot.chain.half_stance);
  CHECK(double(f->ramp.start) == doctest::Approx((44.0 - 5.0) * x_f / 49.0).epsilon(1e-5));
  CHECK(double(f->ramp.target) == 0.0);
  CHECK(cmd.tau_phi != T(0));
  CHECK(ctl.internal_state_finite());
}

TEST_CASE_TEMPLATE("safe state entered in double support: the balance hold keeps the integral while the CoP is lost",
                   T, float, double) {
  typename Ctl<T>::Config c;
  Ctl<T> ctl(c);
  poise_examples::ScriptedPlant<T> plant(c);
  typename Ctl<T>::Command cmd;
  typename Ctl<T>::Measurement m;
  for (int k = 0; k < 1500; ++k) cmd = ctl.update(m = plant.measure(cmd));  // in the first shift
  REQUIRE(cmd.phase == Phase::shift_to_left);
  // Every cell NaN: the monitor holds, then loses the sensors; sensor_lost latches safe.
  typename Ctl<T>::Measurement lost = m;
  lost.forces.setConstant(std::numeric_limits<T>::quiet_NaN());
  int k = 0;
  for (; k < 5000 && cmd.phase != Phase::safe; ++k) cmd = ctl.update(lost);
  REQUIRE(cmd.phase == Phase::safe);
  cmd = ctl.update(lost);
  const auto* f = std::get_if<SafeState<T>>(&ctl.phase_state());
  REQUIRE(f != nullptr);
  CHECK_FALSE(f->landing);
  // No valid CoP: the reference stays where it starts (the present lean is held).
  CHECK(f->ramp.start == f->ramp.target);
  const T integral = ctl.double_support_law().integral_torque();
  for (int j = 0; j < 2000; ++j) cmd = ctl.update(lost);
  CHECK(ctl.double_support_law().integral_torque() == integral);  // frozen
  CHECK(cmd.phase == Phase::safe);
  CHECK(poise::all_finite(cmd.tau));
  CHECK(ctl.internal_state_finite());
}
