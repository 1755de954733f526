// SPDX-License-Identifier: MIT
// Reference generators (Sections IV.A, IV.C, V.B): cosine blend, smooth ramp, swing-foot lift
// profile and the up-hold-down trapezoid, against hand-computed values, finite differences
// and one-sided limits at every segment boundary.
#include <doctest/doctest.h>
#include <poise/control/references.hpp>

#include <cmath>
#include <initializer_list>
#include <limits>
#include <type_traits>

namespace {

template <typename T>
constexpr bool is_float() {
  return std::is_same<T, float>::value;
}
// Absolute tolerance on values of order 1.
template <typename T>
double tol() {
  return is_float<T>() ? 2e-6 : 1e-13;
}

#define CHECK_NEAR(a, b, eps) CHECK(std::abs(double(a) - double(b)) <= (eps))

// Central finite difference of f at x with step h, evaluated in double from T samples.
template <typename T, typename F>
double central_difference(F f, double x, double h) {
  return (double(f(T(x + h))) - double(f(T(x - h)))) / (2 * h);
}
// Step for the finite difference and the tolerance on a rate of order 1.
template <typename T>
double fd_step() {
  return is_float<T>() ? 1e-2 : 1e-5;
}
template <typename T>
double fd_tol() {
  return is_float<T>() ? 2e-4 : 1e-8;
}

const double kPi = 3.14159265358979323846;

}  // namespace

// ---------------------------------------------------------------------------------------------
// cosine_blend
// ---------------------------------------------------------------------------------------------

TEST_CASE_TEMPLATE("references: cosine_blend hand values", T, float, double) {
  // 0.5 (1 - cos(pi s)): s = 0.25 -> 0.5 (1 - sqrt(2)/2), s = 0.75 -> 0.5 (1 + sqrt(2)/2).
  CHECK(double(poise::cosine_blend(T(0))) == 0.0);
  CHECK_NEAR(poise::cosine_blend(T(0.25)), 0.14644660940672624, tol<T>());
  CHECK_NEAR(poise::cosine_blend(T(0.5)), 0.5, tol<T>());
  CHECK_NEAR(poise::cosine_blend(T(0.75)), 0.85355339059327376, tol<T>());
  CHECK(double(poise::cosine_blend(T(1))) == 1.0);
  // Outside [0, 1]: 0 before, 1 after.
  CHECK(double(poise::cosine_blend(T(-0.25))) == 0.0);
  CHECK(double(poise::cosine_blend(T(-1e6))) == 0.0);
  CHECK(double(poise::cosine_blend(T(1.25))) == 1.0);
  CHECK(double(poise::cosine_blend(T(1e6))) == 1.0);
  CHECK(double(poise::cosine_blend(-std::numeric_limits<T>::infinity())) == 0.0);
  CHECK(double(poise::cosine_blend(std::numeric_limits<T>::infinity())) == 1.0);
  // Symmetry about s = 0.5: b(s) + b(1 - s) = 1.
  for (double s : {0.1, 0.2, 0.3, 0.4}) {
    CAPTURE(s);
    CHECK_NEAR(double(poise::cosine_blend(T(s))) + double(poise::cosine_blend(T(1 - s))), 1.0,
               2 * tol<T>());
  }
}

TEST_CASE_TEMPLATE("references: cosine_blend_rate vs central differences", T, float, double) {
  // Hand values: 0.5 pi sin(pi s).
  CHECK_NEAR(poise::cosine_blend_rate(T(0.5)), kPi / 2, tol<T>());
  CHECK_NEAR(poise::cosine_blend_rate(T(0.25)), 0.5 * kPi * std::sqrt(0.5), tol<T>());
  CHECK(double(poise::cosine_blend_rate(T(0))) == 0.0);
  CHECK(double(poise::cosine_blend_rate(T(1))) == 0.0);
  CHECK(double(poise::cosine_blend_rate(T(-0.5))) == 0.0);
  CHECK(double(poise::cosine_blend_rate(T(1.5))) == 0.0);
  auto b = [](T s) { return poise::cosine_blend(s); };
  for (double s : {0.05, 0.1, 0.25, 0.4, 0.5, 0.6, 0.75, 0.9, 0.95}) {
    CAPTURE(s);
    CHECK_NEAR(poise::cosine_blend_rate(T(s)), central_difference<T>(b, s, fd_step<T>()),
               fd_tol<T>() * 10);
  }
  // The documented peak rate pi / 2 is the maximum over [0, 1].
  double peak = 0;
  for (int i = 0; i <= 1000; ++i) {
    const double r = double(poise::cosine_blend_rate(T(i / 1000.0)));
    if (r > peak) peak = r;
  }
  CHECK_NEAR(peak, kPi / 2, tol<T>());
}

