// SPDX-License-Identifier: MIT
// Torque allocation of eq. (38): Jacobian (eqs. 33-36) against finite differences, an
// independent loop-closure solve and autodiff; virtual work (eq. 37); closed-form inverses
// against a pseudo-inverse; the load-aware split against an independent QP solve; the
// weight-shift sweep; the sideways-force and foot-CoP signs against whole-robot statics;
// singular postures and bad input.
#include <doctest/doctest.h>

#include <poise/analysis/stepping_config_builder.hpp>
#include <poise/control/stepping_model.hpp>
#include <poise/control/torque_allocator.hpp>
#include <poise/core/autodiff.hpp>

#include <Eigen/Dense>

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <vector>

namespace {

using Vec2d = Eigen::Vector2d;
using Vec4d = Eigen::Vector4d;
constexpr double pi_d = 3.14159265358979323846;

template <typename T>
using Vec4 = Eigen::Matrix<T, 4, 1>;
template <typename T>
using Vec2 = Eigen::Matrix<T, 2, 1>;

template <typename T>
constexpr bool is_float() { return sizeof(T) == sizeof(float); }

poise::ClosedChainParams<double> params_with(double x_f) {
  poise::ClosedChainParams<double> p;
  p.half_stance = x_f;
  return p;
}

template <typename T>
poise::ClosedChainParams<T> cast_params(const poise::ClosedChainParams<double>& p) {
  poise::ClosedChainParams<T> q;
  q.body_mass = T(p.body_mass);
  q.leg_mass = T(p.leg_mass);
  q.foot_mass = T(p.foot_mass);
  q.leg_length = T(p.leg_length);
  q.leg_com = T(p.leg_com);
  q.half_hip_width = T(p.half_hip_width);
  q.half_foot_width = T(p.half_foot_width);
  q.half_stance = T(p.half_stance);
  return q;
}

/// Allocator config with generous limits (no saturation) for the algebraic tests.
template <typename T>
poise::TorqueAllocatorConfig<T> loose_config(const poise::ClosedChainParams<double>& p) {
  poise::TorqueAllocatorConfig<T> c;
  c.model = cast_params<T>(p);
  c.torque_limit.setConstant(T(1e3));
  return c;
}

// ---------------------------------------------------------------------------------------
// Independent kinematics: the loop constraint written out from Fig. 3 and solved by Newton.
// ---------------------------------------------------------------------------------------

/// Residual of eqs. (25), (29) and of the hip-to-hip distance and body direction: four
/// equations in theta. Written from the figure, not from ClosedChain.
Vec4d loop_residual(const Vec4d& th, double phi, const poise::ClosedChainParams<double>& p) {
  const double L = p.leg_length, lb = p.half_hip_width, xf = p.half_stance;
  // Right hip via the right leg, left hip via the left leg.
  const Vec2d hr(-xf + L * std::sin(th(0)), L * std::cos(th(0)));
  const Vec2d hl(xf - L * std::sin(th(3)), L * std::cos(th(3)));
  // Body link from the left hip to the right hip: its direction follows from the left
  // leg's direction rotated by the left hip angle.
  const double body = th(2) - th(3);
  const Vec2d hr_body = hl - 2.0 * lb * Vec2d(std::sin(body), std::cos(body));
  Vec4d r;
  r(0) = 0.5 * (th(0) - th(3)) - phi;
  r(1) = -th(0) + th(1) + th(2) - th(3) - pi_d;
  r.tail<2>() = hr - hr_body;
  return r;
}

/// Newton solve of the loop from the parallel-leg guess; false if it does not converge.
bool newton_posture(double phi, const poise::ClosedChainParams<double>& p, Vec4d& th) {
  th << phi, 0.5 * pi_d + phi, 0.5 * pi_d - phi, -phi;
  for (int it = 0; it < 50; ++it) {
    const Vec4d r = loop_residual(th, phi, p);
    if (r.norm() < 1e-14) return true;
    Eigen::Matrix4d jac;
    for (int k = 0; k < 4; ++k) {
      Vec4d d = Vec4d::Zero();
      d(k) = 1e-7;
      jac.col(k) = (loop_residual(th + d, phi, p) - loop_residual(th - d, phi, p)) / 2e-7;
    }
    th -= jac.fullPivLu().solve(r);
  }
  return loop_residual(th, phi, p).norm() < 1e-12;
}

// ---------------------------------------------------------------------------------------
// Independent sideways-force model and QP of the load-aware split.
// ---------------------------------------------------------------------------------------

/// H of each foot, solved from each leg's moment balance about its hip, written as a sum of
/// moments (r x f) of the forces acting on the leg (ground force through the massless foot,
/// leg weight, joint torques with the sign facts of the brief).
Vec2d test_sideways_force(const Vec4d& th, const Vec4d& tau, const Vec2d& v,
                          const poise::ClosedChainParams<double>& p, double g) {
  const double L = p.leg_length, l = p.leg_com, m = p.leg_mass, mf = p.foot_mass;
  auto cross = [](const Vec2d& a, const Vec2d& b) { return a(0) * b(1) - a(1) * b(0); };
  // Right leg, hip at the origin: ankle at -L u, CoM at -(L - l) u, u = (sin, cos)(th_RA);
  // the foot's weight m_f g acts at the ankle (V is read under the foot).
  const Vec2d ur(std::sin(th(0)), std::cos(th(0)));
  // moment(H) = cross(-L ur, (H, V - m_f g)) + cross(-(L-l) ur, (0, -m g)) - tau_RA - tau_RH = 0,
  // linear in H: cross(-L ur, (1, 0)) H + rest = 0.
  const double rest_r = cross(-L * ur, Vec2d(0, v(0) - mf * g)) + cross(-(L - l) * ur, Vec2d(0, -m * g)) -
                        tau(0) - tau(1);
  const double hr = -rest_r / cross(-L * ur, Vec2d(1, 0));
  // Left leg: u = (-sin, cos)(th_LA); joint moments on it: +tau_LA + tau_LH.
  const Vec2d ul(-std::sin(th(3)), std::cos(th(3)));
  const double rest_l = cross(-L * ul, Vec2d(0, v(1) - mf * g)) + cross(-(L - l) * ul, Vec2d(0, -m * g)) +
                        tau(3) + tau(2);
  const double hl = -rest_l / cross(-L * ul, Vec2d(1, 0));
  return Vec2d(hr, hl);
}

struct SplitWeights {
  double wa = 1, wh = 1, wf = 1, ts = 1, mu = 1, eps = 0.5, frac = 0.8;
};

/// The split's cost as a stacked least-squares residual |A tau - b|^2.
void split_least_squares(const Vec4d& th, const Vec2d& v, const poise::ClosedChainParams<double>& p,
                         double g, const SplitWeights& w, Eigen::MatrixXd& a, Eigen::VectorXd& b) {
  a.setZero(6, 4);
  b.setZero(6);
  const double lf = p.half_foot_width;
  a(0, 0) = std::sqrt(w.wa) / (lf * (v(0) + w.eps));
  a(1, 3) = std::sqrt(w.wa) / (lf * (v(1) + w.eps));
  a(2, 1) = std::sqrt(w.wh) / w.ts;
  a(3, 2) = std::sqrt(w.wh) / w.ts;
  // H = C tau + d, read off the independent model.
  const Vec2d d = test_sideways_force(th, Vec4d::Zero(), v, p, g);
  for (int k = 0; k < 2; ++k) {
    const double s = std::sqrt(w.wf) / (w.mu * (v(k) + w.eps));
    for (int i = 0; i < 4; ++i) {
      Vec4d e = Vec4d::Zero();
      e(i) = 1.0;
      a(4 + k, i) = s * (test_sideways_force(th, e, v, p, g)(k) - d(k));
    }
    b(4 + k) = -s * d(k);
  }
}

/// Minimise |A tau - b|^2 subject to C tau = c by a null-space parametrisation (dense QR).
Vec4d constrained_least_squares(const Eigen::MatrixXd& a, const Eigen::VectorXd& b,
                                const Eigen::MatrixXd& c, const Eigen::VectorXd& cv) {
  const int k = static_cast<int>(c.rows());
  Eigen::HouseholderQR<Eigen::MatrixXd> qr(c.transpose());
  const Eigen::MatrixXd q = qr.householderQ() * Eigen::MatrixXd::Identity(4, 4);
  const Eigen::MatrixXd basis = q.rightCols(4 - k);
  const Eigen::VectorXd tau0 = c.completeOrthogonalDecomposition().solve(cv);
  const Eigen::MatrixXd an = a * basis;
  const Eigen::VectorXd z = an.colPivHouseholderQr().solve(b - a * tau0);
  return tau0 + basis * z;
}

/// Independent split: the QP with the ankles marked in `fixed` held at `value`.
Vec4d independent_split(const Vec4d& th, const Vec4d& j, double tau_phi, const Vec2d& v,
                        const poise::ClosedChainParams<double>& p, double g, const SplitWeights& w,
                        const bool fixed[2], const Vec2d& value) {
  Eigen::MatrixXd a;
  Eigen::VectorXd b;
  split_least_squares(th, v, p, g, w, a, b);
  const int k = 1 + (fixed[0] ? 1 : 0) + (fixed[1] ? 1 : 0);
  Eigen::MatrixXd c = Eigen::MatrixXd::Zero(k, 4);
  Eigen::VectorXd cv(k);
  c.row(0) = j.transpose();
  cv(0) = tau_phi;
  int r = 1;
  if (fixed[0]) { c(r, 0) = 1; cv(r) = value(0); ++r; }
  if (fixed[1]) { c(r, 3) = 1; cv(r) = value(1); ++r; }
  return constrained_least_squares(a, b, c, cv);
}

double split_cost(const Vec4d& tau, const Vec4d& th, const Vec2d& v,
                  const poise::ClosedChainParams<double>& p, double g, const SplitWeights& w) {
  Eigen::MatrixXd a;
  Eigen::VectorXd b;
  split_least_squares(th, v, p, g, w, a, b);
  return (a * tau - b).squaredNorm();
}

template <typename T>
poise::LoadAwareSplit<T> make_split(const SplitWeights& w) {
  poise::LoadAwareSplit<T> s;
  s.ankle_weight = T(w.wa);
  s.hip_weight = T(w.wh);
  s.friction_weight = T(w.wf);
  s.torque_scale = T(w.ts);
  s.friction_coefficient = T(w.mu);
  s.load_epsilon = T(w.eps);
  s.ankle_limit_fraction = T(w.frac);
  return s;
}

/// A random valid posture (hips in (0, pi)) for the given stance.
Vec4d random_posture(std::mt19937& rng, const poise::ClosedChainParams<double>& p, double max_phi = 0.55) {
  std::uniform_real_distribution<double> u(-max_phi, max_phi);
  const poise::ClosedChain<double> chain(p);
  for (;;) {
    const auto post = chain.inverse(u(rng));
    if (post.status == poise::Status::ok) return post.theta;
  }
}

template <typename T>
Vec4<T> cast4(const Vec4d& v) { return v.cast<T>(); }
template <typename T>
Vec2<T> cast2(const Vec2d& v) { return v.cast<T>(); }

}  // namespace

