// SPDX-License-Identifier: MIT
#pragma once

/// @file phase_machine.hpp
/// The phase state machine of in-place lateral stepping (Sections IV.B, IV.D, V.B).
///
/// ```
///            start_time             CoP guard                    touchdown guard
///  balance ------------> shift_to_S ---------> single_support_S ----------------> touchdown_hold
///     ^                      ^                                                        |
///     | steps done           +-------------------- hold_time, S := other side -------+
///     +--------------------------------------------------------------------------------+
///  any phase --(safety guard: persistent invalid input, fall, single-support timeout)--> safe (latched)
/// ```
/// S is the next support side; it alternates after every completed step. The guards are
/// policies (template parameters), so a user can replace any of them with a struct of the
/// same shape: a nested `Config` with `ValidationReport validate() const noexcept`, `reset()`,
/// and `bool update(const GuardInput&, const Config&) noexcept`.

#include <poise/core/duration.hpp>
#include <poise/core/scalar.hpp>
#include <poise/core/validation.hpp>

#include <cstdint>
#include <limits>

namespace poise {

/// Phase of the stepping cycle.
enum class Phase : std::uint8_t {
  balance = 0,         ///< double support, CoP held at the midpoint (initial and final)
  shift_to_right = 1,  ///< double support, CoP moving toward the right foot
  shift_to_left = 2,   ///< double support, CoP moving toward the left foot
  single_right = 3,    ///< single support on the right foot, left foot swinging
  single_left = 4,     ///< single support on the left foot, right foot swinging
  touchdown_hold = 5,  ///< double support right after touchdown, CoP held (Section V.B)
  safe = 6,            ///< latched safe state: joint hold, no stepping
};

/// Short name of a phase ("balance", "shift_to_right", ...).
inline const char* phase_name(Phase p) noexcept {
  switch (p) {
    case Phase::balance: return "balance";
    case Phase::shift_to_right: return "shift_to_right";
    case Phase::shift_to_left: return "shift_to_left";
    case Phase::single_right: return "single_right";
    case Phase::single_left: return "single_left";
    case Phase::touchdown_hold: return "touchdown_hold";
    case Phase::safe: return "safe";
  }
  return "unknown";
}

/// True in the phases where both feet are on the ground.
constexpr bool is_double_support(Phase p) noexcept {
  return p == Phase::balance || p == Phase::shift_to_right || p == Phase::shift_to_left ||
         p == Phase::touchdown_hold;
}
/// True in single support.
constexpr bool is_single_support(Phase p) noexcept {
  return p == Phase::single_right || p == Phase::single_left;
}

/// Support side: the foot that carries the robot (or will, during a shift).
enum class Side : std::int8_t { right = -1, left = 1 };
/// +1 for left, -1 for right: the direction of that foot along +x.
template <typename Scalar>
constexpr Scalar side_sign(Side s) noexcept {
  return s == Side::left ? Scalar(1) : Scalar(-1);
}
constexpr Side other(Side s) noexcept { return s == Side::left ? Side::right : Side::left; }
/// Foot index in the contact geometry (right = 0, left = 1).
constexpr int foot_index(Side s) noexcept { return s == Side::left ? 1 : 0; }

/// What the guards see every tick (filled by the controller).
template <typename Scalar>
struct GuardInput {
  /// Since the current phase began, exactly (integer nanoseconds). Compare it with a
  /// configured limit as `in.phase_time < Duration::threshold(limit)`: float and double then
  /// decide on the same tick (core/duration.hpp).
  Duration phase_time{};
  Scalar time_in_phase = Scalar(0);  ///< [s] the same, as a scalar (computed, not summed)
  Scalar cop = Scalar(0);            ///< [m] total CoP, +x toward the left foot
  /// The CoP was computed from a loaded, valid reading. The composed controller also sets it
  /// false in a shift while a cell of the foot about to lift reads zero under load (a dead
  /// cell not yet confirmed; at most for the monitor's stuck time): a switch guard waits then.
  bool cop_valid = false;
  Side support = Side::right;        ///< support side of the current or next single support
  /// [N] normal force on the swing foot (the composed controller, with the offset estimation
  /// on: no more than the support foot's load drop since the swing foot's flight began, so
  /// that a cell offset on the swing foot is no contact)
  Scalar swing_load = Scalar(0);
  /// [N] standard deviation of the noise in `swing_load` where a contact would be a surprise
  /// (the composed controller: while the swing foot is in its flight, before the approach to
  /// the ground; estimated from the cells' one-tick changes, after the force low-pass), 0 in
  /// the approach and where no noise is known.
  Scalar swing_load_noise = Scalar(0);
  Scalar total_load = Scalar(0);     ///< [N] total normal force
  /// |sum of this tick's readings - weight| / weight, the readings before the force low-pass
  /// (the composed controller: less four standard deviations of the sum's noise; 0 while the
  /// weight is not known, or with a cell failed or dead for more than 10 ms): a contact
  /// transient moves the sum off the robot's weight for a few ticks (Box2D: 6 ticks from 6 %
  /// to 173 % of the weight), a quasi-static shift does not.
  Scalar load_deviation = Scalar(0);
  bool input_valid = true;           ///< the measurement passed validation this tick
  Scalar phi = Scalar(0);            ///< [rad] sway angle (eq. 25)
};

/// Double -> single support (Section IV.B): the CoP has passed `threshold` toward the support
/// foot (side * P > threshold) on `debounce_ticks` consecutive valid ticks, and the shift
/// has lasted at least `min_dwell`. Hysteresis: the count restarts only once side * P drops
/// below threshold - hysteresis (single-sample glitches in between neither count nor reset).
/// Nor do ticks of a contact transient (GuardInput::load_deviation above
/// `max_load_deviation`): the switch is not taken amid one. Measured in Box2D: a lift-off on
/// the tick a contact glitch's reading arrived (the force sum 6 % of the weight, then 130-173 %
/// for 5 ticks) began the single support amid those readings, the support foot's loads
/// oscillating, and the robot fell (docs/robustness.md, "Contact transients at the switches", 3).
template <typename Scalar>
struct CopThresholdGuard {
  struct Config {
    /// [m] from the midpoint toward the support foot. Relative: x_f - 0.2 l_f
    /// (make_stepping_config; 0.066 at x_f = 0.07, l_f = 0.02); must lie on the support sole.
    Scalar threshold = Scalar(0.066);
    Scalar hysteresis = Scalar(0.002); ///< [m] >= 0. Relative: 0.1 l_f
    int debounce_ticks = 20;           ///< consecutive ticks above the threshold, >= 1. Robot-independent
    Scalar min_dwell = Scalar(0.9);    ///< [s] minimum time in the shift, >= 0. Robot-independent
    /// > 0: ticks whose GuardInput::load_deviation exceeds this neither count nor reset.
    /// Robot-independent (a fraction of the weight): the lift's own rise of the force sum is
    /// 4 % of the weight, 2 N of noise on each cell of a 25 N robot 16 % (one standard deviation).
    Scalar max_load_deviation = Scalar(0.25);

