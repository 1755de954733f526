// SPDX-License-Identifier: MIT
// poise::IntegralCopLaw (eqs. 4, 17, 26): hand-calculated ticks and the integrator rules
// documented in integral_cop_law.hpp.
#include <doctest/doctest.h>

#include <poise/control/integral_cop_law.hpp>

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <type_traits>

namespace {

template <typename T>
poise::IntegralCopLawInput<T> make_input(double q, double qdot, double q_d, double error,
                                         double dt, bool integrate = true) {
  poise::IntegralCopLawInput<T> in;
  in.q = T(q);
  in.qdot = T(qdot);
  in.q_d = T(q_d);
  in.error = T(error);
  in.dt = T(dt);
  in.integrate = integrate;
  return in;
}

template <typename T>
poise::IntegralCopLawConfig<T> make_config(double kp, double kd, double kf, double tau_limit,
                                           double integral_limit, double max_dt = 0.1) {
  poise::IntegralCopLawConfig<T> c;
  c.kp = T(kp);
  c.kd = T(kd);
  c.kf = T(kf);
  c.tau_limit = T(tau_limit);
  c.integral_limit = T(integral_limit);
  c.max_dt = T(max_dt);
  return c;
}

template <typename T>
double eps_of() {
  return std::is_same<T, float>::value ? 2e-6 : 1e-13;
}

}  // namespace

TEST_CASE_TEMPLATE("integral_cop_law: hand-calculated ticks", T, float, double) {
  // K_p = 2, K_d = 0.5, K_f = 4, limits far away.
  poise::IntegralCopLaw<T> law(make_config<T>(2, 0.5, 4, 100, 100));
  REQUIRE(law.validate().ok());
  const double eps = eps_of<T>();

  // Tick 1: u_i = 4 * 0.5 * 0.01 = 0.02; PD = -0.5 * 0.2 + 2 (0 - 0.1) = -0.3; tau = -0.28.
  auto out = law.update(make_input<T>(0.1, 0.2, 0.0, 0.5, 0.01));
  CHECK(out.status == poise::Status::ok);
  CHECK(double(out.integral_torque) == doctest::Approx(0.02).epsilon(eps));
  CHECK(double(out.tau) == doctest::Approx(-0.28).epsilon(eps));
  // Tick 2: u_i = 0.02 + 4 (-0.25) 0.02 = 0; PD = -0.5 (-0.1) + 2 (0.02 - 0.05) = -0.01.
  out = law.update(make_input<T>(0.05, -0.1, 0.02, -0.25, 0.02));
  CHECK(std::abs(double(out.integral_torque)) <= eps);
  CHECK(double(out.tau) == doctest::Approx(-0.01).epsilon(1e3 * eps));
  // Tick 3: u_i = 0 + 4 * 1 * 0.005 = 0.02; PD = 0; tau = 0.02.
  out = law.update(make_input<T>(0.0, 0.0, 0.0, 1.0, 0.005));
  CHECK(double(out.integral_torque) == doctest::Approx(0.02).epsilon(1e3 * eps));
  CHECK(double(out.tau) == doctest::Approx(0.02).epsilon(1e3 * eps));
  CHECK(law.last_torque() == out.tau);
  CHECK(law.integral_torque() == out.integral_torque);
  CHECK(out.status == poise::Status::ok);
}

TEST_CASE_TEMPLATE("integral_cop_law: the integral is K_f * sum(e dt)", T, float, double) {
  const double kp = 3.0, kd = 0.7, kf = 25.0;
  poise::IntegralCopLaw<T> law(make_config<T>(kp, kd, kf, 1e6, 1e6));
  std::mt19937 rng(1729u);
  std::uniform_real_distribution<double> ue(-0.02, 0.03);
  std::uniform_real_distribution<double> uq(-0.3, 0.3);
  std::uniform_real_distribution<double> udt(0.0005, 0.002);
  double sum = 0.0;  // reference integral, in double
  double worst = 0.0;
  for (int k = 0; k < 2000; ++k) {
    const T e = T(ue(rng));
    const T dt = T(udt(rng));
    const T q = T(uq(rng));
    const T qdot = T(uq(rng));
    const T qd = T(uq(rng));
    sum += kf * double(e) * double(dt);
    const auto out = law.update(make_input<T>(double(q), double(qdot), double(qd), double(e),
                                              double(dt)));
    REQUIRE(out.status == poise::Status::ok);
    const double expected_tau =
        -kd * double(qdot) + kp * (double(qd) - double(q)) + sum;  // eq. (4)/(17)
    worst = std::max(worst, std::abs(double(out.tau) - expected_tau));
    worst = std::max(worst, std::abs(double(out.integral_torque) - sum));
  }
  CHECK(std::abs(sum) > 0.2);  // the sum is not trivially zero (expected ~0.31)
  CHECK(worst <= (std::is_same<T, float>::value ? 2e-5 : 1e-12));
}

