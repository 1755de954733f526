// SPDX-License-Identifier: MIT
#pragma once

/// @file scalar.hpp
/// Scalar policy helpers. Every poise component is a template over `Scalar` (float, double,
/// or Eigen's AutoDiffScalar). Math is called unqualified after `using std::sin;` so that
/// argument-dependent lookup finds the overloads of custom scalars; the few operations that
/// must look at the plain value of a scalar (finiteness tests, comparisons in guards) go
/// through the helpers below.

#include <poise/core/config.hpp>

#include <cmath>
#include <limits>
#include <type_traits>

namespace poise {

/// Traits of a scalar type. Specialised for Eigen::AutoDiffScalar in
/// <poise/core/autodiff.hpp>.
template <typename Scalar, typename Enable = void>
struct ScalarTraits {
  /// Underlying floating-point type (float for float, double for AutoDiffScalar<VectorXd>).
  using Real = Scalar;
  /// Plain value of a scalar.
  static Real value(const Scalar& x) noexcept { return x; }
};

/// Plain value of a scalar (identity for float and double).
template <typename Scalar>
inline typename ScalarTraits<Scalar>::Real value_of(const Scalar& x) noexcept {
  return ScalarTraits<Scalar>::value(x);
}

/// True when the value of x is neither NaN nor infinite.
template <typename Scalar>
inline bool is_finite(const Scalar& x) noexcept {
  using std::isfinite;
  return isfinite(value_of(x));
}

/// True when every coefficient of an Eigen expression is finite.
template <typename Derived>
inline bool all_finite(const Derived& m) noexcept {
  for (int i = 0; i < m.size(); ++i) {
    if (!is_finite(m.coeff(i))) return false;
  }
  return true;
}

/// Clamp x to [lo, hi] (lo <= hi assumed). Works for any scalar with operator<.
template <typename Scalar>
inline Scalar clamp(const Scalar& x, const Scalar& lo, const Scalar& hi) noexcept {
  return x < lo ? lo : (hi < x ? hi : x);
}

/// |x| through argument-dependent lookup (std::abs for float and double: one bit operation,
/// no branch, which a noisy sign would mispredict half of the time).
template <typename Scalar>
inline Scalar abs_value(const Scalar& x) noexcept {
  using std::abs;
  return abs(x);
}

/// Clamp x to [-limit, limit].
template <typename Scalar>
inline Scalar clamp_abs(const Scalar& x, const Scalar& limit) noexcept {
  return clamp(x, Scalar(-limit), limit);
}

/// Sign of x in {-1, 0, 1}.
template <typename Scalar>
inline Scalar sign(const Scalar& x) noexcept {
  return Scalar(x > Scalar(0) ? 1 : (x < Scalar(0) ? -1 : 0));
}

/// Replace a non-finite value by a fallback (used only on outputs, after the guards).
template <typename Scalar>
inline Scalar finite_or(const Scalar& x, const Scalar& fallback) noexcept {
  return is_finite(x) ? x : fallback;
}

/// pi in the requested scalar type.
template <typename Scalar>
inline Scalar pi() noexcept {
  return Scalar(3.14159265358979323846264338327950288);
}

}  // namespace poise
