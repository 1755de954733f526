// SPDX-License-Identifier: MIT
#pragma once

/// @file allocator_concepts.hpp
/// The contracts of the torque allocator's two policies (eq. 38), checked at compile time.
///
/// A generalized-inverse policy gives (J^T)^*, a 4-vector with J^T (J^T)^* = 1:
///
/// ```
/// struct MyInverse {
///   template <typename Scalar>
///   Eigen::Matrix<Scalar, 4, 1> generalized_inverse(const Eigen::Matrix<Scalar, 4, 1>& j) const noexcept;
///   poise::ValidationReport validate() const noexcept;
/// };
/// ```
///
/// A null-space policy gives p of eq. (38), which the allocator projects onto the null space
/// of J^T (so any finite p keeps J^T tau = tau_phi):
///
/// ```
/// struct MyNullSpace {
///   poise::NullSpaceResult<Scalar> null_space_vector(const poise::NullSpaceInput<Scalar>& in) const noexcept;
///   poise::ValidationReport validate() const noexcept;
/// };
/// ```
///
/// Both are called every tick: noexcept, no allocation, fixed-size types. A non-finite p is
/// the policy's bug; the allocator then reports Status::non_finite_input with zero torque.

#include <poise/control/torque_allocator.hpp>
#include <poise/core/validation.hpp>

#include <Eigen/Core>

#include <type_traits>
#include <utility>

namespace poise {
namespace detail {

template <typename P, typename = void>
struct policy_validates : std::false_type {};
template <typename P>
struct policy_validates<P, std::void_t<decltype(std::declval<const P&>().validate())>>
    : std::is_same<decltype(std::declval<const P&>().validate()), ValidationReport> {};

template <typename P, typename Scalar, typename = void>
struct has_generalized_inverse : std::false_type {};
template <typename P, typename Scalar>
struct has_generalized_inverse<P, Scalar,
                               std::void_t<decltype(std::declval<const P&>().template generalized_inverse<Scalar>(
                                   std::declval<const Eigen::Matrix<Scalar, 4, 1>&>()))>>
    : std::is_convertible<decltype(std::declval<const P&>().template generalized_inverse<Scalar>(
                              std::declval<const Eigen::Matrix<Scalar, 4, 1>&>())),
                          Eigen::Matrix<Scalar, 4, 1>> {};

template <typename P, typename Scalar, typename = void>
struct has_null_space_vector : std::false_type {};
template <typename P, typename Scalar>
struct has_null_space_vector<P, Scalar,
                             std::void_t<decltype(std::declval<const P&>().null_space_vector(
                                 std::declval<const NullSpaceInput<Scalar>&>()))>>
    : std::is_convertible<decltype(std::declval<const P&>().null_space_vector(
                              std::declval<const NullSpaceInput<Scalar>&>())),
                          NullSpaceResult<Scalar>> {};

}  // namespace detail

/// Compile-time check of the generalized-inverse policy contract.
template <typename P, typename Scalar>
struct GeneralizedInverseCheck {
  static_assert(detail::has_generalized_inverse<P, Scalar>::value,
                "poise generalized inverse: missing `template <typename Scalar> Eigen::Matrix<Scalar, 4, 1> "
                "generalized_inverse(const Eigen::Matrix<Scalar, 4, 1>& j) const noexcept`");
  static_assert(detail::policy_validates<P>::value,
                "poise generalized inverse: missing `poise::ValidationReport validate() const noexcept`");
  static constexpr bool value = true;
};

/// Compile-time check of the null-space policy contract.
template <typename P, typename Scalar>
struct NullSpaceCheck {
  static_assert(detail::has_null_space_vector<P, Scalar>::value,
                "poise null-space policy: missing `poise::NullSpaceResult<Scalar> null_space_vector(const "
                "poise::NullSpaceInput<Scalar>&) const noexcept`");
  static_assert(detail::policy_validates<P>::value,
                "poise null-space policy: missing `poise::ValidationReport validate() const noexcept`");
  static constexpr bool value = true;
};

}  // namespace poise
