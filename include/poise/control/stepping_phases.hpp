// SPDX-License-Identifier: MIT
#pragma once

/// @file stepping_phases.hpp
/// The mutable state of each phase behaviour of the stepping controller, one type each,
/// held in one `std::variant` (SteppingPhaseState). Each type holds only what its phase
/// needs; the controller's `enter` and `torque` functions are overloaded on these types.
///
/// | type | phases | state |
/// |---|---|---|
/// | StartupState | before the first good tick | none |
/// | BalanceShiftState | balance, shift_to_left, shift_to_right | CoP reference ramp P_d(t), landing protection |
/// | TouchdownState | touchdown_hold | the same, started from the last sample before contact |
/// | StepState | single_left, single_right | start posture, swing-foot start and integral, touchdown sample, last air torques |
/// | SafeState | safe | swing-foot landing (entered in single support), then the double-support hold |

#include <poise/control/phase_machine.hpp>
#include <poise/control/references.hpp>
#include <poise/core/duration.hpp>
#include <poise/model/single_support.hpp>

#include <Eigen/Core>

#include <variant>

namespace poise {

/// Before the first good tick: nothing to control yet.
struct StartupState {};

/// Landing protection after a touchdown (control/landing_protection.hpp): which foot landed
/// and when; carried through the double-support phases that follow the touchdown.
struct LandingState {
  bool active = false;       ///< a touchdown happened (the protection may still be on)
  Duration at{};             ///< controller time of that touchdown
  Side side = Side::left;    ///< the newly landed foot
};

/// Double support: law (26) tracks the CoP reference P_d(t) (Section IV.A).
template <typename Scalar>
struct DoubleSupportState {
  SmoothRamp<Scalar> ramp{};  ///< P_d(t) [m], t from `t0`
  Duration t0{};              ///< controller time when this phase's control began
  LandingState landing{};
  /// [m] the reference this phase ends on (the next double-support phase starts there).
  Scalar reference_end() const noexcept { return ramp.value(ramp.duration); }
};

/// Balance and shifts: the reference ramps to the midpoint or toward the support foot.
template <typename Scalar>
struct BalanceShiftState : DoubleSupportState<Scalar> {};

/// Touchdown hand-over: the reference held at the CoP of the last sample before contact.
template <typename Scalar>
struct TouchdownState : DoubleSupportState<Scalar> {};

/// Single support: law (17) on the support ankle, the swing leg along its profile.
template <typename Scalar>
struct StepState {
  Duration t0{};                     ///< controller time when the step's control began
  SupportJoints<Scalar> q0{};        ///< posture at lift-off (support frame)
  Eigen::Matrix<Scalar, 2, 1> swing_start = Eigen::Matrix<Scalar, 2, 1>::Zero();  ///< [m] swing ankle at lift-off
  Scalar swing_integral = Scalar(0); ///< [m] integral on the swing foot's sideways error
  /// The last sample before contact (torques and CoP of the tick before the touchdown
  /// guard's first contact tick): the touchdown hand-over starts from it.
  Eigen::Matrix<Scalar, 4, 1> contact_tau = Eigen::Matrix<Scalar, 4, 1>::Zero();
  Scalar contact_cop = Scalar(0);
  bool contact_valid = false;
  /// The support foot's mean load while the swing foot was surely in the air [N], over the
  /// ticks on which the swing foot read less than the smallest offset step, and those ticks
  /// (0: none yet). A touchdown must take load off the support foot: a cell
  /// offset on the swing foot adds load there but takes none off the support foot.
  Scalar support_air_load = Scalar(0);
  int support_air_ticks = 0;
  /// The torques of the last tick the swing foot was unloaded before its touchdown (H = 0
  /// then), once there was one (`air_valid`): the reference of the landing friction limit,
  /// which acts from the touchdown on (`touched`: a load above landing.min_load after the
  /// flight; bounces included).
  Eigen::Matrix<Scalar, 4, 1> air_tau = Eigen::Matrix<Scalar, 4, 1>::Zero();
  bool air_valid = false;
  bool touched = false;
  /// A bounce: touched, then unloaded on every tick since `unloaded_since` (`unloaded`).
  bool unloaded = false;
  Duration unloaded_since{};
};

/// Safe state (latched). Entered in single support, it first puts the swing foot down
/// (`landing`): the swing ankle returns to the nominal stance width and descends to the
/// ground it lifted off from, the support ankle keeps law (17) while its CoP is valid (else
/// a position hold). Once the swing foot carries load (or its target has been on the floor
/// for a while, when the sensors are lost) the robot is in double support and is held there:
/// by law (26) toward the midpoint (`SafeHold::balance`, the integral frozen while the CoP is
/// invalid) or by a joint PD on the posture of that moment (`SafeHold::joint`).
template <typename Scalar>
struct SafeState : DoubleSupportState<Scalar> {
  Eigen::Matrix<Scalar, 4, 1> posture = Eigen::Matrix<Scalar, 4, 1>::Zero();  ///< [rad] held by SafeHold::joint
  bool landing = false;        ///< entered in single support: the swing foot is being put down
  Side support = Side::right;  ///< support side while landing
  Duration landing_t0{};       ///< controller time the landing began
  SupportJoints<Scalar> q0{};  ///< posture at entry (support frame)
  Eigen::Matrix<Scalar, 2, 1> swing_start = Eigen::Matrix<Scalar, 2, 1>::Zero();  ///< [m] swing ankle at entry
  Scalar ground = Scalar(0);   ///< [m] swing-ankle height at the step's lift-off: the ground
  int contact_ticks = 0;       ///< consecutive ticks with the swing foot loaded
  bool down = false;           ///< the swing foot is down (contact seen)
  Scalar down_height = Scalar(0);  ///< [m] swing-ankle height when contact was seen (held from then)
};

/// The state of the current phase behaviour.
template <typename Scalar>
using SteppingPhaseState =
    std::variant<StartupState, BalanceShiftState<Scalar>, TouchdownState<Scalar>, StepState<Scalar>, SafeState<Scalar>>;

}  // namespace poise
