// SPDX-License-Identifier: MIT
#pragma once

/// @file stepping_settings.hpp
/// The settings of the stepping controller, grouped by concern. Each group validates itself
/// (`validate()`; groups that depend on the robot take it as an argument) and every
/// threshold is defined once:
///
/// | group | what | used by |
/// |---|---|---|
/// | `robot` | lengths and masses of the closed chain, gravity | every stage (kinematics, statics) |
/// | `sensing` | CoP estimator, per-sensor monitor, input limits | the sense stage |
/// | `double_support` | law (26), CoP reference, feedforward, allocator policies, landing protection | balance, shift, touchdown hold |
/// | `single_support` | law (17) or the experiment variant, swing leg | the step |
/// | `phases` | phase timing and each guard policy's settings | the phase machine |
/// | `limits` | joint torque limits, the bumpless blend, the safe hold | the last stage |
///
/// Units and signs: docs/conventions.md. The defaults are tuned on the Box2D model of the
/// paper's robot (examples/box2d) with x_f = 0.07 m; for another robot build the settings
/// from its dimensions with `make_stepping_config` (analysis/stepping_config_builder.hpp),
/// which gives these defaults for that robot and says, for every setting, whether it is
/// relative to the geometry or the weight, derived from the model, or robot-independent.

#include <poise/control/integral_cop_law.hpp>
#include <poise/control/landing_protection.hpp>
#include <poise/control/phase_machine.hpp>
#include <poise/control/references.hpp>
#include <poise/control/stepping_policies.hpp>
#include <poise/core/scalar.hpp>
#include <poise/core/validation.hpp>
#include <poise/estimation/contact_sensing.hpp>
#include <poise/estimation/cop_estimator.hpp>
#include <poise/estimation/load_cell_offsets.hpp>
#include <poise/estimation/sensor_monitor.hpp>
#include <poise/model/closed_chain.hpp>

#include <Eigen/Core>

#include <cstdint>
#include <type_traits>

namespace poise {

/// How the support ankle is controlled in single support.
enum class SingleSupportMode : std::uint8_t {
  cop = 0,         ///< law (17) on the support foot's own CoP (the paper's method)
  experiment = 1,  ///< position control of the support ankle (Section V.B: the robot's variant)
};

/// How the swing leg is driven in single support.
enum class SwingMode : std::uint8_t {
  task_space = 0,   ///< swing ankle held sideways and lifted along a height profile (IK + PD)
  joint_space = 1,  ///< the paper: support hip extends and flexes back, legs kept parallel
};

namespace detail {
template <typename Scalar>
bool positive(const Scalar& v) noexcept {
  return is_finite(v) && v > Scalar(0);
}
template <typename Scalar>
bool non_negative(const Scalar& v) noexcept {
  return is_finite(v) && !(v < Scalar(0));
}
template <typename Scalar>
bool valid_profile(const UpHoldDown<Scalar>& p) noexcept {
  return is_finite(p.amplitude) && positive(p.up_time) && non_negative(p.hold_time) && positive(p.down_time);
}
}  // namespace detail

/// The robot: what the controller knows of the plant (docs/conventions.md for the frames).
template <typename Scalar>
struct RobotSettings {
  /// L, l, l_B, l_f, x_f [m] and M, m, m_f [kg]. The masses are used only by the optional
  /// model-based terms (hip gravity compensation, sideways-force estimate, feedforward).
  ClosedChainParams<Scalar> chain{};
  Scalar gravity = Scalar(9.81);  ///< [m/s^2] used by the same optional terms