TEST_CASE_TEMPLATE("integral_cop_law: anti-windup by conditional integration", T, float,
                   double) {
  SUBCASE("windup of the integral itself stops at the torque limit and unwinds at once") {
    // K_p = K_d = 0, K_f = 1, tau_limit = 1, step = 1 * 100 * 0.001 = 0.1 per tick.
    poise::IntegralCopLaw<T> law(make_config<T>(0, 0, 1, 1, 10));
    poise::IntegralCopLawOutput<T> out;
    for (int k = 0; k < 9; ++k) {
      out = law.update(make_input<T>(0, 0, 0, 100, 0.001));
      CHECK(out.status == poise::Status::ok);
    }
    CHECK(double(out.integral_torque) == doctest::Approx(0.9).epsilon(1e-5));
    for (int k = 0; k < 100; ++k) out = law.update(make_input<T>(0, 0, 0, 100, 0.001));
    // Integration stopped once u_i reached the limit: u_i <= 1 + one step, tau = limit.
    CHECK(double(law.integral_torque()) >= 1.0 - 1e-5);
    CHECK(double(law.integral_torque()) <= 1.1 + 1e-5);
    CHECK(out.tau == T(1));
    CHECK(poise::has(out.status, poise::Status::integrator_frozen));
    CHECK(poise::has(out.status, poise::Status::torque_saturated));
    const T wound = law.integral_torque();
    // Unwinding (e < 0) is allowed on the very next tick.
    out = law.update(make_input<T>(0, 0, 0, -100, 0.001));
    CHECK_FALSE(poise::has(out.status, poise::Status::integrator_frozen));
    CHECK(double(out.integral_torque) == doctest::Approx(double(wound) - 0.1).epsilon(1e-5));
  }
  SUBCASE("a saturating PD term freezes only the saturating direction") {
    // PD = K_p (q_d - q) = 10 * 1 = 10 > tau_limit = 1.
    poise::IntegralCopLaw<T> law(make_config<T>(10, 0, 1, 1, 10));
    auto out = law.update(make_input<T>(-1, 0, 0, 100, 0.001));
    CHECK(out.integral_torque == T(0));
    CHECK(out.tau == T(1));
    CHECK(poise::has(out.status, poise::Status::integrator_frozen));
    CHECK(poise::has(out.status, poise::Status::torque_saturated));
    out = law.update(make_input<T>(-1, 0, 0, -100, 0.001));
    CHECK(double(out.integral_torque) == doctest::Approx(-0.1).epsilon(1e-5));
    CHECK_FALSE(poise::has(out.status, poise::Status::integrator_frozen));
    // Negative saturation, mirrored.
    law.reset();
    out = law.update(make_input<T>(1, 0, 0, -100, 0.001));
    CHECK(out.integral_torque == T(0));
    CHECK(out.tau == T(-1));
    CHECK(poise::has(out.status, poise::Status::integrator_frozen));
    out = law.update(make_input<T>(1, 0, 0, 100, 0.001));
    CHECK(double(out.integral_torque) == doctest::Approx(0.1).epsilon(1e-5));
  }
}

