// SPDX-License-Identifier: MIT
#pragma once

/// @file autodiff.hpp
/// Opt-in support for Eigen's AutoDiffScalar (unsupported/Eigen/AutoDiff) as a poise scalar.
/// Include this header before instantiating a component with an AutoDiffScalar.

#include <poise/core/scalar.hpp>

#include <Eigen/Core>
#include <unsupported/Eigen/AutoDiff>

namespace poise {

template <typename DerType>
struct ScalarTraits<Eigen::AutoDiffScalar<DerType>, void> {
  using Real = typename Eigen::internal::traits<
      typename Eigen::internal::remove_all<DerType>::type>::Scalar;
  static Real value(const Eigen::AutoDiffScalar<DerType>& x) noexcept { return x.value(); }
};

}  // namespace poise