  ValidationReport validate() const noexcept {
    ValidationReport r = chain.validate();
    r.require(detail::positive(gravity), "robot.gravity", "must be finite and > 0");
    r.require(chain.half_stance > chain.half_foot_width, "model.half_stance", "must exceed half_foot_width (the soles would overlap)");
    return r;
  }
  /// [N] (M + 2 m + 2 m_f) g: the load the feet carry at rest, from the model's masses.
  Scalar weight() const noexcept {
    return (chain.body_mass + Scalar(2) * chain.leg_mass + Scalar(2) * chain.foot_mass) * gravity;
  }
};

/// Sensing: the CoP of eqs. (18)-(19), the per-sensor checks before it, the input limits.
template <typename Scalar>
struct SensingSettings {
  /// Eqs. (18)-(19): minimum total and per-foot force, negative tolerance, range.
  /// `cop.min_foot_force` is also the allocator's "foot unloaded" threshold.
  CopEstimatorConfig<Scalar> cop{};
  /// Per-sensor validation before the CoP (stuck, spike, range; one missing point rebuilt
  /// from the weight estimate; hold, then sensor_lost -> safe state). See sensor_monitor.hpp.
  /// Its change_tolerance is 1e-4 N here (the monitor's own default is 0.01 N): the stuck
  /// check needs other cells "changing", and after the low-pass a live cell changes by
  /// a |x - y| per tick, which in a slow shift stays below 0.01 N (no stuck verdict then: a
  /// cell stuck at 4 N made the robot fall); a live filtered cell changes by at least
  /// a * 1 mN (the low-pass snaps within 1 mN), 1.2e-4 N at 20 Hz and 1 kHz, a stuck one by 0.
  SensorMonitorConfig<Scalar> sensors = filtered_monitor();
  /// Load-cell offsets, estimated online and subtracted before the monitor (start-up tare,
  /// in-swing re-zeroing, steps that the force sum follows). See load_cell_offsets.hpp.
  LoadCellOffsetConfig<Scalar> offsets{};
  /// The model-based contact sensing (contact_sensing.hpp): off by default. On, it runs every
  /// fresh tick and gives SteppingCommand::cop_std; with `model_offsets` its offsets replace
  /// those of `offsets` (which is then not run) in everything the controller corrects.
  ContactSensingConfig<Scalar> model{};
  bool model_offsets = true;
  /// Give the model the CoG's velocity along the ground normal from the measured joints (the
  /// kinematics), so that it predicts the force sum's dynamic term N a / g instead of only
  /// allowing for it (ContactSensingConfig::kinematic_fraction; docs/robustness.md)
  bool model_cog = true;
  /// [s] into single support before the swing foot's cells are taken as carrying nothing
  /// (until SteppingModel::air_end): the contact state the model is given. Robot-independent
  Scalar air_settle = Scalar(0.25);
  /// [s] longest wait of a lift-off on a change under test of the model (per shift)
  Scalar model_max_wait = Scalar(0.2);
  /// [N] the model's offsets are subtracted in steps of at least this (its filter moves them
  /// a little every block; a stuck cell's corrected reading must stay constant for the
  /// monitor's stuck test). Robot-independent: the cells' resolution
  Scalar model_quantum = Scalar(0.05);
  /// [Hz] first-order low-pass of the corrected forces before the monitor and the CoP
  /// (0: off). 20 Hz by default: it delays the CoP by 1 / (2 pi f) (8 ms at 20 Hz); with it
  /// 2 N noise made 4 of 25 runs fall instead of most (docs/robustness.md). Relative:
  /// make_stepping_config sets 20 Hz / s_t (the same lag in units of the pendulum time).
  Scalar force_filter_hz = Scalar(20);
  Scalar max_dt = Scalar(0.05);          ///< [s] larger time steps are rejected. Robot-independent
  Scalar max_joint_angle = Scalar(6.3);  ///< [rad] |theta| beyond this is invalid input. Robot-independent


  static SensorMonitorConfig<Scalar> filtered_monitor() noexcept {
    SensorMonitorConfig<Scalar> c;
    c.change_tolerance = Scalar(1e-4);
    return c;
  }

