// SPDX-License-Identifier: MIT
// make_stepping_config (analysis/stepping_config_builder.hpp): the settings for a robot from
// its dimensions, checked against hand calculations, and the cross-checks of
// LateralSteppingConfig::validate() that refuse settings a robot cannot use.
#include <doctest/doctest.h>
#include <poise/poise.hpp>

#include <Eigen/Geometry>

#include <cmath>
#include <complex>
#include <limits>

namespace {

using Params = poise::ClosedChainParams<double>;

/// The Box2D reference robot scaled: lengths by `k`, masses by `mu`.
Params similar(double k, double mu) {
  Params p = poise::stepping_reference_robot<double>();
  p.leg_length *= k;
  p.leg_com *= k;
  p.half_hip_width *= k;
  p.half_foot_width *= k;
  p.half_stance *= k;
  p.body_mass *= mu;
  p.leg_mass *= mu;
  p.foot_mass *= mu;
  return p;
}

constexpr double kWref = (2.5 + 2.0 * 1.25 + 2.0 * 0.08) * 9.81;  // 50.6196 N

}  // namespace

TEST_CASE("builder: the reference robot gets the shipped defaults") {
  const Params ref = poise::stepping_reference_robot<double>();
  poise::SteppingBuildInfo info;
  const auto c = poise::make_stepping_config(ref, 9.81, poise::SteppingDesign<double>(), &info);
  const poise::LateralSteppingConfig<double> d;
  CHECK(c.validate().ok());
  // x_f - 0.2 l_f = 0.07 - 0.004 = 0.066 m (the threshold tuned at x_f = 0.07).
  CHECK(c.phases.shift.threshold == doctest::Approx(0.066).epsilon(1e-12));
  CHECK(c.phases.shift.hysteresis == doctest::Approx(0.002).epsilon(1e-12));
  CHECK(c.double_support.shift_target_inset == 0.0);
  CHECK(c.phases.touchdown.force_threshold == doctest::Approx(d.phases.touchdown.force_threshold).epsilon(1e-12));
  CHECK(c.phases.safety.min_total_load == doctest::Approx(d.phases.safety.min_total_load).epsilon(1e-12));
  CHECK(c.double_support.landing.min_load == doctest::Approx(d.double_support.landing.min_load).epsilon(1e-12));
  CHECK(c.sensing.cop.min_force == doctest::Approx(d.sensing.cop.min_force).epsilon(1e-12));
  CHECK(c.sensing.cop.min_foot_force == doctest::Approx(d.sensing.cop.min_foot_force).epsilon(1e-12));
  CHECK(c.single_support.swing.lift.height == doctest::Approx(d.single_support.swing.lift.height).epsilon(1e-12));
  CHECK(c.single_support.law.kp == doctest::Approx(d.single_support.law.kp).epsilon(1e-12));
  CHECK(c.single_support.law.kd == doctest::Approx(d.single_support.law.kd).epsilon(1e-12));
  CHECK(c.single_support.law.kf == doctest::Approx(d.single_support.law.kf).epsilon(1e-12));
  // The hips' PD: LateralSteppingConfig's (200, 5) placed again for the default 3 ms untold
  // latency (next test case); with no margin it is the default.
  CHECK(c.single_support.swing.hip_kd == doctest::Approx(2.0251).epsilon(1e-4));
  CHECK(c.single_support.swing.hip_kp == doctest::Approx(163.75).epsilon(1e-4));
  poise::SteppingDesign<double> ideal;
  ideal.latency_margin = 0.0;
  const auto c0 = poise::make_stepping_config(ref, 9.81, ideal);
  CHECK(c0.single_support.swing.hip_kd == doctest::Approx(d.single_support.swing.hip_kd).epsilon(1e-12));
  CHECK(c0.single_support.swing.hip_kp == doctest::Approx(d.single_support.swing.hip_kp).epsilon(1e-12));
  // The real-robot estimators are the default: offset estimation on, the 20 Hz low-pass.
  CHECK(c.sensing.offsets.enabled);
  CHECK(c.sensing.force_filter_hz == doctest::Approx(d.sensing.force_filter_hz).epsilon(1e-12));
  CHECK(d.sensing.force_filter_hz == 20.0);
  for (int i = 0; i < 4; ++i) CHECK(c.limits.torque(i) == doctest::Approx(d.limits.torque(i)).epsilon(1e-12));
  CHECK(c.double_support.split.torque_scale == doctest::Approx(1.0).epsilon(1e-12));
  // Law (26): the poles the tuned gains (40, 5, 600) give this robot, placed again.
  CHECK(info.gains_from_model);
  CHECK(info.omega == doctest::Approx(7.3183).epsilon(1e-4));
  CHECK(c.double_support.law.kp == doctest::Approx(40.0).epsilon(1e-5));
  CHECK(c.double_support.law.kd == doctest::Approx(5.0).epsilon(1e-5));
  CHECK(c.double_support.law.kf == doctest::Approx(600.0).epsilon(1e-5));
  CHECK(c.double_support.law.tau_limit == doctest::Approx(12.0).epsilon(1e-12));
}