// ---------------------------------------------------------------------------------------------
// SmoothRamp
// ---------------------------------------------------------------------------------------------

TEST_CASE_TEMPLATE("references: SmoothRamp values", T, float, double) {
  // Section IV.A: from the current CoP (10 mm) to 50 mm in 5 s.
  poise::SmoothRamp<T> r;
  r.start = T(0.01);
  r.target = T(0.05);
  r.duration = T(5);
  CHECK_NEAR(r.value(T(-1)), 0.01, tol<T>() * 0.1);
  CHECK_NEAR(r.value(T(0)), 0.01, tol<T>() * 0.1);
  CHECK_NEAR(r.value(T(1.25)), 0.01 + 0.04 * 0.14644660940672624, tol<T>() * 0.1);
  CHECK_NEAR(r.value(T(2.5)), 0.03, tol<T>() * 0.1);
  CHECK_NEAR(r.value(T(3.75)), 0.01 + 0.04 * 0.85355339059327376, tol<T>() * 0.1);
  CHECK_NEAR(r.value(T(5)), 0.05, tol<T>() * 0.1);
  CHECK_NEAR(r.value(T(100)), 0.05, tol<T>() * 0.1);
  CHECK_FALSE(r.done(T(0)));
  CHECK_FALSE(r.done(T(4.99)));
  CHECK(r.done(T(5)));
  CHECK(r.done(T(6)));

  // Downward ramp.
  poise::SmoothRamp<T> d;
  d.start = T(2);
  d.target = T(-1);
  d.duration = T(0.5);
  CHECK_NEAR(d.value(T(0)), 2.0, tol<T>());
  CHECK_NEAR(d.value(T(0.25)), 0.5, tol<T>());
  CHECK_NEAR(d.value(T(0.5)), -1.0, tol<T>());
  CHECK_NEAR(d.rate(T(0.25)), -3.0 * (kPi / 2) / 0.5, 10 * tol<T>());
}

TEST_CASE_TEMPLATE("references: SmoothRamp rate vs central differences, zero at the ends", T,
                   float, double) {
  poise::SmoothRamp<T> r;
  r.start = T(-0.02);
  r.target = T(0.05);
  r.duration = T(2);
  // Mid rate: 0.07 * (pi / 2) / 2.
  CHECK_NEAR(r.rate(T(1)), 0.07 * kPi / 4, tol<T>() * 0.1);
  auto v = [&r](T t) { return r.value(t); };
  for (double t : {0.1, 0.3, 0.7, 1.0, 1.4, 1.9}) {
    CAPTURE(t);
    CHECK_NEAR(r.rate(T(t)), central_difference<T>(v, t, fd_step<T>()), fd_tol<T>() * 0.1);
  }
  CHECK(double(r.rate(T(0))) == 0.0);
  CHECK(double(r.rate(T(2))) == 0.0);
  CHECK(double(r.rate(T(-1))) == 0.0);
  CHECK(double(r.rate(T(3))) == 0.0);
  // Zero velocity at the ends: the one-sided slopes vanish as the step shrinks
  // (quadratic start: v(h) - v(0) = 0.07 * 0.5 (1 - cos(pi h / 2)) ~ 0.07 pi^2 h^2 / 16).
  const double h = 1e-3;
  CHECK(std::abs((double(r.value(T(h))) - double(r.value(T(0)))) / h) < 1e-4);
  CHECK(std::abs((double(r.value(T(2))) - double(r.value(T(2 - h)))) / h) < 1e-4);
}

TEST_CASE_TEMPLATE("references: SmoothRamp with zero or negative duration jumps to the target", T,
                   float, double) {
  for (T duration : {T(0), T(-1)}) {
    CAPTURE(double(duration));
    poise::SmoothRamp<T> r;
    r.start = T(0.01);
    r.target = T(0.05);
    r.duration = duration;
    for (T t : {T(0), T(0.001), T(1), T(10)}) {
      CHECK(double(r.value(t)) == double(T(0.05)));
      CHECK(double(r.rate(t)) == 0.0);
      CHECK(std::isfinite(double(r.value(t))));
    }
    CHECK(r.done(T(0)));
  }
}

