// SPDX-License-Identifier: MIT
// Box2D only: its five bodies are joined where the chain says (Box2D's joints are soft
// constraints between free bodies, so the legs' and the body link's hip points are read
// separately), and the throwing constructor. The engine-generic plant tests: tests/plant.

#include <poise_sim/box2d_robot.hpp>

#include <box2d/box2d.h>
#include <doctest/doctest.h>

#include <poise/model/closed_chain.hpp>

#include <array>
#include <cmath>
#include <stdexcept>

using poise_sim::Box2DRobot;
using poise_sim::RobotParams;
using poise_sim::SimConfig;

TEST_CASE("Box2D build pose: the legs and the body link meet at the hips of eq. (31)") {
  const RobotParams params;
  const poise::ClosedChain<double> chain(params.to_closed_chain_params());
  for (const double phi0 : {0.0, 0.3}) {
    CAPTURE(phi0);
    SimConfig cfg;
    cfg.phi0 = phi0;
    auto robot = Box2DRobot::create(params, cfg);
    REQUIRE(robot);
    const poise::ChainHips<double> hips = chain.hips(chain.inverse(phi0).theta);
    const double S = cfg.box2d.scale;
    const double L = params.leg_length;
    const double lB = params.half_hip_width;
    auto world = [&](Box2DRobot::Part part, double x, double y) {
      const b2Vec2 p = robot->body(part)->GetWorldPoint(
          b2Vec2(static_cast<float>(x * S), static_cast<float>(y * S)));
      return std::array<double, 2>{p.x / S, p.y / S};
    };
    const auto rh_leg = world(Box2DRobot::Part::right_leg, 0.0, L);
    const auto lh_leg = world(Box2DRobot::Part::left_leg, 0.0, L);
    const auto rh_body = world(Box2DRobot::Part::body, -lB, 0.0);
    const auto lh_body = world(Box2DRobot::Part::body, lB, 0.0);
    const double tol = 1e-4;  // 0.1 mm (float bodies in centimetres)
    for (int k = 0; k < 2; ++k) {
      const auto ku = static_cast<std::size_t>(k);
      CHECK(std::fabs(rh_leg[ku] - hips.right(k)) < tol);
      CHECK(std::fabs(rh_body[ku] - hips.right(k)) < tol);
      CHECK(std::fabs(lh_leg[ku] - hips.left(k)) < tol);
      CHECK(std::fabs(lh_body[ku] - hips.left(k)) < tol);
    }
  }
}

TEST_CASE("Box2D: the constructor throws where create() reports") {
  SimConfig cfg;
  cfg.dt = 0.0;
  CHECK_THROWS_AS(Box2DRobot(RobotParams(), cfg), std::invalid_argument);
  std::string error;
  CHECK_FALSE(Box2DRobot::create(RobotParams(), cfg, &error));
  CHECK(error.find("dt") != std::string::npos);
}