namespace {
// The hips' loop of the builder's model, evaluated directly: L(j w) = (kd j w + kp)
// e^(-j w tau) / (I (j w)^2) on the leg's inertia I with the delay tau.
std::complex<double> hip_loop(double inertia, double kd, double kp, double tau, double w) {
  const std::complex<double> jw(0.0, w);
  return (kd * jw + kp) * std::exp(-jw * tau) / (inertia * jw * jw);
}
}  // namespace

TEST_CASE("builder: the hips' PD for the default 3 ms untold latency; the low-pass in pendulum time") {
  // Reference leg: I = m ((L - l)^2 + L^2 / 12) + m_f L^2 = 1.25 (0.01 + 0.04 / 12) + 0.08 * 0.04
  // = 0.0198667 kg m^2. Loop delay tau = 3 ms + 1.5 * 1 ms = 4.5 ms. The ideal (200, 5) cross
  // over at 254.7 1/s (I^2 w^4 = 25 w^2 + 200^2), where the delay lags 1.146 rad > 0.55: so
  // the PD is placed at omega_c = 0.55 / tau = 122.22 1/s with the lead 25 deg + 0.55 rad =
  // 0.98633 rad: kd = I omega_c sin(lead) = 2.0251, kp = I omega_c^2 cos(lead) = 163.75.
  const Params ref = poise::stepping_reference_robot<double>();
  const double inertia = 1.25 * (0.01 + 0.04 / 12.0) + 0.08 * 0.04;
  const auto c = poise::make_stepping_config(ref);
  const double kd = c.single_support.swing.hip_kd, kp = c.single_support.swing.hip_kp;
  CHECK(kd == doctest::Approx(inertia * 122.222 * std::sin(0.986332)).epsilon(1e-4));
  CHECK(kp == doctest::Approx(inertia * 122.222 * 122.222 * std::cos(0.986332)).epsilon(1e-4));
  // The loop itself: unit gain at 122.22 1/s, 25 degrees (0.436332 rad) from -180 there.
  const std::complex<double> at_wc = hip_loop(inertia, kd, kp, 0.0045, 0.55 / 0.0045);
  CHECK(std::abs(at_wc) == doctest::Approx(1.0).epsilon(1e-9));
  CHECK(std::arg(at_wc) + 3.14159265358979 == doctest::Approx(0.436332).epsilon(1e-9));
  // 6 ms of margin: tau = 7.5 ms, omega_c = 73.333 1/s: kd 1.2150, kp 58.95.
  poise::SteppingDesign<double> slow;
  slow.latency_margin = 0.006;
  const auto c6 = poise::make_stepping_config(ref, 9.81, slow);
  CHECK(c6.single_support.swing.hip_kd == doctest::Approx(1.2150).epsilon(1e-4));
  CHECK(c6.single_support.swing.hip_kp == doctest::Approx(58.95).epsilon(1e-4));
  CHECK(std::abs(hip_loop(inertia, c6.single_support.swing.hip_kd, c6.single_support.swing.hip_kp, 0.0075,
                          0.55 / 0.0075)) == doctest::Approx(1.0).epsilon(1e-9));
  // A slow loop with gains that already meet the specification keeps them: no margin, tau =
  // 1.5 ms: the ideal crossover 254.7 1/s lags 0.382 rad, the margin is 59 degrees.
  poise::SteppingDesign<double> none;
  none.latency_margin = 0.0;
  const auto c0 = poise::make_stepping_config(ref, 9.81, none);
  CHECK(c0.single_support.swing.hip_kd == 5.0);
  CHECK(c0.single_support.swing.hip_kp == 200.0);
  // No margin, 1 ms told: tau = 2.5 ms, the ideal lags 0.64 rad > 0.55: omega_c = 220 1/s,
  // kd = I 220 sin(0.98633) = 3.6450; I 220^2 cos(0.98633) = 530.6 is above the ideal 200,
  // so kp stays 200 (a lower kp only adds lead).
  poise::SteppingDesign<double> told;
  told.latency_margin = 0.0;
  told.latency = 0.001;
  const auto c1 = poise::make_stepping_config(ref, 9.81, told);
  CHECK(c1.single_support.swing.hip_kd == doctest::Approx(inertia * 220.0 * std::sin(0.986332)).epsilon(1e-4));
  CHECK(c1.single_support.swing.hip_kp == 200.0);
  // The force low-pass is 20 Hz / s_t: L = 0.25 m gives s_t = sqrt(0.25 / 0.2) = 1.1180,
  // 17.889 Hz; under g = 9.81 / 4 on the reference s_t = 2, 10 Hz.
  Params p = ref;
  p.leg_length = 0.25;
  p.leg_com = 0.125;
  CHECK(poise::make_stepping_config(p).sensing.force_filter_hz == doctest::Approx(17.8885).epsilon(1e-4));
  CHECK(poise::make_stepping_config(ref, 9.81 / 4.0).sensing.force_filter_hz == doctest::Approx(10.0).epsilon(1e-12));
}

