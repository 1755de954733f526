// SPDX-License-Identifier: MIT
#pragma once

/// @file status.hpp
/// Status flags returned by every poise update function. A status is a bit set: several
/// conditions can hold at once (for example a clamped negative reading *and* a saturated
/// torque). `Status::ok` (no bit set) means the output was computed from valid input with no
/// limit active. Every output is finite whatever the status; see docs/robustness.md.

#include <cstdint>

/// Everything poise provides: contact geometries, CoP estimation, sensor validation, the
/// integral-CoP law, the closed-chain model, the torque allocator, the phase machine, the
/// stepping controller and the offline analysis. Implementation helpers live in
/// `poise::detail` and are not part of the API.
namespace poise {

/// Conditions reported by an update function, as a bit set: combine with `|`, test one
/// condition with has(), test for no condition at all with is_ok().
enum class Status : std::uint32_t {
  ok = 0,                       ///< no bit set: valid input, no limit active
  // --- input problems -------------------------------------------------------------------
  non_finite_input = 1u << 0,   ///< a NaN or Inf input was rejected (the output is a fallback)
  negative_force = 1u << 1,     ///< a negative force reading was clipped to zero
  point_excluded = 1u << 2,     ///< at least one contact point was excluded (mask or fault)
  unloaded = 1u << 3,           ///< total normal force below the threshold: CoP not computed
  foot_unloaded = 1u << 4,      ///< one foot's normal force below the threshold
  invalid_dt = 1u << 5,         ///< dt non-finite, <= 0 or above the configured maximum
  invalid_config = 1u << 6,     ///< parameters failed validate(); output is zero / safe
  // --- limits ---------------------------------------------------------------------------
  torque_saturated = 1u << 8,   ///< an output torque hit its limit
  integrator_clamped = 1u << 9, ///< the integral state hit its limit
  integrator_frozen = 1u << 10, ///< the integral was not advanced this tick (unloaded/saturated)
  // --- geometry / model -----------------------------------------------------------------
  singular = 1u << 12,          ///< near-singular posture (J1 + J3 -> 0); bounded fallback
  out_of_range = 1u << 13,      ///< posture outside 0 < theta_RH, theta_LH < pi
  no_solution = 1u << 14,       ///< no closed-chain posture exists for the request
  // --- controller -----------------------------------------------------------------------
  safe_state = 1u << 16,        ///< the controller is latched in its safe state
  stale_input = 1u << 17,       ///< the measurement was flagged stale by the caller
  // --- per-sensor validation (SensorMonitor) ----------------------------------------------
  sensor_fault = 1u << 18,      ///< a contact point failed validation (stuck, spike, range, NaN)
  reconstructed = 1u << 19,     ///< one missing point was rebuilt from the weight estimate
  cop_held = 1u << 20,          ///< too few good points: last good readings held (bounded time)
  sensor_lost = 1u << 21,       ///< too few good points for longer than the hold time
};

/// Union of two bit sets.
constexpr Status operator|(Status a, Status b) noexcept {
  return static_cast<Status>(static_cast<std::uint32_t>(a) | static_cast<std::uint32_t>(b));
}
/// Intersection of two bit sets.
constexpr Status operator&(Status a, Status b) noexcept {
  return static_cast<Status>(static_cast<std::uint32_t>(a) & static_cast<std::uint32_t>(b));
}
/// Adds the bits of `b` to `a`.
constexpr Status& operator|=(Status& a, Status b) noexcept { return a = a | b; }

/// True when every bit of `flag` is set in `s`.
constexpr bool has(Status s, Status flag) noexcept {
  return flag != Status::ok && (s & flag) == flag;
}

/// True when no bit is set.
constexpr bool is_ok(Status s) noexcept { return s == Status::ok; }

}  // namespace poise