// =========================================================================================
// Jacobian
// =========================================================================================

TEST_CASE_TEMPLATE("allocator: J matches central differences of the closed chain (two routes)", T,
                   float, double) {
  std::mt19937 rng(11);
  const double tol = is_float<T>() ? 2e-4 : 1e-7;
  double worst_inverse = 0.0, worst_newton = 0.0;
  for (double x_f : {0.05, 0.06, 0.08, 0.09, 0.10, 0.07}) {
    const auto p = params_with(x_f);
    const poise::ClosedChain<double> chain(p);
    const poise::TorqueAllocator<T> alloc(loose_config<T>(p));
    std::uniform_real_distribution<double> u(-0.5, 0.5);
    for (int n = 0; n < 8; ++n) {
      const double phi = u(rng);
      const auto post = chain.inverse(phi);
      if (post.status != poise::Status::ok) continue;
      // Route 1: ClosedChain::inverse.
      const double h = 1e-6;
      const Vec4d fd = (chain.inverse(phi + h).theta - chain.inverse(phi - h).theta) / (2 * h);
      // Route 2: Newton on the loop residual written in this test.
      Vec4d th0, thp, thm;
      REQUIRE(newton_posture(phi, p, th0));
      REQUIRE(newton_posture(phi + h, p, thp));
      REQUIRE(newton_posture(phi - h, p, thm));
      CHECK((th0 - post.theta).norm() < 1e-10);
      const Vec4d fd_newton = (thp - thm) / (2 * h);

      typename poise::TorqueAllocator<T>::Input in;
      in.theta = cast4<T>(post.theta);
      in.tau_phi = T(1);
      in.foot_load << T(20), T(20);
      const auto out = alloc.update(in);
      const Vec4d j = out.jacobian.template cast<double>();
      worst_inverse = std::max(worst_inverse, (j - fd).cwiseAbs().maxCoeff());
      worst_newton = std::max(worst_newton, (j - fd_newton).cwiseAbs().maxCoeff());
      // Eq. (28): J_RA - J_LA = 2.
      CHECK(std::abs(j(0) - j(3) - 2.0) < tol * 10);
    }
  }
  MESSAGE("max |J - FD(inverse)| = " << worst_inverse << ", max |J - FD(Newton)| = " << worst_newton);
  CHECK(worst_inverse < (is_float<T>() ? 2e-5 * 100 : 1e-6));
  CHECK(worst_newton < (is_float<T>() ? 2e-5 * 100 : 1e-6));
}

TEST_CASE("allocator: dtheta/dphi from autodiff of ClosedChain::inverse equals jacobian()") {
  using Ad = Eigen::AutoDiffScalar<Eigen::Matrix<double, 1, 1>>;
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(-0.5, 0.5);
  for (double x_f : {0.05, 0.07, 0.09, 0.10}) {
    const auto p = params_with(x_f);
    const poise::ClosedChain<Ad> chain_ad(cast_params<Ad>(p));
    const poise::ClosedChain<double> chain(p);
    for (int n = 0; n < 6; ++n) {
      const double phi = u(rng);
      const Ad phi_ad(phi, Eigen::Matrix<double, 1, 1>::Constant(1.0));
      const auto post = chain_ad.inverse(phi_ad);
      if (post.status != poise::Status::ok) continue;
      Vec4d th, dth;
      for (int i = 0; i < 4; ++i) {
        th(i) = post.theta(i).value();
        dth(i) = post.theta(i).derivatives()(0);
      }
      const auto jac = chain.jacobian(th);
      CHECK((jac.j - dth).cwiseAbs().maxCoeff() < 1e-10);
    }
  }
}