  ValidationReport validate() const noexcept {
    ValidationReport r;
    r.merge(cop.validate(), "sensing.");  // reported as sensing.cop.*
    r.merge(sensors.validate(), "sensing.");
    r.merge(offsets.validate(), "sensing.");
    r.merge(model.validate(), "sensing.");
    r.require(detail::non_negative(air_settle), "sensing.air_settle", "must be finite and >= 0");
    r.require(detail::non_negative(model_max_wait), "sensing.model_max_wait", "must be finite and >= 0");
    r.require(detail::non_negative(model_quantum), "sensing.model_quantum", "must be finite and >= 0");
    r.require(detail::non_negative(force_filter_hz), "sensing.force_filter_hz", "must be finite and >= 0");
    r.require(detail::positive(max_dt), "sensing.max_dt", "must be finite and > 0");
    r.require(detail::positive(max_joint_angle), "sensing.max_joint_angle", "must be finite and > 0");
    return r;
  }
};

/// Double support (balance, shifts, touchdown hold): law (26) on phi and eq. (38).
template <typename Scalar, typename Inverse, typename NullSpace>
struct DoubleSupportSettings {
  /// Law (26) on phi: K_p [N m/rad], K_d [N m s/rad], K_f [N m/(m s)], limits [N m].
  /// Derived: make_stepping_config places the poles on DoubleSupportModel; limits ~ W L.
  IntegralCopLawConfig<Scalar> law =
      IntegralCopLawConfig<Scalar>().with_kp(Scalar(40)).with_kd(Scalar(5)).with_kf(Scalar(600))
          .with_tau_limit(Scalar(12)).with_integral_limit(Scalar(12));
  Scalar shift_time = Scalar(3.0);    ///< [s] CoP reference ramp toward the support foot, > 0. Robot-independent
  Scalar balance_time = Scalar(1.0);  ///< [s] ramp to the midpoint in the balance phase, > 0. Robot-independent
  /// [m] CoP target of a shift, measured from the support ankle toward the midpoint (0: the
  /// CoP ends over the support ankle; the shift guard's threshold must lie before it; in
  /// (-l_f, x_f): the target lies before the outer sole edge). Relative: 0 l_f.
  Scalar shift_target_inset = Scalar(0.0);
  bool feedforward = true;  ///< level-ground feedforward of phi_d and G (StaticMap)
  /// Generalized inverse of eq. (38) (Policies::Inverse).
  Inverse inverse{};
  /// Null-space policy of eq. (38) (Policies::NullSpace; the default is the load-aware split
  /// with friction use weighted 30x: default_null_space, stepping_policies.hpp).
  NullSpace split = default_null_space<Scalar, NullSpace>();
  LandingSettings<Scalar> landing{};