TEST_CASE("builder: law (26) by coefficient matching, independent of Ackermann") {
  // The closed loop Mbar s^3 + (K_d - K_f |Pbar| Mbar) s^2 + (K_p + G') s + K_f Sbar
  // (docs/gain_design.md) with the poles omega * normalized_poles: K_f = Mbar c0 / Sbar,
  // K_p = Mbar c1 - G', K_d = Mbar c2 + K_f |Pbar| Mbar.
  Params p = poise::stepping_reference_robot<double>();
  p.half_stance = 0.09;
  p.half_foot_width = 0.03;
  p.leg_length = 0.25;
  const auto c = poise::make_stepping_config(p);
  poise::DoubleSupportModelConfig<double> mc;
  mc.chain = p;
  const poise::DoubleSupportModel<double> model(mc);
  const auto lin = model.linearize(model.stationary(0.045));
  const double w = std::sqrt(-lin.d_gravity_torque / lin.mass);
  const double re = -1.513774 * w, im = 0.795942 * w, r3 = -0.553721 * w;
  // (s - r3)(s^2 - 2 re s + re^2 + im^2)
  const double q = re * re + im * im;
  const double c2 = -2.0 * re - r3, c1 = q + 2.0 * re * r3, c0 = -r3 * q;
  const double kf = lin.mass * c0 / lin.d_static_cop;
  const double kp = lin.mass * c1 - lin.d_gravity_torque;
  const double kd = lin.mass * c2 + kf * std::fabs(lin.cop_torque_gain) * lin.mass;
  CHECK(c.double_support.law.kp == doctest::Approx(kp).epsilon(1e-8));
  CHECK(c.double_support.law.kd == doctest::Approx(kd).epsilon(1e-8));
  CHECK(c.double_support.law.kf == doctest::Approx(kf).epsilon(1e-8));
}

TEST_CASE("builder: x_f = 0.09 m, the issue's robot") {
  Params p = poise::stepping_reference_robot<double>();
  p.half_stance = 0.09;
  const auto c = poise::make_stepping_config(p);
  CHECK(c.validate().ok());
  CHECK(c.phases.shift.threshold == doctest::Approx(0.086).epsilon(1e-12));  // 0.09 - 0.2 * 0.02
  // The defaults (0.066 m absolute) lie 24 mm inside the ankle, 4 mm off the sole: refused.
  poise::LateralSteppingConfig<double> d;
  d.robot.chain = p;
  const auto r = d.validate();
  CHECK_FALSE(r.ok());
  CHECK(r.mentions("phases.shift.threshold"));
  // A wider sole (l_f = 0.035) moves the threshold 7 mm before the ankle: 0.07 - 0.007.
  Params wide = poise::stepping_reference_robot<double>();
  wide.half_foot_width = 0.035;
  CHECK(poise::make_stepping_config(wide).phases.shift.threshold == doctest::Approx(0.063).epsilon(1e-12));
}

