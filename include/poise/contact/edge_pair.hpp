// SPDX-License-Identifier: MIT
#pragma once

/// @file edge_pair.hpp
/// One sole touching the ground at its two edges (Section II: heel and toe; frontal plane:
/// outer and inner edge), the ankle at the sole's middle at zero height.

#include <poise/contact/concepts.hpp>

#include <Eigen/Core>

namespace poise {

/// Two contact points at -half_width (point 0) and +half_width (point 1) from the ankle.
///
/// In Section II point 0 is the heel (F_H at x = -l) and point 1 the toe (F_T at x = +l), so
/// that eq. (16) gives P = l (F_T - F_H) / (F_T + F_H). In a frontal-plane double-support
/// layout (TwoFeet) the right foot's point 0 is its outer edge (RO) and the left foot's
/// point 0 its inner edge (LI): see docs/conventions.md.
template <typename S>
struct EdgePair {
  using Scalar = S;
  static constexpr int points = 2;
  static constexpr int feet = 1;
  static constexpr int foot_of(int /*i*/) noexcept { return 0; }

  Eigen::Matrix<S, 2, 1> position;  ///< [m] coordinate of each edge (ankle at 0)
  Eigen::Matrix<S, 1, 1> ankle;     ///< [m] ankle coordinate (0)

  /// @param half_width [m] distance from the ankle to each edge (l_f, or l in Section II), > 0
  explicit EdgePair(const S& half_width = S(0.02)) {
    position << -half_width, half_width;
    ankle << S(0);
  }
  /// Half width of the sole [m].
  S half_width() const noexcept { return position(1); }
};

}  // namespace poise
