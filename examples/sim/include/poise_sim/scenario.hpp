// SPDX-License-Identifier: MIT
#pragma once

/// @file scenario.hpp
/// Scenario helpers around the plants (plant.hpp): a slope schedule alpha(t) and a joint-PD
/// hold used to validate a plant (no balance controller).

#include <poise_sim/plant.hpp>

#include <array>
#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace poise_sim {

/// Locale-independent parse of a whole token (surrounding blanks and a leading '+' allowed)
/// as a finite double; false when it is not one.
bool parse_number(std::string_view s, double& out);

/// Parse of a whole token (a leading '+' allowed, no blanks) as a non-negative integer;
/// false when it is not one or does not fit.
bool parse_unsigned(std::string_view s, unsigned long long& out);

/// A number as text, "%.10g" (shortest round-trip-enough form used in CSV, JSON and flags).
std::string format_number(double v);

/// Slope alpha(t) [rad], piecewise linear through (time, slope) points, constant before the
/// first and after the last point. Text form: "T:RAD,T:RAD,..." with T [s] non-decreasing
/// (two equal times make a step change), e.g. "0:0,5:0.2,20:0.2,25:-0.1". Spaces around
/// numbers are allowed. An empty schedule is alpha = 0.
class SlopeSchedule {
 public:
  struct Point {
    double time = 0.0;   ///< [s]
    double slope = 0.0;  ///< [rad]
  };

  SlopeSchedule() = default;
  /// alpha(t) = alpha for all t.
  static SlopeSchedule constant(double alpha);
  /// Parse the text form. On error: std::nullopt and, if given, `*error` says what and where.
  /// Never throws. Rejects empty text or entries, missing ':', numbers that do not parse or
  /// are not finite, decreasing times and |slope| >= pi/2.
  static std::optional<SlopeSchedule> parse(std::string_view text, std::string* error = nullptr);

  /// alpha at time t [rad].
  double at(double t) const noexcept;
  const std::vector<Point>& points() const noexcept { return points_; }
  /// max |alpha| over all time [rad].
  double max_abs() const noexcept;
  /// Text form ("T:RAD,..."), parseable by parse().
  std::string to_string() const;

 private:
  std::vector<Point> points_;
};

/// Per-joint PD gains for the hold, order RA, RH, LH, LA. Measured on a slope of 0.3 rad
/// switched on at t = 0: with equal gains (50 each) every joint takes a quarter of the sway
/// torque, the ankle torques exceed l_f times the foot loads and the uphill foot rolls onto
/// its inner edge (8.5 mrad); with very soft ankles (10 / 50) the hips squeeze the feet
/// sideways and the uphill foot slides 0.57 mm in the first 0.15 s. These gains keep both
/// feet flat (within Box2D's slop band) and stuck (0.013 mm). The ankle damping stays below
/// 2 I_foot / dt (examples/box2d/README.md, "Box2D facts": the light foot).
struct PdGains {
  std::array<double, 4> kp{20.0, 80.0, 80.0, 20.0};  ///< [N m/rad]
  std::array<double, 4> kd{0.5, 3.0, 3.0, 0.5};      ///< [N m s/rad]
};

struct PdHoldOptions {
  Engine engine = Engine::box2d;  ///< the plant's engine (engines.hpp)
  SimConfig sim;           ///< plant settings (sim.initial_slope is replaced by slope.at(0))
  PdGains gains;           ///< tau = kp (theta0 - theta) - kd thetadot
  bool stop_on_fall = true;  ///< end the run at the first fall
  /// Called after every step (optional), e.g. to record forces or to push the robot
  /// (set_slope() from here is overridden by the schedule at the next step).
  std::function<void(Plant&, const Sensors&)> on_step;
};

struct PdHoldSummary {
  std::string error;                   ///< non-empty: the robot could not be built (nothing ran)
  bool fell = false;                   ///< a fall was detected
  double fall_time = -1.0;             ///< [s] time of the fall, negative if none
  std::uint32_t fall_reason = fall_none;  ///< FallReason bits
  double max_foot_slip = 0.0;          ///< [m] max over time and feet of |ankle x - initial x|
  double simulated_time = 0.0;         ///< [s]
  long long steps = 0;                 ///< number of step() calls
  double wall_seconds_per_step = 0.0;  ///< [s] measured cost of one step (PD included)
  std::array<double, 4> final_theta{}; ///< [rad]
  std::array<double, 4> final_force{}; ///< [N] RO, RI, LI, LO
};

/// Build the robot in its closed-chain pose (options.sim.phi0) and hold that posture with a
/// joint PD for `duration` seconds while the slope follows `slope`. Never throws.
PdHoldSummary run_pd_hold(const RobotParams& params, const SlopeSchedule& slope, double duration,
                          const PdHoldOptions& options = PdHoldOptions());

}  // namespace poise_sim