    ValidationReport validate() const noexcept {
      ValidationReport r;
      r.require(is_finite(threshold) && threshold > Scalar(0), "shift_guard.threshold",
                "must be finite and > 0");
      r.require(is_finite(max_load_deviation) && max_load_deviation > Scalar(0), "shift_guard.max_load_deviation",
                "must be finite and > 0");
      r.require(is_finite(hysteresis) && !(hysteresis < Scalar(0)), "shift_guard.hysteresis",
                "must be finite and >= 0");
      r.require(debounce_ticks >= 1, "shift_guard.debounce_ticks", "must be >= 1");
      r.require(is_finite(min_dwell) && !(min_dwell < Scalar(0)), "shift_guard.min_dwell",
                "must be finite and >= 0");
      return r;
    }
  };

  void reset() noexcept { count_ = 0; }
  bool update(const GuardInput<Scalar>& in, const Config& c) noexcept {
    // Invalid ticks and a contact transient's neither count nor reset (a NaN deviation: none).
    if (!in.cop_valid || !in.input_valid || c.max_load_deviation < in.load_deviation) return false;
    const Scalar toward = side_sign<Scalar>(in.support) * in.cop;
    if (toward > c.threshold) {
      if (count_ < c.debounce_ticks) ++count_;
    } else if (toward < c.threshold - c.hysteresis) {
      count_ = 0;
    }
    return count_ >= c.debounce_ticks && !(in.phase_time < Duration::threshold(c.min_dwell));
  }
  int count() const noexcept { return count_; }

