// SPDX-License-Identifier: MIT
// Statics of the resting robot held by a joint PD: corner forces, the CoP, the
// friction forces and each foot's moment balance, on flat ground and on slopes.

#include "test_support.hpp"

#include <poise_sim/scenario.hpp>

#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>

using poise_sim::RobotParams;
using poise_sim::Sensors;

namespace {

struct StaticSample {
  double force_sum = 0.0;
  double lateral_sum = 0.0;
  double cop = 0.0;          // from the true corner positions
  double cop_nominal = 0.0;  // from the nominal corners -+(x_f +- l_f)
  double zmp = 0.0;          // CoM projected along gravity onto the ground
  double com_x = 0.0;
  double com_y = 0.0;
  std::array<double, 4> force{};
  std::array<double, 4> tau{};
};

// Hold for `settle` seconds under a PD plus constant bias torques, return the last sample.
StaticSample settle(double alpha, double seconds, const std::array<double, 4>& bias) {
  const RobotParams params;
  poise_sim::SimConfig cfg;
  cfg.initial_slope = alpha;
  auto robot = plant_test::make(params, cfg);
  REQUIRE(robot);
  const std::array<double, 4> theta0 = robot->initial_theta();
  const poise_sim::PdGains k;
  const Sensors* s = &robot->sensors();
  const auto steps = static_cast<int>(std::lround(seconds / cfg.dt));
  for (int n = 0; n < steps; ++n) {
    std::array<double, 4> tau{};
    for (std::size_t i = 0; i < 4; ++i) {
      tau[i] = k.kp[i] * (theta0[i] - s->theta[i]) - k.kd[i] * s->theta_dot[i] + bias[i];
    }
    s = &robot->step(tau);
  }
  REQUIRE_FALSE(robot->fallen());
  StaticSample out;
  const double xf = params.half_stance;
  const double lf = params.half_foot_width;
  out.force_sum = plant_test::force_sum(*s);
  out.lateral_sum = s->truth.foot_lateral_force[0] + s->truth.foot_lateral_force[1];
  out.cop = plant_test::cop(*s, plant_test::corner_x(*s, lf));
  out.cop_nominal = plant_test::cop(*s, {-(xf + lf), -(xf - lf), xf - lf, xf + lf});
  // Statics: the ZMP is where the line through the CoM along gravity (-sin a, -cos a)
  // meets the ground y = 0:  x_ZMP = x_G - y_G tan(alpha).
  out.com_x = s->truth.com_x;
  out.com_y = s->truth.com_y;
  out.zmp = s->truth.com_x - s->truth.com_y * std::tan(alpha);
  out.force = s->force;
  out.tau = s->tau;
  return out;
}

}  // namespace

TEST_CASE("resting robot: corner forces carry the weight and the CoP is the ZMP") {
  const RobotParams params;
  const double weight = params.total_mass() * plant_test::kG;
  for (const double alpha : {0.0, 0.2, 0.3}) {
    CAPTURE(alpha);
    const StaticSample r = settle(alpha, 3.0, {0, 0, 0, 0});
    const double expected = weight * std::cos(alpha);
    const double rel = (r.force_sum - expected) / expected;
    CHECK(std::fabs(rel) < 0.005);
    // Friction carries the downhill weight component: ground on robot +m g sin(alpha) along x.
    CHECK(std::fabs(r.lateral_sum - weight * std::sin(alpha)) < 0.005 * weight);
    CHECK(std::fabs(r.cop - r.zmp) < 1e-3);
    CHECK(std::fabs(r.cop_nominal - r.zmp) < 1e-3);
    // Contact forces are never negative; at 0.3 rad the PD posture leaves the uphill
    // foot's outer corner nearly unloaded (0.4 N in Box2D, 0.1 N in MuJoCo), below that
    // every corner carries > 1 N.
    for (double f : r.force) CHECK(f >= 0.0);
    if (alpha <= 0.2) {
      for (double f : r.force) CHECK(f > 1.0);
    }
    MESSAGE("alpha " << alpha << ": force sum error " << rel * 100 << " %, CoP " << r.cop * 1e3
                     << " mm, ZMP from CoM " << r.zmp * 1e3 << " mm (CoP - ZMP "
                     << (r.cop - r.zmp) * 1e3 << " mm), lateral "
                     << r.lateral_sum << " N vs " << weight * std::sin(alpha) << " N");
  }
}

