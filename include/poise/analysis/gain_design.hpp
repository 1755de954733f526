// SPDX-License-Identifier: MIT
#pragma once

/// @file gain_design.hpp
/// Gain design for law (26) on the linearization (45)-(46) of the double-support model: pole
/// placement (Ackermann's formula) and LQ (Newton-Kleinman on the Riccati equation), each
/// result checked with analysis/stability.hpp, and the conversion of the designed gains into
/// an IntegralCopLawConfig (control/integral_cop_law.hpp). Free functions over a
/// DoubleSupportLinearization, or over a DoubleSupportModel and one of its stationary states
/// (model/double_support_dynamics.hpp). How to use them: docs/gain_design.md. For real
/// scalars (float, double); off the hot path, allocation-free and noexcept.

#include <poise/core/scalar.hpp>
#include <poise/core/status.hpp>
#include <poise/core/validation.hpp>
#include <poise/control/integral_cop_law.hpp>
#include <poise/model/double_support_dynamics.hpp>
#include <poise/analysis/closed_loop.hpp>
#include <poise/analysis/stability.hpp>

#include <Eigen/Core>
#include <Eigen/LU>

#include <complex>
#include <limits>

namespace poise {

/// Weights of the LQ design: J = integral(x^T Q x + R u^2) dt with Q = diag(state_weights).
template <typename Scalar>
struct LqWeights {
  using Vector3 = Eigen::Matrix<Scalar, 3, 1>;
  /// diag(Q): [1/rad^2] on dphi, [1/(rad/s)^2] on dphidot, [1/(m s)^2] on dtau_f; each > 0.
  Vector3 state_weights = Vector3(Scalar(100), Scalar(1), Scalar(1e5));
  Scalar input_weight = Scalar(1);  ///< R [1/(N m)^2], > 0
  int max_iterations = 60;          ///< Newton-Kleinman iterations, >= 1
  /// Relative change of the gain vector at which the iteration stops, > 0 (0 = 100 eps).
  Scalar tolerance = Scalar(0);