 private:
  int count_ = 0;
};

/// Single -> double support (Section IV.D): the swing foot's normal force exceeds
/// `force_threshold` (plus `noise_sigmas` times GuardInput::swing_load_noise) on `ticks`
/// consecutive ticks, counted only after `min_time` in single support (touchdown spikes then
/// false contacts right after lift-off cannot trigger it). The noise term keeps load-cell
/// noise from faking a contact with the foot at the top of its swing (measured with 2 N of
/// noise: one touchdown in five detected 11-16 mm above the ground, the foot then dropped;
/// docs/robustness.md, "Noise: false touchdowns in flight").
/// `first_contact()` is true on the tick a run of contact ticks starts, so the controller can
/// keep the last sample *before* contact.
template <typename Scalar>
struct DebouncedTouchdownGuard {
  struct Config {
    Scalar force_threshold = Scalar(1.5);  ///< [N] > 0. Relative: 2.96 % of the weight (M + 2 m + 2 m_f) g
    int ticks = 10;                        ///< consecutive ticks, >= 1. Robot-independent
    Scalar min_time = Scalar(0.5);         ///< [s] in single support before contact counts. Robot-independent
    /// >= 0: the threshold is raised by this many standard deviations of the swing load's
    /// noise (GuardInput::swing_load_noise). Robot-independent
    Scalar noise_sigmas = Scalar(3);

    ValidationReport validate() const noexcept {
      ValidationReport r;
      r.require(is_finite(force_threshold) && force_threshold > Scalar(0),
                "touchdown_guard.force_threshold", "must be finite and > 0");
      r.require(ticks >= 1, "touchdown_guard.ticks", "must be >= 1");
      r.require(is_finite(min_time) && !(min_time < Scalar(0)), "touchdown_guard.min_time",
                "must be finite and >= 0");
      r.require(is_finite(noise_sigmas) && !(noise_sigmas < Scalar(0)), "touchdown_guard.noise_sigmas",
                "must be finite and >= 0");
      return r;
    }
  };

  void reset() noexcept {
    count_ = 0;
    first_ = false;
  }
  bool update(const GuardInput<Scalar>& in, const Config& c) noexcept {
    first_ = false;
    if (in.phase_time < Duration::threshold(c.min_time) || !in.input_valid) {
      count_ = 0;
      return false;
    }
    // A non-finite noise figure counts as none (the threshold stays the configured one).
    const Scalar noise = is_finite(in.swing_load_noise) && in.swing_load_noise > Scalar(0) ? in.swing_load_noise : Scalar(0);
    if (in.swing_load > c.force_threshold + c.noise_sigmas * noise) {
      if (count_ == 0) first_ = true;
      if (count_ < c.ticks) ++count_;
    } else {
      count_ = 0;
    }
    return count_ >= c.ticks;
  }
  /// True on the first tick of the current run of contact ticks.
  bool first_contact() const noexcept { return first_; }
  int count() const noexcept { return count_; }

 private:
  int count_ = 0;
  bool first_ = false;
};

/// Any phase -> safe: invalid input on `invalid_ticks` consecutive ticks, the robot
/// airborne (total load below `min_total_load`) on `airborne_ticks` consecutive ticks, or
/// |phi| beyond `phi_limit` (a fall). Single support lasting longer than
/// `single_support_timeout` is handled by the machine itself.
template <typename Scalar>
struct DefaultSafetyGuard {
  struct Config {
    int invalid_ticks = 50;               ///< >= 1. Robot-independent
    Scalar min_total_load = Scalar(2.0);  ///< [N]. Relative: 3.95 % of the weight
    int airborne_ticks = 50;              ///< >= 1. Robot-independent
    Scalar phi_limit = Scalar(1.2);       ///< [rad] > 0. Robot-independent (an angle)

    ValidationReport validate() const noexcept {
      ValidationReport r;
      r.require(invalid_ticks >= 1, "safety_guard.invalid_ticks", "must be >= 1");
      r.require(is_finite(min_total_load) && !(min_total_load < Scalar(0)),
                "safety_guard.min_total_load", "must be finite and >= 0");
      r.require(airborne_ticks >= 1, "safety_guard.airborne_ticks", "must be >= 1");
      r.require(is_finite(phi_limit) && phi_limit > Scalar(0), "safety_guard.phi_limit",
                "must be finite and > 0");
      return r;
    }
  };