TEST_CASE("allocator: instantiates with AutoDiffScalar; dtau/dtau_phi = G, d(J^T tau)/dtau_phi = 1") {
  using Ad = Eigen::AutoDiffScalar<Eigen::Matrix<double, 1, 1>>;
  const auto p = params_with(0.07);
  std::mt19937 rng(3);
  const Vec4d th = random_posture(rng, p);
  poise::TorqueAllocatorConfig<Ad> c;
  c.model = cast_params<Ad>(p);
  c.torque_limit.setConstant(Ad(1e3));
  typename poise::TorqueAllocator<Ad>::Input in;
  for (int i = 0; i < 4; ++i) in.theta(i) = Ad(th(i));
  in.tau_phi = Ad(1.5, Eigen::Matrix<double, 1, 1>::Constant(1.0));
  in.foot_load << Ad(10), Ad(39);

  const poise::TorqueAllocator<Ad> plain(c);
  const auto a = plain.update(in);
  CHECK(a.status == poise::Status::ok);
  for (int i = 0; i < 4; ++i) {
    CHECK(a.tau(i).derivatives()(0) == doctest::Approx(a.generalized_inverse(i).value()));
  }
  const poise::TorqueAllocator<Ad, poise::WeightedInverse<Ad>, poise::LoadAwareSplit<Ad>> split(c);
  const auto b = split.update(in);
  Ad work = Ad(0);
  for (int i = 0; i < 4; ++i) work += b.jacobian(i).value() * b.tau(i);
  CHECK(work.value() == doctest::Approx(1.5));
  CHECK(work.derivatives()(0) == doctest::Approx(1.0));
}

// =========================================================================================
// Virtual work and the projector
// =========================================================================================

namespace {

template <typename T, typename Inv, typename Ns>
void check_virtual_work(const Inv& inv, const Ns& ns, std::mt19937& rng, double& worst_work,
                        double& worst_null, double& worst_power) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (double x_f : {0.06, 0.07, 0.09}) {
    const auto p = params_with(x_f);
    const poise::TorqueAllocator<T, Inv, Ns> alloc(loose_config<T>(p), inv, ns);
    REQUIRE(alloc.validate().ok());
    for (int n = 0; n < 12; ++n) {
      const Vec4d th = random_posture(rng, p);
      typename poise::TorqueAllocator<T, Inv, Ns>::Input in;
      in.theta = cast4<T>(th);
      const double tau_phi = 5.0 * u(rng);
      in.tau_phi = T(tau_phi);
      const double vr = 2.0 + 45.0 * (0.5 + 0.5 * u(rng));
      in.foot_load << T(vr), T(49.0 - vr);
      const auto out = alloc.update(in);
      CHECK(!poise::has(out.status, poise::Status::torque_saturated));
      const Vec4d j = out.jacobian.template cast<double>();
      const Vec4d tau = out.tau.template cast<double>();
      // Eq. (37): J^T tau = tau_phi.
      worst_work = std::max(worst_work, std::abs(j.dot(tau) - tau_phi));
      CHECK(double(out.tau_phi_achieved) == doctest::Approx(tau_phi).epsilon(is_float<T>() ? 1e-4 : 1e-10).scale(1.0));
      // The projector I - G J^T does no work: J^T (I - G J^T) r = 0 for random r.
      const Vec4d g = out.generalized_inverse.template cast<double>();
      for (int k = 0; k < 3; ++k) {
        const Vec4d r = 3.0 * Vec4d(u(rng), u(rng), u(rng), u(rng));
        const Vec4<T> rt = cast4<T>(r);
        const Vec4<T> pr = rt - out.generalized_inverse * out.jacobian.dot(rt);  // (I - G J^T) r in T
        worst_null = std::max(worst_null, std::abs(out.jacobian.dot(pr)) / (1.0 + r.norm()));
      }
      CHECK(std::abs(j.dot(g) - 1.0) < (is_float<T>() ? 1e-5 : 1e-12));
      // Power: thetadot = J phidot gives thetadot . tau = phidot tau_phi.
      const double phidot = u(rng);
      const Vec4d thetadot = j * phidot;
      worst_power = std::max(worst_power, std::abs(thetadot.dot(tau) - phidot * tau_phi));
    }
  }
}

}  // namespace

TEST_CASE_TEMPLATE("allocator: virtual work J^T tau = tau_phi for every policy combination", T, float,
                   double) {
  std::mt19937 rng(7);
  double work = 0, null = 0, power = 0;
  const Vec4<T> w = (Vec4<T>() << T(4), T(1), T(2), T(0.5)).finished();
  check_virtual_work<T>(poise::MinimumNormInverse(), poise::ZeroNullSpace(), rng, work, null, power);
  check_virtual_work<T>(poise::WeightedInverse<T>(w), poise::ZeroNullSpace(), rng, work, null, power);
  check_virtual_work<T>(poise::MinimumNormInverse(), poise::LoadAwareSplit<T>(), rng, work, null, power);
  check_virtual_work<T>(poise::WeightedInverse<T>(w), poise::LoadAwareSplit<T>(), rng, work, null, power);
  MESSAGE("max |J^T tau - tau_phi| = " << work << " N m, max |J^T (I - G J^T) r| / (1+|r|) = " << null
                                       << ", max power error = " << power << " W");
  const double tol = is_float<T>() ? 2e-5 : 1e-12;
  CHECK(work < tol * 20);
  CHECK(null < tol);
  CHECK(power < tol * 20);
}

TEST_CASE_TEMPLATE("allocator: closed-form inverses equal an independent pseudo-inverse", T, float,
                   double) {
  std::mt19937 rng(13);
  std::uniform_real_distribution<double> uw(0.2, 5.0);
  const auto p = params_with(0.08);
  const poise::ClosedChain<double> chain(p);
  const double tol = is_float<T>() ? 1e-5 : 1e-13;
  for (int n = 0; n < 20; ++n) {
    const Vec4d th = random_posture(rng, p);
    const Vec4d j = chain.jacobian(th).j;
    const Eigen::MatrixXd jt = j.transpose();
    const Eigen::MatrixXd pinv = jt.completeOrthogonalDecomposition().pseudoInverse();
    const Vec4d g_min = poise::MinimumNormInverse::generalized_inverse<T>(cast4<T>(j)).template cast<double>();
    CHECK((g_min - Vec4d(pinv.col(0))).cwiseAbs().maxCoeff() < tol);
    // Weighted: G_W = W^-1/2 pinv(J^T W^-1/2), via an SVD.
    const Vec4d w(uw(rng), uw(rng), uw(rng), uw(rng));
    const Eigen::MatrixXd ws = w.cwiseInverse().cwiseSqrt().asDiagonal();
    const Eigen::MatrixXd jw = jt * ws;
    Eigen::JacobiSVD<Eigen::MatrixXd> svd(jw, Eigen::ComputeThinU | Eigen::ComputeThinV);
    const Eigen::MatrixXd pinv_w = svd.matrixV() * svd.singularValues().cwiseInverse().asDiagonal() *
                                   svd.matrixU().transpose();
    const Vec4d g_ref = ws * pinv_w.col(0);
    const poise::WeightedInverse<T> winv(cast4<T>(w));
    const Vec4d g_w = winv.generalized_inverse(cast4<T>(j)).template cast<double>();
    CHECK((g_w - g_ref).cwiseAbs().maxCoeff() < tol);
    // ... and it is the least-weighted-norm solution: perturbing along the null space of
    // J^T increases sum w tau^2.
    const Vec4d r(uw(rng) - 2.5, uw(rng) - 2.5, uw(rng) - 2.5, uw(rng) - 2.5);
    const Vec4d other = g_ref + (r - g_ref * j.dot(r)) * 0.1;
    CHECK((g_ref.cwiseAbs2().dot(w)) <= (other.cwiseAbs2().dot(w)) + 1e-15);
  }
}

