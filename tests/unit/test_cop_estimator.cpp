// SPDX-License-Identifier: MIT
// CoP estimator (eqs. 16, 18, 19): hand-computed values for every geometry policy, the
// rejection rules, and the unloaded fallback.
#include <doctest/doctest.h>
#include <poise/contact/double_support.hpp>
#include <poise/contact/edge_pair.hpp>
#include <poise/contact/load_cells.hpp>
#include <poise/estimation/cop_estimator.hpp>

#include <cmath>
#include <limits>
#include <random>

using poise::Status;

namespace {
template <typename T>
double tol() {
  return std::is_same<T, float>::value ? 1e-5 : 1e-12;
}

// A user-written geometry: four FSRs under one sole at +-1 cm and +-3 cm.
template <typename S>
struct FourFsr {
  using Scalar = S;
  static constexpr int points = 4;
  static constexpr int feet = 1;
  static constexpr int foot_of(int) noexcept { return 0; }
  Eigen::Matrix<S, 4, 1> position;
  Eigen::Matrix<S, 1, 1> ankle;
  FourFsr() {
    position << S(-0.03), S(-0.01), S(0.01), S(0.03);
    ankle << S(0);
  }
};
static_assert(poise::is_contact_geometry_v<FourFsr<double>>, "user geometry must satisfy the contract");
struct NotAGeometry {};
static_assert(!poise::is_contact_geometry_v<NotAGeometry>, "the contract check must reject an empty struct");
}  // namespace

TEST_CASE_TEMPLATE("eq. (16): one sole, heel and toe", T, float, double) {
  // Section II: heel at -l, toe at +l, P = l (F_T - F_H) / (F_T + F_H).
  const T l = T(0.05);
  poise::CopEstimator<T, poise::EdgePair> est{poise::EdgePair<T>(l)};
  Eigen::Matrix<T, 2, 1> f;
  f << T(30), T(10);  // F_H = 30, F_T = 10: P = 0.05 * (10 - 30) / 40 = -0.025
  const auto e = est.update(f);
  CHECK(e.status == Status::ok);
  CHECK(e.loaded);
  CHECK(double(e.cop) == doctest::Approx(-0.025).epsilon(tol<T>()));
  CHECK(double(e.total_force) == doctest::Approx(40.0));
  CHECK(double(e.foot_cop_local(0)) == doctest::Approx(-0.025).epsilon(tol<T>()));
}

TEST_CASE_TEMPLATE("eq. (18): double-support edges, hand-computed", T, float, double) {
  const T x_f = T(0.07), l_f = T(0.02);
  poise::CopEstimator<T, poise::DoubleSupportEdges> est(poise::make_double_support_edges(x_f, l_f));
  // Positions: RO -0.09, RI -0.05, LI 0.05, LO 0.09.
  CHECK(double(est.geometry().position(0)) == doctest::Approx(-0.09));
  CHECK(double(est.geometry().position(1)) == doctest::Approx(-0.05));
  CHECK(double(est.geometry().position(2)) == doctest::Approx(0.05));
  CHECK(double(est.geometry().position(3)) == doctest::Approx(0.09));
  Eigen::Matrix<T, 4, 1> f;
  f << T(5), T(10), T(20), T(15);  // F_all = 50
  // P = (-0.09*5 - 0.05*10 + 0.05*20 + 0.09*15) / 50 = (-0.45 - 0.5 + 1.0 + 1.35) / 50 = 0.028
  const auto e = est.update(f);
  CHECK(e.status == Status::ok);
  CHECK(double(e.cop) == doctest::Approx(0.028).epsilon(tol<T>()));
  CHECK(double(e.total_force) == doctest::Approx(50.0));
  // Right foot: 15 N, CoP (-0.45 - 0.5) / 15 = -0.0633..., local -0.0633 + 0.07 = 0.00666...
  CHECK(double(e.foot_force(0)) == doctest::Approx(15.0));
  CHECK(double(e.foot_cop(0)) == doctest::Approx(-0.95 / 15.0).epsilon(tol<T>()));
  CHECK(double(e.foot_cop_local(0)) == doctest::Approx(-0.95 / 15.0 + 0.07).epsilon(tol<T>()));
  // Left foot: 35 N, CoP (1.0 + 1.35) / 35, local minus 0.07.
  CHECK(double(e.foot_cop(1)) == doctest::Approx(2.35 / 35.0).epsilon(tol<T>()));
  CHECK(double(e.foot_cop_local(1)) == doctest::Approx(2.35 / 35.0 - 0.07).epsilon(tol<T>()));
  // Foot moment balance (docs/conventions.md): F_O - F_I = tau_A / l_f, foot-local inward CoP
  // p = l_f (F_I - F_O) / (F_I + F_O): right foot inward = +x.
  CHECK(double(e.foot_cop_local(0)) == doctest::Approx(0.02 * (10.0 - 5.0) / 15.0).epsilon(tol<T>()));
  CHECK(double(-e.foot_cop_local(1)) == doctest::Approx(0.02 * (20.0 - 15.0) / 35.0).epsilon(tol<T>()));
}

