// SPDX-License-Identifier: MIT
// The level-ground static map of law (26)'s feedforward (control/static_map.hpp) and the
// closed-form generalized gravity force G = dV/dphi of eq. (39)
// (ClosedChain::gravity_force): against an independent Richardson-extrapolated central
// difference of the potential along the inverse map, for several stance widths; the float
// table against the double one; phi(P) against the CoG it is meant to put over P.
#include <doctest/doctest.h>

#include <poise/control/static_map.hpp>
#include <poise/model/closed_chain.hpp>

#include <cmath>

namespace {

/// V(phi) = m_total g y_G at the posture of the inverse map (eqs. 22, 39), in double.
double potential(const poise::ClosedChain<double>& chain, double phi, double g) {
  const auto& p = chain.params();
  const double weight = g * (2 * p.leg_mass + p.body_mass + 2 * p.foot_mass);
  return weight * chain.cog(chain.inverse(phi).theta)(1);
}

/// dV/dphi by Richardson extrapolation of two central differences (error O(h^4)).
double potential_slope(const poise::ClosedChain<double>& chain, double phi, double g) {
  const double h = 1e-3;
  const double d1 = (potential(chain, phi + h, g) - potential(chain, phi - h, g)) / (2 * h);
  const double d2 = (potential(chain, phi + h / 2, g) - potential(chain, phi - h / 2, g)) / h;
  return (4 * d2 - d1) / 3;
}

}  // namespace

TEST_CASE("closed chain: G of eq. (39) in closed form equals dV/dphi by finite differences") {
  for (const double x_f : {0.05, 0.07, 0.09}) {
    for (const double m_f : {0.0, 0.08}) {
      poise::ClosedChainParams<double> p;
      p.half_stance = x_f;
      p.foot_mass = m_f;
      const poise::ClosedChain<double> chain(p);
      for (double phi = -0.5; phi <= 0.5 + 1e-12; phi += 0.05) {
        const auto post = chain.inverse(phi);
        REQUIRE(post.status == poise::Status::ok);
        const double g_exact = chain.gravity_force(post.theta, 9.81);
        const double g_fd = potential_slope(chain, phi, 9.81);
        CAPTURE(x_f);
        CAPTURE(m_f);
        CAPTURE(phi);
        CHECK(g_exact == doctest::Approx(g_fd).epsilon(1e-7).scale(1.0));
      }
      // Level ground, upright: no gravity torque; leaning toward +x lowers the CoG, so
      // V = m g y_G falls and G = dV/dphi < 0 (and > 0 leaning toward -x).
      CHECK(std::abs(chain.gravity_force(chain.inverse(0.0).theta, 9.81)) < 1e-12);
      CHECK(chain.gravity_force(chain.inverse(0.2).theta, 9.81) < 0.0);
      CHECK(chain.gravity_force(chain.inverse(-0.2).theta, 9.81) > 0.0);
    }
  }
}

TEST_CASE("closed chain: G is 0 for non-finite angles or invalid parameters") {
  const poise::ClosedChain<double> chain;
  Eigen::Vector4d theta = chain.inverse(0.1).theta;
  theta(1) = std::nan("");
  CHECK(chain.gravity_force(theta, 9.81) == 0.0);
  poise::ClosedChainParams<double> bad;
  bad.leg_length = -1.0;
  const poise::ClosedChain<double> invalid(bad);
  CHECK(invalid.gravity_force(chain.inverse(0.1).theta, 9.81) == 0.0);
}

TEST_CASE("static map: the float table matches the double one; phi(P) puts the CoG over P") {
  const poise::ClosedChain<double> chain_d;
  const poise::ClosedChain<float> chain_f;
  poise::StaticMap<double> map_d;
  poise::StaticMap<float> map_f;
  REQUIRE(map_d.build(chain_d, 9.81));
  REQUIRE(map_f.build(chain_f, 9.81f));
  double worst_g = 0.0, worst_phi = 0.0, worst_cog = 0.0;
  const double lo = map_d.cop_min(), hi = map_d.cop_max();
  for (int i = 0; i <= 200; ++i) {
    const double cop = lo + (hi - lo) * i / 200.0;
    worst_g = std::fmax(worst_g, std::abs(double(map_f.gravity(float(cop))) - map_d.gravity(cop)));
    worst_phi = std::fmax(worst_phi, std::abs(double(map_f.phi(float(cop))) - map_d.phi(cop)));
    // The table's own accuracy: linear interpolation between 65 nodes.
    worst_cog = std::fmax(worst_cog, std::abs(chain_d.cog(chain_d.inverse(map_d.phi(cop)).theta)(0) - cop));
  }
  MESSAGE("float vs double: G ", worst_g, " N m, phi ", worst_phi, " rad; CoG error ", worst_cog, " m");
  // A central difference with h = 1e-4 in float was off by up to 3e-3 N m.
  CHECK(worst_g < 2e-5);
  CHECK(worst_phi < 2e-6);
  CHECK(worst_cog < 1e-4);
  // Interpolated G equals the closed form at the interpolated posture (within the
  // interpolation error of the table) across the whole range.
  for (const double cop : {lo, 0.5 * lo, 0.0, 0.01, 0.5 * hi, hi}) {
    const double phi = map_d.phi(cop);
    CAPTURE(cop);
    CHECK(std::abs(map_d.gravity(cop) - chain_d.gravity_force(chain_d.inverse(phi).theta, 9.81)) < 2e-3);
  }
}