// =========================================================================================
// Load-aware split
// =========================================================================================

TEST_CASE_TEMPLATE("allocator: load-aware split equals an independent QP solution", T, float, double) {
  std::mt19937 rng(17);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  const SplitWeights w;  // the documented defaults
  const double g = 9.81;
  int clamped = 0, free_cases = 0;
  double worst = 0, worst_cost_gap = 0;
  for (double x_f : {0.07, 0.09}) {
    const auto p = params_with(x_f);
    const poise::ClosedChain<double> chain(p);
    const poise::TorqueAllocator<T, poise::MinimumNormInverse, poise::LoadAwareSplit<T>> alloc(
        loose_config<T>(p), poise::MinimumNormInverse(), make_split<T>(w));
    for (int n = 0; n < 30; ++n) {
      const Vec4d th = random_posture(rng, p);
      const double vr = 1.0 + 47.0 * u(rng);
      const Vec2d v(vr, 49.0 - vr);
      const double tau_phi = (n % 3 == 0 ? 0.05 : 5.0) * (2.0 * u(rng) - 1.0);
      typename decltype(alloc)::Input in;
      in.theta = cast4<T>(th);
      in.tau_phi = T(tau_phi);
      in.foot_load = cast2<T>(v);
      const auto out = alloc.update(in);
      const Vec4d j = chain.jacobian(th).j;
      const bool fixed[2] = {out.ankle_limited[0], out.ankle_limited[1]};
      const Vec2d lim = w.frac * p.half_foot_width * v;
      const Vec2d value(out.tau(0) < T(0) ? -lim(0) : lim(0), out.tau(3) < T(0) ? -lim(1) : lim(1));
      const Vec4d ref = independent_split(th, j, tau_phi, v, p, g, w, fixed, value);
      const Vec4d tau = out.tau.template cast<double>();
      worst = std::max(worst, (tau - ref).cwiseAbs().maxCoeff() / (1.0 + ref.cwiseAbs().maxCoeff()));
      // The unclamped optimum violates exactly the limits that were clamped (first pass).
      const bool none[2] = {false, false};
      const Vec4d free_opt = independent_split(th, j, tau_phi, v, p, g, w, none, Vec2d::Zero());
      if (fixed[0] || fixed[1]) {
        ++clamped;
        CHECK((std::abs(free_opt(0)) > lim(0) * 0.999 || std::abs(free_opt(3)) > lim(1) * 0.999));
      } else {
        ++free_cases;
        CHECK(std::abs(free_opt(0)) <= lim(0) * 1.001);
        CHECK(std::abs(free_opt(3)) <= lim(1) * 1.001);
      }
      // Compare with the exact box-constrained optimum (all 9 active sets enumerated; when
      // nothing was clamped the feasible unconstrained optimum is already the optimum).
      if (!fixed[0] && !fixed[1]) continue;
      double best = std::numeric_limits<double>::infinity();
      for (int a = -1; a <= 1; ++a) {
        for (int b = -1; b <= 1; ++b) {
          const bool f2[2] = {a != 0, b != 0};
          const Vec4d cand = independent_split(th, j, tau_phi, v, p, g, w, f2, Vec2d(a * lim(0), b * lim(1)));
          if (std::abs(cand(0)) > lim(0) * (1 + 1e-9) + 1e-12 || std::abs(cand(3)) > lim(1) * (1 + 1e-9) + 1e-12) continue;
          if (std::abs(j.dot(cand) - tau_phi) > 1e-9) continue;
          best = std::min(best, split_cost(cand, th, v, p, g, w));
        }
      }
      const double mine = split_cost(tau, th, v, p, g, w);
      worst_cost_gap = std::max(worst_cost_gap, (mine - best) / (1.0 + best));
    }
  }
  MESSAGE("split vs independent QP: max rel. error " << worst << " (" << clamped << " clamped, "
                                                     << free_cases << " free); max relative cost gap to the box-constrained optimum "
                                                     << worst_cost_gap);
  CHECK(clamped > 5);
  CHECK(free_cases > 5);
  CHECK(worst < (is_float<T>() ? 2e-3 : 1e-8));
  CHECK(worst_cost_gap < (is_float<T>() ? 1e-2 : 1e-7));
}

TEST_CASE_TEMPLATE("allocator: eq. (38) returns the split unchanged for any generalized inverse", T,
                   float, double) {
  std::mt19937 rng(19);
  std::uniform_real_distribution<double> u(0.1, 4.0);
  const auto p = params_with(0.07);
  const poise::TorqueAllocator<T, poise::MinimumNormInverse, poise::LoadAwareSplit<T>> a(loose_config<T>(p));
  for (int n = 0; n < 10; ++n) {
    const Vec4d th = random_posture(rng, p);
    const Vec4<T> w = cast4<T>(Vec4d(u(rng), u(rng), u(rng), u(rng)));
    const poise::TorqueAllocator<T, poise::WeightedInverse<T>, poise::LoadAwareSplit<T>> b(
        loose_config<T>(p), poise::WeightedInverse<T>(w));
    typename decltype(a)::Input in;
    in.theta = cast4<T>(th);
    in.tau_phi = T(u(rng) - 2.0);
    in.foot_load << T(5 * u(rng)), T(40);
    const auto oa = a.update(in);
    const auto ob = b.update(in);
    const double tol = is_float<T>() ? 1e-4 : 1e-12;
    CHECK((oa.tau - oa.null_space_vector).cwiseAbs().maxCoeff() < T(tol));
    CHECK((ob.tau - ob.null_space_vector).cwiseAbs().maxCoeff() < T(tol));
    CHECK((oa.tau - ob.tau).cwiseAbs().maxCoeff() < T(tol));
    CHECK(!((oa.generalized_inverse - ob.generalized_inverse).cwiseAbs().maxCoeff() < T(1e-3)));
  }
}

