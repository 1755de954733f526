// SPDX-License-Identifier: MIT
#pragma once

/// @file duration.hpp
/// Exact time for the control loop. A float running sum of dt loses time: a thousand 0.001f
/// do not add up to 1, a float clock reads 119.946 s after 120 s and stops advancing at
/// 32768 s (about 9 hours) when 0.001 falls below half its spacing. poise keeps every clock
/// (the controller's time, each phase's elapsed time, the sensor monitor's timers) as a
/// Duration: whole nanoseconds in a 64-bit integer, which adds without loss for 292 years.
/// Seconds are computed from the integer when needed (a ramp's argument), never summed.
///
/// Time limits from a configuration (a hold time, a minimum dwell) are compared as Durations
/// too, rounded to whole microseconds (`Duration::threshold`): 0.3f is 0.30000001 s and 0.3 is
/// 0.29999999999999999 s, and both become 300000 us, so a float and a double controller
/// given the same dt switch on the same tick.

#include <poise/core/scalar.hpp>

#include <cmath>
#include <cstdint>
#include <limits>
#include <type_traits>

namespace poise {

/// A non-negative span of time in whole nanoseconds (saturating at about 292 years).
class Duration {
 public:
  constexpr Duration() noexcept = default;

  /// From whole nanoseconds (negative -> 0).
  static constexpr Duration from_ns(std::int64_t ns) noexcept { return Duration(ns < 0 ? 0 : ns); }

  /// From seconds [s], rounded to the nearest nanosecond, in the scalar's own precision (no
  /// double arithmetic for float: a microcontroller without a double FPU links no soft-double
  /// code). Non-finite or negative -> 0; beyond the range -> max().
  template <typename Scalar>
  static Duration from_seconds(const Scalar& seconds) noexcept {
    return scaled(value_of(seconds), 1000000000, 1);
  }

  /// A configured time limit [s], rounded to the nearest whole microsecond (see the file
  /// comment: float and double configurations give the same threshold). Non-finite or
  /// negative -> 0; beyond the range -> max().
  template <typename Scalar>
  static Duration threshold(const Scalar& seconds) noexcept {
    return scaled(value_of(seconds), 1000000, 1000);
  }

  static constexpr Duration max() noexcept { return Duration(std::numeric_limits<std::int64_t>::max()); }

  constexpr std::int64_t ns() const noexcept { return ns_; }

  /// [s] as Scalar: whole seconds plus the remaining nanoseconds, each converted once (the
  /// result is the integer's value to the scalar's precision; nothing accumulates).
  template <typename Scalar>
  Scalar seconds() const noexcept {
    using Real = typename ScalarTraits<Scalar>::Real;
    const std::uint64_t ns = static_cast<std::uint64_t>(ns_);  // >= 0: unsigned division is exact and shorter
    const std::int64_t whole = static_cast<std::int64_t>(ns / 1000000000u);
    const std::int64_t rest = static_cast<std::int64_t>(ns % 1000000000u);
    return Scalar(to_real<Real>(whole)) + Scalar(to_real<Real>(rest)) * Scalar(Real(1e-9));
  }

  /// Saturating sum.
  friend constexpr Duration operator+(Duration a, Duration b) noexcept {
#if defined(__GNUC__) || defined(__clang__)
    std::int64_t sum = 0;  // both >= 0: an overflow can only be upward
    return Duration(__builtin_add_overflow(a.ns_, b.ns_, &sum) ? std::numeric_limits<std::int64_t>::max() : sum);
#else
    return Duration(std::numeric_limits<std::int64_t>::max() - a.ns_ < b.ns_
                        ? std::numeric_limits<std::int64_t>::max()
                        : a.ns_ + b.ns_);
#endif
  }
  Duration& operator+=(Duration b) noexcept { return *this = *this + b; }
  /// Difference, 0 when b is later than a.
  friend constexpr Duration operator-(Duration a, Duration b) noexcept {
    return Duration(a.ns_ < b.ns_ ? 0 : a.ns_ - b.ns_);
  }
  friend constexpr bool operator<(Duration a, Duration b) noexcept { return a.ns_ < b.ns_; }
  friend constexpr bool operator<=(Duration a, Duration b) noexcept { return a.ns_ <= b.ns_; }
  friend constexpr bool operator>(Duration a, Duration b) noexcept { return a.ns_ > b.ns_; }
  friend constexpr bool operator>=(Duration a, Duration b) noexcept { return a.ns_ >= b.ns_; }
  friend constexpr bool operator==(Duration a, Duration b) noexcept { return a.ns_ == b.ns_; }
  friend constexpr bool operator!=(Duration a, Duration b) noexcept { return a.ns_ != b.ns_; }

 private:
  constexpr explicit Duration(std::int64_t ns) noexcept : ns_(ns) {}

  /// round(seconds * per_second) * unit_ns, for Real = float or double.
  template <typename Real>
  static Duration scaled(Real seconds, std::int64_t per_second, std::int64_t unit_ns) noexcept {
    using std::isfinite;
    if (!isfinite(seconds) || !(seconds > Real(0))) return Duration();
    const Real units = seconds * static_cast<Real>(per_second);
    // 2^62 units at most (the multiplication by unit_ns must not overflow either).
    const Real limit = static_cast<Real>(std::int64_t(1) << 62) / static_cast<Real>(unit_ns);
    if (!(units < limit)) return max();
    return Duration(to_int(units + Real(0.5)) * unit_ns);  // truncation of x + 0.5: rounding
  }

  // Conversions between int64 and the scalar through two 31-bit halves: on a float-only FPU
  // (Cortex-M4F) the direct int64 <-> float conversions of the runtime library go through
  // double (__aeabi_f2ulz), the 32-bit ones are single instructions.
  static constexpr std::int64_t half = std::int64_t(1) << 31;
  template <typename Real>
  static Real to_real(std::int64_t v) noexcept {  // v >= 0
    // double: the direct conversion rounds once, as the sum of the exact halves does.
    if constexpr (std::is_same<Real, double>::value) return static_cast<double>(v);
    return static_cast<Real>(static_cast<std::int32_t>(v >> 31)) * static_cast<Real>(half) +
           static_cast<Real>(static_cast<std::int32_t>(v & (half - 1)));
  }
  template <typename Real>
  static std::int64_t to_int(Real x) noexcept {  // 0 <= x < 2^62: truncation toward zero
    // double: the direct truncation is exact, as the halves are (a soft-double target calls
    // its runtime library either way).
    if constexpr (std::is_same<Real, double>::value) return static_cast<std::int64_t>(x);
    using std::floor;
    const Real high = floor(x / static_cast<Real>(half));
    const Real low = x - high * static_cast<Real>(half);
    return std::int64_t(static_cast<std::int32_t>(high)) * half + static_cast<std::int32_t>(low);
  }

  std::int64_t ns_ = 0;
};

}  // namespace poise