  ValidationReport validate(const RobotSettings<Scalar>& robot) const noexcept {
    ValidationReport r;
    r.merge(law.validate(), "double_support.");  // reported as double_support.law.*
    r.merge(inverse.validate(), "double_support.");
    r.merge(split.validate(), "double_support.");
    r.merge(landing.validate());
    r.require(detail::positive(shift_time), "double_support.shift_time", "must be finite and > 0");
    r.require(detail::positive(balance_time), "double_support.balance_time", "must be finite and > 0");
    // The target x_f - inset must lie toward the support foot (inset < x_f) and where the CoP
    // can be: before the support sole's outer edge x_f + l_f (inset > -l_f).
    r.require(is_finite(shift_target_inset) && shift_target_inset < robot.chain.half_stance &&
                  Scalar(-robot.chain.half_foot_width) < shift_target_inset,
              "double_support.shift_target_inset",
              "must be finite and in (-l_f, x_f): the target x_f - inset lies before the outer sole edge x_f + l_f");
    // The landing protection keeps min_load on the new foot only while the total exceeds
    // 2 min_load (LandingProtection::null_space_vector).
    r.require(!(robot.weight() < Scalar(2) * landing.min_load), "double_support.landing.min_load",
              "must be at most half the robot's weight (M + 2 m + 2 m_f) g");
    return r;
  }
  /// [m] how far from the midpoint a shift drives the CoP reference: x_f - inset.
  Scalar shift_target(const RobotSettings<Scalar>& robot) const noexcept {
    return robot.chain.half_stance - shift_target_inset;
  }
};

/// The experiment variant of Section V.B: the support ankle position-controlled.
template <typename Scalar>
struct ExperimentSettings {
  /// Support-ankle angle offset profile [rad], inward positive (negative = tilt the support
  /// leg outward, toward the support foot). The paper's robot used -0.2 rad over 3 s, held
  /// 2 s, back over 3 s (`LateralSteppingConfig::paper()`); the default is scaled to the
  /// simulated robot's 2 s single support (with the paper's 8 s profile the support leg is
  /// still tilted outward at touchdown and the robot falls).
  UpHoldDown<Scalar> ankle{Scalar(-0.05), Scalar(0.6), Scalar(0.5), Scalar(0.6)};  ///< robot-independent
  Scalar kp = Scalar(100);  ///< [N m/rad] >= 0. Relative: ~ W L
  Scalar kd = Scalar(2);    ///< [N m s/rad] >= 0. Relative: ~ W L sqrt(L / g)
};

/// The swing leg in single support.
template <typename Scalar>
struct SwingSettings {
  SwingMode mode = SwingMode::task_space;
  /// Swing-foot height profile (task space). Height relative: 0.075 L (< L); times and the
  /// landing approach robot-independent.
  LiftProfile<Scalar> lift{};
  /// Joint-space variant: support-hip extension profile [rad] (paper: 0.9 rad, 5 s, 5 s on
  /// the real robot; smaller for the simulated one).
  UpHoldDown<Scalar> hip_extension{Scalar(0.12), Scalar(0.6), Scalar(0.5), Scalar(0.6)};
  /// [1/s] integral on the swing foot's sideways error, >= 0. Robot-independent: a time
  /// constant (125 ms) well inside the swing's lowering (0.6 s), so the foot lands where it
  /// should; with 2 / s it landed 30-40 um off on 0.15 rad, every step (docs/robustness.md).
  Scalar width_gain = Scalar(8.0);
  Scalar hip_kp = Scalar(200);      ///< [N m/rad] hip PD. Relative: ~ W L
  Scalar hip_kd = Scalar(5);        ///< [N m s/rad]. Relative: ~ W L sqrt(L / g)
  bool hip_gravity_compensation = true;  ///< the paper's "nonlinear compensation" of the hips
  /// [N m/rad] keeps the swing sole parallel. Robot-independent here: the foot's inertia and
  /// actuator are not in the model (re-tune for your foot)
  Scalar ankle_kp = Scalar(2);
  Scalar ankle_kd = Scalar(0.05);   ///< [N m s/rad] (keep below 2 I_foot / dt). As ankle_kp
  /// mu [-] the foot/ground Coulomb coefficient the controller assumes (the same assumption
  /// as the load-aware split's friction_coefficient), > 0.
  Scalar friction_coefficient = Scalar(1);
  /// [-] in [0, 1]: from the swing foot's touchdown (a load above double_support.landing.
  /// min_load once its flight is over) until the touchdown guard ends single support
  /// (bounces included), its sideways force is kept
  /// within landing_friction_use * mu * V (friction_limited_hip_torque,
  /// landing_protection.hpp): the swing hip's push no longer slides the lightly loaded foot.
  /// 0 keeps H at its air value (zero). Robot-independent (a fraction of the friction cone).
  Scalar landing_friction_use = Scalar(0.5);
  /// A bounce: the swing foot, touched down, unloaded again (a load at most
  /// sensing.cop.min_foot_force). Once it has read so on consecutive ticks for
  /// bounce_hold_time, the limit's air reference follows the swing control's torques with
  /// the time constant bounce_release_time (release_air_reference, landing_protection.hpp),
  /// so a foot that bounced off comes back down under the swing PD. Held (the air torques
  /// kept), such a foot hung above the ground until the single support timed out
  /// (docs/robustness.md, "A bounce freezes the swing hip").
  /// [s] >= 0. Robot-independent: longer than a bounce that comes straight back (1-4 ms on
  /// the reference robot; with 10 ms no robot of the family that stepped before changed its
  /// run, with 5 ms one fell) and than load-cell noise reading a loaded foot as unloaded now
  /// and then (released from the first unloaded tick, 2 N noise runs fell).
  Scalar bounce_hold_time = Scalar(0.01);
  /// [s] > 0, +inf: never released (the behaviour before these two settings). Robot-
  /// independent: short against the swing's lowering and the single-support timeout.
  Scalar bounce_release_time = Scalar(0.02);
};

/// Single support: law (17) on the support ankle (or the experiment variant) and the swing.
template <typename Scalar>
struct SingleSupportSettings {
  SingleSupportMode mode = SingleSupportMode::cop;
  /// Law (17) on the support ankle, CoP form (e = p_d - p, p positive inward [m]).
  /// Relative: K_p ~ W L, K_d ~ W L sqrt(L / g), K_f ~ W sqrt(g / L), limits ~ W l_f.
  IntegralCopLawConfig<Scalar> law =
      IntegralCopLawConfig<Scalar>().with_kp(Scalar(100)).with_kd(Scalar(2)).with_kf(Scalar(300))
          .with_tau_limit(Scalar(2)).with_integral_limit(Scalar(2));
  Scalar support_cop_target = Scalar(0);     ///< p_d [m] inward of the support ankle, |p_d| <= l_f. Relative: 0 l_f
  Scalar ankle_load_fraction = Scalar(0.8);  ///< support-ankle torque <= fraction * l_f * load, (0, 1]. Already relative
  ExperimentSettings<Scalar> experiment{};
  SwingSettings<Scalar> swing{};

