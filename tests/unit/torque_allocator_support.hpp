// SPDX-License-Identifier: MIT
// Shared helpers of the torque-allocator tests (test_torque_allocator_*.cpp): parameters,
// an independent least-squares form of the load-aware split, random postures, casts. One
// header so that the three test files, split to keep each translation unit's compile time
// and memory small, use the same definitions.
#pragma once

#include <doctest/doctest.h>

#include <poise/control/torque_allocator.hpp>
#include <poise/core/autodiff.hpp>

#include <Eigen/Dense>

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <vector>

namespace poise_test_allocator {


using Vec2d = Eigen::Vector2d;
using Vec4d = Eigen::Vector4d;
inline constexpr double pi_d = 3.14159265358979323846;

template <typename T>
using Vec4 = Eigen::Matrix<T, 4, 1>;
template <typename T>
using Vec2 = Eigen::Matrix<T, 2, 1>;

template <typename T>
constexpr bool is_float() { return sizeof(T) == sizeof(float); }

inline poise::ClosedChainParams<double> params_with(double x_f) {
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
inline Vec4d loop_residual(const Vec4d& th, double phi, const poise::ClosedChainParams<double>& p) {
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
inline bool newton_posture(double phi, const poise::ClosedChainParams<double>& p, Vec4d& th) {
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
inline Vec2d test_sideways_force(const Vec4d& th, const Vec4d& tau, const Vec2d& v,
                          const poise::ClosedChainParams<double>& p, double g) {
  const double L = p.leg_length, l = p.leg_com, m = p.leg_mass;
  auto cross = [](const Vec2d& a, const Vec2d& b) { return a(0) * b(1) - a(1) * b(0); };
  // Right leg, hip at the origin: ankle at -L u, CoM at -(L - l) u, u = (sin, cos)(th_RA).
  const Vec2d ur(std::sin(th(0)), std::cos(th(0)));
  // moment(H) = cross(-L ur, (H, V)) + cross(-(L-l) ur, (0, -m g)) - tau_RA - tau_RH = 0,
  // linear in H: cross(-L ur, (1, 0)) H + rest = 0.
  const double rest_r = cross(-L * ur, Vec2d(0, v(0))) + cross(-(L - l) * ur, Vec2d(0, -m * g)) -
                        tau(0) - tau(1);
  const double hr = -rest_r / cross(-L * ur, Vec2d(1, 0));
  // Left leg: u = (-sin, cos)(th_LA); joint moments on it: +tau_LA + tau_LH.
  const Vec2d ul(-std::sin(th(3)), std::cos(th(3)));
  const double rest_l = cross(-L * ul, Vec2d(0, v(1))) + cross(-(L - l) * ul, Vec2d(0, -m * g)) +
                        tau(3) + tau(2);
  const double hl = -rest_l / cross(-L * ul, Vec2d(1, 0));
  return Vec2d(hr, hl);
}

struct SplitWeights {
  double wa = 1, wh = 1, wf = 1, ts = 1, mu = 1, eps = 0.5, frac = 0.8;
};

/// The split's cost as a stacked least-squares residual |A tau - b|^2.
inline void split_least_squares(const Vec4d& th, const Vec2d& v, const poise::ClosedChainParams<double>& p,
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
inline Vec4d constrained_least_squares(const Eigen::MatrixXd& a, const Eigen::VectorXd& b,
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
inline Vec4d independent_split(const Vec4d& th, const Vec4d& j, double tau_phi, const Vec2d& v,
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

inline double split_cost(const Vec4d& tau, const Vec4d& th, const Vec2d& v,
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
inline Vec4d random_posture(std::mt19937& rng, const poise::ClosedChainParams<double>& p, double max_phi = 0.55) {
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


}  // namespace poise_test_allocator