TEST_CASE("builder: a geometrically similar robot scales by weight, length and pendulum time") {
  // Lengths x1.5, masses x2: s_W = 2, s_T = 3, s_A = 3, s_t = sqrt(1.5).
  const Params p = similar(1.5, 2.0);
  const auto c = poise::make_stepping_config(p);
  CHECK(c.validate().ok());
  const double st = std::sqrt(1.5);
  CHECK(c.phases.shift.threshold == doctest::Approx(0.099).epsilon(1e-12));  // 0.105 - 0.006
  CHECK(c.phases.touchdown.force_threshold == doctest::Approx(3.0).epsilon(1e-12));
  CHECK(c.phases.safety.min_total_load == doctest::Approx(4.0).epsilon(1e-12));
  CHECK(c.double_support.landing.min_load == doctest::Approx(8.0).epsilon(1e-12));
  CHECK(c.single_support.swing.lift.height == doctest::Approx(0.0225).epsilon(1e-12));  // 0.075 * 0.30
  CHECK(c.limits.torque(1) == doctest::Approx(24.0).epsilon(1e-12));
  CHECK(c.limits.torque(0) == doctest::Approx(6.0).epsilon(1e-12));
  CHECK(c.single_support.law.kd == doctest::Approx(2.0 * 3.0 * st).epsilon(1e-12));
  CHECK(c.single_support.law.kf == doctest::Approx(300.0 * 2.0 / st).epsilon(1e-12));
  // Pole placement on a similar robot scales like the dimensional rule (Mbar ~ mu k^2,
  // G' ~ mu k, Sbar ~ k, Pbar ~ 1/mu, omega ~ k^-1/2): (40 s_T, 5 s_T s_t, 600 s_W / s_t).
  CHECK(c.double_support.law.kp == doctest::Approx(120.0).epsilon(1e-5));
  CHECK(c.double_support.law.kd == doctest::Approx(15.0 * st).epsilon(1e-5));
  CHECK(c.double_support.law.kf == doctest::Approx(1200.0 / st).epsilon(1e-5));
  poise::SteppingDesign<double> scaled;
  scaled.gain_rule = poise::DoubleSupportGainRule::scaled;
  poise::SteppingBuildInfo info;
  const auto s = poise::make_stepping_config(p, 9.81, scaled, &info);
  CHECK_FALSE(info.gains_from_model);
  CHECK(s.double_support.law.kp == doctest::Approx(120.0).epsilon(1e-12));
  CHECK(s.double_support.law.kd == doctest::Approx(15.0 * st).epsilon(1e-12));
  CHECK(s.double_support.law.kf == doctest::Approx(1200.0 / st).epsilon(1e-12));
  CHECK(kWref == doctest::Approx(50.6196).epsilon(1e-9));
}

namespace {
/// Whether the closed chain can bring its CoG to x [m] in double support, by brute force: a
/// scan of phi in 10^5 steps of [0, pi/2] from the upright posture, stopped at the first
/// posture inverse() does not find in range (independent of ClosedChain::cog_reach's
/// 256 samples and bisection). On a slope alpha [rad], x is a horizontal distance toward the
/// uphill foot: the ground frame's CoG (x_G, y_G) rotated by alpha, the uphill (+x) end up,
/// puts the CoG at x_G cos alpha - y_G sin alpha.
bool cog_reaches(const poise::ClosedChainParams<double>& p, double x, double alpha = 0.0) {
  const poise::ClosedChain<double> chain(p);
  const Eigen::Rotation2D<double> ground(alpha);  // ground frame -> world
  for (int k = 0; k <= 100000; ++k) {
    const auto post = chain.inverse(1.5707963267948966 * k / 100000.0);
    if (post.status != poise::Status::ok) return false;
    if ((ground * chain.cog(post.theta))(0) >= x) return true;
  }
  return false;
}
}  // namespace