  ValidationReport validate(const RobotSettings<Scalar>& robot) const noexcept {
    using detail::non_negative;
    using detail::positive;
    ValidationReport r;
    r.merge(law.validate(), "single_support.");  // reported as single_support.law.*
    const Scalar a = support_cop_target < Scalar(0) ? Scalar(-support_cop_target) : support_cop_target;
    r.require(is_finite(support_cop_target) && !(robot.chain.half_foot_width < a),
              "single_support.support_cop_target", "must be finite and within the sole (|p_d| <= l_f)");
    r.require(positive(ankle_load_fraction) && !(Scalar(1) < ankle_load_fraction),
              "single_support.ankle_load_fraction", "must be in (0, 1]");
    r.require(detail::valid_profile(experiment.ankle), "single_support.experiment.ankle",
              "amplitude finite, times > 0 (hold >= 0)");
    r.require(non_negative(experiment.kp), "single_support.experiment.kp", "must be finite and >= 0");
    r.require(non_negative(experiment.kd), "single_support.experiment.kd", "must be finite and >= 0");
    const LiftProfile<Scalar>& l = swing.lift;
    r.require(non_negative(l.height) && positive(l.rise_time) && non_negative(l.hold_time) &&
                  positive(l.lower_time) && positive(l.landing_speed) && is_finite(l.touch_height) &&
                  is_finite(l.floor_height) && !(l.touch_height < l.floor_height),
              "single_support.swing.lift", "heights finite (touch >= floor), times > 0 (hold >= 0), speed > 0");
    r.require(l.height < robot.chain.leg_length, "single_support.swing.lift",
              "height must be below the leg length L (the swing foot cannot be lifted higher)");
    r.require(detail::valid_profile(swing.hip_extension), "single_support.swing.hip_extension",
              "amplitude finite, times > 0 (hold >= 0)");
    r.require(non_negative(swing.width_gain), "single_support.swing.width_gain", "must be finite and >= 0");
    r.require(non_negative(swing.hip_kp), "single_support.swing.hip_kp", "must be finite and >= 0");
    r.require(non_negative(swing.hip_kd), "single_support.swing.hip_kd", "must be finite and >= 0");
    r.require(non_negative(swing.ankle_kp), "single_support.swing.ankle_kp", "must be finite and >= 0");
    r.require(non_negative(swing.ankle_kd), "single_support.swing.ankle_kd", "must be finite and >= 0");
    r.require(positive(swing.friction_coefficient), "single_support.swing.friction_coefficient",
              "must be finite and > 0");
    r.require(non_negative(swing.landing_friction_use) && !(Scalar(1) < swing.landing_friction_use),
              "single_support.swing.landing_friction_use", "must be in [0, 1]");
    r.require(non_negative(swing.bounce_hold_time), "single_support.swing.bounce_hold_time",
              "must be finite and >= 0");
    r.require(swing.bounce_release_time > Scalar(0), "single_support.swing.bounce_release_time",
              "must be > 0 (+inf: the air torques are held)");
    return r;
  }
};

/// How the safe state holds the robot once both feet are down (stepping_phases.hpp).
enum class SafeHold : std::uint8_t {
  /// Law (26) on phi toward the midpoint through eq. (38) with the null-space policy; the
  /// integral is frozen while the CoP is invalid (a lost sensor), so the slope it learned is
  /// kept. The default: a joint hold loads the closed chain against itself and let the feet
  /// slip after a touchdown (docs/robustness.md).
  balance = 0,
  joint = 1,  ///< a joint PD (safe_kp, safe_kd) on the posture when both feet are down
};

/// Limits and the safe hold: applied by the last stage of the tick.
template <typename Scalar>
struct LimitSettings {
  /// [N m] per-joint torque limits RA, RH, LH, LA, > 0: the one clamp of the tick.
  /// Relative: ankles ~ W l_f, hips ~ W L.
  Eigen::Matrix<Scalar, 4, 1> torque =
      (Eigen::Matrix<Scalar, 4, 1>() << Scalar(2), Scalar(8), Scalar(8), Scalar(2)).finished();
  Scalar blend_time = Scalar(0.2);  ///< [s] torque jumps at switches fade out over this, >= 0. Robot-independent
  /// [-] in (0, 1]: in double support the blend keeps each ankle torque within this fraction
  /// of its sole's capacity l_f V, the excess going to the same leg's hip (limit_ankles_to_soles).
  /// Already relative (of l_f V)
  Scalar blend_sole_fraction = Scalar(0.8);
  SafeHold safe_hold = SafeHold::balance;  ///< the safe state's double-support hold
  Scalar safe_kp = Scalar(30);      ///< [N m/rad] joint hold (SafeHold::joint), >= 0. Relative: ~ W L
  Scalar safe_kd = Scalar(1);       ///< [N m s/rad] >= 0. Relative: ~ W L sqrt(L / g)

