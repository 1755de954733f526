// SPDX-License-Identifier: MIT
#pragma once

/// @file concepts.hpp
/// The contact-geometry policy contract, checked at compile time.
///
/// A contact geometry describes where the force-sensing points of one sole (or of both soles
/// in double support) are. It is a class template over the scalar type with:
///
/// ```
/// template <typename S> struct MyGeometry {
///   using Scalar = S;
///   static constexpr int points = N;            // number of sensing points, 1..32
///   static constexpr int feet = F;              // 1 (one sole) or 2 (right = 0, left = 1)
///   static constexpr int foot_of(int i) noexcept;  // foot index of point i, in [0, feet)
///   Eigen::Matrix<S, N, 1> position;            // coordinate of each point along the axis [m]
///   Eigen::Matrix<S, F, 1> ankle;               // ankle coordinate of each foot [m]
/// };
/// ```
///
/// All coordinates are along the one horizontal axis in which the CoP is estimated (lateral
/// x of docs/conventions.md in the frontal plane; the sagittal axis in Section II), in one
/// frame. Points of foot 0 must come first, then those of foot 1. Positions are run-time
/// values; N and F are compile-time so that every buffer is fixed-size.


#include <Eigen/Core>

#include <type_traits>

namespace poise {
namespace detail {

template <typename G, typename = void>
struct has_scalar : std::false_type {};
template <typename G>
struct has_scalar<G, std::void_t<typename G::Scalar>> : std::true_type {};

template <typename G, typename = void>
struct has_points : std::false_type {};
template <typename G>
struct has_points<G, std::void_t<decltype(G::points)>>
    : std::is_convertible<decltype(G::points), int> {};

template <typename G, typename = void>
struct has_feet : std::false_type {};
template <typename G>
struct has_feet<G, std::void_t<decltype(G::feet)>> : std::is_convertible<decltype(G::feet), int> {};

template <typename G, typename = void>
struct has_foot_of : std::false_type {};
template <typename G>
struct has_foot_of<G, std::void_t<decltype(G::foot_of(0))>>
    : std::is_convertible<decltype(G::foot_of(0)), int> {};

template <typename G, typename = void>
struct has_position : std::false_type {};
template <typename G>
struct has_position<G, std::void_t<decltype(std::declval<G&>().position)>> : std::true_type {};

template <typename G, typename = void>
struct has_ankle : std::false_type {};
template <typename G>
struct has_ankle<G, std::void_t<decltype(std::declval<G&>().ankle)>> : std::true_type {};

}  // namespace detail

/// Compile-time check of the contact-geometry contract, with one readable message per
/// missing piece. Instantiated by every component that takes a geometry.
template <typename G>
struct ContactGeometryCheck {
  static_assert(detail::has_scalar<G>::value,
                "poise contact geometry: missing `using Scalar = S;`");
  static_assert(detail::has_points<G>::value,
                "poise contact geometry: missing `static constexpr int points` (number of sensing points)");
  static_assert(detail::has_feet<G>::value,
                "poise contact geometry: missing `static constexpr int feet` (1 or 2)");
  static_assert(detail::has_foot_of<G>::value,
                "poise contact geometry: missing `static constexpr int foot_of(int i) noexcept`");
  static_assert(detail::has_position<G>::value,
                "poise contact geometry: missing member `Eigen::Matrix<Scalar, points, 1> position`");
  static_assert(detail::has_ankle<G>::value,
                "poise contact geometry: missing member `Eigen::Matrix<Scalar, feet, 1> ankle`");
  static constexpr bool value = true;
};

/// True when G satisfies the contract (for use in user static_asserts / SFINAE).
template <typename G>
constexpr bool is_contact_geometry_v =
    detail::has_scalar<G>::value && detail::has_points<G>::value && detail::has_feet<G>::value &&
    detail::has_foot_of<G>::value && detail::has_position<G>::value && detail::has_ankle<G>::value;

/// Checks of the values (evaluated once the members exist).
template <typename G>
constexpr bool check_geometry_counts() noexcept {
  static_assert(G::points >= 1 && G::points <= 32,
                "poise contact geometry: `points` must be in [1, 32]");
  static_assert(G::feet == 1 || G::feet == 2, "poise contact geometry: `feet` must be 1 or 2");
  for (int i = 0; i < G::points; ++i) {
    if (G::foot_of(i) < 0 || G::foot_of(i) >= G::feet) return false;
    if (i > 0 && G::foot_of(i) < G::foot_of(i - 1)) return false;
  }
  return true;
}

}  // namespace poise