TEST_CASE_TEMPLATE("eq. (18) against a random independent sum", T, float, double) {
  std::mt19937 rng(42);
  std::uniform_real_distribution<double> force(0.0, 40.0), xf(0.03, 0.15), lf(0.005, 0.03);
  for (int k = 0; k < 500; ++k) {
    const double x = xf(rng), l = lf(rng);
    double F[4] = {force(rng), force(rng), force(rng), force(rng)};
    poise::CopEstimator<T, poise::DoubleSupportEdges> est(poise::make_double_support_edges(T(x), T(l)));
    Eigen::Matrix<T, 4, 1> f;
    f << T(F[0]), T(F[1]), T(F[2]), T(F[3]);
    const double all = F[0] + F[1] + F[2] + F[3];
    // Eq. (18) written out as printed in the paper.
    const double p = -F[0] / all * (x + l) - F[1] / all * (x - l) + F[2] / all * (x - l) + F[3] / all * (x + l);
    const auto e = est.update(f);
    REQUIRE(e.loaded);
    CHECK(double(e.cop) == doctest::Approx(p).epsilon(1e-4).scale(0.1));
  }
}

TEST_CASE_TEMPLATE("three load cells per sole and a user geometry", T, float, double) {
  poise::CopEstimator<T, poise::LoadCells3> one(poise::LoadCells3<T>(T(-0.02), T(0.01), T(0.03)));
  Eigen::Matrix<T, 3, 1> f;
  f << T(10), T(20), T(10);  // (-0.2 + 0.2 + 0.3) / 40 = 0.0075
  CHECK(double(one.update(f).cop) == doctest::Approx(0.0075).epsilon(tol<T>()));

  // Double support with three cells per foot: 6 points, right ones first, translated.
  poise::DoubleSupportLoadCells<T> layout(T(0.1), poise::LoadCells3<T>(T(-0.02), T(0.01), T(0.03)));
  poise::CopEstimator<T, poise::DoubleSupportLoadCells> two(layout);
  Eigen::Matrix<T, 6, 1> g;
  g << T(10), T(20), T(10), T(0), T(0), T(40);  // right: -0.12, -0.09, -0.07; left: 0.08, 0.11, 0.13
  const double p = (10 * -0.12 + 20 * -0.09 + 10 * -0.07 + 40 * 0.13) / 80.0;
  const auto e = two.update(g);
  CHECK(double(e.cop) == doctest::Approx(p).epsilon(tol<T>()));
  CHECK(double(e.foot_cop(1)) == doctest::Approx(0.13).epsilon(tol<T>()));
  CHECK(double(e.foot_cop_local(0)) == doctest::Approx(0.0075).epsilon(tol<T>()));

  poise::CopEstimator<T, FourFsr> fsr;
  Eigen::Matrix<T, 4, 1> h;
  h << T(1), T(2), T(3), T(4);  // (-0.03 - 0.02 + 0.03 + 0.12) / 10 = 0.01
  CHECK(double(fsr.update(h).cop) == doctest::Approx(0.01).epsilon(tol<T>()));
}