  ValidationReport validate() const noexcept {
    ValidationReport r;
    bool lim = true;
    for (int i = 0; i < 4; ++i) lim = lim && detail::positive(torque(i));
    r.require(lim, "limits.torque", "must be finite and > 0");
    r.require(detail::non_negative(blend_time), "limits.blend_time", "must be finite and >= 0");
    r.require(detail::positive(blend_sole_fraction) && !(Scalar(1) < blend_sole_fraction), "limits.blend_sole_fraction",
              "must be in (0, 1]");
    r.require(detail::non_negative(safe_kp), "limits.safe_kp", "must be finite and >= 0");
    r.require(detail::non_negative(safe_kd), "limits.safe_kd", "must be finite and >= 0");
    return r;
  }
};

/// Every setting of the stepping controller over a policy bundle (stepping_policies.hpp).
template <typename Scalar, typename Policies = DefaultSteppingPolicies<Scalar>>
struct LateralSteppingConfig {
  using ShiftGuard = typename Policies::ShiftGuard;
  using TouchdownGuard = typename Policies::TouchdownGuard;
  using SafetyGuard = typename Policies::SafetyGuard;
  using Inverse = typename Policies::Inverse;
  using NullSpace = typename Policies::NullSpace;

  RobotSettings<Scalar> robot{};
  SensingSettings<Scalar> sensing{};
  DoubleSupportSettings<Scalar, Inverse, NullSpace> double_support{};
  SingleSupportSettings<Scalar> single_support{};
  /// Phase timing and the guards' settings (`phases.shift`, `.touchdown`, `.safety`: each
  /// guard policy's own Config).
  PhaseMachineConfig<Scalar, ShiftGuard, TouchdownGuard, SafetyGuard> phases{};
  LimitSettings<Scalar> limits{};

