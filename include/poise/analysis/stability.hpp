// SPDX-License-Identifier: MIT
#pragma once

/// @file stability.hpp
/// Local stability of law (26) closed around the double-support model, at a stationary
/// state: the characteristic polynomial of the linearization (45)-(46) and its Routh-Hurwitz
/// conditions, gain bounds derived from them, and the closed-loop poles (Eigen's eigenvalue
/// solver). Free functions over a DoubleSupportLinearization (model/double_support_dynamics.hpp,
/// DoubleSupportModel::linearize) and a gain set (analysis/closed_loop.hpp). For real scalars
/// (float, double); off the hot path, allocation-free and noexcept.

#include <poise/core/scalar.hpp>
#include <poise/core/status.hpp>
#include <poise/model/double_support_dynamics.hpp>
#include <poise/analysis/closed_loop.hpp>

#include <Eigen/Core>
#include <Eigen/Eigenvalues>

#include <complex>

namespace poise {

/// Coefficients of the closed-loop characteristic polynomial
/// a3 s^3 + a2 s^2 + a1 s + a0 with a3 = Mbar, a2 = K_d + sigma K_f Pbar Mbar,
/// a1 = K_p + G', a0 = sigma K_f Sbar, and its Routh-Hurwitz test
/// (a3 > 0: a2 > 0, a1 > 0, a0 > 0, a2 a1 > a3 a0).
template <typename Scalar>
struct RouthHurwitz {
  Scalar a3 = Scalar(0), a2 = Scalar(0), a1 = Scalar(0), a0 = Scalar(0);
  bool damping_positive = false;    ///< a2 > 0: K_f < K_d / (|Pbar| Mbar) for sigma = +1
  bool stiffness_positive = false;  ///< a1 > 0: K_p > -G'
  bool integral_positive = false;   ///< a0 > 0: sigma K_f > 0 (S > 0)
  bool cross_term = false;          ///< a2 a1 > a3 a0
  bool stable = false;              ///< all of the above (a3 > 0 assumed)
};

/// Bounds on the gains of law (26) from the Routh-Hurwitz conditions at a stationary state.
template <typename Scalar>
struct GainLimits {
  Scalar kp_min = Scalar(0);  ///< -G' [N m/rad]: K_p must exceed it
  Scalar kf_max = Scalar(0);  ///< upper bound on K_f for the given K_d, K_p [N m/(m s)]
  Scalar kf_max_damping = Scalar(0);  ///< the (weaker) bound from a2 > 0 alone
  Status status = Status::ok;  ///< out_of_range when K_p <= -G' (no stabilizing K_f)
};

/// Result of checking a gain set at a stationary state.
template <typename Scalar>
struct GainCheck {
  using Poles = Eigen::Matrix<std::complex<Scalar>, 3, 1>;
  Poles poles = Poles::Zero();          ///< eigenvalues of A + B [-K_p, -K_d, sigma K_f], by real part
  Scalar max_real_part = Scalar(0);     ///< [1/s]
  bool left_half_plane = false;         ///< all poles with a negative real part
  RouthHurwitz<Scalar> routh{};         ///< the Theorem-1-style conditions
  bool consistent = false;              ///< the two verdicts agree
};

/// Characteristic polynomial and Routh-Hurwitz conditions of the closed loop:
/// Mbar s^3 + (K_d + sigma K_f Pbar Mbar) s^2 + (K_p + G') s + sigma K_f Sbar.
template <typename Scalar>
RouthHurwitz<Scalar> routh_hurwitz(const DoubleSupportLinearization<Scalar>& lin,
                                   const DoubleSupportGains<Scalar>& g,
                                   CopIntegralSign sign = CopIntegralSign::law_26) noexcept {
  const Scalar sg = integral_sign<Scalar>(sign);
  RouthHurwitz<Scalar> r;
  r.a3 = lin.mass;
  r.a2 = g.kd + sg * g.kf * lin.cop_torque_gain * lin.mass;  // Eqs. (45)-(46) closed by (26)
  r.a1 = g.kp + lin.d_gravity_torque;
  r.a0 = sg * g.kf * lin.d_static_cop;
  r.damping_positive = r.a2 > Scalar(0);
  r.stiffness_positive = r.a1 > Scalar(0);
  r.integral_positive = r.a0 > Scalar(0);
  r.cross_term = r.a2 * r.a1 > r.a3 * r.a0;
  r.stable = r.a3 > Scalar(0) && r.damping_positive && r.stiffness_positive &&
             r.integral_positive && r.cross_term;
  return r;
}

/// Gain bounds for law (26): K_p > -G', and for K_p > -G'
/// K_f < K_d (K_p + G') / (Mbar (Sbar + |Pbar| (K_p + G'))) (from a2 a1 > a3 a0, which is
/// always tighter than a2 > 0: K_f < K_d / (|Pbar| Mbar)).
template <typename Scalar>
GainLimits<Scalar> gain_limits(const DoubleSupportLinearization<Scalar>& lin, const Scalar& kd,
                               const Scalar& kp) noexcept {
  GainLimits<Scalar> out;
  out.kp_min = -lin.d_gravity_torque;
  const Scalar abs_p = -lin.cop_torque_gain;
  out.kf_max_damping = abs_p > Scalar(0) ? kd / (abs_p * lin.mass) : Scalar(0);
  const Scalar k = kp + lin.d_gravity_torque;
  if (!(k > Scalar(0))) {
    out.status = Status::out_of_range;
    return out;
  }
  out.kf_max = kd * k / (lin.mass * (lin.d_static_cop + abs_p * k));
  return out;
}

/// Eigenvalues of a real 3x3 matrix, sorted by real part then imaginary part.
template <typename Scalar>
Eigen::Matrix<std::complex<Scalar>, 3, 1> eigenvalues3(const Eigen::Matrix<Scalar, 3, 3>& m) noexcept {
  Eigen::EigenSolver<Eigen::Matrix<Scalar, 3, 3>> es(m, false);
  Eigen::Matrix<std::complex<Scalar>, 3, 1> ev = es.eigenvalues();
  for (int i = 0; i < 3; ++i) {
    for (int j = i + 1; j < 3; ++j) {
      const bool swap = ev(j).real() < ev(i).real() ||
                        (ev(j).real() == ev(i).real() && ev(j).imag() < ev(i).imag());
      if (swap) {
        const std::complex<Scalar> tmp = ev(i);
        ev(i) = ev(j);
        ev(j) = tmp;
      }
    }
  }
  return ev;
}

/// Closed-loop poles for a gain set, sorted by real part.
template <typename Scalar>
Eigen::Matrix<std::complex<Scalar>, 3, 1> closed_loop_poles(
    const DoubleSupportLinearization<Scalar>& lin, const DoubleSupportGains<Scalar>& g,
    CopIntegralSign sign = CopIntegralSign::law_26) noexcept {
  return eigenvalues3<Scalar>(closed_loop_matrix(lin, g, sign));
}

/// Both stability verdicts for a gain set.
template <typename Scalar>
GainCheck<Scalar> check_gains(const DoubleSupportLinearization<Scalar>& lin,
                              const DoubleSupportGains<Scalar>& g,
                              CopIntegralSign sign = CopIntegralSign::law_26) noexcept {
  GainCheck<Scalar> c;
  c.poles = closed_loop_poles(lin, g, sign);
  c.max_real_part = c.poles(0).real();
  for (int i = 1; i < 3; ++i) {
    if (c.poles(i).real() > c.max_real_part) c.max_real_part = c.poles(i).real();
  }
  c.left_half_plane = c.max_real_part < Scalar(0);
  c.routh = routh_hurwitz(lin, g, sign);
  c.consistent = c.left_half_plane == c.routh.stable;
  return c;
}

}  // namespace poise
