// SPDX-License-Identifier: MIT
#pragma once

/// @file load_cells.hpp
/// One sole carrying three load cells (the experiment robot of Section V).

#include <poise/contact/concepts.hpp>

#include <Eigen/Core>

namespace poise {

/// Three load cells under one sole at run-time lateral coordinates relative to the ankle.
/// Only the coordinate along the CoP axis matters for a one-axis CoP: cells placed at the
/// same lateral coordinate (e.g. toe and heel of the same edge) simply add.
template <typename S>
struct LoadCells3 {
  using Scalar = S;
  static constexpr int points = 3;
  static constexpr int feet = 1;
  static constexpr int foot_of(int /*i*/) noexcept { return 0; }

  Eigen::Matrix<S, 3, 1> position;  ///< [m] coordinate of each cell (ankle at 0)
  Eigen::Matrix<S, 1, 1> ankle;     ///< [m] ankle coordinate (0)

  /// Default: one cell under the outer-negative edge and two under the positive edge of a
  /// 2 x 0.02 m sole (a common triangle layout, seen from the front).
  LoadCells3() : LoadCells3(S(-0.02), S(0.02), S(0.02)) {}
  /// @param x0,x1,x2 [m] coordinates of the three cells relative to the ankle
  LoadCells3(const S& x0, const S& x1, const S& x2) {
    position << x0, x1, x2;
    ankle << S(0);
  }
};

}  // namespace poise
