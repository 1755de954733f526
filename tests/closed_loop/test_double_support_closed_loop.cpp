// SPDX-License-Identifier: MIT
// Closed-loop tests of the double-support weight shift (Section III, Fig. 4): the nonlinear
// 1-DoF model of poise/model/double_support_dynamics.hpp, integrated here with RK4, under
// poise::IntegralCopLaw (law 26: q = phi, error = P_d - P_CoP) sampled at 1 kHz with a
// zero-order hold.
//
// Robot: the paper's (M = 2.5, m = 1.25, L = 0.20, l = 0.1, l_B = 0.07, l_f = 0.02), uniform
// rods, x_f = 0.07 and 0.10, flat ground and alpha = 0.2 rad (tilted gravity, eqs. 50-51; the
// controller does not know the slope).
//
// The sensor: P_CoP is the model's exact ZMP (eq. 40) at the sampling instant, under the
// torque held since the previous sample (what the force sensors read just before the new
// torque is applied).
//
// Initial state: at rest in the stationary state for the initial CoP target, the law's
// integral initialized bumplessly to the holding torque G(phi_0), phi_d = phi_0 (the
// posture measured at the start; the integral absorbs K_p (phi - phi_d) at the end).
#include <doctest/doctest.h>

#include <poise/analysis/closed_loop.hpp>
#include <poise/analysis/gain_design.hpp>
#include <poise/analysis/stability.hpp>
#include <poise/model/double_support_dynamics.hpp>
#include <poise/control/integral_cop_law.hpp>

#include <algorithm>
#include <cmath>
#include <complex>
#include <cstdio>
#include <string>