TEST_CASE_TEMPLATE("allocator: weight-shift sweep keeps ankles within 0.8 l_f V; p = 0 does not", T,
                   float, double) {
  // A weight shift: V_R from 40 N down to 2 N, V_L = 49 N - V_R, |tau_phi| up to 5 N m,
  // sway angles across the shift, stances x_f = l_B and x_f > l_B.
  double ratio_zero = 0, ratio_split = 0, work_split = 0, cop_split = 0;
  int violations_zero = 0, small_violations_zero = 0, points = 0;
  bool all_split_ok = true;
  for (double x_f : {0.07, 0.09}) {
    const auto p = params_with(x_f);
    const poise::ClosedChain<double> chain(p);
    poise::TorqueAllocatorConfig<T> c = loose_config<T>(p);
    const poise::TorqueAllocator<T> zero(c);
    const poise::TorqueAllocator<T, poise::MinimumNormInverse, poise::LoadAwareSplit<T>> split(c);
    for (int iphi = 0; iphi <= 4; ++iphi) {
      const double phi = -0.5 + iphi * 0.25;
      const auto post = chain.inverse(phi);
      REQUIRE(post.status == poise::Status::ok);
      for (int iv = 0; iv <= 13; ++iv) {
        const double vr = 40.0 - iv * (38.0 / 13.0);
        for (int it = 0; it <= 10; ++it) {
          const double tau_phi = -5.0 + it;
          typename decltype(zero)::Input in;
          in.theta = cast4<T>(post.theta);
          in.tau_phi = T(tau_phi);
          in.foot_load << T(vr), T(49.0 - vr);
          const auto oz = zero.update(in);
          const auto os = split.update(in);
          const double cap_r = p.half_foot_width * vr, cap_l = p.half_foot_width * (49.0 - vr);
          ratio_zero = std::max({ratio_zero, std::abs(double(oz.tau(0))) / cap_r, std::abs(double(oz.tau(3))) / cap_l});
          ratio_split = std::max({ratio_split, std::abs(double(os.tau(0))) / cap_r, std::abs(double(os.tau(3))) / cap_l});
          work_split = std::max(work_split, std::abs(double(os.tau_phi_achieved) - tau_phi));
          const bool zero_violates = std::abs(double(oz.tau(0))) > 0.8 * cap_r ||
                                     std::abs(double(oz.tau(3))) > 0.8 * cap_l;
          violations_zero += zero_violates ? 1 : 0;
          if (std::abs(tau_phi) <= 1.0) small_violations_zero += zero_violates ? 1 : 0;
          ++points;
          // The predicted foot CoP stays inside 0.8 l_f.
          cop_split = std::max(cop_split, double(os.foot_cop_inward.cwiseAbs().maxCoeff()));
          all_split_ok = all_split_ok && !os.ankle_limit_missed && !poise::has(os.status, poise::Status::singular);
        }
      }
    }
  }
  MESSAGE("max |tau_A| / (l_f V): p = 0 -> " << ratio_zero << ", load-aware split -> " << ratio_split
                                             << "; p = 0 exceeds 0.8 l_f V at " << violations_zero << " of "
                                             << points << " points (" << small_violations_zero
                                             << " with |tau_phi| <= 1 N m); max |J^T tau - tau_phi| of the split = "
                                             << work_split);
  CHECK(ratio_split <= 0.8 * (1 + 1e-4));
  CHECK(cop_split <= 0.8 * 0.02 * (1 + 1e-4));  // predicted foot CoPs inside 0.8 l_f
  CHECK(all_split_ok);
  CHECK(ratio_zero > 1.0);  // p = 0 rolls the unloading foot over: the policy is needed
  CHECK(violations_zero > 0);
  CHECK(work_split < (is_float<T>() ? 1e-4 : 1e-10));
}

// =========================================================================================
// Sign check of the sideways-force model and of the foot CoP: whole-robot statics
// =========================================================================================

namespace {

struct StaticSolution {
  Vec4d tau;
  Vec2d h, v;
  double residual;
};

/// Static equilibrium of the three links (massless feet) under gravity g_vec, for joint
/// torques tau: solves the 9 link equations for the 8 contact/hip force components (least
/// squares; residual 0 iff tau is statically admissible). Moments are CCW about the origin;
/// joint moments on the links as in the brief's sign facts.
StaticSolution statics_for(const Vec4d& th, const Vec4d& tau, const poise::ClosedChainParams<double>& p,
                           const Vec2d& gvec) {
  const double L = p.leg_length, l = p.leg_com, xf = p.half_stance, m = p.leg_mass, M = p.body_mass;
  auto cross = [](const Vec2d& a, const Vec2d& b) { return a(0) * b(1) - a(1) * b(0); };
  const Vec2d ar(-xf, 0), al(xf, 0);
  const Vec2d ur(std::sin(th(0)), std::cos(th(0))), ul(-std::sin(th(3)), std::cos(th(3)));
  const Vec2d pr = ar + L * ur, pl = al + L * ul;
  const Vec2d cr = ar + l * ur, cl = al + l * ul, cb = 0.5 * (pr + pl);
  // Unknowns: HR VR HL VL hRx hRy hLx hLy (h: force of the body on the leg at its hip).
  Eigen::Matrix<double, 9, 8> a = Eigen::Matrix<double, 9, 8>::Zero();
  Eigen::Matrix<double, 9, 1> b;
  // Right leg: forces, moment.
  a(0, 0) = 1; a(0, 4) = 1; b(0) = -m * gvec(0);
  a(1, 1) = 1; a(1, 5) = 1; b(1) = -m * gvec(1);
  a(2, 1) = ar(0); a(2, 0) = -ar(1); a(2, 5) = pr(0); a(2, 4) = -pr(1);
  b(2) = -cross(cr, m * gvec) + tau(0) + tau(1);  // joint moments on the right leg: -tau_RA - tau_RH
  // Left leg.
  a(3, 2) = 1; a(3, 6) = 1; b(3) = -m * gvec(0);
  a(4, 3) = 1; a(4, 7) = 1; b(4) = -m * gvec(1);
  a(5, 3) = al(0); a(5, 2) = -al(1); a(5, 7) = pl(0); a(5, 6) = -pl(1);
  b(5) = -cross(cl, m * gvec) - tau(3) - tau(2);  // on the left leg: +tau_LA + tau_LH
  // Body: -h_R - h_L + M g = 0, moments of -h at the hips, joint moments +tau_RH - tau_LH.
  a(6, 4) = -1; a(6, 6) = -1; b(6) = -M * gvec(0);
  a(7, 5) = -1; a(7, 7) = -1; b(7) = -M * gvec(1);
  a(8, 5) = -pr(0); a(8, 4) = pr(1); a(8, 7) = -pl(0); a(8, 6) = pl(1);
  b(8) = -cross(cb, M * gvec) - tau(1) + tau(2);
  const Eigen::Matrix<double, 8, 1> x = a.colPivHouseholderQr().solve(b);
  StaticSolution s;
  s.tau = tau;
  s.h << x(0), x(2);
  s.v << x(1), x(3);
  s.residual = (a * x - b).norm();
  return s;
}

/// Static generalized force dU/dphi by central differences of the potential energy along
/// the closed-chain posture family.
double static_tau_phi(double phi, const poise::ClosedChainParams<double>& p, const Vec2d& gvec) {
  const poise::ClosedChain<double> chain(p);
  auto energy = [&](double f) {
    const Vec4d th = chain.inverse(f).theta;
    const double L = p.leg_length, l = p.leg_com, xf = p.half_stance;
    const Vec2d ur(std::sin(th(0)), std::cos(th(0))), ul(-std::sin(th(3)), std::cos(th(3)));
    const Vec2d cr = Vec2d(-xf, 0) + l * ur, cl = Vec2d(xf, 0) + l * ul;
    const Vec2d cb = 0.5 * (Vec2d(-xf, 0) + L * ur + Vec2d(xf, 0) + L * ul);
    return -(p.leg_mass * gvec.dot(cr) + p.leg_mass * gvec.dot(cl) + p.body_mass * gvec.dot(cb));
  };
  const double h = 1e-6;
  return (energy(phi + h) - energy(phi - h)) / (2 * h);
}

}  // namespace

