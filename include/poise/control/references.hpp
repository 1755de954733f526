// SPDX-License-Identifier: MIT
#pragma once

/// @file references.hpp
/// Reference generators used by the stepping controller (Section IV.A and IV.C): a smooth
/// point-to-point ramp for the CoP in double support, and the lift profile of the swing
/// foot in single support. All are pure functions of time: noexcept, allocation-free.

#include <poise/core/scalar.hpp>

namespace poise {

/// Smooth 0 -> 1 blend with zero velocity at both ends: 0.5 (1 - cos(pi s)) for s in [0, 1],
/// 0 before and 1 after. Its peak rate is pi / 2 per unit of s.
template <typename Scalar>
inline Scalar cosine_blend(const Scalar& s) noexcept {
  using std::cos;
  if (!(s > Scalar(0))) return Scalar(0);
  if (!(s < Scalar(1))) return Scalar(1);
  return Scalar(0.5) * (Scalar(1) - cos(pi<Scalar>() * s));
}

/// Rate of cosine_blend with respect to s.
template <typename Scalar>
inline Scalar cosine_blend_rate(const Scalar& s) noexcept {
  using std::sin;
  if (!(s > Scalar(0)) || !(s < Scalar(1))) return Scalar(0);
  return Scalar(0.5) * pi<Scalar>() * sin(pi<Scalar>() * s);
}

/// A smooth ramp from `start` to `target` over `duration` seconds, starting at time 0
/// (Section IV.A: "the reference trajectory was set so that the CoP moved from the current
/// position to 50 mm away from the midpoint in 5 s"). Zero velocity at both ends.
template <typename Scalar>
struct SmoothRamp {
  Scalar start = Scalar(0);     ///< value at t <= 0 [unit of the ramped quantity]
  Scalar target = Scalar(0);    ///< value at t >= duration
  Scalar duration = Scalar(1);  ///< [s] > 0 (a non-positive duration jumps to the target)

  /// Value at time t [s] since the ramp started.
  Scalar value(const Scalar& t) const noexcept {
    if (!(duration > Scalar(0))) return target;
    return start + (target - start) * cosine_blend(Scalar(t / duration));
  }
  /// Rate at time t [unit/s].
  Scalar rate(const Scalar& t) const noexcept {
    if (!(duration > Scalar(0))) return Scalar(0);
    return (target - start) * cosine_blend_rate(Scalar(t / duration)) / duration;
  }
  /// Value and rate at time t from one evaluation of t / duration.
  void value_and_rate(const Scalar& t, Scalar& v, Scalar& r) const noexcept {
    if (!(duration > Scalar(0))) {
      v = target;
      r = Scalar(0);
      return;
    }
    const Scalar s = Scalar(t / duration);
    v = start + (target - start) * cosine_blend(s);            // as value(t)
    r = (target - start) * cosine_blend_rate(s) / duration;  // as rate(t)
  }
  /// True once t >= duration.
  bool done(const Scalar& t) const noexcept { return !(t < duration); }
};

/// Lift profile of the swing foot in single support: rise to `height` in `rise_time`, hold
/// for `hold_time`, come back down to `touch_height` in `lower_time`, then keep descending at
/// `landing_speed` down to `floor_height` (below the ground, so that contact is certain), all
/// relative to the height of the swing sole at lift-off [m]. Time t [s] from lift-off.
template <typename Scalar>
struct LiftProfile {
  Scalar height = Scalar(0.015);        ///< [m] clearance at the top
  Scalar rise_time = Scalar(0.6);       ///< [s]
  Scalar hold_time = Scalar(0.5);       ///< [s]
  Scalar lower_time = Scalar(0.6);      ///< [s]
  Scalar touch_height = Scalar(0.002);  ///< [m] end of the smooth descent, just above ground
  Scalar landing_speed = Scalar(0.01);  ///< [m/s] final approach speed (gentle touchdown)
  Scalar floor_height = Scalar(-0.005); ///< [m] the approach stops here

  /// Height [m] at time t [s].
  Scalar value(const Scalar& t) const noexcept {
    if (!(t > Scalar(0))) return Scalar(0);
    if (t < rise_time) return height * cosine_blend(Scalar(t / rise_time));
    const Scalar t_down = rise_time + hold_time;
    if (t < t_down) return height;
    const Scalar t_land = t_down + lower_time;
    if (t < t_land)
      return height + (touch_height - height) * cosine_blend(Scalar((t - t_down) / lower_time));
    const Scalar h = touch_height - landing_speed * (t - t_land);
    return h < floor_height ? floor_height : h;
  }
  /// Time [s] at which the smooth part ends and the constant-speed approach begins.
  Scalar approach_start() const noexcept { return rise_time + hold_time + lower_time; }
};

/// Trapezoid in time used by the paper's experiment for the support ankle in single support
/// (Section V.B: "extended 0.2 rad in 3 s, kept 2 s, flexed back in 3 s") and by the
/// joint-space hip extension (0.9 rad over 5 s and back over 5 s): 0 -> amplitude over
/// `up_time` (smooth), hold for `hold_time`, back to 0 over `down_time`.
template <typename Scalar>
struct UpHoldDown {
  Scalar amplitude = Scalar(0);   ///< [rad]
  Scalar up_time = Scalar(1);     ///< [s] > 0
  Scalar hold_time = Scalar(0);   ///< [s] >= 0
  Scalar down_time = Scalar(1);   ///< [s] > 0

  Scalar value(const Scalar& t) const noexcept {
    if (!(t > Scalar(0))) return Scalar(0);
    if (t < up_time) return amplitude * cosine_blend(Scalar(t / up_time));
    if (t < up_time + hold_time) return amplitude;
    return amplitude * (Scalar(1) - cosine_blend(Scalar((t - up_time - hold_time) / down_time)));
  }
  Scalar total_time() const noexcept { return up_time + hold_time + down_time; }
};

}  // namespace poise