  void reset() noexcept {
    invalid_ = 0;
    airborne_ = 0;
  }
  bool update(const GuardInput<Scalar>& in, const Config& c) noexcept {
    invalid_ = in.input_valid ? 0 : invalid_ + (invalid_ < c.invalid_ticks ? 1 : 0);
    const bool air = in.input_valid && in.total_load < c.min_total_load;
    airborne_ = air ? airborne_ + (airborne_ < c.airborne_ticks ? 1 : 0) : 0;
    const bool fell = in.input_valid && is_finite(in.phi) && c.phi_limit < abs_value(in.phi);
    return invalid_ >= c.invalid_ticks || airborne_ >= c.airborne_ticks || fell;
  }

 private:
  int invalid_ = 0;
  int airborne_ = 0;
};

/// Why the machine switched (for logs and tests).
enum class Transition : std::uint8_t {
  none = 0,
  start_stepping,     ///< balance -> shift after start_time
  cop_threshold,      ///< shift -> single support
  touchdown,          ///< single support -> touchdown hold
  hold_elapsed,       ///< touchdown hold -> shift toward the other foot
  safety,             ///< -> safe (guard)
  timeout,            ///< single support too long -> safe
  steps_done,         ///< touchdown hold -> balance (all steps taken)
};

/// Configuration of the phase machine (guards' configs included). Its times are
/// robot-independent (make_stepping_config keeps them).
template <typename Scalar, typename ShiftGuard, typename TouchdownGuard, typename SafetyGuard>
struct PhaseMachineConfig {
  Scalar start_time = Scalar(1.0);    ///< [s] initial balance before the first shift, >= 0
  Scalar hold_time = Scalar(0.3);     ///< [s] touchdown hold, >= 0 (paper's experiment: 1 s)
  Scalar single_support_timeout = Scalar(5.0);  ///< [s] > 0; longer single support -> safe
  int steps = -1;                     ///< steps to take; < 0 forever, 0 none
  Side first_support = Side::left;    ///< support foot of the first step
  typename ShiftGuard::Config shift;
  typename TouchdownGuard::Config touchdown;
  typename SafetyGuard::Config safety;

  ValidationReport validate() const noexcept {
    ValidationReport r;
    r.require(is_finite(start_time) && !(start_time < Scalar(0)), "phase.start_time",
              "must be finite and >= 0");
    r.require(is_finite(hold_time) && !(hold_time < Scalar(0)), "phase.hold_time",
              "must be finite and >= 0");
    r.require(is_finite(single_support_timeout) && single_support_timeout > Scalar(0),
              "phase.single_support_timeout", "must be finite and > 0");
    r.merge(shift.validate());
    r.merge(touchdown.validate());
    r.merge(safety.validate());
    return r;
  }
};

/// The phase state machine. `update` is noexcept and allocation-free; time advances by the
/// dt given (non-finite or non-positive dt does not advance time), kept exactly in integer
/// nanoseconds (core/duration.hpp), and every time limit is compared as a Duration.
template <typename Scalar, typename ShiftGuard = CopThresholdGuard<Scalar>,
          typename TouchdownGuard = DebouncedTouchdownGuard<Scalar>,
          typename SafetyGuard = DefaultSafetyGuard<Scalar>>
class PhaseMachine {
 public:
  using Config = PhaseMachineConfig<Scalar, ShiftGuard, TouchdownGuard, SafetyGuard>;

  explicit PhaseMachine(const Config& config = Config()) noexcept { set_config(config); }

  /// Replace the configuration and restart from the initial balance (reset()).
  void set_config(const Config& c) noexcept {
    config_ = c;
    start_time_ = Duration::threshold(c.start_time);
    hold_time_ = Duration::threshold(c.hold_time);
    timeout_ = Duration::threshold(c.single_support_timeout);
    reset();
  }
  const Config& config() const noexcept { return config_; }

  /// Back to the initial balance, guards reset, no steps taken.
  void reset() noexcept {
    phase_ = Phase::balance;
    support_ = config_.first_support;
    phase_time_ = Duration();
    steps_completed_ = 0;
    stepping_done_ = config_.steps == 0;
    shift_.reset();
    touchdown_.reset();
    safety_.reset();
  }