// ---------------------------------------------------------------------------------------------
// LiftProfile
// ---------------------------------------------------------------------------------------------

namespace {
// One-sided limits at b agree (continuity), step eps to each side.
template <typename T, typename F>
void check_continuous_at(F f, double b, double eps, double max_jump) {
  CAPTURE(b);
  const double left = double(f(T(b - eps)));
  const double right = double(f(T(b + eps)));
  const double at = double(f(T(b)));
  CHECK(std::abs(left - right) <= max_jump);
  CHECK(std::abs(left - at) <= max_jump);
  CHECK(std::abs(right - at) <= max_jump);
}
template <typename T>
double eps_t() {
  return is_float<T>() ? 1e-5 : 1e-8;
}
}  // namespace

TEST_CASE_TEMPLATE("references: LiftProfile with the default parameters", T, float, double) {
  // height 15 mm, rise 0.6 s, hold 0.5 s, lower 0.6 s to 2 mm, then 10 mm/s down to -5 mm.
  // Segments: [0, 0.6] rise, [0.6, 1.1] hold, [1.1, 1.7] lower, [1.7, 2.4] approach
  // (2 mm - (-5 mm) = 7 mm at 10 mm/s = 0.7 s), then the floor.
  const poise::LiftProfile<T> p;
  const double vt = is_float<T>() ? 1e-7 : 1e-12;  // value tolerance [m]
  CHECK(double(p.value(T(-1))) == 0.0);
  CHECK(double(p.value(T(0))) == 0.0);
  CHECK_NEAR(p.value(T(0.15)), 0.015 * 0.14644660940672624, vt);
  CHECK_NEAR(p.value(T(0.3)), 0.0075, vt);
  CHECK_NEAR(p.value(T(0.6)), 0.015, vt);
  CHECK_NEAR(p.value(T(0.85)), 0.015, vt);
  CHECK_NEAR(p.value(T(1.0999)), 0.015, vt);
  CHECK_NEAR(p.value(T(1.1)), 0.015, vt);
  CHECK_NEAR(p.value(T(1.4)), 0.015 - 0.013 * 0.5, vt);  // halfway down to touch_height
  CHECK_NEAR(double(p.approach_start()), 1.7, vt);
  CHECK_NEAR(p.value(p.approach_start()), 0.002, vt);
  CHECK_NEAR(p.value(T(1.9)), 0.0, 10 * vt);
  CHECK_NEAR(p.value(T(2.0)), -0.001, 10 * vt);
  CHECK_NEAR(p.value(T(2.3)), -0.004, 10 * vt);
  CHECK_NEAR(p.value(T(2.4)), -0.005, 10 * vt);
  CHECK(double(p.value(T(2.5))) == double(T(-0.005)));
  CHECK(double(p.value(T(100))) == double(T(-0.005)));
}

TEST_CASE_TEMPLATE("references: LiftProfile segments and continuity", T, float, double) {
  poise::LiftProfile<T> p;
  p.height = T(0.02);
  p.rise_time = T(0.4);
  p.hold_time = T(0.2);
  p.lower_time = T(0.3);
  p.touch_height = T(0.003);
  p.landing_speed = T(0.02);
  p.floor_height = T(-0.004);
  // Boundaries: 0, 0.4, 0.6, 0.9 (approach_start), 0.9 + 0.007 / 0.02 = 1.25 (floor).
  const double vt = is_float<T>() ? 1e-7 : 1e-12;
  CHECK_NEAR(double(p.approach_start()), 0.9, vt);
  CHECK(double(p.value(T(0))) == 0.0);
  CHECK_NEAR(p.value(T(0.2)), 0.01, vt);
  CHECK_NEAR(p.value(T(0.5)), 0.02, vt);
  CHECK_NEAR(p.value(T(0.75)), 0.02 - 0.017 * 0.5, vt);
  CHECK_NEAR(p.value(T(0.9)), 0.003, vt);

  // Constant-speed descent at landing_speed between approach_start and the floor.
  for (double t : {0.95, 1.0, 1.1, 1.2}) {
    CAPTURE(t);
    CHECK_NEAR(p.value(T(t)), 0.003 - 0.02 * (t - 0.9), 10 * vt);
    const double slope = (double(p.value(T(t + 0.01))) - double(p.value(T(t - 0.01)))) / 0.02;
    CHECK(slope == doctest::Approx(-0.02).epsilon(is_float<T>() ? 1e-3 : 1e-9));
  }
  // Clamped at the floor afterwards.
  for (double t : {1.25, 1.3, 2.0, 50.0}) {
    CAPTURE(t);
    CHECK_NEAR(p.value(T(t)), -0.004, 10 * vt);
    CHECK(double(p.value(T(t))) >= double(p.floor_height));
  }

  // Continuity at every segment boundary; the largest slope is the rise's peak,
  // 0.02 * (pi / 2) / 0.4 ~ 0.079 m/s, so the one-sided limits at +-eps differ by < 0.2 eps.
  auto f = [&p](T t) { return p.value(t); };
  const double eps = eps_t<T>();
  for (double b : {0.0, 0.4, 0.6, 0.9, 1.25})
    check_continuous_at<T>(f, b, eps, 0.2 * 2 * eps + 10 * vt);

  // Monotone: non-decreasing during the rise, non-increasing from the end of the hold on.
  double prev = double(p.value(T(0)));
  for (int i = 1; i <= 400; ++i) {
    const double v = double(p.value(T(i * 0.001)));
    CHECK(v >= prev - vt);
    prev = v;
  }
  prev = double(p.value(T(0.6)));
  for (int i = 601; i <= 2000; ++i) {
    const double v = double(p.value(T(i * 0.001)));
    CHECK(v <= prev + vt);
    prev = v;
  }
}