  ValidationReport validate() const noexcept {
    ValidationReport r;
    for (int i = 0; i < 3; ++i) {
      r.require(is_finite(state_weights(i)) && state_weights(i) > Scalar(0),
                "lq.state_weights", "must be finite and > 0");
    }
    r.require(is_finite(input_weight) && input_weight > Scalar(0), "lq.input_weight",
              "must be finite and > 0");
    r.require(max_iterations >= 1, "lq.max_iterations", "must be >= 1");
    r.require(is_finite(tolerance) && !(tolerance < Scalar(0)), "lq.tolerance",
              "must be finite and >= 0");
    return r;
  }
};

/// A designed gain set and its check.
template <typename Scalar>
struct GainDesign {
  using Matrix3 = Eigen::Matrix<Scalar, 3, 3>;
  using Row3 = Eigen::Matrix<Scalar, 1, 3>;
  DoubleSupportGains<Scalar> gains{};  ///< (K_p, K_d, K_f) for law (26)
  Row3 state_feedback = Row3::Zero();  ///< K with u = -K x: (K_p, K_d, -K_f)
  GainCheck<Scalar> check{};
  Matrix3 riccati = Matrix3::Zero();   ///< LQ only: the stabilizing CARE solution P
  Scalar riccati_residual = Scalar(0); ///< LQ only: max |residual| of the scaled CARE (Q = I)
  int iterations = 0;                  ///< LQ only: Newton-Kleinman iterations used
  /// invalid_config (bad weights or poles), no_solution (not controllable, not converged or
  /// not stabilizing), or the status of the linearization.
  Status status = Status::ok;
};

/// Ackermann's formula for a single-input 3-state system: the row K with
/// det(sI - (A - B K)) = s^3 + c(2) s^2 + c(1) s + c(0). Returns false when the
/// controllability matrix is singular.
template <typename Scalar>
bool ackermann3(const Eigen::Matrix<Scalar, 3, 3>& a, const Eigen::Matrix<Scalar, 3, 1>& b,
                const Eigen::Matrix<Scalar, 3, 1>& c, Eigen::Matrix<Scalar, 1, 3>& k) noexcept {
  using Matrix3 = Eigen::Matrix<Scalar, 3, 3>;
  Matrix3 ctrb;
  ctrb.col(0) = b;
  ctrb.col(1) = a * b;
  ctrb.col(2) = a * ctrb.col(1);
  const Matrix3 a2 = a * a;
  const Matrix3 phi_a = a2 * a + c(2) * a2 + c(1) * a + c(0) * Matrix3::Identity();
  Eigen::FullPivLU<Matrix3> lu(ctrb.transpose());
  if (!lu.isInvertible()) return false;
  const Eigen::Matrix<Scalar, 3, 1> w = lu.solve(Eigen::Matrix<Scalar, 3, 1>::UnitZ());
  k = w.transpose() * phi_a;  // K = [0 0 1] C^-1 phi_d(A)
  return all_finite(k);
}

namespace detail {
namespace double_support {

template <typename Scalar>
DoubleSupportGains<Scalar> gains_from_feedback(const Eigen::Matrix<Scalar, 1, 3>& k) noexcept {
  DoubleSupportGains<Scalar> g;
  g.kp = k(0);   // u = -K x = -K_p dphi - K_d dphidot + K_f dtau_f (eq. 26)
  g.kd = k(1);
  g.kf = -k(2);
  return g;
}

template <typename Scalar>
bool linearization_usable(const DoubleSupportLinearization<Scalar>& lin) noexcept {
  return !has(lin.status, Status::no_solution) && !has(lin.status, Status::invalid_config) &&
         lin.controllability_rank == 3 && all_finite(lin.a) && all_finite(lin.b);
}

}  // namespace double_support
}  // namespace detail

/// Pole placement for law (26): gains whose closed-loop poles are `poles` (three real poles,
/// or one real pole and a complex-conjugate pair), by Ackermann's formula.
template <typename Scalar>
GainDesign<Scalar> design_pole_placement(
    const DoubleSupportLinearization<Scalar>& lin,
    const Eigen::Matrix<std::complex<Scalar>, 3, 1>& poles) noexcept {
  using std::abs;
  using Cx = std::complex<Scalar>;
  GainDesign<Scalar> out;
  out.status = lin.status;
  if (!detail::double_support::linearization_usable(lin)) {
    out.status |= Status::no_solution;
    return out;
  }
  for (int i = 0; i < 3; ++i) {
    if (!is_finite(poles(i).real()) || !is_finite(poles(i).imag())) {
      out.status |= Status::invalid_config;
      return out;
    }
  }
  // Desired polynomial (s - p0)(s - p1)(s - p2) = s^3 + c2 s^2 + c1 s + c0.
  const Cx s1 = poles(0) + poles(1) + poles(2);
  const Cx s2 = poles(0) * poles(1) + poles(0) * poles(2) + poles(1) * poles(2);
  const Cx s3 = poles(0) * poles(1) * poles(2);
  const Scalar scale = abs(poles(0)) + abs(poles(1)) + abs(poles(2)) + Scalar(1);
  const Scalar tol = Scalar(1000) * std::numeric_limits<Scalar>::epsilon();
  if (abs(s1.imag()) > tol * scale || abs(s2.imag()) > tol * scale * scale ||
      abs(s3.imag()) > tol * scale * scale * scale) {
    out.status |= Status::invalid_config;  // not closed under conjugation
    return out;
  }
  Eigen::Matrix<Scalar, 3, 1> c;
  c << -s3.real(), s2.real(), -s1.real();
  Eigen::Matrix<Scalar, 1, 3> k;
  if (!ackermann3<Scalar>(lin.a, lin.b, c, k)) {
    out.status |= Status::no_solution;
    return out;
  }
  out.state_feedback = k;
  out.gains = detail::double_support::gains_from_feedback(k);
  out.check = check_gains(lin, out.gains);
  return out;
}

/// Pole placement at the stationary state `s` of `model`.
template <typename Scalar>
GainDesign<Scalar> design_pole_placement(const DoubleSupportModel<Scalar>& model,
                                         const DoubleSupportStationary<Scalar>& s,
                                         const Eigen::Matrix<std::complex<Scalar>, 3, 1>& poles) noexcept {
  return design_pole_placement(model.linearize(s), poles);
}

/// LQ design for law (26): minimizes integral(x^T Q x + R u^2) dt with Q = diag(weights) on
/// the linearization, u = -K x. The continuous algebraic Riccati equation
///   A^T P + P A - P B R^-1 B^T P + Q = 0
/// is solved by Newton-Kleinman iteration (each step a 3x3 Lyapunov equation solved as a
/// 9x9 linear system, Kronecker form), in coordinates scaled by sqrt(Q) and sqrt(R), from a
/// stabilizing gain given by pole placement. Converges quadratically; the result is the
/// stabilizing solution (unique for Q > 0 and (A, B) controllable).
template <typename Scalar>
GainDesign<Scalar> design_lq(const DoubleSupportLinearization<Scalar>& lin,
                             const LqWeights<Scalar>& weights) noexcept {
  using std::abs;
  using std::sqrt;
  using Matrix3 = Eigen::Matrix<Scalar, 3, 3>;
  using Vector3 = Eigen::Matrix<Scalar, 3, 1>;
  using Row3 = Eigen::Matrix<Scalar, 1, 3>;
  using Matrix9 = Eigen::Matrix<Scalar, 9, 9>;
  using Vector9 = Eigen::Matrix<Scalar, 9, 1>;
  GainDesign<Scalar> out;
  out.status = lin.status;
  if (!weights.validate().ok()) {
    out.status |= Status::invalid_config;
    return out;
  }
  if (!detail::double_support::linearization_usable(lin)) {
    out.status |= Status::no_solution;
    return out;
  }
  // Scaled coordinates z = D x, v = sqrt(R) u: cost integral(z^T z + v^2).
  Vector3 dsc;
  for (int i = 0; i < 3; ++i) dsc(i) = sqrt(weights.state_weights(i));
  const Scalar rs = sqrt(weights.input_weight);
  Matrix3 az;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) az(i, j) = dsc(i) * lin.a(i, j) / dsc(j);
  const Vector3 bz = dsc.cwiseProduct(lin.b) / rs;

