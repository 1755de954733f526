// SPDX-License-Identifier: MIT
#pragma once
// Shared helpers of the plant tests (tests/plant). The same sources are built once per
// engine (CMake: poise_plant_tests_box2d, poise_plant_tests_mujoco) with POISE_TEST_ENGINE
// naming it; every test runs against the plant that make_plant builds in that engine.

#include <poise_sim/engines.hpp>
#include <poise_sim/plant.hpp>

#include <doctest/doctest.h>

#include <array>
#include <cmath>
#include <memory>
#include <string>

#ifndef POISE_TEST_ENGINE
#error "POISE_TEST_ENGINE must name the engine (box2d or mujoco)"
#endif

namespace plant_test {

constexpr double kPi = 3.14159265358979323846;
constexpr double kG = 9.81;

constexpr poise_sim::Engine kEngine = poise_sim::Engine::POISE_TEST_ENGINE;

/// The plant under test; nullptr (and `*error`) as make_plant.
inline std::unique_ptr<poise_sim::Plant> make(const poise_sim::RobotParams& params,
                                              const poise_sim::SimConfig& config = poise_sim::SimConfig(),
                                              std::string* error = nullptr) {
  return poise_sim::make_plant(kEngine, params, config, error);
}

/// Eq. (29) residual of a sensor reading [rad].
inline double closure_residual(const std::array<double, 4>& th) {
  return -th[0] + th[1] + th[2] - th[3] - kPi;
}

/// Corner x positions [m] (ground frame) from the true ankle positions, order RO RI LI LO.
inline std::array<double, 4> corner_x(const poise_sim::Sensors& s, double l_f) {
  const auto& a = s.truth.ankle_x;
  return {a[0] - l_f, a[0] + l_f, a[1] - l_f, a[1] + l_f};
}

inline double force_sum(const poise_sim::Sensors& s) {
  return s.force[0] + s.force[1] + s.force[2] + s.force[3];
}

/// CoP [m] of the four corner forces at the given corner positions.
inline double cop(const poise_sim::Sensors& s, const std::array<double, 4>& x) {
  double num = 0.0;
  for (std::size_t i = 0; i < 4; ++i) num += s.force[i] * x[i];
  return num / force_sum(s);
}

/// Length of the long PD holds [s]. Nearly all the cost is inside the (prebuilt, optimised)
/// engine library, so Debug builds run them at full length too (about 1 s CPU per hold).
constexpr double kLongHold = 60.0;

}  // namespace plant_test