namespace {

using Model = poise::DoubleSupportModel<double>;
using Gains = poise::DoubleSupportGains<double>;
using Poles = Eigen::Matrix<std::complex<double>, 3, 1>;

Model paper_robot(double x_f, double alpha) {
  poise::DoubleSupportModelConfig<double> c;  // defaults: the paper's masses and lengths, rods
  c.chain.half_stance = x_f;
  c.slope = alpha;
  return Model(c);
}

struct Run {
  double settle = 0.0;        ///< [s] last time |P - P_d| > band, after t_ref_end
  double final_error = 0.0;   ///< [m] |P - P_d| at the end
  double rms_shift = 0.0;     ///< [m] RMS of P - P_d until t_ref_end
  double max_tau = 0.0;       ///< [N m]
  double min_force = 1e9;     ///< [N] smallest F_all
  double t_end = 0.0;         ///< [s] simulated time
  bool settled = false;       ///< stayed inside the band for `hold` seconds before t_max
  bool limits_hit = false;    ///< the law saturated or clamped
};

// Reference: quintic ramp from p0 to p1 over [0, t_ramp] (t_ramp = 0: a step at t = 0).
double reference(double t, double p0, double p1, double t_ramp) {
  if (t_ramp <= 0.0) return p1;
  const double s = std::min(1.0, std::max(0.0, t / t_ramp));
  return p0 + (p1 - p0) * s * s * s * (10.0 - 15.0 * s + 6.0 * s * s);
}

// Simulate from rest at the stationary state for p0 while P_d goes to p1.
Run simulate(const Model& plant, const Gains& gains, double p0, double p1, double t_ramp, double band,
             double hold, double t_max) {
  Run out;
  poise::IntegralCopLawConfig<double> lc = poise::to_law_config(gains);
  lc.tau_limit = 20.0;       // [N m]
  lc.integral_limit = 30.0;  // [N m]
  poise::IntegralCopLaw<double> law(lc);
  const auto s0 = plant.stationary(p0);
  REQUIRE(poise::is_ok(s0.status));
  double phi = s0.phi, rate = 0.0;
  const double phi_d = s0.phi;
  REQUIRE(poise::is_ok(law.initialize_bumpless(s0.tau_phi, phi, rate, phi_d)));
  double tau = law.last_torque();
  const double dt = 1e-3;  // control period; one RK4 step per period (fastest pole ~ -40 1/s)
  auto accel = [&](double p, double w) { return plant.acceleration(p, w, tau); };
  double last_bad = 0.0, sum_sq = 0.0;
  int n_shift = 0;
  const int steps = static_cast<int>(std::lround(t_max / dt));
  for (int k = 0; k <= steps; ++k) {
    const double t = k * dt;
    const double pd = reference(t, p0, p1, t_ramp);
    const auto terms = plant.terms(phi);
    const auto meas = Model::cop(terms, rate, tau);  // what the force sensors read now
    out.min_force = std::min(out.min_force, meas.total_force);
    const double e = pd - meas.cop;
    if (t <= t_ramp) {
      sum_sq += e * e;
      ++n_shift;
    }
    if (std::abs(e) > band) last_bad = t;
    out.final_error = std::abs(e);
    out.t_end = t;
    if (t > t_ramp && t - last_bad >= hold) {
      out.settled = true;
      break;
    }
    poise::IntegralCopLawInput<double> in;
    in.q = phi;
    in.qdot = rate;
    in.q_d = phi_d;
    in.error = e;
    in.dt = dt;
    const auto o = law.update(in);
    if (poise::has(o.status, poise::Status::torque_saturated) ||
        poise::has(o.status, poise::Status::integrator_clamped)) {
      out.limits_hit = true;
    }
    tau = o.tau;  // zero-order hold over [t, t + dt]
    out.max_tau = std::max(out.max_tau, std::abs(tau));
    const double k1p = rate, k1v = Model::acceleration(terms, rate, tau);
    const double k2p = rate + dt / 2 * k1v, k2v = accel(phi + dt / 2 * k1p, rate + dt / 2 * k1v);
    const double k3p = rate + dt / 2 * k2v, k3v = accel(phi + dt / 2 * k2p, rate + dt / 2 * k2v);
    const double k4p = rate + dt * k3v, k4v = accel(phi + dt * k3p, rate + dt * k3v);
    phi += dt / 6 * (k1p + 2 * k2p + 2 * k3p + k4p);
    rate += dt / 6 * (k1v + 2 * k2v + 2 * k3v + k4v);
  }
  out.settle = std::max(0.0, last_bad - std::max(t_ramp, 0.0));
  out.rms_shift = n_shift > 0 ? std::sqrt(sum_sq / n_shift) : 0.0;
  return out;
}

std::string poles_text(const Poles& p) {
  std::string s;
  for (int i = 0; i < 3; ++i) {
    char buf[64];
    std::snprintf(buf, sizeof buf, "%s%.3f%+.3fj", i ? ", " : "", p(i).real(), p(i).imag());
    s += buf;
  }
  return s;
}

constexpr double target = 0.03;  // [m] CoP target of the weight shift
constexpr double ramp = 3.0;     // [s] quintic ramp 0 -> target

struct Designs {
  Gains paper{};  // (K_p, K_d, K_f) = (10, 5, 100): Section IV.E
  poise::GainDesign<double> lq;
  poise::GainDesign<double> placed;
  poise::DoubleSupportLinearization<double> lin;
};

Designs design(const Model& plant) {
  Designs d;
  const auto s = plant.stationary(target);  // designed at the stationary state of the target
  d.lin = plant.linearize(s);
  d.lq = poise::design_lq(plant, s, poise::LqWeights<double>{});  // diag(100, 1, 1e5), R = 1
  Poles want;
  want << std::complex<double>(-10, 0), std::complex<double>(-4, 3), std::complex<double>(-4, -3);
  d.placed = poise::design_pole_placement(plant, s, want);
  return d;
}

void ramp_scenario(double x_f, double alpha) {
  const Model plant = paper_robot(x_f, alpha);
  const Designs d = design(plant);
  REQUIRE(poise::is_ok(d.lq.status));
  REQUIRE(poise::is_ok(d.placed.status));
  const auto paper_check = poise::check_gains(d.lin, d.paper);
  REQUIRE(paper_check.left_half_plane);
  const double band = 5e-4;  // [m] settled: |P - P_d| stays below 0.5 mm ...
  const double hold = 3.0;   // [s] ... for at least 3 s

  const Run rp = simulate(plant, d.paper, 0.0, target, ramp, band, hold, 40.0);
  const Run rl = simulate(plant, d.lq.gains, 0.0, target, ramp, band, hold, 15.0);
  const Run rc = simulate(plant, d.placed.gains, 0.0, target, ramp, band, hold, 15.0);
  for (const Run* r : {&rp, &rl, &rc}) {
    // Settled: after `settle`, |P - P_d| < 0.5 mm (< 1 mm) for the `hold` seconds simulated.
    CHECK(r->settled);
    CHECK(r->final_error < band);
    CHECK_FALSE(r->limits_hit);
    CHECK(r->min_force > 0.0);
  }
  // The designed gains settle clearly faster (at least 2x; in fact far more).
  CHECK(rl.settle * 2.0 < rp.settle);
  CHECK(rc.settle * 2.0 < rp.settle);
  // They also track the shift itself more closely.
  CHECK(rl.rms_shift < rp.rms_shift);
  CHECK(rc.rms_shift < rp.rms_shift);

  MESSAGE("ramp 0 -> " << target << " m in " << ramp << " s, x_f = " << x_f << ", alpha = " << alpha
          << "\n  paper (K_p, K_d, K_f) = (10, 5, 100): poles " << poles_text(paper_check.poles)
          << "; settles " << rp.settle << " s after the ramp (0.5 mm band), RMS during ramp "
          << rp.rms_shift * 1e3 << " mm, max |tau| " << rp.max_tau << " N m"
          << "\n  LQ (" << d.lq.gains.kp << ", " << d.lq.gains.kd << ", " << d.lq.gains.kf << "): poles "
          << poles_text(d.lq.check.poles) << "; settles " << rl.settle << " s, RMS " << rl.rms_shift * 1e3
          << " mm, max |tau| " << rl.max_tau << " N m"
          << "\n  poles (-10, -4+-3j) (" << d.placed.gains.kp << ", " << d.placed.gains.kd << ", "
          << d.placed.gains.kf << "): settles " << rc.settle << " s, RMS " << rc.rms_shift * 1e3
          << " mm, max |tau| " << rc.max_tau << " N m");
}

void step_scenario(double x_f, double alpha) {
  // A 5 mm step of P_d at the target (from rest at target - 5 mm): 2 % settling time.
  const Model plant = paper_robot(x_f, alpha);
  const Designs d = design(plant);
  REQUIRE(poise::is_ok(d.lq.status));
  REQUIRE(poise::is_ok(d.placed.status));
  const double step = 0.005;
  const double band = 0.02 * step;
  const double hold = 2.0;
  const Run rp = simulate(plant, d.paper, target - step, target, 0.0, band, hold, 40.0);
  const Run rl = simulate(plant, d.lq.gains, target - step, target, 0.0, band, hold, 10.0);
  const Run rc = simulate(plant, d.placed.gains, target - step, target, 0.0, band, hold, 10.0);
  for (const Run* r : {&rp, &rl, &rc}) {
    CHECK(r->settled);
    CHECK_FALSE(r->limits_hit);
  }
  CHECK(rl.settle * 2.0 < rp.settle);
  CHECK(rc.settle * 2.0 < rp.settle);
  // The 2 % settling time follows the slowest pole: about 4 / |Re p|; with the
  // non-minimum-phase CoP response it is of that order, not much smaller.
  const auto paper_check = poise::check_gains(d.lin, d.paper);
  const double slow_paper = -paper_check.max_real_part;
  CHECK(rp.settle > 2.0 / slow_paper);
  CHECK(rp.settle < 6.0 / slow_paper);
  MESSAGE("5 mm step at P_d = " << target << " m, x_f = " << x_f << ", alpha = " << alpha
          << ": 2% settling time paper " << rp.settle << " s, LQ " << rl.settle << " s, poles (-10, -4+-3j) "
          << rc.settle << " s");
}

}  // namespace