TEST_CASE_TEMPLATE("integral_cop_law: integral clamp, freeze and reset", T, float, double) {
  SUBCASE("clamp") {
    // step 0.1 per tick, integral_limit 0.25: 0.1, 0.2, then clamped to 0.25.
    poise::IntegralCopLaw<T> law(make_config<T>(2, 0, 1, 100, 0.25));
    law.update(make_input<T>(0, 0, 0, 100, 0.001));
    auto out = law.update(make_input<T>(0, 0, 0, 100, 0.001));
    CHECK_FALSE(poise::has(out.status, poise::Status::integrator_clamped));
    out = law.update(make_input<T>(0.5, 0, 0, 100, 0.001));
    CHECK(out.integral_torque == T(0.25));
    CHECK(poise::has(out.status, poise::Status::integrator_clamped));
    // PD = 2 (0 - 0.5) = -1; tau = -1 + 0.25.
    CHECK(double(out.tau) == doctest::Approx(-0.75).epsilon(1e-6));
    out = law.update(make_input<T>(0, 0, 0, -100, 0.001));
    CHECK(double(out.integral_torque) == doctest::Approx(0.15).epsilon(1e-5));
  }
  SUBCASE("integrate == false freezes the integral") {
    poise::IntegralCopLaw<T> law(make_config<T>(2, 1, 5, 100, 100));
    law.update(make_input<T>(0, 0, 0, 1, 0.01));  // u_i = 0.05
    const T before = law.integral_torque();
    const auto out = law.update(make_input<T>(0.1, 0.2, 0, 50, 0.01, false));
    CHECK(out.integral_torque == before);
    CHECK(out.status == poise::Status::integrator_frozen);
    // tau = -1 * 0.2 + 2 (0 - 0.1) + 0.05 = -0.35
    CHECK(double(out.tau) == doctest::Approx(-0.35).epsilon(1e-5));
  }
  SUBCASE("reset") {
    poise::IntegralCopLaw<T> law(make_config<T>(2, 1, 5, 100, 1));
    law.update(make_input<T>(0, 0, 0, 1, 0.01));
    CHECK(law.integral_torque() != T(0));
    CHECK(law.last_torque() != T(0));
    law.reset();
    CHECK(law.integral_torque() == T(0));
    CHECK(law.last_torque() == T(0));
    law.reset(T(0.3));
    CHECK(law.integral_torque() == T(0.3));
    const auto out = law.update(make_input<T>(0, 0, 0, 0, 0.01));
    CHECK(out.tau == T(0.3));
    law.reset(T(7));
    CHECK(law.integral_torque() == T(1));  // clamped to integral_limit
    law.reset(T(-7));
    CHECK(law.integral_torque() == T(-1));
    law.reset(std::numeric_limits<T>::quiet_NaN());
    CHECK(law.integral_torque() == T(0));
  }
}

TEST_CASE_TEMPLATE("integral_cop_law: bumpless initialisation", T, float, double) {
  poise::IntegralCopLaw<T> law;  // K_p = 10, K_d = 5, K_f = 100, limits 10
  // Dyadic numbers, so that every step below is exact in float and double:
  // PD = -5 * 0.25 + 10 (0.0625 - 0.125) = -1.875, so the integral must be 0.75 + 1.875.
  const T q = T(0.125), qdot = T(0.25), q_d = T(0.0625);
  const T tau_now = T(0.75);
  CHECK(law.initialize_bumpless(tau_now, q, qdot, q_d) == poise::Status::ok);
  CHECK(law.integral_torque() == T(2.625));
  CHECK(law.last_torque() == tau_now);
  // The first tick at the same state with no error reproduces tau_now.
  auto out = law.update(make_input<T>(double(q), double(qdot), double(q_d), 0.0, 0.001));
  CHECK(out.tau == tau_now);
  CHECK(out.status == poise::Status::ok);

  // Continuity: a small step (dt = 1 ms) moves tau by
  // -K_p dq - K_d dqdot + K_f e dt = -10 * 1e-4 + 5 * 1e-3 + 100 * 0.01 * 0.001 = 0.005.
  CHECK(law.initialize_bumpless(tau_now, q, qdot, q_d) == poise::Status::ok);
  out = law.update(make_input<T>(double(q) + 1e-4, double(qdot) - 1e-3, double(q_d), 0.01,
                                 0.001));
  CHECK(double(out.tau) - double(tau_now) == doctest::Approx(0.005).epsilon(1e-4));

  SUBCASE("clamped") {
    // PD = -5 at q = 0.5: integral needed = 9 + 5 = 14 > 10 -> clamped, output 5.
    CHECK(law.initialize_bumpless(T(9), T(0.5), T(0), T(0)) == poise::Status::integrator_clamped);
    CHECK(law.integral_torque() == T(10));
    CHECK(double(law.last_torque()) == doctest::Approx(5.0));
  }
  SUBCASE("non-finite arguments leave the state untouched") {
    law.reset(T(1.5));
    const T nan = std::numeric_limits<T>::quiet_NaN();
    CHECK(law.initialize_bumpless(nan, q, qdot, q_d) == poise::Status::non_finite_input);
    CHECK(law.initialize_bumpless(tau_now, q, std::numeric_limits<T>::infinity(), q_d) ==
          poise::Status::non_finite_input);
    CHECK(law.integral_torque() == T(1.5));
  }
  SUBCASE("finite arguments whose PD term overflows leave the state untouched") {
    // -K_d qdot = +inf and K_p (q_d - q) = -inf: the PD term is inf - inf = NaN.
    law.reset(T(1.5));
    const T big = std::numeric_limits<T>::max();
    CHECK(law.initialize_bumpless(T(0), big, -big, T(0)) == poise::Status::non_finite_input);
    CHECK(law.integral_torque() == T(1.5));
    const auto o = law.update(make_input<T>(0, 0, 0, 0, 0.001));
    CHECK(o.tau == T(1.5));
  }
}