TEST_CASE("closed chain: cog_reach against a brute-force scan and the loop's closing limit") {
  // The reference robot reaches far beyond its ankle; a wide stance on narrow hips
  // (x_f = 0.135, L = 0.30, l_B = 0.07 m) does not: its loop cannot close beyond
  // x_f sin(phi) = l_B (phi = asin(0.07 / 0.135) = 0.5452 rad), and a hip leaves (0, pi)
  // before that.
  for (double xf : {0.05, 0.07, 0.09, 0.105, 0.135}) {
    for (double len : {0.15, 0.20, 0.30}) {
      poise::ClosedChainParams<double> p = poise::stepping_reference_robot<double>();
      p.half_stance = xf;
      p.leg_length = len;
      p.leg_com = len / 2;
      const poise::ClosedChain<double> chain(p);
      const double reach = chain.cog_reach();
      CAPTURE(xf);
      CAPTURE(len);
      // The brute force reaches 0.1 mm less, not 0.1 mm more.
      CHECK(cog_reaches(p, reach - 1e-4));
      CHECK_FALSE(cog_reaches(p, reach + 1e-4));
    }
  }
  poise::ClosedChainParams<double> wide = poise::stepping_reference_robot<double>();
  wide.half_stance = 0.135;
  wide.leg_length = 0.30;
  wide.leg_com = 0.15;
  const poise::ClosedChain<double> chain(wide);
  CHECK(chain.inverse(std::asin(0.07 / 0.135) + 1e-6).status != poise::Status::ok);  // no real root
  CHECK(chain.cog_reach() < 0.135 - 0.02);  // not even over the sole's inner edge
  CHECK(std::abs(chain.cog_reach(0.0)) < 1e-15);  // upright: x_G = 0
  CHECK(chain.cog_reach(-1.0) == 0.0);  // invalid phi_max
}

namespace {
/// The most the CoG gets past the uphill ankle on a slope alpha [rad], x_f cos alpha
/// subtracted, from the geometry alone (no ClosedChain): ankle angles theta_RA = s + phi,
/// theta_LA = s - phi (eq. 25), legs along (sin theta_RA, cos theta_RA) from (-x_f, 0) and
/// (-sin theta_LA, cos theta_LA) from (x_f, 0); s from the loop's closure |hip_L - hip_R| =
/// 2 l_B by Newton, continued from upright in steps of 1e-5 rad of phi; the scan ends where
/// the closure has no root or a hip's angle between leg and body leaves (0, pi) (the cross
/// product changes sign). CoG: each leg's mass l from its ankle, the body's at the hips'
/// midpoint, the feet's at the ankles; rotated by alpha into the world.
double margin_by_geometry(const poise::ClosedChainParams<double>& p, double alpha) {
  const double L = p.leg_length, l = p.leg_com, xf = p.half_stance, lb = p.half_hip_width;
  const double total = p.body_mass + 2 * p.leg_mass + 2 * p.foot_mass;
  auto cross = [](const Eigen::Vector2d& a, const Eigen::Vector2d& b) { return a(0) * b(1) - a(1) * b(0); };
  struct Pose {
    Eigen::Vector2d ar, al, hr, hl;
  };
  auto pose = [&](double s, double phi) {
    Pose q;
    q.ar = Eigen::Vector2d(-xf, 0);
    q.al = Eigen::Vector2d(xf, 0);
    q.hr = q.ar + L * Eigen::Vector2d(std::sin(s + phi), std::cos(s + phi));
    q.hl = q.al + L * Eigen::Vector2d(-std::sin(s - phi), std::cos(s - phi));
    return q;
  };
  auto closure = [&](double s, double phi) {
    const Pose q = pose(s, phi);
    return (q.hl - q.hr).norm() - 2 * lb;
  };
  double s = std::asin((xf - lb) / L);  // upright: 2 x_f - 2 L sin s = 2 l_B
  const Pose up = pose(s, 0);
  const double sign_r = cross(up.hl - up.hr, up.ar - up.hr), sign_l = cross(up.hr - up.hl, up.al - up.hl);
  double best = -1e9;
  for (int k = 0; k <= 157080; ++k) {
    const double phi = 1e-5 * k;
    bool ok = false;
    for (int it = 0; it < 30; ++it) {
      const double f0 = closure(s, phi), d = (closure(s + 1e-7, phi) - closure(s - 1e-7, phi)) / 2e-7;
      if (!(std::abs(d) > 1e-9)) break;
      const double step = f0 / d;
      s -= step;
      if (std::abs(step) < 1e-13) {
        ok = std::abs(closure(s, phi)) < 1e-10;
        break;
      }
    }
    if (!ok) break;
    const Pose q = pose(s, phi);
    if (cross(q.hl - q.hr, q.ar - q.hr) * sign_r <= 0 || cross(q.hr - q.hl, q.al - q.hl) * sign_l <= 0) break;
    const Eigen::Vector2d ur = (q.hr - q.ar) / L, ul = (q.hl - q.al) / L;
    const Eigen::Vector2d g = (p.leg_mass * (q.ar + l * ur + q.al + l * ul) + p.body_mass * 0.5 * (q.hr + q.hl) +
                               p.foot_mass * (q.ar + q.al)) / total;
    best = std::max(best, g(0) * std::cos(alpha) - g(1) * std::sin(alpha));
  }
  return best - xf * std::cos(alpha);
}
}  // namespace

