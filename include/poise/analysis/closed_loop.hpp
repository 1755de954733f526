// SPDX-License-Identifier: MIT
#pragma once

/// @file closed_loop.hpp
/// Law (26) closed around the double-support model (model/double_support_dynamics.hpp): its
/// gains, the integral at a stationary state (eq. 42 at rest), the nonlinear closed loop of
/// eqs. (42)-(44) and the closed-loop matrix of the linearization (45)-(46). Free functions
/// over an immutable model and its inputs; the stability verdicts are in
/// analysis/stability.hpp and the gain design in analysis/gain_design.hpp.
///
/// The law of eq. (26) is tau_phi = -K_d phidot + K_p (phi_d - phi) + K_f tau_f with
/// tau_f = integral(P_d - P_CoP) dt. The printed eqs. (41), (43), (44) define
/// tau_f = integral(P_CoP - P_d) dt, which flips the sign of the integral action; that is a
/// typo (only the sign of (26) can be stable, see routh_hurwitz() in analysis/stability.hpp).
/// CopIntegralSign selects either one so the verdict can be checked.
///
/// Analysis code (off the hot path), but allocation-free (fixed-size Eigen only) and
/// noexcept. No eigenvalue solver here.

#include <poise/core/scalar.hpp>
#include <poise/core/status.hpp>
#include <poise/core/validation.hpp>
#include <poise/model/double_support_dynamics.hpp>

#include <Eigen/Core>

namespace poise {

/// Sign of the integral action: +1 is law (26) (tau_f = integral(P_d - P_CoP)), -1 is the
/// printed eq. (41) (tau_f = integral(P_CoP - P_d)) with the same +K_f tau_f in (42).
enum class CopIntegralSign : int { law_26 = 1, printed_eq41 = -1 };

/// +1 or -1 as a scalar.
template <typename Scalar>
inline Scalar integral_sign(CopIntegralSign s) noexcept {
  return s == CopIntegralSign::printed_eq41 ? Scalar(-1) : Scalar(1);
}

/// Gains of law (26).
template <typename Scalar>
struct DoubleSupportGains {
  Scalar kp = Scalar(10);   ///< K_p [N m/rad]
  Scalar kd = Scalar(5);    ///< K_d [N m s/rad]
  Scalar kf = Scalar(100);  ///< K_f [N m/(m s)]

  ValidationReport validate() const noexcept {
    ValidationReport r;
    r.require(is_finite(kp), "gains.kp", "must be finite");
    r.require(is_finite(kd), "gains.kd", "must be finite");
    r.require(is_finite(kf), "gains.kf", "must be finite");
    return r;
  }
};

/// The integral at the stationary state for given gains and phi_d.
template <typename Scalar>
struct StationaryIntegral {
  Scalar tau_f = Scalar(0);            ///< taubar_f [m s]
  Scalar integral_torque = Scalar(0);  ///< K_f taubar_f [N m] (IntegralCopLaw's u_i)
  Status status = Status::ok;          ///< invalid_config when K_f = 0
};

namespace detail {
namespace double_support {

/// T in a non-deduced context (std::type_identity is C++20): the scalar of these functions
/// is deduced from the model, the stationary state or the gains, and plain numbers and
/// Eigen expressions convert to it.
template <typename T>
struct TypeIdentity {
  using type = T;
};
template <typename T>
using NonDeduced = typename TypeIdentity<T>::type;

}  // namespace double_support
}  // namespace detail

/// The integral at the stationary state for gains and phi_d (eq. 42 at rest):
/// K_f taubar_f = taubar_phi - K_p (phi_d - phibar). Both sign conventions add +K_f tau_f in
/// (42), so taubar_f has this value in each one's own definition of tau_f (law 26:
/// integral(P_d - P_CoP); printed eq. 41: integral(P_CoP - P_d)).
template <typename Scalar>
StationaryIntegral<Scalar> stationary_integral(
    const DoubleSupportStationary<Scalar>& s, const DoubleSupportGains<Scalar>& gains,
    const detail::double_support::NonDeduced<Scalar>& phi_desired) noexcept {
  StationaryIntegral<Scalar> out;
  out.integral_torque = s.tau_phi - gains.kp * (phi_desired - s.phi);  // Eq. (42) with phidot = 0
  if (gains.kf == Scalar(0)) {
    out.status = Status::invalid_config;
    return out;
  }
  out.tau_f = out.integral_torque / gains.kf;
  return out;
}

/// The nonlinear closed loop of eqs. (42)-(44) for `model` in the state
/// x = (phi, phidot, tau_f), with the continuous law
/// tau_phi = -K_d phidot + K_p (phi_d - phi) + K_f tau_f:
/// returns dx/dt = (phidot, phiddot, dtau_f/dt). Sign law_26: dtau_f/dt = P_d - P_CoP;
/// printed_eq41: dtau_f/dt = P_CoP - P_d (eqs. 41, 43 as printed).
template <typename Scalar>
Eigen::Matrix<Scalar, 3, 1> closed_loop_derivative(
    const DoubleSupportModel<Scalar>& model,
    const detail::double_support::NonDeduced<Eigen::Matrix<Scalar, 3, 1>>& x,
    const detail::double_support::NonDeduced<Scalar>& cop_target,
    const DoubleSupportGains<Scalar>& gains,
    const detail::double_support::NonDeduced<Scalar>& phi_desired,
    CopIntegralSign sign = CopIntegralSign::law_26) noexcept {
  const Scalar tau = -gains.kd * x(1) + gains.kp * (phi_desired - x(0)) + gains.kf * x(2);  // Eq. (42), right side
  const DoubleSupportCop<Scalar> c =
      DoubleSupportModel<Scalar>::cop(model.terms(x(0)), x(1), tau);  // Eqs. (39)-(40)
  Eigen::Matrix<Scalar, 3, 1> dx;
  dx(0) = x(1);
  dx(1) = c.phi_ddot;                                        // Eq. (42)
  dx(2) = integral_sign<Scalar>(sign) * (cop_target - c.cop);  // Eqs. (43)-(44), sign of (26) for law_26
  return dx;
}

/// Closed-loop matrix of the linearization under law (26) (sigma = +1) or the printed (41):
/// dtau_phi = -K_p dphi - K_d dphidot + sigma K_f dtau_f.
template <typename Scalar>
Eigen::Matrix<Scalar, 3, 3> closed_loop_matrix(const DoubleSupportLinearization<Scalar>& lin,
                                               const DoubleSupportGains<Scalar>& g,
                                               CopIntegralSign sign = CopIntegralSign::law_26) noexcept {
  Eigen::Matrix<Scalar, 1, 3> k;
  k << -g.kp, -g.kd, integral_sign<Scalar>(sign) * g.kf;  // Eq. (26) linearized
  return lin.a + lin.b * k;
}

}  // namespace poise
