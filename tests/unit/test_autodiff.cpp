// SPDX-License-Identifier: MIT
// Every component compiles and runs with Eigen's AutoDiffScalar, and the derivatives it
// yields match hand-derived ones.
#include <doctest/doctest.h>
#include <poise/core/autodiff.hpp>
#include <poise/poise.hpp>

using Ad = Eigen::AutoDiffScalar<Eigen::Matrix<double, 1, 1>>;

namespace {
Ad variable(double v) { return Ad(v, Eigen::Matrix<double, 1, 1>::Constant(1.0)); }
}  // namespace

TEST_CASE("autodiff: dP_CoP/dF_LO of eq. (18) equals (x_LO - P) / F_all") {
  poise::CopEstimator<Ad, poise::DoubleSupportEdges> est(poise::make_double_support_edges(Ad(0.07), Ad(0.02)));
  Eigen::Matrix<Ad, 4, 1> f;
  f << Ad(5), Ad(10), Ad(20), variable(15.0);
  const auto e = est.update(f);
  const double p = e.cop.value();
  CHECK(p == doctest::Approx(0.028));
  // d/dF_LO [sum F_i x_i / sum F_i] = (x_LO - P) / F_all
  CHECK(e.cop.derivatives()(0) == doctest::Approx((0.09 - p) / 50.0));
}

TEST_CASE("autodiff: the balance law's torque is linear in the error with slope K_f dt") {
  poise::IntegralCopLaw<Ad>::Config c;
  c.kp = Ad(10);
  c.kd = Ad(5);
  c.kf = Ad(100);
  poise::IntegralCopLaw<Ad> law(c);
  poise::IntegralCopLaw<Ad>::Input in;
  in.q = Ad(0.1);
  in.qdot = Ad(0.2);
  in.q_d = Ad(0.0);
  in.error = variable(0.01);
  in.dt = Ad(0.001);
  const auto out = law.update(in);
  // tau = -5 * 0.2 + 10 * (0 - 0.1) + 100 * 0.01 * 0.001 = -1.999
  CHECK(out.tau.value() == doctest::Approx(-1.999));
  CHECK(out.tau.derivatives()(0) == doctest::Approx(100 * 0.001));
  CHECK(out.status == poise::Status::ok);
}

TEST_CASE("autodiff: closed chain phi, CoG and inverse map") {
  poise::ClosedChainParams<Ad> p;
  p.half_stance = Ad(0.10);
  poise::ClosedChain<Ad> chain(p);
  const auto posture = chain.inverse(variable(0.3));
  REQUIRE(posture.status == poise::Status::ok);
  // d phi / d phi through the inverse map and eq. (25) is exactly 1.
  CHECK(poise::ClosedChain<Ad>::phi(posture.theta).derivatives()(0) == doctest::Approx(1.0));
  // The closure residual (eq. 29) stays 0 along the map, so its derivative is 0.
  CHECK(poise::ClosedChain<Ad>::closure_residual(posture.theta).derivatives()(0) ==
        doctest::Approx(0.0).scale(1.0));
  const auto jac = chain.jacobian(posture.theta);
  for (int i = 0; i < 4; ++i)
    CHECK(posture.theta(i).derivatives()(0) == doctest::Approx(jac.j(i).value()).epsilon(1e-9));
}