TEST_CASE("closed chain: cog_reach on a slope, toward the uphill foot, against a brute-force scan") {
  for (double alpha : {0.15, 0.2}) {
    for (double xf : {0.05, 0.09, 0.105}) {
      for (double len : {0.15, 0.30}) {
        poise::ClosedChainParams<double> p = poise::stepping_reference_robot<double>();
        p.half_stance = xf;
        p.leg_length = len;
        p.leg_com = len / 2;
        const poise::ClosedChain<double> chain(p);
        const double reach = chain.cog_reach(1.5707963267948966, alpha);
        CAPTURE(alpha);
        CAPTURE(xf);
        CAPTURE(len);
        CHECK(reach == chain.cog_reach(1.5707963267948966, -alpha));  // the harder side either way
        CHECK(reach < chain.cog_reach());                              // harder than level ground
        CHECK(cog_reaches(p, reach - 1e-4, alpha));
        CHECK_FALSE(cog_reaches(p, reach + 1e-4, alpha));
        // The downhill side reaches further: the mirror, the ground tilted the other way.
        CHECK(cog_reaches(p, reach + 1e-4, -alpha));
      }
    }
  }
  // x_f / L = 0.45 at L = 0.20 m (docs/robustness.md, "the chain's reach"): on 0.15 rad its
  // CoG gets 3.7 mm past the uphill ankle (x_f cos alpha) and on 0.2 rad it falls 1.0 mm
  // short of it; the reference robot has 72 mm to spare on 0.2 rad.
  poise::ClosedChainParams<double> wide = poise::stepping_reference_robot<double>();
  wide.half_stance = 0.09;
  const poise::ClosedChain<double> w(wide);
  CHECK(w.cog_reach(1.5707963267948966, 0.15) - 0.09 * std::cos(0.15) == doctest::Approx(0.0037).epsilon(0.05));
  CHECK(w.cog_reach(1.5707963267948966, 0.2) - 0.09 * std::cos(0.2) == doctest::Approx(-0.0010).epsilon(0.1));
  const poise::ClosedChain<double> ref(poise::stepping_reference_robot<double>());
  CHECK(ref.cog_reach(1.5707963267948966, 0.2) - 0.07 * std::cos(0.2) > 0.07);
  // The same margins from the geometry alone, without ClosedChain (margin_by_geometry).
  for (double alpha : {0.0, 0.15, 0.2}) {
    CAPTURE(alpha);
    const double geometric = margin_by_geometry(wide, alpha);
    const double library = w.cog_reach(1.5707963267948966, alpha) - 0.09 * std::cos(alpha);
    MESSAGE("alpha " << alpha << ": margin " << library * 1e3 << " mm (cog_reach), " << geometric * 1e3
                     << " mm (geometry)");
    CHECK(library == doctest::Approx(geometric).epsilon(1e-5).scale(1.0));  // within 0.01 mm
  }
  CHECK(margin_by_geometry(wide, 0.0) == doctest::Approx(0.0177).epsilon(0.01));
  CHECK(margin_by_geometry(wide, 0.15) == doctest::Approx(0.0037).epsilon(0.05));
  CHECK(margin_by_geometry(wide, 0.2) == doctest::Approx(-0.0010).epsilon(0.1));
  // Bad slopes: 0 (as for a bad phi_max).
  CHECK(w.cog_reach(1.5707963267948966, std::numeric_limits<double>::quiet_NaN()) == 0.0);
  CHECK(w.cog_reach(1.5707963267948966, 1.6) == 0.0);
}