TEST_CASE("foot moment balance: F_O - F_I = tau_A / l_f (ankle torque sign under load)") {
  // Extra ankle torques: tau_RA = +0.2 N m (right leg pushed inward, the foot's outer edge
  // pressed), tau_LA = -0.15 N m (left leg pushed outward, the left foot's inner edge pressed).
  const RobotParams params;
  const double lf = params.half_foot_width;
  const double mf = params.effective_foot_mass();
  const double hf = params.foot_height;
  for (const double alpha : {0.0, 0.3}) {
    CAPTURE(alpha);
    const StaticSample r = settle(alpha, 3.0, {0.2, 0.0, 0.0, -0.15});
    // Moment of each foot about its ankle (massless foot plus the foot's own weight, whose
    // CoM is h_f / 2 above the ankle: m_f g sin(alpha) h_f / 2).
    const double foot_w = mf * plant_test::kG * std::sin(alpha) * hf / 2;
    const double right = r.force[0] - r.force[1];  // F_RO - F_RI
    const double left = r.force[3] - r.force[2];   // F_LO - F_LI
    CHECK(right == doctest::Approx((r.tau[0] + foot_w) / lf).epsilon(0.01));
    CHECK(left == doctest::Approx((r.tau[3] - foot_w) / lf).epsilon(0.01));
    CHECK(right > 0.0);  // tau_RA > 0 loads RO
    CHECK(left < 0.0);   // tau_LA < 0 loads LI
    MESSAGE("alpha " << alpha << ": F_RO - F_RI = " << right << " N vs "
                     << (r.tau[0] + foot_w) / lf << " N; F_LO - F_LI = " << left << " N vs "
                     << (r.tau[3] - foot_w) / lf << " N");
  }
}

TEST_CASE("a robot dropped onto its feet settles: the weight on the soles, the CoP at the ZMP") {
  const RobotParams params;
  const double weight = params.total_mass() * plant_test::kG;
  for (const double alpha : {0.0, 0.2}) {
    CAPTURE(alpha);
    poise_sim::SimConfig cfg;
    cfg.initial_slope = alpha;
    cfg.initial_lift = 0.01;  // [m] soles 10 mm above the ground at t = 0
    auto robot = plant_test::make(params, cfg);
    REQUIRE(robot);
    const std::array<double, 4> theta0 = robot->initial_theta();
    const poise_sim::PdGains k;
    const Sensors* s = &robot->sensors();
    CHECK(plant_test::force_sum(*s) == 0.0);
    double peak = 0.0;
    for (int n = 0; n < 3000; ++n) {
      std::array<double, 4> tau{};
      for (std::size_t i = 0; i < 4; ++i) tau[i] = k.kp[i] * (theta0[i] - s->theta[i]) - k.kd[i] * s->theta_dot[i];
      s = &robot->step(tau);
      peak = std::max(peak, plant_test::force_sum(*s));
    }
    REQUIRE_FALSE(robot->fallen());
    // The landing's impact exceeds the weight; 3 s later the soles carry W cos(alpha) again.
    CHECK(peak > weight);
    const double expected = weight * std::cos(alpha);
    CHECK(std::fabs(plant_test::force_sum(*s) - expected) < 0.005 * expected);
    const double zmp = s->truth.com_x - s->truth.com_y * std::tan(alpha);
    CHECK(std::fabs(plant_test::cop(*s, plant_test::corner_x(*s, params.half_foot_width)) - zmp) < 1e-3);
    // Both feet down and flat: the ankles at the ground within a contact's compression.
    for (std::size_t f = 0; f < 2; ++f) {
      CHECK(std::fabs(s->truth.ankle_y[f]) < 2e-4);
      CHECK(std::fabs(s->truth.foot_angle[f]) < 2e-3);
      CHECK(s->truth.contact_points[f] == 2);
    }
    MESSAGE("alpha " << alpha << ": landing peak " << peak << " N (weight " << weight << " N), ankles at y "
                     << s->truth.ankle_y[0] * 1e3 << " / " << s->truth.ankle_y[1] * 1e3 << " mm");
  }
}
