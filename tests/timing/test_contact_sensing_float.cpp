// SPDX-License-Identifier: MIT
// ContactSensing in float over 10^7 ticks (about 2.8 h at 1 kHz): the covariance stays
// symmetric positive definite (Joseph form) and the estimate right. In this optimised runner
// (like the float time tests): unoptimised it takes minutes.
#include <doctest/doctest.h>
#include <poise/contact/double_support.hpp>
#include <poise/contact/edge_pair.hpp>
#include <poise/estimation/contact_sensing.hpp>

#include "unit/contact_sensing_support.hpp"

#include <Eigen/Dense>

#include <cmath>
#include <random>

namespace {
template <typename S>
using Layout = poise::TwoFeet<S, poise::EdgePair>;
}  // namespace

TEST_CASE("contact sensing: float over 10^7 ticks keeps a symmetric positive definite covariance") {
  // About 2.8 h at 1 kHz in float with 1 N of noise and a 2 N offset jump every 1000 s on a
  // rotating cell: the covariance stays symmetric with positive eigenvalues (Joseph form),
  // the offsets and the load stay right.
  using S = float;
  const Layout<S> geo(S(0.07), poise::EdgePair<S>(S(0.02)));
  poise_test::SyntheticWalk<S, Layout> walk(geo);
  poise::ContactSensingConfig<S> c;
  c.enabled = true;
  poise::ContactSensing<S, Layout> est(geo, c);
  poise::ContactSensing<S, Layout>::Input in;
  poise::ContactSensing<S, Layout>::Estimate out;
  std::mt19937 rng(11);
  std::normal_distribution<float> noise(0.f, 1.f);
  Eigen::Vector4d truth = Eigen::Vector4d::Zero();
  const long long ticks = 10000000;
  double worst_asym = 0, min_eig = 1e9;
  for (long long k = 0; k < ticks; ++k) {
    if (k > 0 && k % 1000000 == 0) truth((k / 1000000) % 4) += ((k / 1000000) % 2 ? 2.0 : -2.0);
    const auto tk = walk.at(k);
    for (int i = 0; i < 4; ++i) in.forces(i) = float(tk.force(i) + truth(i)) + noise(rng);
    in.air_mask = tk.air;
    in.single_support = tk.single;
    est.update(in, 0.001f, out);
    if (k % 100000 == 99999) {
      const Eigen::Matrix<double, 5, 5> P = est.covariance().cast<double>();
      worst_asym = std::max(worst_asym, (P - P.transpose()).cwiseAbs().maxCoeff());
      min_eig = std::min(min_eig, Eigen::SelfAdjointEigenSolver<Eigen::Matrix<double, 5, 5>>(P).eigenvalues().minCoeff());
    }
  }
  CHECK(worst_asym < 1e-6);
  CHECK(min_eig > 0.0);
  for (int i = 0; i < 4; ++i) CHECK(std::abs(double(out.offsets(i)) - truth(i)) < 0.3);
  CHECK(std::abs(double(out.load) - walk.weight) / walk.weight < 0.01);
}
