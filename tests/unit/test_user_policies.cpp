// SPDX-License-Identifier: MIT
// A user's policies plugged into the stepping controller through the bundle, written only
// from the documentation (stepping_policies.hpp, guard_concepts.hpp, allocator_concepts.hpp):
// a shift guard that lifts off after a fixed time in the shift (whatever the CoP) and a
// null-space policy that pushes the hips against each other. Checked against independent
// numbers: the lift-off tick from the guard's own time limit, J^T tau = tau_phi (eq. 37)
// with J from ClosedChain, and the torque the squeeze adds against the projector of eq. (38)
// computed by hand. tests/headers/check_policy_messages.cmake checks the compile-time
// messages for broken policies.
#include <doctest/doctest.h>

#include <poise/runtime.hpp>

#include "../../examples/scripted_plant.hpp"

#include <cmath>

namespace {

/// Lifts off `after` seconds into a shift.
template <typename S>
struct TimedShiftGuard {
  struct Config {
    S after = S(1.2);  ///< [s]
    poise::ValidationReport validate() const noexcept {
      poise::ValidationReport r;
      r.require(poise::is_finite(after) && !(after < S(0)), "timed_shift.after", "must be finite and >= 0");
      return r;
    }
  };
  void reset() noexcept {}
  bool update(const poise::GuardInput<S>& in, const Config& c) noexcept {
    return !(in.phase_time < poise::Duration::threshold(c.after));
  }
};

/// p = (0, s, -s, 0): the hips press against each other by s [N m] (projected by eq. 38).
template <typename S>
struct SqueezeNullSpace {
  S squeeze = S(0.3);
  poise::NullSpaceResult<S> null_space_vector(const poise::NullSpaceInput<S>& /*in*/) const noexcept {
    poise::NullSpaceResult<S> r;
    r.p << S(0), squeeze, -squeeze, S(0);
    return r;
  }
  poise::ValidationReport validate() const noexcept {
    poise::ValidationReport r;
    r.require(poise::is_finite(squeeze), "squeeze", "must be finite");
    return r;
  }
};

template <typename S>
struct UserPolicies : poise::DefaultSteppingPolicies<S> {
  using ShiftGuard = TimedShiftGuard<S>;
  using NullSpace = SqueezeNullSpace<S>;
};

struct NotAGuard {};
struct GuardWithoutFirstContact {
  struct Config {
    poise::ValidationReport validate() const noexcept { return {}; }
  };
  void reset() noexcept {}
  bool update(const poise::GuardInput<double>&, const Config&) noexcept { return false; }
};

static_assert(poise::SteppingPoliciesCheck<UserPolicies<double>, double>::value, "");
static_assert(poise::SteppingPolicyMembersCheck<UserPolicies<float>, float>::value, "");
static_assert(poise::is_guard_v<TimedShiftGuard<double>, double>, "");
static_assert(!poise::is_guard_v<NotAGuard, double>, "");
static_assert(poise::is_guard_v<GuardWithoutFirstContact, double>, "");
static_assert(!poise::detail::guard_has_first_contact<GuardWithoutFirstContact>::value, "");

}  // namespace

TEST_CASE_TEMPLATE("user policies: a timed shift guard and a squeezing null space run the controller", T, float,
                   double) {
  using Controller = poise::LateralSteppingController<T, UserPolicies<T>>;
  typename Controller::Config config;
  config.phases.shift.after = T(1.2);
  config.double_support.split.squeeze = T(0.3);
  Controller controller(config);
  REQUIRE_MESSAGE(controller.valid(), controller.validation().to_string());

  poise::LateralSteppingConfig<T> plant_config;  // the same robot for the scripted plant
  plant_config.robot.chain = config.robot.chain;
  poise_examples::ScriptedPlant<T> plant(plant_config);
  const poise::ClosedChain<T> chain(config.robot.chain);
  poise::SteppingCommand<T> cmd;
  long lift_off_tick = -1, shift_tick = -1;
  double worst_virtual_work = 0.0;
  for (long tick = 1; tick <= 4000 && lift_off_tick < 0; ++tick) {
    const auto m = plant.measure(cmd, 0.001);
    cmd = controller.update(m);
    if (cmd.transition == poise::Transition::start_stepping) shift_tick = tick;
    if (cmd.transition == poise::Transition::cop_threshold) lift_off_tick = tick;
    if (poise::is_double_support(cmd.phase) && cmd.transition == poise::Transition::none &&
        !poise::has(cmd.status, poise::Status::torque_saturated)) {
      // Eq. (37), independently: J^T tau = tau_phi with J from the closed chain. The blend
      // of a switch adds an offset only on switching ticks and the 0.2 s after them.
      if (tick > shift_tick + 250 && shift_tick > 0) {
        const double jt = double(chain.jacobian(m.theta).j.dot(cmd.tau));
        worst_virtual_work = std::fmax(worst_virtual_work, std::abs(jt - double(cmd.tau_phi)));
      }
    }
  }
  // start_time 1 s, then the user's guard: 1.2 s in the shift, whatever the CoP.
  CHECK(shift_tick == 1000);
  CHECK(lift_off_tick == 1000 + 1200);
  CHECK(controller.phase_machine().phase() == poise::Phase::single_left);
  MESSAGE("worst |J^T tau - tau_phi| in the shift: ", worst_virtual_work, " N m");
  CHECK(worst_virtual_work < (sizeof(T) == sizeof(float) ? 1e-4 : 1e-9));
}

TEST_CASE("user policies: the squeeze reaches the hips through the null space") {
  // The same tick with squeeze 0 and 0.3: the difference of the torques is the projected p,
  // (I - G J^T) p with G = J / (J^T J) (MinimumNormInverse, eq. 38), computed here by hand.
  using Controller = poise::LateralSteppingController<double, UserPolicies<double>>;
  typename Controller::Config with, without;
  with.double_support.split.squeeze = 0.3;
  without.double_support.split.squeeze = 0.0;
  with.double_support.feedforward = without.double_support.feedforward = false;
  Controller a(with), b(without);
  poise::LateralSteppingConfig<double> plant_config;
  poise_examples::ScriptedPlant<double> plant(plant_config);
  poise::SteppingCommand<double> ca, cb;
  poise::LateralSteppingController<double>::Measurement m;
  for (int tick = 0; tick < 600; ++tick) {  // balance, no switch after the first tick
    m = plant.measure(cb, 0.001);
    ca = a.update(m);
    cb = b.update(m);
  }
  REQUIRE(ca.phase == poise::Phase::balance);
  const Eigen::Vector4d j = poise::ClosedChain<double>(with.robot.chain).jacobian(m.theta).j;
  const Eigen::Vector4d g = j / j.squaredNorm();
  Eigen::Vector4d p;
  p << 0.0, 0.3, -0.3, 0.0;
  const Eigen::Vector4d projected = p - g * j.dot(p);
  // Law (26) sees the same measurements, so tau_phi is the same in both.
  CHECK(ca.tau_phi == doctest::Approx(cb.tau_phi).epsilon(1e-12));
  for (int i = 0; i < 4; ++i) {
    CAPTURE(i);
    CHECK((ca.tau - cb.tau)(i) == doctest::Approx(projected(i)).epsilon(1e-9).scale(1.0));
  }
}
