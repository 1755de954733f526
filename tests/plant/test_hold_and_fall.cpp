// SPDX-License-Identifier: MIT
// Zero torques: the closed four-bar falls sideways. Joint PD: holds on 0, 0.2, 0.3 rad slopes
// with the feet stuck.

#include "test_support.hpp"

#include <poise_sim/scenario.hpp>

#include <doctest/doctest.h>

#include <cmath>
#include <vector>

using poise_sim::RobotParams;
using poise_sim::SimConfig;
using poise_sim::SlopeSchedule;

TEST_CASE("with zero torques the four-bar falls sideways within about 3 s") {
  struct Case {
    double alpha;
    double phi0;
    double limit;  // [s]
  };
  // The exact symmetric pose on flat ground is an unstable equilibrium: only Box2D's float
  // rounding starts that fall (2.6 s measured), hence the looser bound there; MuJoCo's
  // double-precision, mirror-symmetric model has no such rounding to start it, so that case
  // is Box2D's only.
  std::vector<Case> cases = {{0.0, 0.01, 3.0}, {0.2, 0.0, 3.0}, {-0.3, 0.0, 3.0}};
  if (plant_test::kEngine == poise_sim::Engine::box2d) cases.push_back({0.0, 0.0, 3.5});
  for (const Case& c : cases) {
    CAPTURE(c.alpha);
    CAPTURE(c.phi0);
    SimConfig cfg;
    cfg.initial_slope = c.alpha;
    cfg.phi0 = c.phi0;
    auto robot = plant_test::make(RobotParams(), cfg);
    REQUIRE(robot);
    while (!robot->fallen() && robot->time() < 5.0) robot->step({0, 0, 0, 0});
    CHECK(robot->fallen());
    CHECK(robot->fall_time() > 0.0);
    CHECK(robot->fall_time() < c.limit);
    const poise_sim::Sensors& s = robot->sensors();
    MESSAGE("alpha " << c.alpha << ", phi0 " << c.phi0 << ": fell at " << robot->fall_time()
                     << " s, reason bits " << robot->fall_reason() << ", phi "
                     << (s.theta[0] - s.theta[3]) / 2 << " rad, CoM x " << s.truth.com_x << " m");
    // Downhill: toward -x on a positive slope, +x on a negative one; toward +phi0 on flat.
    if (c.alpha > 0.0) CHECK(s.truth.com_x < 0.0);
    if (c.alpha < 0.0) CHECK(s.truth.com_x > 0.0);
    if (c.alpha == 0.0 && c.phi0 > 0.0) CHECK(s.truth.com_x > 0.0);
    // phi (eq. 25) is positive when the CoM moves toward +x.
    CHECK((s.theta[0] - s.theta[3]) * s.truth.com_x > 0.0);
  }
}

TEST_CASE("joint PD holds the robot on 0, 0.2 and 0.3 rad slopes") {
  const double duration = plant_test::kLongHold;
  const RobotParams params;
  for (const double alpha : {0.0, 0.2, 0.3}) {
    CAPTURE(alpha);
    const poise_sim::PdHoldSummary r =
        poise_sim::run_pd_hold(params, SlopeSchedule::constant(alpha), duration);
    REQUIRE(r.error.empty());
    CHECK_FALSE(r.fell);
    CHECK(r.simulated_time == doctest::Approx(duration));
    // The feet do not creep: no more than 0.5 mm in 60 s, also where friction carries the
    // downhill weight (MuJoCo's soft friction needs its noslip pass for this,
    // examples/mujoco/README.md; Box2D's contacts stick).
    CHECK(r.max_foot_slip < 0.5e-3);
    // The residual of eq. (29) from the joint encoders is the angle between the two feet:
    // a foot may tilt inside Box2D's slop band (0.05 mm over 4 cm, 1.25 mrad) or, in
    // MuJoCo, on its soft contacts' unequal compression.
    CHECK(std::fabs(plant_test::closure_residual(r.final_theta)) < 2e-3);
    MESSAGE("alpha " << alpha << ", " << duration << " s: fell " << r.fell << ", max foot slip "
                     << r.max_foot_slip * 1e3 << " mm, final phi "
                     << (r.final_theta[0] - r.final_theta[3]) / 2 << " rad, "
                     << r.wall_seconds_per_step * 1e6 << " us/step");
  }
}

TEST_CASE("joint PD follows a slope schedule 0 -> 0.3 -> -0.2 rad") {
  std::string error;
  const auto slope = SlopeSchedule::parse("0:0, 1:0.3, 4:0.3, 6:-0.2", &error);
  REQUIRE_MESSAGE(slope, error);
  double max_alpha_seen = 0.0;
  poise_sim::PdHoldOptions options;
  options.on_step = [&](poise_sim::Plant& robot, const poise_sim::Sensors& s) {
    max_alpha_seen = std::max(max_alpha_seen, s.truth.slope);
    CHECK(robot.slope() == s.truth.slope);
  };
  const poise_sim::PdHoldSummary r = poise_sim::run_pd_hold(RobotParams(), *slope, 8.0, options);
  REQUIRE(r.error.empty());
  CHECK_FALSE(r.fell);
  CHECK(r.max_foot_slip < 1e-3);
  CHECK(max_alpha_seen == doctest::Approx(0.3));
}

TEST_CASE("a strong lateral push topples the PD-held robot, a small one does not") {
  for (const double impulse : {0.05, 8.0}) {
    CAPTURE(impulse);
    poise_sim::PdHoldOptions options;
    bool pushed = false;
    options.on_step = [&](poise_sim::Plant& robot, const poise_sim::Sensors& s) {
      if (!pushed && s.time >= 0.5) {
        robot.apply_impulse(impulse);
        pushed = true;
      }
    };
    const poise_sim::PdHoldSummary r =
        poise_sim::run_pd_hold(RobotParams(), SlopeSchedule(), 3.0, options);
    REQUIRE(r.error.empty());
    CHECK(pushed);
    if (impulse < 1.0) {
      CHECK_FALSE(r.fell);
    } else {
      CHECK(r.fell);
    }
  }
}
