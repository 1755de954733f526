// SPDX-License-Identifier: MIT
// The landing friction limit (friction_limited_hip_torque, landing_protection.hpp) against a
// hand calculation of the leg's moment balance about its hip (sideways_force_model.hpp).
//
// Leg tilted by theta_A = atan(3/4) (sin 0.6, cos 0.8), L = 0.2 m: the gain of H on the
// leg's torques is 1 / (L cos theta_A) = 6.25 N/(N m) (right; -6.25 left) and a load V adds
// V tan(theta_A) = 0.75 V to H (right; -0.75 V left). The leg weight and foot weight terms
// do not depend on V or tau and cancel against the air reference.
#include <doctest/doctest.h>

#include <poise/control/landing_protection.hpp>
#include <poise/control/stepping_settings.hpp>

#include <Eigen/Core>

#include <cmath>

namespace {

template <typename T>
using Vec4 = Eigen::Matrix<T, 4, 1>;

template <typename T>
poise::SidewaysForceModel<T> model() {
  poise::SidewaysForceModel<T> m;
  m.leg_length = T(0.2);
  m.leg_com = T(0.1);
  m.leg_weight = T(1.25 * 9.81);
  m.foot_weight = T(0.08 * 9.81);
  return m;
}

template <typename T>
Vec4<T> tilted() {
  const T a = T(std::atan2(3.0, 4.0));
  Vec4<T> theta;
  theta << a, T(1.2), T(1.9), a;  // RA, RH, LH, LA (only the ankles enter H)
  return theta;
}

template <typename T>
T tol() {
  return sizeof(T) == sizeof(float) ? T(2e-5) : T(1e-12);
}

}  // namespace

TEST_CASE_TEMPLATE("landing friction: a push beyond the cone is cut to its edge (hand values)", T, float, double) {
  using poise::friction_limited_hip_torque;
  const auto m = model<T>();
  const Vec4<T> theta = tilted<T>();
  Vec4<T> air, tau;
  air << T(0), T(0.5), T(0.5), T(0);
  tau << T(0), T(0.6), T(0.6), T(0);  // each hip 0.1 N m past its air torque
  bool limited = false;
  SUBCASE("right foot, V = 2 N, ratio 0.5") {
    // H = 6.25 * 0.1 + 0.75 * 2 = 2.125 N > 0.5 * 2 = 1 N: tau_RH = 0.6 + (1 - 2.125) / 6.25 = 0.42.
    const T h = friction_limited_hip_torque(m, theta, 0, tau, air, T(2), T(0.5), &limited);
    CHECK(limited);
    CHECK(std::abs(h - T(0.42)) < tol<T>());
  }
  SUBCASE("left foot, V = 2 N, ratio 0.5 (mirror: H = -2.125 N cut to -1 N)") {
    const T h = friction_limited_hip_torque(m, theta, 1, tau, air, T(2), T(0.5), &limited);
    CHECK(limited);
    CHECK(std::abs(h - T(0.42)) < tol<T>());
  }
  SUBCASE("right foot, ratio 1.2: H = 2.125 N is inside 2.4 N, the torque is kept") {
    const T h = friction_limited_hip_torque(m, theta, 0, tau, air, T(2), T(1.2), &limited);
    CHECK_FALSE(limited);
    CHECK(h == tau(poise::right_hip));
  }
  SUBCASE("a pull inward is cut too: tau_RH 0.1 N m below the air torque, V = 1 N") {
    // H = -0.625 + 0.75 = 0.125 N: inside 0.5 N, kept. With V = 0.1 N: H = -0.625 + 0.075 =
    // -0.55 N < -0.05 N: tau_RH = 0.4 + (-0.05 + 0.55) / 6.25 = 0.48.
    Vec4<T> pull = air;
    pull(poise::right_hip) = T(0.4);
    CHECK(friction_limited_hip_torque(m, theta, 0, pull, air, T(1), T(0.5), &limited) == T(0.4));
    CHECK_FALSE(limited);
    const T h = friction_limited_hip_torque(m, theta, 0, pull, air, T(0.1), T(0.5), &limited);
    CHECK(limited);
    CHECK(std::abs(h - T(0.48)) < tol<T>());
  }
}

TEST_CASE_TEMPLATE("landing friction: an unloaded foot keeps the leg's air torque sum", T, float, double) {
  // V = 0: the cone is a point, H = 0, so tau_A + tau_H returns to its air value (the ankle
  // torque is kept, the hip takes the difference): 0.02 + 0.48 = 0 + 0.5.
  const auto m = model<T>();
  const Vec4<T> theta = tilted<T>();
  Vec4<T> air, tau;
  air << T(0), T(0.5), T(0.5), T(0);
  tau << T(0.02), T(0.6), T(0.6), T(0.02);
  bool limited = false;
  const T hr = poise::friction_limited_hip_torque(m, theta, 0, tau, air, T(0), T(0.5), &limited);
  CHECK(limited);
  CHECK(std::abs(hr - T(0.48)) < tol<T>());
  const T hl = poise::friction_limited_hip_torque(m, theta, 1, tau, air, T(-3), T(0.5), &limited);  // a negative reading is no load
  CHECK(limited);
  CHECK(std::abs(hl - T(0.48)) < tol<T>());
}

TEST_CASE("landing friction: the result puts the model's H change on the cone's edge") {
  // Cross-check with SidewaysForceModel::force: H(tau_out, V) - H(tau_air, 0) = ratio * V.
  const auto m = model<double>();
  const Vec4<double> theta = tilted<double>();
  Vec4<double> air, tau;
  air << 0.01, 0.5, 0.45, -0.01;
  // By hand (gains +-6.25, V tan = +-2.25 at V = 3 N): right 6.25 (0.02 + 0.4) + 2.25 = 4.875,
  // left -6.25 (0.03 + 0.45) - 2.25 = -5.25; both beyond ratio V = 1.2 N, so both are limited.
  tau << 0.03, 0.9, 0.9, 0.02;
  for (int foot = 0; foot < 2; ++foot) {
    const double v = 3.0, ratio = 0.4;
    Vec4<double> out = tau;
    const int hip = foot == 0 ? poise::right_hip : poise::left_hip;
    bool limited = false;
    out(hip) = poise::friction_limited_hip_torque(m, theta, foot, tau, air, v, ratio, &limited);
    CHECK(limited);
    Eigen::Vector2d load = Eigen::Vector2d::Zero();
    load(foot) = v;
    const double dh = m.force(theta, out, load)(foot) - m.force(theta, air, Eigen::Vector2d::Zero())(foot);
    CHECK(std::abs(std::abs(dh) - ratio * v) < 1e-12);
  }
}

TEST_CASE("landing friction: the settings are validated and named") {
  poise::LateralSteppingConfig<double> c;
  CHECK(c.validate().ok());
  c.single_support.swing.friction_coefficient = std::nan("");
  CHECK(c.validate().mentions("single_support.swing.friction_coefficient"));
  c = poise::LateralSteppingConfig<double>();
  c.single_support.swing.friction_coefficient = 0.0;
  CHECK(c.validate().mentions("single_support.swing.friction_coefficient"));
  c = poise::LateralSteppingConfig<double>();
  c.single_support.swing.landing_friction_use = 1.5;
  CHECK(c.validate().mentions("single_support.swing.landing_friction_use"));
  c.single_support.swing.landing_friction_use = -0.1;
  CHECK(c.validate().mentions("single_support.swing.landing_friction_use"));
  c.single_support.swing.landing_friction_use = 0.0;  // allowed: H kept at its air value
  CHECK(c.validate().ok());
}
