#include <doctest/doctest.h>
#include <poise/poise.hpp>

TEST_CASE_TEMPLATE("smoke", T, float, double) {
  poise::CopEstimator<T, poise::DoubleSupportEdges> est(poise::make_double_support_edges<T>(T(0.07), T(0.02)));
  Eigen::Matrix<T, 4, 1> f; f << T(10), T(10), T(10), T(10);
  auto e = est.update(f);
  CHECK(e.cop == doctest::Approx(0.0));
}