  /// Advance by dt [s] with this tick's guard input (its phase_time, time_in_phase and
  /// support fields are overwritten by the machine's own). Returns the transition taken
  /// (none if none).
  Transition update(GuardInput<Scalar> in, const Scalar& dt) noexcept {
    return update(in, Duration::from_seconds(dt));
  }
  /// The same with the time step as a Duration (the controller converts dt once a tick). A
  /// huge step saturates the phase time (still "late"), never overflows.
  Transition update(GuardInput<Scalar> in, Duration dt) noexcept {
    first_contact_ = false;
    phase_time_ += dt;
    in.phase_time = phase_time_;
    in.time_in_phase = phase_time_.seconds<Scalar>();
    in.support = support_;
    if (phase_ == Phase::safe) return Transition::none;
    if (safety_.update(in, config_.safety)) return enter(Phase::safe, Transition::safety);
    switch (phase_) {
      case Phase::balance:
        if (!stepping_done_ && !(phase_time_ < start_time_))
          return enter(shift_phase(support_), Transition::start_stepping);
        break;
      case Phase::shift_to_right:
      case Phase::shift_to_left:
        if (shift_.update(in, config_.shift))
          return enter(single_phase(support_), Transition::cop_threshold);
        break;
      case Phase::single_right:
      case Phase::single_left: {
        const bool landed = touchdown_.update(in, config_.touchdown);
        first_contact_ = touchdown_.first_contact();
        if (landed) {
          ++steps_completed_;
          return enter(Phase::touchdown_hold, Transition::touchdown);
        }
        if (timeout_ < phase_time_)
          return enter(Phase::safe, Transition::timeout);
        break;
      }
      case Phase::touchdown_hold:
        if (!(phase_time_ < hold_time_)) {
          support_ = other(support_);
          if (config_.steps >= 0 && steps_completed_ >= config_.steps) {
            stepping_done_ = true;
            return enter(Phase::balance, Transition::steps_done);
          }
          return enter(shift_phase(support_), Transition::hold_elapsed);
        }
        break;
      case Phase::safe:
        break;
    }
    return Transition::none;
  }

  /// Force the latched safe state (e.g. on an external emergency stop).
  void enter_safe() noexcept { enter(Phase::safe, Transition::safety); }

  Phase phase() const noexcept { return phase_; }
  /// Support side of the current single support, or of the next one during a shift.
  Side support() const noexcept { return support_; }
  /// [s] since the current phase began (from the exact phase_time()).
  Scalar time_in_phase() const noexcept { return phase_time_.seconds<Scalar>(); }
  /// Since the current phase began, exactly.
  Duration phase_time() const noexcept { return phase_time_; }
  int steps_completed() const noexcept { return steps_completed_; }
  const TouchdownGuard& touchdown_guard() const noexcept { return touchdown_; }
  /// True when, during this update, the touchdown guard saw the first tick of a run of
  /// contact ticks (also when that same tick completed the touchdown).
  bool first_contact() const noexcept { return first_contact_; }
  const ShiftGuard& shift_guard() const noexcept { return shift_; }

 private:
  static Phase shift_phase(Side s) noexcept {
    return s == Side::left ? Phase::shift_to_left : Phase::shift_to_right;
  }
  static Phase single_phase(Side s) noexcept {
    return s == Side::left ? Phase::single_left : Phase::single_right;
  }
  Transition enter(Phase p, Transition why) noexcept {
    phase_ = p;
    phase_time_ = Duration();
    shift_.reset();
    touchdown_.reset();
    return why;
  }

  Config config_;
  Phase phase_ = Phase::balance;
  Side support_ = Side::left;
  Duration phase_time_{};
  Duration start_time_{};  ///< config_.start_time as a threshold
  Duration hold_time_{};   ///< config_.hold_time as a threshold
  Duration timeout_{};     ///< config_.single_support_timeout as a threshold
  int steps_completed_ = 0;
  bool stepping_done_ = false;
  bool first_contact_ = false;
  ShiftGuard shift_;
  TouchdownGuard touchdown_;
  SafetyGuard safety_;
};

}  // namespace poise