TEST_CASE_TEMPLATE("integral_cop_law: bumpless initialisation at random states", T, float,
                   double) {
  poise::IntegralCopLaw<T> law;  // K_p = 10, K_d = 5, K_f = 100, limits 10
  // Many random states: last_torque() is tau_now exactly; the next tick at the same state is
  // pd + fl(tau_now - pd) rounded, within (ulp(integral) + ulp(tau_now)) / 2 of tau_now (an
  // exact result is not always representable).
  std::mt19937 rng(4242u);
  std::uniform_real_distribution<double> u(-0.5, 0.5);
  int exact = 0;
  int tried = 0;
  double worst_ulps = 0.0;
  for (int k = 0; k < 500; ++k) {
    const T qq = T(u(rng)), qqd = T(u(rng)), qqref = T(u(rng)), tt = T(4.0 * u(rng));
    const poise::Status st = law.initialize_bumpless(tt, qq, qqd, qqref);
    if (st != poise::Status::ok) continue;  // needed integral beyond the limit
    ++tried;
    CHECK(law.last_torque() == tt);
    const T integral = law.integral_torque();
    const auto o = law.update(make_input<T>(double(qq), double(qqd), double(qqref), 0.0, 0.001));
    const double ulp = double(std::numeric_limits<T>::epsilon()) *
                       std::max(std::abs(double(integral)), std::abs(double(tt)));
    worst_ulps = std::max(worst_ulps, std::abs(double(o.tau) - double(tt)) / ulp);
    if (o.tau == tt) ++exact;
  }
  MESSAGE("bumpless: ", exact, " of ", tried, " exact on the next tick, worst ", worst_ulps,
          " ulp");
  CHECK(tried > 300);
  CHECK(worst_ulps <= 1.0);
  CHECK(exact > 0);

}

TEST_CASE_TEMPLATE("integral_cop_law: invalid dt", T, float, double) {
  const T nan = std::numeric_limits<T>::quiet_NaN();
  const T inf = std::numeric_limits<T>::infinity();
  const T bad_dts[] = {T(0), T(-0.001), T(-0.0), nan, inf, -inf, T(0.15)};  // max_dt = 0.1
  for (const T dt : bad_dts) {
    poise::IntegralCopLaw<T> law(make_config<T>(2, 1, 5, 100, 100, 0.1));
    auto prev = law.update(make_input<T>(0.1, 0.2, 0, 1, 0.01));  // u_i = 0.05
    REQUIRE(prev.status == poise::Status::ok);
    auto in = make_input<T>(0.1, 0.2, 0, 1, 0);
    in.dt = dt;
    const auto out = law.update(in);
    CHECK(poise::has(out.status, poise::Status::invalid_dt));
    CHECK(out.integral_torque == prev.integral_torque);  // no integration
    CHECK(out.tau == prev.tau);                           // same state, no jump
    CHECK(std::isfinite(out.tau));
  }
  // dt == max_dt is accepted.
  poise::IntegralCopLaw<T> law(make_config<T>(0, 0, 1, 100, 100, 0.1));
  const auto out = law.update(make_input<T>(0, 0, 0, 1, 0.1));
  CHECK(out.status == poise::Status::ok);
  CHECK(double(out.integral_torque) == doctest::Approx(0.1));
}

