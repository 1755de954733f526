// SPDX-License-Identifier: MIT
#pragma once

/// @file guard_concepts.hpp
/// The guard policy contract of the phase machine, checked at compile time.
///
/// A guard decides one kind of phase switch (double -> single support, single -> double
/// support, any -> safe). It is a class with:
///
/// ```
/// struct MyGuard {
///   struct Config {                                     // its settings, part of the
///     poise::ValidationReport validate() const noexcept; // controller's configuration
///   };
///   void reset() noexcept;                              // a new phase begins
///   bool update(const poise::GuardInput<Scalar>& in,    // every tick of its phase:
///               const Config& c) noexcept;              // true = switch now
/// };
/// ```
///
/// A touchdown guard (single -> double support) also has
/// `bool first_contact() const noexcept`: true on the tick a run of contact ticks begins, so
/// that the controller can start double support from the sample *before* contact. Compare
/// times as `in.phase_time < poise::Duration::threshold(c.my_limit)` (exact, the same tick in
/// float and double; docs/conventions.md, "Time"). Guards are called every tick: noexcept,
/// no allocation.

#include <poise/control/phase_machine.hpp>
#include <poise/core/validation.hpp>

#include <type_traits>
#include <utility>

namespace poise {
namespace detail {

template <typename G, typename = void>
struct guard_has_config : std::false_type {};
template <typename G>
struct guard_has_config<G, std::void_t<typename G::Config>> : std::true_type {};

template <typename G, typename = void>
struct guard_config_validates : std::false_type {};
template <typename G>
struct guard_config_validates<G, std::void_t<decltype(std::declval<const typename G::Config&>().validate())>>
    : std::is_same<decltype(std::declval<const typename G::Config&>().validate()), ValidationReport> {};

template <typename G, typename = void>
struct guard_has_reset : std::false_type {};
template <typename G>
struct guard_has_reset<G, std::void_t<decltype(std::declval<G&>().reset())>> : std::true_type {};

template <typename G, typename Scalar, typename = void>
struct guard_has_update : std::false_type {};
template <typename G, typename Scalar>
struct guard_has_update<G, Scalar,
                        std::void_t<decltype(std::declval<G&>().update(
                            std::declval<const GuardInput<Scalar>&>(), std::declval<const typename G::Config&>()))>>
    : std::is_convertible<decltype(std::declval<G&>().update(std::declval<const GuardInput<Scalar>&>(),
                                                             std::declval<const typename G::Config&>())),
                          bool> {};

template <typename G, typename = void>
struct guard_has_first_contact : std::false_type {};
template <typename G>
struct guard_has_first_contact<G, std::void_t<decltype(std::declval<const G&>().first_contact())>>
    : std::is_convertible<decltype(std::declval<const G&>().first_contact()), bool> {};

template <typename G, typename Scalar>
struct guard_update_noexcept
    : std::integral_constant<bool, noexcept(std::declval<G&>().update(std::declval<const GuardInput<Scalar>&>(),
                                                                      std::declval<const typename G::Config&>()))> {};

}  // namespace detail

/// Compile-time check of the guard contract for scalar `Scalar`, one readable message per
/// missing piece.
template <typename G, typename Scalar>
struct GuardCheck {
  static_assert(detail::guard_has_config<G>::value,
                "poise guard: missing nested `struct Config` (the guard's settings)");
  static_assert(detail::guard_config_validates<G>::value,
                "poise guard: missing `poise::ValidationReport Config::validate() const noexcept`");
  static_assert(detail::guard_has_reset<G>::value, "poise guard: missing `void reset() noexcept`");
  static_assert(detail::guard_has_update<G, Scalar>::value,
                "poise guard: missing `bool update(const poise::GuardInput<Scalar>&, const Config&) noexcept`");
  static constexpr bool value = true;
};
/// The same, plus the touchdown guard's `bool first_contact() const noexcept`.
template <typename G, typename Scalar>
struct TouchdownGuardCheck : GuardCheck<G, Scalar> {
  static_assert(detail::guard_has_first_contact<G>::value,
                "poise touchdown guard: missing `bool first_contact() const noexcept` (true on the "
                "first tick of a run of contact ticks)");
  static constexpr bool value = true;
};

/// True when G satisfies the guard contract (for user static_asserts / SFINAE).
template <typename G, typename Scalar>
constexpr bool is_guard_v = detail::guard_has_config<G>::value && detail::guard_config_validates<G>::value &&
                            detail::guard_has_reset<G>::value && detail::guard_has_update<G, Scalar>::value;

}  // namespace poise
