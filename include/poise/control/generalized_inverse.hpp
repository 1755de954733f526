// SPDX-License-Identifier: MIT
#pragma once

/// @file generalized_inverse.hpp
/// Generalized-inverse policies of eq. (38): G = (J^T)^*, J^T G = 1 (allocator_concepts.hpp
/// gives the contract a user policy must meet).

#include <poise/core/scalar.hpp>
#include <poise/core/status.hpp>
#include <poise/core/validation.hpp>
#include <poise/model/closed_chain.hpp>

#include <Eigen/Core>

#include <array>

namespace poise {

/// Minimum-norm generalized inverse of J^T: G = J / (J^T J) (the Moore-Penrose inverse of a
/// 1x4 row). Outside the singular band of ClosedChain::jacobian, J_RA - J_LA = 2 (eq. 33), so
/// J^T J >= J_RA^2 + J_LA^2 >= 2; the denominator is floored at 2, which is therefore active
/// only where ClosedChain reports Status::singular (there J -> 0 is possible and G stays
/// bounded by |J| / 2 <= 1/sqrt(2), at the cost of J^T G < 1).
struct MinimumNormInverse {
  template <typename Scalar>
  static Eigen::Matrix<Scalar, 4, 1> generalized_inverse(
      const Eigen::Matrix<Scalar, 4, 1>& j) noexcept {
    const Scalar jtj = j.squaredNorm();
    const Scalar den = jtj < Scalar(2) ? Scalar(2) : jtj;
    return j / den;  // Eq. (38): (J^T)^* = J / (J^T J)
  }
  static ValidationReport validate() noexcept { return ValidationReport(); }
};

/// Weighted minimum-norm inverse: G = W^-1 J / (J^T W^-1 J), the torque vector of least
/// sum_i w_i tau_i^2 with J^T tau = tau_phi. A larger weight puts less torque on that joint.
/// Since J_RA - J_LA = 2, J^T W^-1 J >= 4 / (w_RA + w_LA) (Cauchy-Schwarz) outside the
/// singular band; the denominator is floored there (see MinimumNormInverse).
template <typename Scalar>
struct WeightedInverse {
  /// w_i [-] relative weight of each joint (RA, RH, LH, LA), finite and > 0; only ratios matter.
  Eigen::Matrix<Scalar, 4, 1> weights = Eigen::Matrix<Scalar, 4, 1>::Ones();

  WeightedInverse() = default;
  explicit WeightedInverse(const Eigen::Matrix<Scalar, 4, 1>& w) : weights(w) {}

  ValidationReport validate() const noexcept {
    ValidationReport r;
    bool ok = true;
    for (int i = 0; i < 4; ++i) ok = ok && is_finite(weights(i)) && weights(i) > Scalar(0);
    r.require(ok, "inverse.weights", "must be finite and > 0");
    return r;
  }

  Eigen::Matrix<Scalar, 4, 1> generalized_inverse(const Eigen::Matrix<Scalar, 4, 1>& j) const noexcept {
    const Eigen::Matrix<Scalar, 4, 1> wj = j.cwiseQuotient(weights);  // W^-1 J
    const Scalar jwj = j.dot(wj);
    const Scalar floor_value = Scalar(4) / (weights(right_ankle) + weights(left_ankle));
    const Scalar den = jwj < floor_value ? floor_value : jwj;
    return wj / den;  // Eq. (38): (J^T)^* = W^-1 J / (J^T W^-1 J)
  }
};

}  // namespace poise