TEST_CASE_TEMPLATE("integral_cop_law: non-finite inputs hold the last torque", T, float,
                   double) {
  const T nan = std::numeric_limits<T>::quiet_NaN();
  const T inf = std::numeric_limits<T>::infinity();
  for (int field = 0; field < 4; ++field) {
    for (const T bad : {nan, inf, -inf}) {
      poise::IntegralCopLaw<T> law(make_config<T>(2, 1, 5, 100, 100));
      poise::IntegralCopLaw<T> twin(make_config<T>(2, 1, 5, 100, 100));  // never sees it
      const auto a = law.update(make_input<T>(0.1, 0.2, 0, 1, 0.01));
      twin.update(make_input<T>(0.1, 0.2, 0, 1, 0.01));
      auto in = make_input<T>(0.3, -0.1, 0.05, 2, 0.01);
      if (field == 0) in.q = bad;
      if (field == 1) in.qdot = bad;
      if (field == 2) in.q_d = bad;
      if (field == 3) in.error = bad;
      const auto b = law.update(in);
      CHECK(b.status == poise::Status::non_finite_input);
      CHECK(b.tau == a.tau);
      CHECK(b.integral_torque == a.integral_torque);
      CHECK(law.last_torque() == a.tau);
      // State untouched: the next valid tick equals the twin's.
      const auto c = law.update(make_input<T>(0.3, -0.1, 0.05, 2, 0.01));
      const auto d = twin.update(make_input<T>(0.3, -0.1, 0.05, 2, 0.01));
      CHECK(c.tau == d.tau);
      CHECK(c.integral_torque == d.integral_torque);
    }
  }
  // Before any valid update the held torque is zero.
  poise::IntegralCopLaw<T> fresh;
  const auto o = fresh.update(make_input<T>(0, 0, 0, double(nan), 0.001));
  CHECK(o.tau == T(0));
  CHECK(o.status == poise::Status::non_finite_input);
}

TEST_CASE_TEMPLATE("integral_cop_law: invalid configuration", T, float, double) {
  const T nan = std::numeric_limits<T>::quiet_NaN();
  const T inf = std::numeric_limits<T>::infinity();
  struct Bad {
    const char* field;
    int which;
    T value;
  };
  const Bad cases[] = {
      {"law.kp", 0, nan},         {"law.kp", 0, inf},          {"law.kd", 1, T(-1)},
      {"law.kd", 1, nan},         {"law.kf", 2, T(-0.5)},      {"law.kf", 2, inf},
      {"law.tau_limit", 3, T(0)}, {"law.tau_limit", 3, T(-2)}, {"law.tau_limit", 3, nan},
      {"law.integral_limit", 4, T(0)}, {"law.integral_limit", 4, inf},
      {"law.max_dt", 5, T(0)},    {"law.max_dt", 5, T(-0.1)},  {"law.max_dt", 5, nan},
  };
  for (const Bad& bad : cases) {
    auto cfg = make_config<T>(2, 1, 5, 100, 100);
    if (bad.which == 0) cfg.kp = bad.value;
    if (bad.which == 1) cfg.kd = bad.value;
    if (bad.which == 2) cfg.kf = bad.value;
    if (bad.which == 3) cfg.tau_limit = bad.value;
    if (bad.which == 4) cfg.integral_limit = bad.value;
    if (bad.which == 5) cfg.max_dt = bad.value;
    const auto rep = cfg.validate();
    CHECK_MESSAGE(rep.mentions(bad.field), bad.field);
    CHECK(rep.size() == 1);
    poise::IntegralCopLaw<T> law(cfg);
    CHECK(law.validate().mentions(bad.field));
    const auto out = law.update(make_input<T>(0.1, 0.2, 0, 1, 0.01));
    CHECK(out.tau == T(0));
    CHECK(out.integral_torque == T(0));
    CHECK(out.status == poise::Status::invalid_config);
    CHECK(law.initialize_bumpless(T(1), T(0), T(0), T(0)) == poise::Status::invalid_config);
    // A valid configuration restores normal operation.
    law.set_config(make_config<T>(2, 1, 5, 100, 100));
    CHECK(law.update(make_input<T>(0, 0, 0, 1, 0.01)).status == poise::Status::ok);
  }
  // Zero gains are valid (kp may be negative: only finiteness is required).
  CHECK(make_config<T>(0, 0, 0, 1, 1).validate().ok());
  CHECK(make_config<T>(-3, 0, 0, 1, 1).validate().ok());
}