  // Initial stabilizing gain: poles at -w (1, 2, 3), w above the open-loop rates.
  const Scalar w = sqrt(abs(lin.d_gravity_torque) / lin.mass) + Scalar(1);
  Vector3 c0;
  c0 << Scalar(6) * w * w * w, Scalar(11) * w * w, Scalar(6) * w;
  Row3 kz;
  if (!ackermann3<Scalar>(az, bz, c0, kz)) {
    out.status |= Status::no_solution;
    return out;
  }
  const Scalar tol = weights.tolerance > Scalar(0)
                         ? weights.tolerance
                         : Scalar(100) * std::numeric_limits<Scalar>::epsilon();
  Matrix3 p = Matrix3::Zero();
  bool converged = false;
  int it = 0;
  for (; it < weights.max_iterations && !converged; ++it) {
    const Matrix3 ac = az - bz * kz;
    const Matrix3 rhs = -(Matrix3::Identity() + kz.transpose() * kz);
    // Lyapunov ac^T P + P ac = rhs: (I (x) ac^T + ac^T (x) I) vec(P) = vec(rhs).
    Matrix9 big = Matrix9::Zero();
    for (int i = 0; i < 3; ++i) {
      for (int j = 0; j < 3; ++j) {
        for (int k = 0; k < 3; ++k) {
          // Column-major vec: index(r, c) = r + 3 c.
          big(i + 3 * j, k + 3 * j) += ac(k, i);  // (ac^T P)(i, j) = sum_k ac(k, i) P(k, j)
          big(i + 3 * j, i + 3 * k) += ac(k, j);  // (P ac)(i, j) = sum_k P(i, k) ac(k, j)
        }
      }
    }
    Vector9 v;
    for (int j = 0; j < 3; ++j)
      for (int i = 0; i < 3; ++i) v(i + 3 * j) = rhs(i, j);
    Eigen::FullPivLU<Matrix9> lu(big);
    if (!lu.isInvertible()) break;
    const Vector9 sol = lu.solve(v);
    for (int j = 0; j < 3; ++j)
      for (int i = 0; i < 3; ++i) p(i, j) = sol(i + 3 * j);
    p = ((p + p.transpose()) / Scalar(2)).eval();
    const Row3 next = bz.transpose() * p;  // K = R^-1 B^T P (R = 1 when scaled)
    const Scalar change = (next - kz).cwiseAbs().maxCoeff();
    const Scalar size = next.cwiseAbs().maxCoeff();
    kz = next;
    if (!all_finite(kz)) break;
    converged = change <= tol * (Scalar(1) + size);
  }
  out.iterations = it;
  const Matrix3 res = az.transpose() * p + p * az - p * bz * bz.transpose() * p +
                      Matrix3::Identity();  // CARE residual, scaled
  out.riccati_residual = res.cwiseAbs().maxCoeff();
  // Back to physical units: u = -(K_z D / sqrt(R)) x, P_x = D P_z D.
  Row3 k;
  for (int j = 0; j < 3; ++j) k(j) = kz(j) * dsc(j) / rs;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) out.riccati(i, j) = dsc(i) * p(i, j) * dsc(j);
  out.state_feedback = k;
  out.gains = detail::double_support::gains_from_feedback(k);
  out.check = check_gains(lin, out.gains);
  if (!converged || !out.check.left_half_plane) out.status |= Status::no_solution;
  return out;
}

/// LQ design at the stationary state `s` of `model`.
template <typename Scalar>
GainDesign<Scalar> design_lq(const DoubleSupportModel<Scalar>& model,
                             const DoubleSupportStationary<Scalar>& s,
                             const LqWeights<Scalar>& weights) noexcept {
  return design_lq(model.linearize(s), weights);
}

/// Copy designed gains into a law configuration (limits and max_dt kept from `base`).
template <typename Scalar>
IntegralCopLawConfig<Scalar> to_law_config(const DoubleSupportGains<Scalar>& g,
                                           IntegralCopLawConfig<Scalar> base = {}) noexcept {
  base.kp = g.kp;
  base.kd = g.kd;
  base.kf = g.kf;
  return base;
}

}  // namespace poise
