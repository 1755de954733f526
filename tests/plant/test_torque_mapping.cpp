// SPDX-License-Identifier: MIT
// Torque / angle mapping: tau_i > 0 makes theta_i increase, and sum tau_i thetadot_i is the
// mechanical power (rate of change of kinetic energy with gravity off).

#include "test_support.hpp"

#include <doctest/doctest.h>

#include <cmath>

using poise_sim::RobotParams;
using poise_sim::SimConfig;

namespace {
// Free-floating, weightless robot: with no ground, the chain foot-leg-body-leg-foot is open
// and its joint-space inertia is positive definite, so a torque on joint i alone gives
// thetaddot_i of the same sign from rest.
SimConfig weightless() {
  SimConfig cfg;
  cfg.with_ground = false;
  cfg.gravity = 0.0;
  return cfg;
}
}  // namespace

TEST_CASE("a positive torque on one joint increases that joint's angle") {
  const RobotParams params;
  for (int joint = 0; joint < 4; ++joint) {
    for (const double sign : {1.0, -1.0}) {
      CAPTURE(joint);
      CAPTURE(sign);
      auto robot = plant_test::make(params, weightless());
      REQUIRE(robot);
      const std::array<double, 4> theta0 = robot->sensors().theta;
      std::array<double, 4> tau{};
      tau[static_cast<std::size_t>(joint)] = sign * 0.01;  // [N m]
      for (int n = 0; n < 20; ++n) robot->step(tau);
      const poise_sim::Sensors& s = robot->sensors();
      const auto j = static_cast<std::size_t>(joint);
      CHECK(sign * (s.theta[j] - theta0[j]) > 1e-4);
      CHECK(sign * s.theta_dot[j] > 0.0);
      // Nothing else pushes the joints: the chain's energy is what the torque put in.
      CHECK(s.truth.kinetic_energy > 0.0);
    }
  }
}

TEST_CASE("torque power equals the rate of change of kinetic energy (gravity off)") {
  const RobotParams params;
  auto robot = plant_test::make(params, weightless());
  REQUIRE(robot);
  const double dt = robot->config().dt;
  double work = 0.0;
  double max_ke = 0.0;
  double max_power = 0.0;
  double max_rate_error = 0.0;
  double prev_ke = robot->sensors().truth.kinetic_energy;
  std::array<double, 4> prev_rate = robot->sensors().theta_dot;
  const double ke0 = robot->sensors().truth.kinetic_energy;
  // Torques that change sign, so energy goes in and comes back out.
  for (int n = 0; n < 400; ++n) {
    const double t = n * dt;
    const double w = 2.0 * plant_test::kPi * 4.0;
    const std::array<double, 4> tau = {0.010 * std::sin(w * t), -0.020 * std::cos(w * t),
                                       0.015 * std::sin(w * t + 1.0), -0.008 * std::sin(w * t)};
    const poise_sim::Sensors& s = robot->step(tau);
    double power = 0.0;  // sum tau_i thetadot_i over the step (mid-step joint rates)
    for (std::size_t i = 0; i < 4; ++i) power += tau[i] * 0.5 * (prev_rate[i] + s.theta_dot[i]);
    work += power * dt;
    const double ke_rate = (s.truth.kinetic_energy - prev_ke) / dt;
    max_power = std::max(max_power, std::fabs(power));
    max_rate_error = std::max(max_rate_error, std::fabs(ke_rate - power));
    prev_rate = s.theta_dot;
    prev_ke = s.truth.kinetic_energy;
    max_ke = std::max(max_ke, s.truth.kinetic_energy);
    if (n == 99 || n == 199 || n == 399) {
      const double dke = s.truth.kinetic_energy - ke0;
      CAPTURE(n);
      CAPTURE(work);
      CAPTURE(dke);
      CHECK(std::fabs(dke - work) < 0.03 * max_ke);
    }
  }
  CHECK(ke0 == doctest::Approx(0.0));
  // Instantaneous: dKE/dt against sum tau_i thetadot_i, step by step.
  CHECK(max_rate_error < 0.03 * max_power);
  MESSAGE("power check: work " << work << " J, kinetic energy "
                               << robot->sensors().truth.kinetic_energy << " J (peak " << max_ke
                               << " J); max |dKE/dt - sum tau thetadot| " << max_rate_error
                               << " W of peak power " << max_power << " W");
}

TEST_CASE("torques are clamped to the torque limit") {
  RobotParams params;
  params.torque_limit = 2.0;
  auto robot = plant_test::make(params, weightless());
  REQUIRE(robot);
  const poise_sim::Sensors& s = robot->step({5.0, -1.0, -7.0, std::nan("")});
  CHECK(s.tau[0] == 2.0);
  CHECK(s.tau[1] == -1.0);
  CHECK(s.tau[2] == -2.0);
  CHECK(s.tau[3] == 0.0);
  CHECK(s.saturated == 0b0101u);
}

TEST_CASE("a lateral impulse changes the momentum by exactly that impulse") {
  const RobotParams params;
  auto robot = plant_test::make(params, weightless());
  REQUIRE(robot);
  robot->apply_impulse(0.05);  // [N s]
  const poise_sim::Sensors& s = robot->step({0, 0, 0, 0});
  CHECK(params.total_mass() * s.truth.com_vx == doctest::Approx(0.05).epsilon(1e-4));
  CHECK(std::fabs(s.truth.com_vy) < 1e-6);
}