TEST_CASE_TEMPLATE("integral_cop_law: huge finite inputs give a finite bounded output", T,
                   float, double) {
  const double huge = std::is_same<T, float>::value ? 1e30 : 1e300;
  const T big = std::numeric_limits<T>::max();
  poise::IntegralCopLaw<T> law;  // tau_limit = integral_limit = 10
  const double values[] = {huge, -huge};
  for (const double v : values) {
    for (int field = 0; field < 4; ++field) {
      auto in = make_input<T>(0, 0, 0, 0, 0.001);
      if (field == 0) in.q = T(v);
      if (field == 1) in.qdot = T(v);
      if (field == 2) in.q_d = T(v);
      if (field == 3) in.error = T(v);
      const auto out = law.update(in);
      CHECK(std::isfinite(out.tau));
      CHECK(std::abs(out.tau) <= T(10));
      CHECK(std::isfinite(out.integral_torque));
      CHECK(std::abs(out.integral_torque) <= T(10));
    }
  }
  // Overflow inside the law: -K_d qdot = +inf, K_p (q_d - q) = -inf, K_f e dt = inf.
  auto in = make_input<T>(0, 0, 0, 0, 0.001);
  in.q = big;
  in.qdot = -big;
  in.error = big;
  for (int k = 0; k < 3; ++k) {
    const auto out = law.update(in);
    CHECK(std::isfinite(out.tau));
    CHECK(std::abs(out.tau) <= T(10));
    CHECK(std::isfinite(out.integral_torque));
  }
  const auto after = law.update(make_input<T>(0, 0, 0, 0, 0.001));
  CHECK(std::isfinite(after.tau));
  CHECK(std::abs(after.tau) <= T(10));
}

TEST_CASE_TEMPLATE("integral_cop_law: per-tick torque limit", T, float, double) {
  // Config limit 10 N m; PD = K_p (q_d - q) = 10 * 0.5 = 5 N m.
  poise::IntegralCopLaw<T> law(make_config<T>(10, 0, 1, 10, 10));
  auto in = make_input<T>(-0.5, 0, 0, 100, 0.001);
  in.tau_limit = T(2);  // tighter: the output is clamped to 2 and the integral frozen upward
  auto out = law.update(in);
  CHECK(out.tau == T(2));
  CHECK(out.integral_torque == T(0));
  CHECK(poise::has(out.status, poise::Status::torque_saturated));
  CHECK(poise::has(out.status, poise::Status::integrator_frozen));
  // Looser than the configuration, negative or NaN: the configured limit applies, and
  // 5 N m is below it (integration proceeds: u_i = 1 * 100 * 0.001 = 0.1).
  const T ignored[] = {T(50), T(-1), std::numeric_limits<T>::quiet_NaN()};
  for (const T lim : ignored) {
    law.reset();
    in.tau_limit = lim;
    out = law.update(in);
    CHECK(double(out.tau) == doctest::Approx(5.1).epsilon(1e-5));
    CHECK(out.status == poise::Status::ok);
  }
  // Zero: no torque at all (e.g. the foot carries no load).
  law.reset();
  in.tau_limit = T(0);
  out = law.update(in);
  CHECK(out.tau == T(0));
}