TEST_CASE_TEMPLATE("allocator: sideways force and foot CoP signs agree with whole-robot statics", T,
                   float, double) {
  const double g = 9.81;
  const double tol_f = is_float<T>() ? 2e-3 : 1e-8;
  const double tol_s = is_float<T>() ? 1e-4 : 1e-8;
  for (double alpha : {0.0, 0.2, -0.2}) {
    // On a slope the allocator's H model (gravity along -y) is exact for massless legs only.
    auto p = params_with(0.08);
    if (alpha != 0.0) p.leg_mass = 0.0;
    const Vec2d gvec(-g * std::sin(alpha), -g * std::cos(alpha));
    const double total_mass = p.body_mass + 2 * p.leg_mass;
    const poise::ClosedChain<double> chain(p);
    const poise::TorqueAllocator<T> alloc(loose_config<T>(p));
    for (double phi : {-0.3, -0.1, 0.0, 0.15, 0.35}) {
      const Vec4d th = chain.inverse(phi).theta;
      const double tau_phi = static_tau_phi(phi, p, gvec);
      // Minimum-norm torques for the static tau_phi (independent of the loads)...
      typename decltype(alloc)::Input in;
      in.theta = cast4<T>(th);
      in.tau_phi = T(tau_phi);
      in.foot_load << T(20), T(20);
      const Vec4d tau0 = alloc.update(in).tau.template cast<double>();
      // ... are statically admissible (virtual work sign of eq. 37 and J), and so is any
      // null-space addition.
      const Vec4d j = chain.jacobian(th).j;
      const Vec4d g_min = j / j.squaredNorm();
      for (const Vec4d& extra : {Vec4d(0, 0, 0, 0), Vec4d(0.05, -0.3, 0.2, -0.04), Vec4d(-0.03, 0.5, 0.1, 0.02)}) {
        const Vec4d tau = tau0 + extra - g_min * j.dot(extra);
        const StaticSolution s = statics_for(th, tau, p, gvec);
        CHECK(s.residual < 1e-5 * (1 + std::abs(tau_phi)) * (is_float<T>() ? 100 : 1));
        // Whole robot: the feet's forces balance gravity.
        CHECK(s.v.sum() == doctest::Approx(-total_mass * gvec(1)).epsilon(tol_s));
        CHECK(s.h.sum() == doctest::Approx(-total_mass * gvec(0)).epsilon(tol_s).scale(1.0));
        if (s.v.minCoeff() < 1.0) continue;
        // The allocator's H for the statics' loads and these torques.
        const Vec2d h_model =
            alloc.force_model().force(cast4<T>(th), cast4<T>(tau), cast2<T>(s.v)).template cast<double>();
        CHECK(std::abs(h_model(0) - s.h(0)) < tol_f * 10);
        CHECK(std::abs(h_model(1) - s.h(1)) < tol_f * 10);
        CHECK(std::abs(h_model.sum() + total_mass * gvec(0)) < tol_f * 10);
        // The independent test model agrees too (flat ground; it has vertical gravity).
        const Vec2d h_test = test_sideways_force(th, tau, s.v, p, g * std::cos(alpha));
        if (alpha == 0.0) {
          CHECK((h_test - s.h).norm() < tol_s);
        }
        // Foot CoPs from the ankle torques reproduce the whole-robot ZMP:
        // sum (x_ankle + c) V = -sum m_i (x_i g_y - y_i g_x) (moments about the origin).
        const double zmp_moment = [&]() {
          const double L = p.leg_length, l = p.leg_com, xf = p.half_stance;
          const Vec2d ur(std::sin(th(0)), std::cos(th(0))), ul(-std::sin(th(3)), std::cos(th(3)));
          const Vec2d cr = Vec2d(-xf, 0) + l * ur, cl = Vec2d(xf, 0) + l * ul;
          const Vec2d cb = 0.5 * (Vec2d(-xf, 0) + L * ur + Vec2d(xf, 0) + L * ul);
          auto mom = [&](const Vec2d& r, double mass) { return mass * (r(0) * gvec(1) - r(1) * gvec(0)); };
          return -(mom(cr, p.leg_mass) + mom(cl, p.leg_mass) + mom(cb, p.body_mass));
        }();
        const double c_r = -tau(0) / s.v(0), c_l = tau(3) / s.v(1);  // the sign facts
        CHECK(((-p.half_stance + c_r) * s.v(0) + (p.half_stance + c_l) * s.v(1)) ==
              doctest::Approx(zmp_moment).epsilon(tol_s).scale(1.0));
        // ... and the allocator reports exactly these CoPs for its own torques.
        if (extra.isZero()) {
          typename decltype(alloc)::Input in2 = in;
          in2.foot_load = cast2<T>(s.v);
          const auto o = alloc.update(in2);
          CHECK(double(o.foot_cop_local(0)) == doctest::Approx(c_r).epsilon(tol_f).scale(1e-3));
          CHECK(double(o.foot_cop_local(1)) == doctest::Approx(c_l).epsilon(tol_f).scale(1e-3));
          CHECK(double(o.foot_cop_inward(1)) == doctest::Approx(-c_l).epsilon(tol_f).scale(1e-3));
          CHECK(std::abs(double(o.sideways_force(0)) - s.h(0)) < tol_f * 10);
          CHECK(std::abs(double(o.sideways_force(1)) - s.h(1)) < tol_f * 10);
        }
      }
    }
  }
}

TEST_CASE("allocator: a torque that is not statically admissible is detected by the statics") {
  // Sanity of the statics route itself: flipping the sign of tau_phi leaves a residual.
  const auto p = params_with(0.08);
  const poise::ClosedChain<double> chain(p);
  const Vec2d gvec(0, -9.81);
  const double phi = 0.2;
  const Vec4d th = chain.inverse(phi).theta;
  const Vec4d j = chain.jacobian(th).j;
  const double tp = static_tau_phi(phi, p, gvec);
  CHECK(std::abs(tp) > 0.1);
  CHECK(statics_for(th, j * (tp / j.squaredNorm()), p, gvec).residual < 1e-8);
  CHECK(statics_for(th, j * (-tp / j.squaredNorm()), p, gvec).residual > 1e-2);
}

// =========================================================================================
// Singular postures and bad input
// =========================================================================================

TEST_CASE_TEMPLATE("allocator: singular postures give bounded torques and Status::singular", T, float,
                   double) {
  const auto p = params_with(0.07);
  const auto c = loose_config<T>(p);
  const poise::TorqueAllocator<T> zero(c);
  const poise::TorqueAllocator<T, poise::WeightedInverse<T>, poise::LoadAwareSplit<T>> split(c);
  const double tau_phi = 3.0;
  int singular_seen = 0;
  for (double delta : {1e-2, 1e-4, 1e-6, 1e-8, 0.0}) {
    // Both hips near 0, both near pi, and one near 0 with the other near pi (J_1 + J_3 ~ 0).
    const Vec2d hips[3] = {Vec2d(delta, delta), Vec2d(pi_d - delta, pi_d - delta), Vec2d(pi_d + delta, delta)};
    for (const Vec2d& hp : hips) {
      const double sum_ankles = hp(0) + hp(1) - pi_d;  // eq. (29)
      Vec4d th(0.5 * sum_ankles + 0.2, hp(0), hp(1), 0.5 * sum_ankles - 0.2);
      typename decltype(zero)::Input in;
      in.theta = cast4<T>(th);
      in.tau_phi = T(tau_phi);
      in.foot_load << T(20), T(29);
      for (int pol = 0; pol < 2; ++pol) {
        const auto out = pol == 0 ? zero.update(in) : split.update(in);
        CHECK(poise::all_finite(out.tau));
        CHECK(poise::all_finite(out.jacobian));
        CHECK(poise::all_finite(out.sideways_force));
        CHECK(poise::all_finite(out.foot_cop_local));
        CHECK(double(out.tau.cwiseAbs().maxCoeff()) <= 1e3);
        if (pol == 0) {
          CHECK(double(out.tau.norm()) <= tau_phi / std::sqrt(2.0) * 1.001);
        }
        if (delta <= 1e-6) {
          CHECK(poise::has(out.status, poise::Status::singular));
          ++singular_seen;
        }
      }
    }
  }
  CHECK(singular_seen > 0);
}

