// SPDX-License-Identifier: MIT
// Build pose: the plant's bodies sit in the closed-chain posture ClosedChain::inverse(phi0).

#include "test_support.hpp"

#include <doctest/doctest.h>

#include <poise/model/closed_chain.hpp>

#include <stdexcept>

using poise_sim::RobotParams;
using poise_sim::SimConfig;

TEST_CASE("build pose is the closed-chain posture of phi0") {
  const RobotParams params;
  const poise::ClosedChain<double> chain(params.to_closed_chain_params());
  for (const double phi0 : {0.0, 0.3}) {
    CAPTURE(phi0);
    SimConfig cfg;
    cfg.phi0 = phi0;
    std::string error;
    auto robot = plant_test::make(params, cfg, &error);
    REQUIRE_MESSAGE(robot, error);
    const poise_sim::Sensors& s = robot->sensors();
    const poise::ChainPosture<double> ref = chain.inverse(phi0);
    REQUIRE(poise::is_ok(ref.status));

    // Joint angles read back through the engine's joints and the angle mapping.
    for (int i = 0; i < 4; ++i) {
      CAPTURE(i);
      CHECK(std::fabs(s.theta[static_cast<std::size_t>(i)] - ref.theta(i)) < 1e-5);
      CHECK(robot->initial_theta()[static_cast<std::size_t>(i)] == doctest::Approx(ref.theta(i)));
    }
    CHECK(std::fabs(plant_test::closure_residual(s.theta)) < 1e-5);
    CHECK(std::fabs((s.theta[0] - s.theta[3]) / 2 - phi0) < 1e-5);
    if (phi0 == 0.0) CHECK(std::fabs((s.theta[0] - s.theta[3]) / 2) < 1e-6);

    // The soles rest on the ground, both feet at one height: Box2D's ground sits at the rest
    // gap, MuJoCo's soft contacts are compressed by the settled weight (examples/mujoco/
    // README.md, "The model"), by at most a tenth of a millimetre. Every height below is
    // taken from the soles.
    const double sink = 0.5 * (s.truth.ankle_y[0] + s.truth.ankle_y[1]);
    CHECK(std::fabs(sink) < 1e-4);
    CHECK(std::fabs(s.truth.ankle_y[0] - s.truth.ankle_y[1]) < 1e-9);
    // Hips where eq. (31) puts them: the body link's CoM -+ l_B along its tilt.
    const double lB = params.half_hip_width;
    const poise::ChainHips<double> hips = chain.hips(ref.theta);
    const double c = std::cos(s.truth.body_tilt);
    const double sn = std::sin(s.truth.body_tilt);
    const double tol = 1e-6;
    CHECK(std::fabs(s.truth.hip_mid_x - lB * c - hips.right(0)) < tol);
    CHECK(std::fabs(s.truth.hip_mid_y - sink - lB * sn - hips.right(1)) < tol);
    CHECK(std::fabs(s.truth.hip_mid_x + lB * c - hips.left(0)) < tol);
    CHECK(std::fabs(s.truth.hip_mid_y - sink + lB * sn - hips.left(1)) < tol);
    // Feet flat at the ankles +-x_f.
    CHECK(s.truth.ankle_x[0] == doctest::Approx(-params.half_stance));
    CHECK(s.truth.ankle_x[1] == doctest::Approx(params.half_stance));
    CHECK(std::fabs(s.truth.foot_angle[0]) < 1e-9);
    CHECK(std::fabs(s.truth.foot_angle[1]) < 1e-9);
    // Ground-truth CoM equals poise's CoG (feet at the ankles there, here h_f / 2 higher).
    const Eigen::Vector2d cog = chain.cog(ref.theta);
    const double foot_lift = params.foot_height / 2 * 2 * params.effective_foot_mass() / params.total_mass();
    CHECK(std::fabs(s.truth.com_x - cog(0)) < 1e-6);
    CHECK(std::fabs(s.truth.com_y - sink - (cog(1) + foot_lift)) < 1e-6);
    CHECK_FALSE(robot->fallen());
  }
}

TEST_CASE("invalid parameters are reported, not thrown") {
  RobotParams bad;
  bad.leg_mass = -1.0;
  bad.torque_limit = 0.0;
  std::string error;
  CHECK_FALSE(plant_test::make(bad, SimConfig(), &error));
  CHECK(error.find("leg_mass") != std::string::npos);
  CHECK(error.find("torque_limit") != std::string::npos);

  // A stance wider than the hips: no closed-chain posture for |x_f sin(phi0)| > l_B.
  RobotParams wide;
  wide.half_stance = 0.2;
  SimConfig cfg;
  cfg.phi0 = 0.5;
  error.clear();
  CHECK_FALSE(plant_test::make(wide, cfg, &error));
  CHECK(error.find("phi0") != std::string::npos);
  cfg.phi0 = 0.0;
  CHECK(plant_test::make(wide, cfg));

  cfg = SimConfig();
  cfg.dt = 0.0;
  error.clear();
  CHECK_FALSE(plant_test::make(RobotParams(), cfg, &error));
  CHECK(error.find("dt") != std::string::npos);

  auto robot = plant_test::make(RobotParams());
  REQUIRE(robot);
  CHECK(robot->set_slope(0.1));
  CHECK_FALSE(robot->set_slope(std::nan("")));
  CHECK_FALSE(robot->set_slope(2.0));
  CHECK(robot->slope() == 0.1);
  robot->apply_impulse(std::nan(""));
  CHECK(std::isfinite(robot->step({0, 0, 0, 0}).truth.com_vx));
}

TEST_CASE("closed-chain parameters follow the robot model") {
  RobotParams p;
  p.mass_scale = 1.2;
  const auto cc = p.to_closed_chain_params();
  CHECK(cc.body_mass == doctest::Approx(3.0));
  CHECK(cc.leg_mass == doctest::Approx(1.5));
  CHECK(cc.foot_mass == doctest::Approx(0.096));
  const auto nominal = p.to_closed_chain_params(false);
  CHECK(nominal.body_mass == doctest::Approx(2.5));
  CHECK(cc.half_stance == doctest::Approx(0.07));
  CHECK(cc.half_hip_width == doctest::Approx(0.07));
  CHECK(cc.leg_length == doctest::Approx(0.20));
  CHECK(cc.leg_com == doctest::Approx(0.10));
  CHECK(cc.half_foot_width == doctest::Approx(0.02));
  CHECK(p.total_mass() == doctest::Approx(1.2 * (2.5 + 2.5 + 0.16)));
  CHECK(cc.validate().ok());
}
