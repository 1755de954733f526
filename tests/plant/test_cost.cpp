// SPDX-License-Identifier: MIT
// Measured cost of one 1 ms step (reported, not asserted).

#include "test_support.hpp"

#include <poise_sim/scenario.hpp>

#include <doctest/doctest.h>

#include <chrono>
#include <ctime>
#include <string>

TEST_CASE("cost per 1 ms step (reported)") {
  auto robot = plant_test::make(poise_sim::RobotParams());
  REQUIRE(robot);
  const std::array<double, 4> theta0 = robot->initial_theta();
  const poise_sim::PdGains k;
  const int steps = 5000;
  const poise_sim::Sensors* s = &robot->sensors();
  const auto start = std::chrono::steady_clock::now();
  const std::clock_t cpu_start = std::clock();
  for (int n = 0; n < steps; ++n) {
    std::array<double, 4> tau{};
    for (std::size_t i = 0; i < 4; ++i) {
      tau[i] = k.kp[i] * (theta0[i] - s->theta[i]) - k.kd[i] * s->theta_dot[i];
    }
    s = &robot->step(tau);
  }
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  const double cpu_seconds = static_cast<double>(std::clock() - cpu_start) / CLOCKS_PER_SEC;
  CHECK_FALSE(robot->fallen());
  MESSAGE(std::string(poise_sim::engine_name(robot->engine())) << " plant, " << robot->config().dt << " s steps: "
                               << seconds / steps * 1e6 << " us per step wall clock, "
                               << cpu_seconds / steps * 1e6 << " us CPU ("
                               << robot->config().dt * steps / cpu_seconds << "x real time)");
}