// ---------------------------------------------------------------------------------------------
// UpHoldDown
// ---------------------------------------------------------------------------------------------

TEST_CASE_TEMPLATE("references: UpHoldDown (Section V.B ankle: 0.2 rad, 3 s / 2 s / 3 s)", T,
                   float, double) {
  poise::UpHoldDown<T> u;
  u.amplitude = T(0.2);
  u.up_time = T(3);
  u.hold_time = T(2);
  u.down_time = T(3);
  const double vt = is_float<T>() ? 1e-7 : 1e-13;
  CHECK(double(u.total_time()) == doctest::Approx(8.0));
  CHECK(double(u.value(T(-1))) == 0.0);
  CHECK(double(u.value(T(0))) == 0.0);
  CHECK_NEAR(u.value(T(0.75)), 0.2 * 0.14644660940672624, vt);
  CHECK_NEAR(u.value(T(1.5)), 0.1, vt);
  CHECK_NEAR(u.value(T(3)), 0.2, vt);
  CHECK_NEAR(u.value(T(4)), 0.2, vt);
  CHECK_NEAR(u.value(T(5)), 0.2, vt);
  CHECK_NEAR(u.value(T(6.5)), 0.1, vt);
  CHECK_NEAR(u.value(T(7.25)), 0.2 * 0.14644660940672624, vt);
  CHECK_NEAR(u.value(u.total_time()), 0.0, vt);
  CHECK(double(u.value(T(9))) == 0.0);
  CHECK(double(u.value(T(1e6))) == 0.0);

  auto f = [&u](T t) { return u.value(t); };
  // Peak slope 0.2 * (pi / 2) / 3 ~ 0.105 rad/s.
  const double eps = eps_t<T>();
  for (double b : {0.0, 3.0, 5.0, 8.0}) check_continuous_at<T>(f, b, eps, 0.2 * 2 * eps + 10 * vt);
}

TEST_CASE_TEMPLATE("references: UpHoldDown without hold (joint-space hip, 0.9 rad over 5 s)", T,
                   float, double) {
  poise::UpHoldDown<T> u;
  u.amplitude = T(-0.9);  // the sign is the amplitude's
  u.up_time = T(5);
  u.hold_time = T(0);
  u.down_time = T(5);
  const double vt = is_float<T>() ? 2e-7 : 1e-13;
  CHECK(double(u.total_time()) == doctest::Approx(10.0));
  CHECK_NEAR(u.value(T(2.5)), -0.45, vt);
  CHECK_NEAR(u.value(T(5)), -0.9, vt);
  CHECK_NEAR(u.value(T(7.5)), -0.45, vt);
  CHECK_NEAR(u.value(T(10)), 0.0, vt);
  CHECK(double(u.value(T(11))) == 0.0);
  auto f = [&u](T t) { return u.value(t); };
  const double eps = eps_t<T>();
  // Peak slope 0.9 * (pi / 2) / 5 ~ 0.28 rad/s.
  for (double b : {0.0, 5.0, 10.0}) check_continuous_at<T>(f, b, eps, 0.3 * 2 * eps + 10 * vt);
}