TEST_CASE_TEMPLATE("rejection rules: mask, NaN, Inf, negative, out of range", T, float, double) {
  poise::CopEstimator<T, poise::DoubleSupportEdges> est(poise::make_double_support_edges(T(0.07), T(0.02)));
  using F = Eigen::Matrix<T, 4, 1>;
  const T nan = std::numeric_limits<T>::quiet_NaN();
  const T inf = std::numeric_limits<T>::infinity();

  SUBCASE("a masked point is excluded and the CoP recomputed from the rest") {
    F f;
    f << T(100), T(10), T(10), T(10);  // RO reads garbage; mask it
    const auto e = est.update(f, 0b1110u);
    CHECK(poise::has(e.status, Status::point_excluded));
    CHECK(e.excluded_mask == 0b0001u);
    CHECK(double(e.cop) == doctest::Approx((-0.05 * 10 + 0.05 * 10 + 0.09 * 10) / 30.0).epsilon(tol<T>()));
  }
  SUBCASE("NaN and Inf readings exclude their point, never a NaN CoP") {
    for (T bad : {nan, inf, T(-inf)}) {
      F f;
      f << T(10), bad, T(10), T(10);
      const auto e = est.update(f);
      CHECK(poise::has(e.status, Status::non_finite_input));
      CHECK(e.excluded_mask == 0b0010u);
      CHECK(std::isfinite(double(e.cop)));
      CHECK(double(e.cop) == doctest::Approx((-0.09 * 10 + 0.05 * 10 + 0.09 * 10) / 30.0).epsilon(tol<T>()));
    }
  }
  SUBCASE("small negative readings are clipped to zero, large ones are faults") {
    F f;
    f << T(-0.3), T(10), T(10), T(10);
    auto e = est.update(f);
    CHECK(poise::has(e.status, Status::negative_force));
    CHECK(e.excluded_mask == 0u);
    CHECK(double(e.accepted(0)) == 0.0);
    CHECK(double(e.total_force) == doctest::Approx(30.0));
    f(0) = T(-5);
    e = est.update(f);
    CHECK(poise::has(e.status, Status::negative_force));
    CHECK(poise::has(e.status, Status::point_excluded));
    CHECK(e.excluded_mask == 0b0001u);
  }
  SUBCASE("a reading above max_force is excluded") {
    F f;
    f << T(10), T(10), T(2e4), T(10);
    const auto e = est.update(f);
    CHECK(e.excluded_mask == 0b0100u);
    CHECK(double(e.total_force) == doctest::Approx(30.0));
  }
  SUBCASE("airborne: all zero -> unloaded, CoP at the ankle midpoint") {
    const auto e = est.update(F::Zero());
    CHECK(poise::has(e.status, Status::unloaded));
    CHECK_FALSE(e.loaded);
    CHECK(double(e.cop) == 0.0);
    CHECK(poise::has(e.status, Status::foot_unloaded));
    CHECK(double(e.foot_cop(0)) == doctest::Approx(-0.07));
    CHECK(double(e.foot_cop_local(1)) == 0.0);
  }
  SUBCASE("noise below the threshold is not turned into a CoP") {
    F f;
    f << T(0.9), T(0), T(0), T(0.05);  // 0.95 N < min_force = 2 N
    const auto e = est.update(f);
    CHECK(poise::has(e.status, Status::unloaded));
    CHECK(double(e.cop) == 0.0);
  }
  SUBCASE("one foot unloaded (single support): its CoP is its ankle, the total is the other foot's") {
    F f;
    f << T(0), T(0.1), T(20), T(20);
    const auto e = est.update(f);
    CHECK(e.loaded);
    CHECK_FALSE(e.foot_loaded[0]);
    CHECK(e.foot_loaded[1]);
    CHECK(poise::has(e.status, Status::foot_unloaded));
    CHECK(double(e.foot_cop_local(0)) == 0.0);
    CHECK(double(e.foot_cop_local(1)) == doctest::Approx(0.0).scale(1.0));
  }
  SUBCASE("all points dead: unloaded, finite") {
    F f;
    f << nan, nan, nan, nan;
    const auto e = est.update(f);
    CHECK(e.excluded_mask == 0b1111u);
    CHECK(poise::has(e.status, Status::unloaded));
    CHECK(std::isfinite(double(e.cop)));
  }
}

TEST_CASE_TEMPLATE("config and geometry validation name the bad field", T, float, double) {
  poise::CopEstimatorConfig<T> c;
  CHECK(c.validate().ok());
  c.min_force = T(-1);
  c.negative_tolerance = std::numeric_limits<T>::quiet_NaN();
  const auto r = c.validate();
  CHECK_FALSE(r.ok());
  CHECK(r.mentions("cop.min_force"));
  CHECK(r.mentions("cop.negative_tolerance"));
  CHECK_FALSE(r.mentions("cop.max_force"));

  poise::DoubleSupportEdges<T> g = poise::make_double_support_edges(T(0.07), T(0.02));
  g.position(2) = std::numeric_limits<T>::quiet_NaN();
  poise::CopEstimator<T, poise::DoubleSupportEdges> est(g);
  CHECK(est.validate().mentions("geometry.position"));
  Eigen::Matrix<T, 4, 1> f;
  f << T(10), T(10), T(10), T(10);
  const auto e = est.update(f);  // corrupt geometry: a status and a finite output
  CHECK(poise::has(e.status, Status::invalid_config));
  CHECK(std::isfinite(double(e.cop)));
}