TEST_CASE_TEMPLATE("builder: every robot of the family validates, in float and double, unless it cannot reach its shift target",
                   T, float, double) {
  int refused = 0;
  for (double xf : {0.05, 0.07, 0.09})
    for (double len : {0.15, 0.20, 0.30})
      for (double lf : {0.012, 0.02, 0.035})
        for (double mu : {0.5, 1.0, 2.0}) {
          poise::ClosedChainParams<T> p = poise::stepping_reference_robot<T>();
          p.half_stance = T(xf * len / 0.20);
          p.leg_length = T(len);
          p.leg_com = T(len / 2);
          p.half_foot_width = T(lf);
          p.body_mass = T(2.5 * mu);
          p.leg_mass = T(1.25 * mu);
          p.foot_mass = T(0.08 * mu);
          poise::SteppingBuildInfo info;
          const auto c = poise::make_stepping_config(p, T(9.81), poise::SteppingDesign<T>(), &info);
          CAPTURE(xf);
          CAPTURE(len);
          CAPTURE(lf);
          CAPTURE(mu);
          poise::ClosedChainParams<double> pd = poise::stepping_reference_robot<double>();
          pd.half_stance = double(p.half_stance);
          pd.leg_length = len;
          pd.leg_com = len / 2;
          const bool reachable = cog_reaches(pd, double(p.half_stance));  // the shift target, inset 0
          if (!reachable) {
            ++refused;
            CHECK_FALSE(c.validate().ok());
            CHECK(c.validate().mentions("robot.chain"));
            continue;
          }
          CHECK(c.validate().ok());
          CHECK(info.gains_from_model);
          CHECK(c.phases.shift.threshold == doctest::Approx(double(p.half_stance) - 0.2 * lf).epsilon(1e-6));
        }
  // Only the wide, long-legged corner: x_f / L = 0.45 at L = 0.30 m (x_f = 0.135 m), every
  // foot and mass (the CoG reach does not depend on l_f, and the masses scale together).
  CHECK(refused == 9);
}

TEST_CASE("validate: settings the robot cannot use are refused, by field") {
  using Config = poise::LateralSteppingConfig<double>;
  const Config base = poise::make_stepping_config(poise::stepping_reference_robot<double>());
  REQUIRE(base.validate().ok());
  const double weight = base.robot.weight();
  CHECK(weight == doctest::Approx(kWref).epsilon(1e-12));
  {  // inside the sole's inner edge: 0.049 < x_f - l_f = 0.05
    Config c = base;
    c.phases.shift.threshold = 0.049;
    CHECK(c.validate().mentions("phases.shift.threshold"));
    c.phases.shift.threshold = 0.051;  // on the sole
    CHECK(c.validate().ok());
  }
  {  // a target beyond the outer sole edge x_f + l_f = 0.09 cannot be reached
    Config c = base;
    c.double_support.shift_target_inset = -0.021;
    CHECK(c.validate().mentions("double_support.shift_target_inset"));
    c.double_support.shift_target_inset = -0.01;  // 0.08: on the sole, allowed
    CHECK(c.validate().ok());
  }
  {
    Config c = base;
    c.phases.touchdown.force_threshold = weight + 1.0;
    CHECK(c.validate().mentions("touchdown_guard.force_threshold"));
  }
  {
    Config c = base;
    c.phases.safety.min_total_load = weight;
    CHECK(c.validate().mentions("safety_guard.min_total_load"));
  }
  {
    Config c = base;
    c.double_support.landing.min_load = 0.51 * weight;
    CHECK(c.validate().mentions("double_support.landing.min_load"));
    c.double_support.landing.min_load = 0.49 * weight;
    CHECK_FALSE(c.validate().mentions("double_support.landing.min_load"));
  }
  {
    Config c = base;
    c.sensing.cop.min_force = weight * 1.01;
    CHECK(c.validate().mentions("sensing.cop.min_force"));
  }
  {
    Config c = base;
    c.single_support.swing.lift.height = c.robot.chain.leg_length;
    CHECK(c.validate().mentions("single_support.swing.lift"));
  }
  {  // overlapping soles
    Config c = base;
    c.robot.chain.half_foot_width = c.robot.chain.half_stance;
    CHECK(c.validate().mentions("model.half_stance"));
  }
  // The paper's settings still validate (x_f = 0.05 there: the 38 mm switch on the sole).
  CHECK(Config::paper().validate().ok());
}