TEST_SUITE_BEGIN("double support closed loop");

TEST_CASE("double support closed loop: ramp, x_f = 0.07, flat") { ramp_scenario(0.07, 0.0); }
TEST_CASE("double support closed loop: ramp, x_f = 0.07, slope 0.2") { ramp_scenario(0.07, 0.2); }
TEST_CASE("double support closed loop: ramp, x_f = 0.10, flat") { ramp_scenario(0.10, 0.0); }
TEST_CASE("double support closed loop: ramp, x_f = 0.10, slope 0.2") { ramp_scenario(0.10, 0.2); }
TEST_CASE("double support closed loop: step, x_f = 0.07, flat") { step_scenario(0.07, 0.0); }
TEST_CASE("double support closed loop: step, x_f = 0.07, slope 0.2") { step_scenario(0.07, 0.2); }
TEST_CASE("double support closed loop: step, x_f = 0.10, flat") { step_scenario(0.10, 0.0); }
TEST_CASE("double support closed loop: step, x_f = 0.10, slope 0.2") { step_scenario(0.10, 0.2); }

TEST_CASE("double support closed loop: the printed eq. (41) sign falls over") {
  // Same law with the integrand P_CoP - P_d (eqs. 41, 43): it diverges from the equilibrium.
  const Model plant = paper_robot(0.07, 0.0);
  const auto s0 = plant.stationary(0.0);
  poise::IntegralCopLawConfig<double> lc;  // paper gains (10, 5, 100)
  poise::IntegralCopLaw<double> law(lc);
  double phi = s0.phi + 1e-3, rate = 0.0, tau = 0.0;
  law.initialize_bumpless(s0.tau_phi, phi, rate, s0.phi);
  const double dt = 1e-3;
  double t_fall = -1.0;
  for (int k = 0; k < 8000; ++k) {
    const auto meas = plant.cop(phi, rate, tau);
    poise::IntegralCopLawInput<double> in;
    in.q = phi;
    in.qdot = rate;
    in.q_d = s0.phi;
    in.error = -(0.0 - meas.cop);  // printed sign
    in.dt = dt;
    tau = law.update(in).tau;
    auto accel = [&](double p, double w) { return plant.acceleration(p, w, tau); };
    const double k1p = rate, k1v = accel(phi, rate);
    const double k2p = rate + dt / 2 * k1v, k2v = accel(phi + dt / 2 * k1p, rate + dt / 2 * k1v);
    const double k3p = rate + dt / 2 * k2v, k3v = accel(phi + dt / 2 * k2p, rate + dt / 2 * k2v);
    const double k4p = rate + dt * k3v, k4v = accel(phi + dt * k3p, rate + dt * k3v);
    phi += dt / 6 * (k1p + 2 * k2p + 2 * k3p + k4p);
    rate += dt / 6 * (k1v + 2 * k2v + 2 * k3v + k4v);
    if (std::abs(phi - s0.phi) > 0.3) {
      t_fall = k * dt;
      break;
    }
  }
  CHECK(t_fall > 0.0);
  // Growth rate about +1.43 1/s: from 1 mrad to 0.3 rad takes about ln(300) / 1.43 = 4 s.
  CHECK(t_fall < 6.0);
  MESSAGE("printed eq. (41) sign: |phi - phibar| > 0.3 rad after " << t_fall << " s (from a 1 mrad offset)");
}

TEST_SUITE_END();