TEST_CASE_TEMPLATE("allocator: NaN/Inf and bad loads give finite output and status bits", T, float,
                   double) {
  const auto p = params_with(0.07);
  poise::TorqueAllocatorConfig<T> c = loose_config<T>(p);
  const poise::TorqueAllocator<T> zero(c);
  const poise::TorqueAllocator<T, poise::MinimumNormInverse, poise::LoadAwareSplit<T>> split(c);
  std::mt19937 rng(23);
  const Vec4d th = random_posture(rng, p);
  typename decltype(zero)::Input good;
  good.theta = cast4<T>(th);
  good.tau_phi = T(2);
  good.foot_load << T(20), T(29);
  const T nan = std::numeric_limits<T>::quiet_NaN();
  const T inf = std::numeric_limits<T>::infinity();
  auto check_all_finite = [](const auto& o) {
    CHECK(poise::all_finite(o.tau));
    CHECK(poise::all_finite(o.jacobian));
    CHECK(poise::all_finite(o.generalized_inverse));
    CHECK(poise::all_finite(o.null_space_vector));
    CHECK(poise::all_finite(o.foot_cop_local));
    CHECK(poise::all_finite(o.foot_cop_inward));
    CHECK(poise::all_finite(o.sideways_force));
    CHECK(poise::is_finite(o.tau_phi_achieved));
  };
  for (int pol = 0; pol < 2; ++pol) {
    auto run = [&](const typename decltype(zero)::Input& in) { return pol == 0 ? zero.update(in) : split.update(in); };
    CHECK(run(good).status == poise::Status::ok);
    for (const T bad : {nan, inf, T(-inf)}) {
      for (int field = 0; field < 7; ++field) {
        auto in = good;
        if (field < 4) in.theta(field) = bad;
        else if (field == 4) in.tau_phi = bad;
        else in.foot_load(field - 5) = bad;
        const auto o = run(in);
        check_all_finite(o);
        CHECK(poise::has(o.status, poise::Status::non_finite_input));
        CHECK(o.tau.isZero());
      }
    }
    // Zero and negative loads: finite, flagged; the split gives that ankle no torque.
    for (const T load : {T(0), T(-3), T(0.1)}) {
      auto in = good;
      in.foot_load(0) = load;
      const auto o = run(in);
      check_all_finite(o);
      CHECK(poise::has(o.status, poise::Status::foot_unloaded));
      CHECK(poise::has(o.status, poise::Status::negative_force) == (load < T(0)));
      CHECK(o.foot_cop_local(0) == T(0));
      if (pol == 1) {
        CHECK(std::abs(double(o.tau(0))) <= 0.8 * 0.02 * std::max(0.0, double(load)) + 1e-6);
        CHECK(double(o.tau_phi_achieved) == doctest::Approx(2.0).epsilon(1e-4));
      }
    }
    // Both feet unloaded: hips carry everything (split).
    {
      auto in = good;
      in.foot_load << T(0), T(-1);
      const auto o = run(in);
      check_all_finite(o);
      if (pol == 1) {
        CHECK(std::abs(double(o.tau(0))) < 1e-6);
        CHECK(std::abs(double(o.tau(3))) < 1e-6);
        CHECK(double(o.tau_phi_achieved) == doctest::Approx(2.0).epsilon(1e-4));
      }
    }
    // Huge finite tau_phi: saturated, finite.
    {
      auto in = good;
      in.tau_phi = T(1e30);
      const auto o = run(in);
      check_all_finite(o);
      CHECK(poise::has(o.status, poise::Status::torque_saturated));
    }
    // Out-of-range posture (hip beyond pi): flagged, still finite.
    {
      auto in = good;
      in.theta(1) = T(3.5);
      in.theta(0) = in.theta(1) + in.theta(2) - in.theta(3) - T(pi_d);
      const auto o = run(in);
      check_all_finite(o);
      CHECK(poise::has(o.status, poise::Status::out_of_range));
    }
  }
}

TEST_CASE_TEMPLATE("allocator: per-joint torque limits are applied last", T, float, double) {
  const auto p = params_with(0.07);
  poise::TorqueAllocatorConfig<T> c;
  c.model = cast_params<T>(p);
  c.torque_limit << T(0.1), T(0.5), T(8), T(0.1);
  const poise::TorqueAllocator<T> alloc(c);
  std::mt19937 rng(29);
  typename decltype(alloc)::Input in;
  in.theta = cast4<T>(random_posture(rng, p));
  in.tau_phi = T(4);
  in.foot_load << T(20), T(29);
  const auto o = alloc.update(in);
  CHECK(poise::has(o.status, poise::Status::torque_saturated));
  for (int i = 0; i < 4; ++i) CHECK(std::abs(double(o.tau(i))) <= double(c.torque_limit(i)) * (1 + 1e-6));
  CHECK(double(o.tau_phi_achieved) < 4.0);
}

TEST_CASE_TEMPLATE("allocator: validate() names the bad fields; invalid config gives zero torque", T,
                   float, double) {
  poise::TorqueAllocatorConfig<T> c;
  CHECK(c.validate().ok());
  CHECK(poise::LoadAwareSplit<T>().validate().ok());
  CHECK(poise::WeightedInverse<T>().validate().ok());
  c.torque_limit(2) = T(0);
  c.gravity = std::numeric_limits<T>::quiet_NaN();
  c.min_foot_load = T(-1);
  c.model.leg_length = T(0);
  const auto r = c.validate();
  CHECK(r.mentions("allocator.torque_limit"));
  CHECK(r.mentions("allocator.gravity"));
  CHECK(r.mentions("allocator.min_foot_load"));
  CHECK(r.mentions("model.leg_length"));

  poise::LoadAwareSplit<T> s;
  s.ankle_limit_fraction = T(1.5);
  s.load_epsilon = T(0);
  s.hip_weight = T(-1);
  s.torque_scale = std::numeric_limits<T>::infinity();
  const auto rs = s.validate();
  CHECK(rs.mentions("split.ankle_limit_fraction"));
  CHECK(rs.mentions("split.load_epsilon"));
  CHECK(rs.mentions("split.hip_weight"));
  CHECK(rs.mentions("split.torque_scale"));
  CHECK(!rs.mentions("split.ankle_weight"));

  const poise::WeightedInverse<T> wi((Vec4<T>() << T(1), T(0), T(1), T(1)).finished());
  CHECK(wi.validate().mentions("inverse.weights"));

  poise::TorqueAllocatorConfig<T> good;
  poise::TorqueAllocator<T, poise::WeightedInverse<T>, poise::LoadAwareSplit<T>> alloc(good, wi, s);
  CHECK(!alloc.validate().ok());
  typename decltype(alloc)::Input in;
  in.theta << T(0), T(pi_d / 2), T(pi_d / 2), T(0);
  in.tau_phi = T(1);
  in.foot_load << T(20), T(20);
  auto o = alloc.update(in);
  CHECK(o.status == poise::Status::invalid_config);
  CHECK(o.tau.isZero());
  alloc.set_inverse(poise::WeightedInverse<T>());
  alloc.set_null_space(poise::LoadAwareSplit<T>());
  o = alloc.update(in);
  CHECK(o.status == poise::Status::ok);
  CHECK(double(o.tau_phi_achieved) == doctest::Approx(1.0).epsilon(1e-5));
}