  /// The paper's settings where it gives them (gains of (26) = (5, 10, 100), 5 s shift to
  /// 50 mm with x_f = 0.05 m, switch at 38 mm, 1 s touchdown hold), no feedforward; p = 0 is not selectable
  /// here (the split is kept: with p = 0 the simulated robot cannot shift its weight).
  static LateralSteppingConfig paper() noexcept {
    LateralSteppingConfig c;
    c.double_support.law = c.double_support.law.with_kp(Scalar(10)).with_kd(Scalar(5)).with_kf(Scalar(100));
    c.double_support.shift_time = Scalar(5);
    c.double_support.feedforward = false;
    c.phases.hold_time = Scalar(1);
    if constexpr (std::is_same<ShiftGuard, CopThresholdGuard<Scalar>>::value) c.phases.shift.threshold = Scalar(0.038);
    // x_f = 0.05 m: the paper's 50 mm shift target is the support ankle and its 38 mm switch
    // lies on the support sole (with x_f = 0.07 it would lie 12 mm inside the sole's inner
    // edge, which validate() refuses).
    c.robot.chain.half_stance = Scalar(0.05);
    c.double_support.shift_target_inset = c.robot.chain.half_stance - Scalar(0.05);
    c.single_support.experiment.ankle = UpHoldDown<Scalar>{Scalar(-0.2), Scalar(3), Scalar(2), Scalar(3)};
    return c;
  }

  /// Every group's own checks, then the checks across groups. Reports every invalid field.
  ValidationReport validate() const noexcept {
    ValidationReport r = robot.validate();
    const bool robot_ok = r.ok();
    r.merge(sensing.validate());
    r.merge(double_support.validate(robot));
    r.merge(single_support.validate(robot));
    r.merge(phases.validate());
    r.merge(limits.validate());
    const Scalar weight = robot.weight();
    r.require(sensing.cop.min_force < weight, "sensing.cop.min_force",
              "must be below the robot's weight (M + 2 m + 2 m_f) g (the CoP would never be computed)");
    if (robot_ok && is_finite(double_support.shift_target_inset)) {  // a chain to ask
      // The shift brings the CoP, and with it the CoG, over the support foot: the robot must
      // be able to bring its CoG that far in double support. A wide stance on narrow hips
      // cannot (x_f = 0.135 m, L = 0.30 m, l_B = 0.07 m: the postures end at phi = 0.51 rad
      // with the CoG 0.102 m out; docs/robustness.md, "The family's wide corners").
      const ClosedChain<Scalar> chain(robot.chain);
      r.require(!(chain.cog_reach() < double_support.shift_target(robot)), "robot.chain",
                "the CoG cannot reach the shift target x_f - inset in double support (ClosedChain::cog_reach: the "
                "closed chain's postures end before it): this robot cannot shift its weight over one foot");
    }
    if constexpr (std::is_same<ShiftGuard, CopThresholdGuard<Scalar>>::value) {
      // The shipped guard lifts off when the CoP passes its threshold: it must be reachable.
      r.require(phases.shift.threshold < double_support.shift_target(robot), "phases.shift.threshold",
                "must lie before the shift target (x_f - inset)");
      // Lift-off with the total CoP off the support sole puts the CoM outside the remaining
      // support: |threshold - x_f| <= l_f.
      const Scalar off = phases.shift.threshold - robot.chain.half_stance;
      r.require(!(robot.chain.half_foot_width < (off < Scalar(0) ? Scalar(-off) : off)), "phases.shift.threshold",
                "must lie on the support sole (|threshold - x_f| <= l_f)");
    }
    if constexpr (std::is_same<TouchdownGuard, DebouncedTouchdownGuard<Scalar>>::value) {
      r.require(phases.touchdown.force_threshold < weight, "touchdown_guard.force_threshold",
                "must be below the robot's weight (M + 2 m + 2 m_f) g (touchdown would never be seen)");
    }
    if constexpr (std::is_same<SafetyGuard, DefaultSafetyGuard<Scalar>>::value) {
      r.require(phases.safety.min_total_load < weight, "safety_guard.min_total_load",
                "must be below the robot's weight (M + 2 m + 2 m_f) g (the robot standing would count as airborne)");
    }
    return r;
  }
};

}  // namespace poise
