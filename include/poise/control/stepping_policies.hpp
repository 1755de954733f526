// SPDX-License-Identifier: MIT
#pragma once

/// @file stepping_policies.hpp
/// The policy bundle of the stepping controller: one type that names every replaceable part.
///
/// ```
/// template <typename Scalar>
/// struct MyPolicies : poise::DefaultSteppingPolicies<Scalar> {  // change only what differs
///   using ShiftGuard = MyShiftGuard<Scalar>;                     // guard_concepts.hpp
///   using NullSpace = MyNullSpace<Scalar>;                       // allocator_concepts.hpp
/// };
/// poise::LateralSteppingController<double, MyPolicies<double>> controller(config);
/// ```
///
/// | member | what it decides | contract | default |
/// |---|---|---|---|
/// | `template <typename S> using Foot` | one sole's sensing points (both feet use it) | contact/concepts.hpp | `EdgePair` (two edge cells) |
/// | `ShiftGuard` | double -> single support (lift-off) | guard_concepts.hpp | `CopThresholdGuard` |
/// | `TouchdownGuard` | single -> double support | guard_concepts.hpp (+ `first_contact()`) | `DebouncedTouchdownGuard` |
/// | `SafetyGuard` | any phase -> safe | guard_concepts.hpp | `DefaultSafetyGuard` |
/// | `Inverse` | (J^T)^* of eq. (38) | allocator_concepts.hpp | `MinimumNormInverse` |
/// | `NullSpace` | p of eq. (38) in double support | allocator_concepts.hpp | `LoadAwareSplit` |
///
/// The guards' settings are `config.phases.shift`, `.touchdown`, `.safety` (each guard's own
/// `Config`); the inverse and the null-space policy are `config.double_support.inverse` and `.split`.
/// Every policy is checked at compile time with one readable message per missing piece.

#include <poise/contact/concepts.hpp>
#include <poise/contact/edge_pair.hpp>
#include <poise/control/allocator_concepts.hpp>
#include <poise/control/guard_concepts.hpp>
#include <poise/control/phase_machine.hpp>
#include <poise/control/torque_allocator.hpp>

#include <type_traits>

namespace poise {

/// The shipped policies.
template <typename Scalar>
struct DefaultSteppingPolicies {
  template <typename S>
  using Foot = EdgePair<S>;
  using ShiftGuard = CopThresholdGuard<Scalar>;
  using TouchdownGuard = DebouncedTouchdownGuard<Scalar>;
  using SafetyGuard = DefaultSafetyGuard<Scalar>;
  using Inverse = MinimumNormInverse;
  using NullSpace = LoadAwareSplit<Scalar>;
};

namespace detail {

template <typename P, typename Scalar, typename = void>
struct bundle_has_foot : std::false_type {};
template <typename P, typename Scalar>
struct bundle_has_foot<P, Scalar, std::void_t<typename P::template Foot<Scalar>>> : std::true_type {};

#define POISE_BUNDLE_MEMBER_TRAIT(name)                                                    \
  template <typename P, typename = void>                                                   \
  struct bundle_has_##name : std::false_type {};                                           \
  template <typename P>                                                                    \
  struct bundle_has_##name<P, std::void_t<typename P::name>> : std::true_type {};
POISE_BUNDLE_MEMBER_TRAIT(ShiftGuard)
POISE_BUNDLE_MEMBER_TRAIT(TouchdownGuard)
POISE_BUNDLE_MEMBER_TRAIT(SafetyGuard)
POISE_BUNDLE_MEMBER_TRAIT(Inverse)
POISE_BUNDLE_MEMBER_TRAIT(NullSpace)
#undef POISE_BUNDLE_MEMBER_TRAIT

}  // namespace detail

/// Compile-time check of a policy bundle: every member is there, and each satisfies its own
/// contract (the member checks run only once the member exists, so one message per problem).
template <typename P, typename Scalar>
struct SteppingPoliciesCheck {
  static_assert(detail::bundle_has_foot<P, Scalar>::value,
                "poise stepping policies: missing `template <typename S> using Foot = ...;` (a one-sole contact geometry)");
  static_assert(detail::bundle_has_ShiftGuard<P>::value, "poise stepping policies: missing `using ShiftGuard = ...;`");
  static_assert(detail::bundle_has_TouchdownGuard<P>::value,
                "poise stepping policies: missing `using TouchdownGuard = ...;`");
  static_assert(detail::bundle_has_SafetyGuard<P>::value, "poise stepping policies: missing `using SafetyGuard = ...;`");
  static_assert(detail::bundle_has_Inverse<P>::value, "poise stepping policies: missing `using Inverse = ...;`");
  static_assert(detail::bundle_has_NullSpace<P>::value, "poise stepping policies: missing `using NullSpace = ...;`");
  static constexpr bool value = true;
};

/// The member checks (instantiated by the controller after SteppingPoliciesCheck).
template <typename P, typename Scalar>
struct SteppingPolicyMembersCheck {
  static constexpr bool value =
      ContactGeometryCheck<typename P::template Foot<Scalar>>::value &&
      GuardCheck<typename P::ShiftGuard, Scalar>::value &&
      TouchdownGuardCheck<typename P::TouchdownGuard, Scalar>::value &&
      GuardCheck<typename P::SafetyGuard, Scalar>::value &&
      GeneralizedInverseCheck<typename P::Inverse, Scalar>::value &&
      NullSpaceCheck<typename P::NullSpace, Scalar>::value;
};

/// The default null-space policy object of a configuration: the load-aware split with
/// friction use weighted 30x, any other policy default-constructed. With 1 the trailing foot
/// slid on slopes when the robot was 50 % heavier than modelled; with 3 the unloading foot of
/// a short, narrow-footed robot reached |H| = mu V at the end of a shift on 0.15 rad, slid and
/// the robot fell at lift-off (docs/robustness.md, "The unloading foot slid in the shift").
/// The friction terms are already relative to each foot's mu (V + eps), so the weight is the
/// same for every robot.
template <typename Scalar, typename NullSpace>
NullSpace default_null_space() noexcept {
  NullSpace n{};
  if constexpr (std::is_same<NullSpace, LoadAwareSplit<Scalar>>::value) n.friction_weight = Scalar(30);
  return n;
}

}  // namespace poise
