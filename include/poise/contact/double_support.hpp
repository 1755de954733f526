// SPDX-License-Identifier: MIT
#pragma once

/// @file double_support.hpp
/// Both soles on the ground: a two-foot layout built from one single-sole geometry.

#include <poise/contact/concepts.hpp>
#include <poise/contact/edge_pair.hpp>
#include <poise/contact/load_cells.hpp>

#include <Eigen/Core>

namespace poise {

/// Two copies of a one-sole geometry `Foot`, the right foot's ankle at -x_f and the left
/// foot's at +x_f (origin at the ankles' midpoint, +x toward the left foot: Fig. 3 and
/// docs/conventions.md). The right foot's points come first (foot 0), then the left foot's
/// (foot 1); each foot's points are translated, not mirrored.
///
/// With Foot = EdgePair the four points are, in order, RO at -(x_f + l_f), RI at -(x_f - l_f),
/// LI at +(x_f - l_f), LO at +(x_f + l_f): exactly the layout of eq. (18).
template <typename S, template <typename> class Foot>
struct TwoFeet {
  using Scalar = S;
  using FootGeometry = Foot<S>;
  static_assert(ContactGeometryCheck<FootGeometry>::value, "");
  static_assert(FootGeometry::feet == 1, "poise TwoFeet: Foot must describe a single sole");
  static constexpr int points_per_foot = FootGeometry::points;
  static constexpr int points = 2 * FootGeometry::points;
  static constexpr int feet = 2;
  static constexpr int foot_of(int i) noexcept { return i < points_per_foot ? 0 : 1; }

  Eigen::Matrix<S, points, 1> position;  ///< [m] coordinate of each point, origin mid-ankles
  Eigen::Matrix<S, 2, 1> ankle;          ///< [m] (-x_f, +x_f)

  /// @param x_f [m] distance from the midpoint to each ankle, > 0
  /// @param right, left sole geometries relative to their own ankle
  TwoFeet(const S& x_f, const FootGeometry& right, const FootGeometry& left) {
    ankle << -x_f, x_f;
    for (int i = 0; i < points_per_foot; ++i) {
      position(i) = right.position(i) - right.ankle(0) - x_f;
      position(points_per_foot + i) = left.position(i) - left.ankle(0) + x_f;
    }
  }
  /// Same sole geometry on both feet.
  TwoFeet(const S& x_f, const FootGeometry& foot) : TwoFeet(x_f, foot, foot) {}
  /// Default-constructed soles at +-x_f (x_f default 0.07 m, the Box2D example's value).
  explicit TwoFeet(const S& x_f = S(0.07)) : TwoFeet(x_f, FootGeometry()) {}

  /// Distance from the midpoint to each ankle [m].
  S x_f() const noexcept { return ankle(1); }
};

/// The double-support layout of eq. (18): edge contacts RO, RI, LI, LO.
template <typename S>
using DoubleSupportEdges = TwoFeet<S, EdgePair>;

/// Eq. (18) layout from x_f and l_f.
template <typename S>
DoubleSupportEdges<S> make_double_support_edges(const S& x_f, const S& l_f) {
  return DoubleSupportEdges<S>(x_f, EdgePair<S>(l_f));
}

/// Two soles with three load cells each (the experiment robot).
template <typename S>
using DoubleSupportLoadCells = TwoFeet<S, LoadCells3>;

}  // namespace poise