TEST_CASE_TEMPLATE("allocator: limit_ankles_to_soles keeps |tau_A| <= f l_f V and J^T tau (hand calculation)", T,
                   float, double) {
  const double tol = is_float<T>() ? 1e-5 : 1e-12;
  Vec4<T> j;
  j << T(0.5), T(-0.3), T(0.4), T(-0.5);
  Vec4<T> tau;
  tau << T(0.1), T(1.0), T(2.0), T(1.2);
  Vec2<T> load(T(20), T(45));
  // Right: limit 0.8 * 0.02 * 20 = 0.32 > 0.1, untouched. Left: limit 0.72 < 1.2, excess 0.48
  // to the left hip: 2.0 + 0.48 * (-0.5) / 0.4 = 1.4. J^T tau = 0.05 - 0.3 + 0.8 - 0.6 = -0.05,
  // after: 0.05 - 0.3 + 0.56 - 0.36 = -0.05.
  CHECK(poise::limit_ankles_to_soles(tau, j, load, T(0.02), T(0.8)));
  CHECK(double(tau(0)) == doctest::Approx(0.1).epsilon(tol));
  CHECK(double(tau(1)) == doctest::Approx(1.0).epsilon(tol));
  CHECK(double(tau(2)) == doctest::Approx(1.4).epsilon(tol));
  CHECK(double(tau(3)) == doctest::Approx(0.72).epsilon(tol));
  CHECK(double(j.dot(tau)) == doctest::Approx(-0.05).epsilon(tol));
  // Within the limits: nothing changes, false.
  const Vec4<T> kept = tau;
  CHECK_FALSE(poise::limit_ankles_to_soles(tau, j, load, T(0.02), T(0.8)));
  CHECK(tau == kept);
  // A negative right ankle torque beyond it: -0.5 -> -0.32; the right hip takes
  // (-0.5 + 0.32) * 0.5 / -0.3 = +0.3.
  tau << T(-0.5), T(1.0), T(1.4), T(0.72);
  CHECK(poise::limit_ankles_to_soles(tau, j, load, T(0.02), T(0.8)));
  CHECK(double(tau(0)) == doctest::Approx(-0.32).epsilon(tol));
  CHECK(double(tau(1)) == doctest::Approx(1.3).epsilon(tol));
  // An unloaded (negative, NaN) foot carries no ankle torque: all of it to the hip.
  tau << T(0.2), T(1.0), T(2.0), T(0.3);
  load << T(-3), std::numeric_limits<T>::quiet_NaN();
  CHECK(poise::limit_ankles_to_soles(tau, j, load, T(0.02), T(0.8)));
  CHECK(double(tau(0)) == 0.0);
  CHECK(double(tau(3)) == 0.0);
  CHECK(double(tau(1)) == doctest::Approx(1.0 + 0.2 * 0.5 / -0.3).epsilon(tol));
  CHECK(double(tau(2)) == doctest::Approx(2.0 + 0.3 * -0.5 / 0.4).epsilon(tol));
  // A hip without authority: the ankle is limited, the hip left alone.
  j(2) = T(0);
  tau << T(0), T(1), T(2), T(1.2);
  load << T(20), T(45);
  CHECK(poise::limit_ankles_to_soles(tau, j, load, T(0.02), T(0.8)));
  CHECK(double(tau(3)) == doctest::Approx(0.72).epsilon(tol));
  CHECK(double(tau(2)) == 2.0);
}

TEST_CASE("allocator: the default split keeps the unloading foot off its friction limit at the end of a shift") {
  // The short, narrow-footed robot of the family (x_f / L = 0.45, L = 0.15 m, l_f = 0.012 m,
  // masses x0.5) on -0.15 rad, 0.45 and 0.3 s before the first lift-off (docs/robustness.md,
  // "The unloading foot slid in the shift"): the sway angle, the logged torques (their J^T tau
  // is the tau_phi to split) and the loads of two ticks of the traced run, which used
  // friction weight 3. There the right foot read |H| = V (mu = 1 in Box2D), slid 18.6 mm inward and the
  // robot fell at lift-off. The split's H is checked against this file's own leg moment
  // balance (test_sideways_force), which is checked against whole-robot statics above.
  poise::ClosedChainParams<double> p = poise::stepping_reference_robot<double>();
  p.body_mass *= 0.5;
  p.leg_mass *= 0.5;
  p.foot_mass *= 0.5;
  p.leg_length = 0.15;
  p.leg_com = 0.075;
  p.half_stance = 0.0675;
  p.half_foot_width = 0.012;
  const poise::ClosedChain<double> chain(p);
  struct Tick {
    double phi;
    double tau[4];  // RA, RH, LH, LA [N m]
    double v_right, v_left;  // [N]
  };
  const Tick ticks[] = {{0.394858, {-0.0055757, -0.35221, 0.92089, 0.20688}, 1.4653 + 1.9769, 2.1611 + 19.426},
                        {0.432088, {-0.0035025, -0.29575, 1.0573, 0.21268}, 1.2813 + 1.6159, 2.2061 + 19.959}};
  auto friction_use = [&](double weight, const Tick& k) {
    auto c = poise::make_stepping_config(p);
    REQUIRE(c.validate().ok());
    c.double_support.split.friction_weight = weight;
    const poise::SteppingModel<double> model(c);  // the controller's allocator, as it builds it
    REQUIRE(model.validation().ok());
    const auto& alloc = model.allocator();
    const auto post = chain.inverse(k.phi);
    REQUIRE(post.status == poise::Status::ok);
    const Eigen::Vector4d logged(k.tau[0], k.tau[1], k.tau[2], k.tau[3]);
    typename poise::SteppingModel<double>::Allocator::Input in;
    in.theta = post.theta;
    in.tau_phi = chain.jacobian(post.theta).j.dot(logged);
    in.foot_load << k.v_right, k.v_left;
    const auto o = alloc.update(in);
    CHECK(o.tau_phi_achieved == doctest::Approx(in.tau_phi).epsilon(1e-9));  // eq. (37)
    // Both ankles within the split's 0.8 l_f V.
    CHECK(std::abs(o.tau(0)) <= 0.8 * p.half_foot_width * k.v_right + 1e-12);
    CHECK(std::abs(o.tau(3)) <= 0.8 * p.half_foot_width * k.v_left + 1e-12);
    // The same H from the independent leg moment balance, for the split's torques.
    const Vec2d h = test_sideways_force(post.theta, o.tau, Vec2d(k.v_right, k.v_left), p, c.robot.gravity);
    CHECK(double(o.sideways_force(0)) == doctest::Approx(h(0)).epsilon(1e-9).scale(1.0));
    CHECK(double(o.sideways_force(1)) == doctest::Approx(h(1)).epsilon(1e-9).scale(1.0));
    return std::abs(h(0)) / k.v_right;  // |H_R| / V_R; mu = 1
  };
  for (const Tick& k : ticks) {
    CAPTURE(k.phi);
    const double old_use = friction_use(3.0, k);
    const double use = friction_use(poise::LateralSteppingConfig<double>().double_support.split.friction_weight, k);
    MESSAGE("phi " << k.phi << ": |H_R| / V_R = " << old_use << " with weight 3, " << use << " with the default");
    CHECK(old_use > 0.7);  // the model sees what the run measured (0.89 and 1.00 there)
    CHECK(use < 0.25);     // the default leaves the unloading foot far inside its cone
  }
}
