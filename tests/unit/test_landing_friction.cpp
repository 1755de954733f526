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
#include <limits>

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

TEST_CASE_TEMPLATE("landing friction: in a bounce the air reference follows the swing torques (first-order lag)", T,
                   float, double) {
  // dt = 1 ms, T = 19 ms: a = dt / (T + dt) = 0.05 per tick, so after k ticks the reference
  // is tau - (tau - tau_air,0) 0.95^k. By hand: 0.95^20 = exp(20 ln 0.95) = 0.358486.
  Vec4<T> air, tau;
  air << T(0), T(0.5), T(0.5), T(0);
  tau << T(0.1), T(1.5), T(0.5), T(0);
  const T dt = T(0.001), tb = T(0.019);
  REQUIRE(poise::release_air_reference(air, tau, dt, tb));
  CHECK(std::abs(air(poise::right_ankle) - T(0.005)) < tol<T>());
  CHECK(std::abs(air(poise::right_hip) - T(0.55)) < tol<T>());
  CHECK(air(poise::left_hip) == T(0.5));  // no difference, no change
  for (int k = 1; k < 20; ++k) poise::release_air_reference(air, tau, dt, tb);
  CHECK(std::abs(air(poise::right_hip) - T(1.5 - 1.0 * 0.358486)) < T(2e-6) + tol<T>());
  // A foot that bounced off for good: after 0.2 s (0.95^200 = 3.5e-5) the unloaded foot's
  // limited hip torque is the swing PD's (1.5 N m), not the held 0.5 N m.
  for (int k = 20; k < 200; ++k) poise::release_air_reference(air, tau, dt, tb);
  const T h = poise::friction_limited_hip_torque(model<T>(), tilted<T>(), 0, tau, air, T(0), T(0.5));
  CHECK(std::abs(h - T(1.5)) < T(1e-4));
}

TEST_CASE_TEMPLATE("landing friction: the bounce release holds on +inf and refuses bad input", T, float, double) {
  Vec4<T> air, tau;
  air << T(0), T(0.5), T(0.5), T(0);
  tau << T(0.1), T(1.5), T(0.5), T(0);
  const Vec4<T> before = air;
  CHECK(poise::release_air_reference(air, tau, T(0.001), std::numeric_limits<T>::infinity()));
  CHECK(air == before);  // T = +inf: the reference is held
  CHECK_FALSE(poise::release_air_reference(air, tau, T(0.001), T(0)));
  CHECK_FALSE(poise::release_air_reference(air, tau, T(0.001), std::numeric_limits<T>::quiet_NaN()));
  CHECK_FALSE(poise::release_air_reference(air, tau, T(0), T(0.02)));
  CHECK_FALSE(poise::release_air_reference(air, tau, std::numeric_limits<T>::infinity(), T(0.02)));
  Vec4<T> bad = tau;
  bad(poise::right_hip) = std::numeric_limits<T>::quiet_NaN();
  CHECK_FALSE(poise::release_air_reference(air, bad, T(0.001), T(0.02)));
  CHECK(air == before);
}

TEST_CASE("landing friction: bounce_hold_time and bounce_release_time are validated and named") {
  poise::LateralSteppingConfig<double> c;
  CHECK(c.single_support.swing.bounce_release_time == doctest::Approx(0.02));
  c.single_support.swing.bounce_release_time = 0.0;
  CHECK(c.validate().mentions("single_support.swing.bounce_release_time"));
  c.single_support.swing.bounce_release_time = std::nan("");
  CHECK(c.validate().mentions("single_support.swing.bounce_release_time"));
  c.single_support.swing.bounce_release_time = -0.01;
  CHECK(c.validate().mentions("single_support.swing.bounce_release_time"));
  c.single_support.swing.bounce_release_time = std::numeric_limits<double>::infinity();  // allowed: held
  CHECK(c.validate().ok());
  CHECK(c.single_support.swing.bounce_hold_time == doctest::Approx(0.01));
  c.single_support.swing.bounce_hold_time = -0.001;
  CHECK(c.validate().mentions("single_support.swing.bounce_hold_time"));
  c.single_support.swing.bounce_hold_time = std::numeric_limits<double>::infinity();
  CHECK(c.validate().mentions("single_support.swing.bounce_hold_time"));
  c.single_support.swing.bounce_hold_time = 0.0;  // allowed: released from the first unloaded tick
  CHECK(c.validate().ok());
}
