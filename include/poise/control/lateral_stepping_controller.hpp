// SPDX-License-Identifier: MIT
#pragma once

/// @file lateral_stepping_controller.hpp
/// The complete in-place lateral stepping controller (Sections III-V), one object called
/// every control period:
///
/// ```
/// Measurement{theta, theta_dot, corner forces, dt}
///   -> CopEstimator           total CoP, each foot's load and CoP        eqs. (16), (18), (19)
///   -> PhaseMachine           phase, transitions                          Sec. IV.B, IV.D
///   -> references             P_d(t) (double), swing-foot targets (single) Sec. IV.A, IV.C
///   -> double support: law (26) on phi -> TorqueAllocator (38)            eqs. (25)-(38)
///      single support: law (17) on the support ankle, hips PD + gravity compensation
///   -> bumpless blend, per-joint torque limits
///   -> Command{tau, phase, diagnostics}
/// ```
///
/// What the controller needs to know of the robot: the kinematic lengths L, l_B, l_f, x_f
/// (phi, J, swing-foot kinematics) and, only for the optional parts, the masses M, m, m_f
/// and the leg CoM l: the hips' gravity compensation in single support (the paper's
/// "nonlinear compensation"), the sideways-force estimate of the load-aware split, and the
/// level-ground feedforward of law (26). It never needs inertias, the slope, or the CoM.

#include <poise/contact/double_support.hpp>
#include <poise/contact/edge_pair.hpp>
#include <poise/control/integral_cop_law.hpp>
#include <poise/control/phase_machine.hpp>
#include <poise/control/references.hpp>
#include <poise/control/static_map.hpp>
#include <poise/control/stepping_policies.hpp>
#include <poise/control/torque_allocator.hpp>
#include <poise/core/duration.hpp>
#include <poise/core/scalar.hpp>
#include <poise/core/status.hpp>
#include <poise/core/validation.hpp>
#include <poise/estimation/cop_estimator.hpp>
#include <poise/estimation/sensor_monitor.hpp>
#include <poise/model/closed_chain.hpp>
#include <poise/model/single_support.hpp>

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

/// Every parameter of the stepping controller, with units and defaults. The defaults are
/// tuned on the Box2D model of the paper's robot (examples/box2d) with x_f = 0.07 m.
template <typename Scalar, typename Policies = DefaultSteppingPolicies<Scalar>>
struct LateralSteppingConfig {
  using Vec4 = Eigen::Matrix<Scalar, 4, 1>;
  using ShiftGuard = typename Policies::ShiftGuard;
  using TouchdownGuard = typename Policies::TouchdownGuard;
  using SafetyGuard = typename Policies::SafetyGuard;
  using Inverse = typename Policies::Inverse;
  using NullSpace = typename Policies::NullSpace;

  /// Geometry and masses (see the file comment for what is used where).
  ClosedChainParams<Scalar> model{};
  Scalar gravity = Scalar(9.81);  ///< [m/s^2] used by the optional model-based terms
  CopEstimatorConfig<Scalar> cop{};
  /// Per-sensor validation before the CoP (stuck, spike, range; one missing point rebuilt
  /// from the weight estimate; hold, then sensor_lost -> safe state). See sensor_monitor.hpp.
  SensorMonitorConfig<Scalar> sensors{};

  // --- double support ---------------------------------------------------------------------
  /// Law (26) on phi: K_p [N m/rad], K_d [N m s/rad], K_f [N m/(m s)], limits [N m].
  IntegralCopLawConfig<Scalar> double_support_law = make_law(Scalar(40), Scalar(5), Scalar(600), Scalar(12), Scalar(12));
  Scalar shift_time = Scalar(3.0);      ///< [s] CoP reference ramp toward the support foot
  Scalar balance_time = Scalar(1.0);    ///< [s] ramp to the midpoint in the balance phase
  /// [m] CoP target of a shift, measured from the support ankle toward the midpoint (0: the
  /// CoP ends over the support ankle; the switch threshold must lie before it).
  Scalar shift_target_inset = Scalar(0.0);
  bool feedforward = true;              ///< level-ground feedforward of phi_d and G (StaticMap)
  /// Null-space policy of eq. (38) in double support (Policies::NullSpace; the default is the
  /// load-aware split with friction use weighted 3x: with 1 the trailing foot slid on slopes
  /// when the robot was 50 % heavier than modelled).
  NullSpace split = default_null_space<Scalar, NullSpace>();
  /// Generalized inverse of eq. (38) (Policies::Inverse).
  Inverse inverse{};
  /// After touchdown: the split keeps at least this load on the newly landed foot [N] by
  /// moving the old support foot's CoP outward (at most landing_cop_fraction * l_f).
  Scalar landing_min_load = Scalar(4.0);
  Scalar landing_cop_fraction = Scalar(0.8);  ///< [-] in (0, 1]
  Scalar landing_active_time = Scalar(1.5);   ///< [s] full protection after touchdown
  Scalar landing_fade_time = Scalar(1.5);     ///< [s] then faded out linearly

  // --- single support ---------------------------------------------------------------------
  SingleSupportMode single_support_mode = SingleSupportMode::cop;
  /// Law (17) on the support ankle, CoP form (e = p_d - p, p positive inward [m]).
  IntegralCopLawConfig<Scalar> single_support_law = make_law(Scalar(100), Scalar(2), Scalar(300), Scalar(2), Scalar(2));
  Scalar support_cop_target = Scalar(0);     ///< p_d [m] inward of the support ankle
  Scalar ankle_load_fraction = Scalar(0.8);  ///< support-ankle torque <= fraction * l_f * load
  /// Experiment variant (Section V.B): support-ankle angle offset profile [rad], inward
  /// positive (negative = tilt the support leg outward, toward the support foot). The paper's
  /// robot used -0.2 rad over 3 s, held 2 s, back over 3 s (`paper()`); the default is scaled
  /// to the simulated robot's 2 s single support (with the paper's 8 s profile the support leg
  /// is still tilted outward at touchdown and the robot falls).
  UpHoldDown<Scalar> experiment_ankle{Scalar(-0.05), Scalar(0.6), Scalar(0.5), Scalar(0.6)};
  Scalar experiment_kp = Scalar(100);  ///< [N m/rad]
  Scalar experiment_kd = Scalar(2);    ///< [N m s/rad]

  SwingMode swing_mode = SwingMode::task_space;
  LiftProfile<Scalar> lift{};          ///< swing-foot height profile (task space)
  /// Joint-space variant: support-hip extension profile [rad] (paper: 0.9 rad, 5 s, 5 s on
  /// the real robot; smaller for the simulated one).
  UpHoldDown<Scalar> hip_extension{Scalar(0.12), Scalar(0.6), Scalar(0.5), Scalar(0.6)};
  Scalar swing_width_gain = Scalar(2.0);  ///< [1/s] integral on the swing foot's sideways error
  Scalar hip_kp = Scalar(200);         ///< [N m/rad] hip PD in single support
  Scalar hip_kd = Scalar(5);           ///< [N m s/rad]
  bool hip_gravity_compensation = true;
  Scalar swing_ankle_kp = Scalar(2);   ///< [N m/rad] keeps the swing sole parallel
  Scalar swing_ankle_kd = Scalar(0.05);///< [N m s/rad] (keep below 2 I_foot / dt)

  // --- everywhere -------------------------------------------------------------------------
  /// Phase timing and the guards' settings (`phase.shift`, `.touchdown`, `.safety`: each
  /// guard policy's own Config).
  PhaseMachineConfig<Scalar, ShiftGuard, TouchdownGuard, SafetyGuard> phase{};
  Scalar blend_time = Scalar(0.2);     ///< [s] torque jumps at switches fade out over this
  Vec4 torque_limit = (Vec4() << Scalar(2), Scalar(8), Scalar(8), Scalar(2)).finished();  ///< [N m] RA, RH, LH, LA
  Scalar safe_kp = Scalar(30);         ///< [N m/rad] joint hold in the safe state
  Scalar safe_kd = Scalar(1);          ///< [N m s/rad]
  Scalar max_dt = Scalar(0.05);        ///< [s] larger time steps are rejected
  Scalar max_joint_angle = Scalar(6.3);///< [rad] |theta| beyond this is invalid input

  /// The paper's settings where it gives them (gains of (26) = (5, 10, 100), 5 s shift to
  /// 50 mm, switch at 38 mm, 1 s touchdown hold), no feedforward, p = 0 is not selectable
  /// here (the split is kept: with p = 0 the simulated robot cannot shift its weight).
  static LateralSteppingConfig paper() noexcept {
    LateralSteppingConfig c;
    c.double_support_law = make_law(Scalar(10), Scalar(5), Scalar(100), Scalar(12), Scalar(12));
    c.shift_time = Scalar(5);
    c.feedforward = false;
    c.phase.hold_time = Scalar(1);
    if constexpr (std::is_same<ShiftGuard, CopThresholdGuard<Scalar>>::value)
      c.phase.shift.threshold = Scalar(0.038);
    c.shift_target_inset = c.model.half_stance - Scalar(0.05);
    c.experiment_ankle = UpHoldDown<Scalar>{Scalar(-0.2), Scalar(3), Scalar(2), Scalar(3)};
    return c;
  }

  /// Reports every invalid field.
  ValidationReport validate() const noexcept {
    ValidationReport r = model.validate();
    auto pos = [](const Scalar& v) { return is_finite(v) && v > Scalar(0); };
    auto nonneg = [](const Scalar& v) { return is_finite(v) && !(v < Scalar(0)); };
    r.require(pos(gravity), "gravity", "must be finite and > 0");
    r.merge(cop.validate());
    r.merge(sensors.validate());
    r.merge(double_support_law.validate());
    r.merge(single_support_law.validate());
    r.merge(split.validate());
    r.merge(inverse.validate());
    r.merge(phase.validate());
    r.require(pos(shift_time), "shift_time", "must be finite and > 0");
    r.require(pos(balance_time), "balance_time", "must be finite and > 0");
    r.require(nonneg(shift_target_inset) && shift_target_inset < model.half_stance,
              "shift_target_inset", "must be finite and in [0, x_f)");
    if constexpr (std::is_same<ShiftGuard, CopThresholdGuard<Scalar>>::value) {
      // The shipped guard lifts off when the CoP passes its threshold: it must be reachable.
      r.require(phase.shift.threshold < model.half_stance - shift_target_inset,
                "phase.shift.threshold", "must lie before the shift target (x_f - inset)");
    }
    r.require(nonneg(landing_min_load), "landing_min_load", "must be finite and >= 0");
    r.require(pos(landing_cop_fraction) && !(Scalar(1) < landing_cop_fraction),
              "landing_cop_fraction", "must be in (0, 1]");
    r.require(nonneg(landing_active_time), "landing_active_time", "must be finite and >= 0");
    r.require(nonneg(landing_fade_time), "landing_fade_time", "must be finite and >= 0");
    r.require(is_finite(support_cop_target) &&
                  !(model.half_foot_width < (support_cop_target < Scalar(0) ? Scalar(-support_cop_target) : support_cop_target)),
              "support_cop_target", "must be finite and within the sole (|p_d| <= l_f)");
    r.require(pos(ankle_load_fraction) && !(Scalar(1) < ankle_load_fraction),
              "ankle_load_fraction", "must be in (0, 1]");
    r.require(is_finite(experiment_ankle.amplitude) && pos(experiment_ankle.up_time) &&
                  nonneg(experiment_ankle.hold_time) && pos(experiment_ankle.down_time),
              "experiment_ankle", "amplitude finite, times > 0 (hold >= 0)");
    r.require(nonneg(experiment_kp), "experiment_kp", "must be finite and >= 0");
    r.require(nonneg(experiment_kd), "experiment_kd", "must be finite and >= 0");
    r.require(nonneg(lift.height) && pos(lift.rise_time) && nonneg(lift.hold_time) &&
                  pos(lift.lower_time) && pos(lift.landing_speed) && is_finite(lift.touch_height) &&
                  is_finite(lift.floor_height) && !(lift.touch_height < lift.floor_height),
              "lift", "heights finite (touch >= floor), times > 0 (hold >= 0), speed > 0");
    r.require(is_finite(hip_extension.amplitude) && pos(hip_extension.up_time) &&
                  nonneg(hip_extension.hold_time) && pos(hip_extension.down_time),
              "hip_extension", "amplitude finite, times > 0 (hold >= 0)");
    r.require(nonneg(swing_width_gain), "swing_width_gain", "must be finite and >= 0");
    r.require(nonneg(hip_kp), "hip_kp", "must be finite and >= 0");
    r.require(nonneg(hip_kd), "hip_kd", "must be finite and >= 0");
    r.require(nonneg(swing_ankle_kp), "swing_ankle_kp", "must be finite and >= 0");
    r.require(nonneg(swing_ankle_kd), "swing_ankle_kd", "must be finite and >= 0");
    r.require(nonneg(blend_time), "blend_time", "must be finite and >= 0");
    bool lim = true;
    for (int i = 0; i < 4; ++i) lim = lim && pos(torque_limit(i));
    r.require(lim, "torque_limit", "must be finite and > 0");
    r.require(nonneg(safe_kp), "safe_kp", "must be finite and >= 0");
    r.require(nonneg(safe_kd), "safe_kd", "must be finite and >= 0");
    r.require(pos(max_dt), "max_dt", "must be finite and > 0");
    r.require(pos(max_joint_angle), "max_joint_angle", "must be finite and > 0");
    return r;
  }

  /// The default load-aware split (see `split`).
  static LoadAwareSplit<Scalar> make_split() noexcept {
    return default_null_space<Scalar, LoadAwareSplit<Scalar>>();
  }

  static IntegralCopLawConfig<Scalar> make_law(Scalar kp, Scalar kd, Scalar kf, Scalar tau_limit,
                                               Scalar integral_limit) noexcept {
    IntegralCopLawConfig<Scalar> c;
    c.kp = kp;
    c.kd = kd;
    c.kf = kf;
    c.tau_limit = tau_limit;
    c.integral_limit = integral_limit;
    return c;
  }
};

/// One tick of measurements, in the units and signs of docs/conventions.md.
template <typename Scalar, int Points>
struct SteppingMeasurement {
  Eigen::Matrix<Scalar, 4, 1> theta = Eigen::Matrix<Scalar, 4, 1>::Zero();      ///< [rad] RA, RH, LH, LA
  Eigen::Matrix<Scalar, 4, 1> theta_dot = Eigen::Matrix<Scalar, 4, 1>::Zero();  ///< [rad/s]
  Eigen::Matrix<Scalar, Points, 1> forces = Eigen::Matrix<Scalar, Points, 1>::Zero();  ///< [N] vertical, geometry order (RO, RI, LI, LO)
  std::uint32_t valid_mask = 0xFFFFFFFFu;  ///< bit i clear: force point i is not to be used
  Scalar dt = Scalar(0.001);               ///< [s] since the previous update
  bool stale = false;  ///< the frame repeats an old one (lost packet): integrators freeze
};

/// What the controller returns every tick. Every number is finite.
template <typename Scalar>
struct SteppingCommand {
  Eigen::Matrix<Scalar, 4, 1> tau = Eigen::Matrix<Scalar, 4, 1>::Zero();  ///< [N m] RA, RH, LH, LA
  Phase phase = Phase::balance;
  Side support = Side::left;           ///< current or next support foot
  Transition transition = Transition::none;  ///< taken this tick
  int steps_completed = 0;
  Status status = Status::ok;          ///< the controller's own bits (input, limits, safe state)
  Status cop_status = Status::ok;      ///< CopEstimator
  Status sensor_status = Status::ok;   ///< SensorMonitor (sensor_fault, reconstructed, cop_held, sensor_lost)
  std::uint32_t failed_points = 0;     ///< bit i: contact point i failed validation or was masked
  Status law_status = Status::ok;      ///< the active balance law
  Status allocator_status = Status::ok;///< TorqueAllocator (double support)
  // Diagnostics
  Scalar cop = Scalar(0);        ///< [m] measured total CoP
  Scalar cop_ref = Scalar(0);    ///< [m] CoP reference P_d in double support (else the CoP)
  Scalar phi = Scalar(0);        ///< [rad] eq. (25)
  Scalar phi_dot = Scalar(0);    ///< [rad/s] eq. (28)
  Scalar tau_phi = Scalar(0);    ///< [N m] generalized force in double support (J^T tau otherwise)
  Eigen::Matrix<Scalar, 2, 1> foot_load = Eigen::Matrix<Scalar, 2, 1>::Zero();  ///< [N] right, left
  Scalar support_cop = Scalar(0);      ///< [m] support foot's CoP, inward positive (single support)
  Eigen::Matrix<Scalar, 2, 1> swing_target = Eigen::Matrix<Scalar, 2, 1>::Zero();    ///< [m] support frame
  Eigen::Matrix<Scalar, 2, 1> swing_position = Eigen::Matrix<Scalar, 2, 1>::Zero();  ///< [m] support frame
  Scalar time = Scalar(0);             ///< [s] since construction/reset (from `elapsed`)
  Duration elapsed{};                  ///< since construction/reset, exactly (integer ns)
};

/// The composed stepping controller over a policy bundle (stepping_policies.hpp): the
/// one-sole geometry `Policies::Foot` (both feet use it, TwoFeet layout), the phase machine's
/// guards and the allocator's generalized inverse and null-space policy.
template <typename Scalar, typename Policies = DefaultSteppingPolicies<Scalar>>
class LateralSteppingController {
  static_assert(SteppingPoliciesCheck<Policies, Scalar>::value, "poise: invalid stepping policy bundle");
  static_assert(SteppingPolicyMembersCheck<Policies, Scalar>::value, "poise: invalid stepping policy");

 public:
  template <typename S>
  using Foot = typename Policies::template Foot<S>;
  template <typename S>
  using Layout = TwoFeet<S, Policies::template Foot>;
  using Config = LateralSteppingConfig<Scalar, Policies>;
  using Geometry = Layout<Scalar>;
  using Estimator = CopEstimator<Scalar, Layout>;
  using Monitor = SensorMonitor<Scalar, Geometry::points>;
  static constexpr int points = Geometry::points;
  using Measurement = SteppingMeasurement<Scalar, points>;
  using Command = SteppingCommand<Scalar>;
  using Machine = PhaseMachine<Scalar, typename Policies::ShiftGuard, typename Policies::TouchdownGuard,
                               typename Policies::SafetyGuard>;
  using Allocator = TorqueAllocator<Scalar, typename Policies::Inverse, typename Policies::NullSpace>;
  using Vec2 = Eigen::Matrix<Scalar, 2, 1>;
  using Vec4 = Eigen::Matrix<Scalar, 4, 1>;

  /// Configure with a given two-foot sensor layout.
  LateralSteppingController(const Config& config, const Geometry& geometry)
      : config_(config), estimator_(geometry, config.cop) {
    configure();
  }
  /// Configure with both soles built from l_f when Foot<Scalar> is constructible from it
  /// (EdgePair), else default-constructed, at +-x_f of the model.
  explicit LateralSteppingController(const Config& config = Config())
      : LateralSteppingController(config, default_geometry(config)) {}

  const Config& config() const noexcept { return config_; }
  /// The validation of the configuration given at construction.
  const ValidationReport& validation() const noexcept { return validation_; }
  bool valid() const noexcept { return validation_.ok(); }

  /// Back to the initial balance (integrators zero, no steps).
  void reset() noexcept {
    machine_.reset();
    monitor_.reset();
    have_check_ = false;
    ds_law_.reset();
    ss_law_.reset();
    time_ = Duration();
    have_last_ = false;
    last_tau_.setZero();
    blend_offset_.setZero();
    blending_ = false;
    landed_ = false;
    ds_started_ = false;
    snapshot_valid_ = false;
    entry_pending_ = false;
  }

  /// One control tick: noexcept, allocation-free, fixed-size.
  Command update(const Measurement& m) noexcept {
    Command cmd;
    if (!validation_.ok()) {
      cmd.status = Status::invalid_config | Status::safe_state;
      cmd.phase = Phase::safe;
      return cmd;
    }
    // ---- input validation --------------------------------------------------------------
    Status st = Status::ok;
    bool input_ok = all_finite(m.theta) && all_finite(m.theta_dot);
    for (int i = 0; input_ok && i < 4; ++i) {
      const Scalar a = m.theta(i) < Scalar(0) ? Scalar(-m.theta(i)) : m.theta(i);
      if (config_.max_joint_angle < a) input_ok = false;
    }
    if (!input_ok) st |= Status::non_finite_input;
    const bool dt_ok = is_finite(m.dt) && m.dt > Scalar(0) && !(config_.max_dt < m.dt);
    if (!dt_ok) st |= Status::invalid_dt;
    if (m.stale) st |= Status::stale_input;
    const Scalar dt = dt_ok ? m.dt : Scalar(0);
    const Duration step = dt_ok ? Duration::from_seconds(m.dt) : Duration();
    time_ += step;  // exact: integer nanoseconds (core/duration.hpp)

    // Per-sensor validation; a stale frame repeats the previous verdict (no new history).
    if (!m.stale || !have_check_) {
      check_ = monitor_.update(m.forces, m.valid_mask, dt);
      have_check_ = true;
    }
    cmd.sensor_status = check_.status;
    cmd.failed_points = check_.failed_mask;
    const bool sensors_ok = !has(check_.status, Status::sensor_lost);
    if (!sensors_ok) st |= Status::sensor_lost;
    const CopEstimate<Scalar, points, 2> est = estimator_.update(check_.forces, check_.valid_mask);
    cmd.cop_status = est.status;
    cmd.cop = est.cop;
    cmd.foot_load = est.foot_force;
    const bool cop_ok = est.loaded && !has(est.status, Status::invalid_config) && sensors_ok;

    const Scalar phi = input_ok ? ClosedChain<Scalar>::phi(m.theta) : last_phi_;           // Eq. (25)
    const Scalar phi_dot = input_ok ? ClosedChain<Scalar>::phi_rate(m.theta_dot) : Scalar(0);  // Eq. (28)
    cmd.phi = phi;
    cmd.phi_dot = phi_dot;

    // ---- phase machine -------------------------------------------------------------------
    const Phase before = machine_.phase();
    GuardInput<Scalar> gi;
    gi.cop = est.cop;
    gi.cop_valid = cop_ok;
    gi.swing_load = swing_load(est, foot_index(other(machine_.support())));
    gi.total_load = est.total_force;
    gi.input_valid = input_ok && dt_ok && sensors_ok;  // sensor_lost latches safe like bad input
    gi.phi = phi;
    const Transition tr = machine_.update(gi, step);
    // Keep the last sample before contact: on the first tick of a touchdown run, the
    // previous tick's values are the pre-contact sample (the torques at detection, after the
    // landing transient, made the new foot unload in Box2D).
    if (machine_.first_contact()) {
      snapshot_tau_ = prev_tau_;
      snapshot_cop_ = prev_cop_;
      snapshot_valid_ = have_last_;
    }
    cmd.transition = tr;
    cmd.phase = machine_.phase();
    cmd.support = machine_.support();
    cmd.steps_completed = machine_.steps_completed();

    if (!(input_ok && dt_ok)) {
      // Hold the last valid torques (finite); the safety guard latches safe if it persists.
      // A phase entered on a bad tick (start, hold elapsed, safe) runs its entry action on
      // the next good one (the safe state captures its posture then).
      if (tr != Transition::none && !entry_pending_) {
        entry_pending_ = true;
        pending_before_ = before;
      }
      cmd.tau = last_tau_;
      cmd.status = st | (cmd.phase == Phase::safe ? Status::safe_state : Status::ok);
      cmd.elapsed = time_;
      cmd.time = time_.seconds<Scalar>();
      return cmd;
    }
    last_phi_ = phi;

    // ---- entry actions -------------------------------------------------------------------
    const bool pending = entry_pending_ && tr == Transition::none;
    if (tr != Transition::none || !ds_started_ || entry_pending_)
      on_enter(pending ? pending_before_ : before, m, est, phi);
    entry_pending_ = false;

    // ---- control of the current phase ----------------------------------------------------
    Vec4 tau = Vec4::Zero();
    const bool integrate = cop_ok && !m.stale;
    const Phase ph = machine_.phase();
    if (is_double_support(ph)) {
      tau = double_support(m, est, phi, phi_dot, integrate, cmd);
    } else if (is_single_support(ph)) {
      tau = single_support(m, est, integrate, cmd);
    } else {  // safe
      tau = config_.safe_kp * (safe_posture_ - m.theta) - config_.safe_kd * m.theta_dot;
      st |= Status::safe_state;
      cmd.cop_ref = est.cop;
    }
    // Huge finite rates times the gains can overflow the phase torque: limit it before it
    // reaches tau_phi and the blend offset (internal state), not only after the blend.
    for (int i = 0; i < 4; ++i) {
      tau(i) = clamp_abs(tau(i), Scalar(config_.torque_limit(i)));
      if (!is_finite(tau(i))) {
        tau(i) = Scalar(0);
        st |= Status::non_finite_input;
      }
    }
    if (!is_double_support(ph)) cmd.tau_phi = jacobian_of(m.theta).dot(tau);

    // ---- bumpless blend and limits ------------------------------------------------------
    if ((tr != Transition::none || pending) && have_last_) {
      blend_offset_ = last_tau_ - tau;  // this tick's torque equals the last one
      blend_start_ = time_;
      blending_ = true;
    }
    if (blending_) {
      // The offset fades linearly from 1 at the switch to 0 after blend_time.
      const Duration since = time_ - blend_start_;
      if (since < blend_duration_) {
        tau += blend_offset_ * (Scalar(1) - since.seconds<Scalar>() / config_.blend_time);
      } else {
        blending_ = false;
      }
    }
    for (int i = 0; i < 4; ++i) {
      const Scalar lim = config_.torque_limit(i);
      if (!(tau(i) < lim) || !(Scalar(-lim) < tau(i))) {  // at or beyond the limit
        tau(i) = clamp_abs(tau(i), lim);
        st |= Status::torque_saturated;
      }
      if (!is_finite(tau(i))) {
        tau(i) = Scalar(0);
        st |= Status::non_finite_input;
      }
    }
    prev_tau_ = last_tau_;
    prev_cop_ = last_cop_;
    last_tau_ = tau;
    last_cop_ = est.cop;
    have_last_ = true;
    cmd.tau = tau;
    cmd.status = st;
    cmd.elapsed = time_;
    cmd.time = time_.seconds<Scalar>();
    return cmd;
  }

  const Machine& phase_machine() const noexcept { return machine_; }
  const Estimator& estimator() const noexcept { return estimator_; }
  const Monitor& sensor_monitor() const noexcept { return monitor_; }
  const IntegralCopLaw<Scalar>& double_support_law() const noexcept { return ds_law_; }
  const IntegralCopLaw<Scalar>& single_support_law() const noexcept { return ss_law_; }
  const StaticMap<Scalar>& static_map() const noexcept { return static_map_; }

  /// True when every internal state value (time, integrators, references, held torques,
  /// blend, swing state) is finite: the invariant docs/robustness.md promises for any input.
  bool internal_state_finite() const noexcept {
    const Scalar values[] = {ramp_.start, ramp_.target, ramp_.duration,
                             last_cop_, prev_cop_, last_phi_, snapshot_cop_,
                             swing_integral_, ds_law_.integral_torque(),
                             ds_law_.last_torque(), ss_law_.integral_torque(), ss_law_.last_torque()};
    for (const Scalar& v : values)
      if (!is_finite(v)) return false;
    if (!is_finite(monitor_.weight())) return false;
    return all_finite(last_tau_) && all_finite(prev_tau_) && all_finite(snapshot_tau_) &&
           all_finite(blend_offset_) && all_finite(swing_start_) && all_finite(safe_posture_) &&
           is_finite(ss_q0_.support_ankle) && is_finite(ss_q0_.support_hip) &&
           is_finite(ss_q0_.swing_hip) && is_finite(ss_q0_.swing_ankle);
  }

 private:
  static Geometry default_geometry(const Config& c) {
    return make_geometry(c, std::is_constructible<Foot<Scalar>, Scalar>());
  }
  static Geometry make_geometry(const Config& c, std::true_type) {
    return Geometry(c.model.half_stance, Foot<Scalar>(c.model.half_foot_width));
  }
  static Geometry make_geometry(const Config& c, std::false_type) {
    return Geometry(c.model.half_stance, Foot<Scalar>());
  }

  void configure() {
    validation_ = config_.validate();
    validation_.merge(estimator_.validate());
    monitor_.set_config(config_.sensors);
    chain_ = ClosedChain<Scalar>(config_.model);
    kin_ = SingleSupportKinematics<Scalar>(config_.model);
    typename Allocator::Config ac;
    ac.model = config_.model;
    ac.torque_limit = config_.torque_limit;
    ac.gravity = config_.gravity;
    allocator_ = Allocator(ac, config_.inverse, config_.split);
    validation_.merge(allocator_.validate());
    ds_law_.set_config(config_.double_support_law);
    ss_law_.set_config(config_.single_support_law);
    machine_.set_config(config_.phase);
    blend_duration_ = Duration::threshold(config_.blend_time);
    landing_active_ = Duration::threshold(config_.landing_active_time);
    landing_end_ = landing_active_ + Duration::threshold(config_.landing_fade_time);
    if (config_.feedforward && validation_.ok() && !static_map_.build(chain_, config_.gravity))
      validation_.add("feedforward", "the static map could not be built for this model");
    reset();
  }

  Vec4 jacobian_of(const Vec4& theta) const noexcept { return chain_.jacobian(theta).j; }

  /// The swing foot's load for the touchdown guard, from its points that passed the sensor
  /// checks only: a rebuilt or held value (e.g. a biased cell stuck while the foot is in the
  /// air) must not fake a contact. If every point of that foot failed, the foot's total.
  Scalar swing_load(const CopEstimate<Scalar, points, 2>& est, int foot) const noexcept {
    Scalar good = Scalar(0);
    bool any = false;
    for (int i = 0; i < points; ++i) {
      if (Geometry::foot_of(i) != foot || ((check_.failed_mask >> i) & 1u)) continue;
      good += est.accepted(i);
      any = true;
    }
    return any ? good : est.foot_force(foot);
  }

  /// phi_d and the feedforward torque for a CoP reference.
  void reference_terms(const Scalar& p_ref, Scalar& phi_d, Scalar& tau_ff) const noexcept {
    if (config_.feedforward && static_map_.valid()) {
      phi_d = static_map_.phi(p_ref);
      tau_ff = static_map_.gravity(p_ref);
    } else {
      phi_d = Scalar(0);
      tau_ff = Scalar(0);
    }
  }

  void on_enter(Phase before, const Measurement& m, const CopEstimate<Scalar, points, 2>& est,
                const Scalar& phi) noexcept {
    const Phase ph = machine_.phase();
    const Scalar x_f = config_.model.half_stance;
    if (!ds_started_) {  // very first tick: balance from the measured CoP to the midpoint
      ds_started_ = true;
      ramp_ = SmoothRamp<Scalar>{est.loaded ? est.cop : Scalar(0), Scalar(0), config_.balance_time};
      phase_t0_ = time_;
      Scalar phi_d, ff;
      reference_terms(ramp_.start, phi_d, ff);
      ds_law_.initialize_bumpless(Scalar(0) - ff, phi, Scalar(0), phi_d);
      // The machine may leave the balance on this very tick (start_time <= dt, or safe):
      // then that phase's entry action follows.
      if (ph == Phase::balance) return;
    }
    phase_t0_ = time_;
    if (ph == Phase::shift_to_left || ph == Phase::shift_to_right) {
      const Scalar side = side_sign<Scalar>(machine_.support());
      const Scalar start = before == Phase::touchdown_hold || before == Phase::balance
                               ? ramp_.value(ramp_.duration) : est.cop;
      ramp_ = SmoothRamp<Scalar>{start, side * (x_f - config_.shift_target_inset), config_.shift_time};
    } else if (ph == Phase::balance) {
      ramp_ = SmoothRamp<Scalar>{ramp_.value(ramp_.duration), Scalar(0), config_.balance_time};
    } else if (ph == Phase::touchdown_hold) {
      // Start double support from the last sample before contact: the CoP then as the held
      // reference, and the integrator from the phi-torque of the torques then (no rate term).
      const Vec4 tau0 = snapshot_valid_ ? snapshot_tau_ : last_tau_;
      // The sample can be a glitch (a contact point dropping out for one tick reads as the
      // sole's edge); the CoM at touchdown is over the support foot, so the held reference is
      // kept between the ankles.
      const Scalar p_raw = snapshot_valid_ ? snapshot_cop_ : est.cop;
      const Scalar p0 = clamp_abs(p_raw, Scalar(x_f - config_.shift_target_inset));
      ramp_ = SmoothRamp<Scalar>{p0, p0, config_.shift_time};
      Scalar phi_d, ff;
      reference_terms(p0, phi_d, ff);
      const Scalar tau_phi0 = jacobian_of(m.theta).dot(tau0);  // Eq. (37): tau_phi = J^T tau
      ds_law_.initialize_bumpless(tau_phi0 - ff, phi, Scalar(0), phi_d);
      landed_ = true;
      touchdown_at_ = time_;
      landing_side_ = other(machine_.support());  // support() flips only after the hold
    } else if (is_single_support(ph)) {
      const bool left = machine_.support() == Side::left;
      const SupportJoints<Scalar> q = to_support(m.theta, left);
      ss_q0_ = q;
      const SingleSupportPose<Scalar> pose = kin_.pose(q);
      swing_start_ = pose.swing_ankle;
      swing_integral_ = Scalar(0);
      // Bumpless: the ankle law starts from the torque the support ankle had.
      const Scalar tau_a = last_tau_(left ? left_ankle : right_ankle);
      const SupportJoints<Scalar> qd = to_support(m.theta_dot, left);
      ss_law_.initialize_bumpless(tau_a, q.support_ankle, qd.support_ankle, q.support_ankle);
      snapshot_valid_ = false;
    } else if (ph == Phase::safe) {
      safe_posture_ = m.theta;
    }
  }

  Vec4 double_support(const Measurement& m, const CopEstimate<Scalar, points, 2>& est,
                      const Scalar& phi, const Scalar& phi_dot, bool integrate, Command& cmd) noexcept {
    const Scalar t = (time_ - phase_t0_).template seconds<Scalar>();
    const Scalar p_ref = ramp_.value(t);
    Scalar phi_d, ff;
    reference_terms(p_ref, phi_d, ff);
    typename IntegralCopLaw<Scalar>::Input li;
    li.q = phi;
    // Damping acts on the rate relative to the reference's own lean rate (feedforward only).
    const Scalar phi_d_rate = config_.feedforward && static_map_.valid()
                                  ? Scalar(static_map_.phi_slope(p_ref) * ramp_.rate(t)) : Scalar(0);
    li.qdot = phi_dot - phi_d_rate;
    li.q_d = phi_d;
    li.error = cop_error(p_ref, est.cop);  // Eq. (26): integral of P_d - P_CoP
    li.dt = m.dt;
    li.integrate = integrate;
    const auto lo = ds_law_.update(li);
    const Scalar tau_phi = lo.tau + ff;  // Eq. (26) plus the optional level-ground feedforward
    cmd.law_status = lo.status;
    cmd.cop_ref = p_ref;
    cmd.tau_phi = tau_phi;
    typename Allocator::Input ai;
    ai.theta = m.theta;
    ai.tau_phi = tau_phi;
    ai.foot_load = est.foot_force;
    const auto out = allocator_.update(ai);  // Eq. (38)
    cmd.allocator_status = out.status;
    Vec4 tau = out.tau;
    // Protect the newly landed foot right after touchdown (full weight for
    // landing_active_time, then faded out linearly over landing_fade_time).
    const Duration since_touchdown = time_ - touchdown_at_;
    if (landed_ && since_touchdown < landing_end_) {
      Scalar w = Scalar(1);
      if (since_touchdown > landing_active_)
        w = Scalar(1) - (since_touchdown - landing_active_).template seconds<Scalar>() /
                            (config_.landing_fade_time > Scalar(0) ? config_.landing_fade_time : Scalar(1));
      Vec4 prot;
      if (landing_split(m.theta, out.jacobian, tau_phi, est, prot)) tau = w * prot + (Scalar(1) - w) * tau;
    }
    return tau;
  }

  /// Landing protection (needed on slopes in Box2D): each foot's CoP at its ankle, except that
  /// if the newly landed foot would carry less than landing_min_load, the old support foot's
  /// CoP moves outward (up to landing_cop_fraction l_f) until it does; the ankle torques
  /// follow from those loads; the hips supply the rest of tau_phi (J^T tau = tau_phi) with
  /// their remaining freedom keeping each foot's sideways force proportional to its load.
  bool landing_split(const Vec4& theta, const Vec4& j, const Scalar& tau_phi,
                     const CopEstimate<Scalar, points, 2>& est, Vec4& tau) const noexcept {
    const int n = foot_index(landing_side_);  // new foot
    const int o = 1 - n;                      // old support foot
    const Scalar total = est.total_force;
    if (!(total > config_.landing_min_load * Scalar(2))) return false;
    const Scalar x_f = config_.model.half_stance;
    const Scalar l_f = config_.model.half_foot_width;
    const Scalar xo = o == 0 ? Scalar(-x_f) : x_f;  // ankle coordinates
    const Scalar xn = n == 0 ? Scalar(-x_f) : x_f;
    // Loads with both foot CoPs at their ankles: V_n = total (P - x_o) / (x_n - x_o).
    const Scalar p = est.cop;
    Scalar vn = total * (p - xo) / (xn - xo);
    Scalar c_o = Scalar(0);  // old foot's CoP offset from its ankle, +x
    if (vn < config_.landing_min_load) {
      vn = config_.landing_min_load;
      const Scalar vo = total - vn;
      // Moment balance: vo (xo + c_o) + vn xn = total p.
      c_o = (total * p - vn * xn) / vo - xo;
      const Scalar cmax = config_.landing_cop_fraction * l_f;
      c_o = clamp_abs(c_o, cmax);
    }
    const Scalar vo = total - vn;
    // Ankle torques from the foot CoPs (massless foot): c_R = -tau_RA / V_R, c_L = tau_LA / V_L.
    Vec4 t = Vec4::Zero();
    if (o == 0) t(right_ankle) = -c_o * vo; else t(left_ankle) = c_o * vo;
    // Hips (j: the allocator's Jacobian of this tick): J_RH tau_RH + J_LH tau_LH = tau_phi - J_A . tau_A, and H_R / V_R = H_L / V_L.
    Eigen::Matrix<Scalar, 2, 1> load;
    load(o) = vo;
    load(n) = vn;
    const SidewaysForceMap<Scalar> fm = allocator_.force_model().map(theta, load);
    const Scalar rhs1 = tau_phi - j(right_ankle) * t(right_ankle) - j(left_ankle) * t(left_ankle);
    // H_k = g_k . tau + off_k; condition V_L H_R - V_R H_L = 0.
    const Scalar vr = load(0), vl = load(1);
    Eigen::Matrix<Scalar, 2, 2> a;
    Eigen::Matrix<Scalar, 2, 1> b;
    a(0, 0) = j(right_hip);
    a(0, 1) = j(left_hip);
    a(1, 0) = vl * fm.gain(0, right_hip) - vr * fm.gain(1, right_hip);
    a(1, 1) = vl * fm.gain(0, left_hip) - vr * fm.gain(1, left_hip);
    b(0) = rhs1;
    b(1) = -(vl * (fm.gain(0, right_ankle) * t(right_ankle) + fm.gain(0, left_ankle) * t(left_ankle) + fm.offset(0)) -
             vr * (fm.gain(1, right_ankle) * t(right_ankle) + fm.gain(1, left_ankle) * t(left_ankle) + fm.offset(1)));
    const Scalar det = a(0, 0) * a(1, 1) - a(0, 1) * a(1, 0);
    const Scalar scale = a.cwiseAbs().sum();
    if (!(scale > Scalar(0))) return false;
    const Scalar rel = (det < Scalar(0) ? Scalar(-det) : det) / (scale * scale);
    if (!(rel > Scalar(1e-9))) return false;
    t(right_hip) = (b(0) * a(1, 1) - a(0, 1) * b(1)) / det;
    t(left_hip) = (a(0, 0) * b(1) - a(1, 0) * b(0)) / det;
    if (!all_finite(t)) return false;
    tau = t;
    return true;
  }

  Vec4 single_support(const Measurement& m, const CopEstimate<Scalar, points, 2>& est,
                      bool integrate, Command& cmd) noexcept {
    const bool left = machine_.support() == Side::left;
    const int sf = left ? 1 : 0;
    const Scalar t = (time_ - phase_t0_).template seconds<Scalar>();
    const SupportJoints<Scalar> q = to_support(m.theta, left);
    const SupportJoints<Scalar> qd = to_support(m.theta_dot, left);
    const SingleSupportPose<Scalar> pose = kin_.pose(q);
    SupportJoints<Scalar> tq;
    // Support ankle.
    const Scalar load = est.foot_force(sf);
    const Scalar ankle_cap = config_.ankle_load_fraction * config_.model.half_foot_width *
                             (load > Scalar(0) ? load : Scalar(0));
    const Scalar p_in = left ? Scalar(-est.foot_cop_local(1)) : est.foot_cop_local(0);  // inward
    cmd.support_cop = p_in;
    cmd.cop_ref = est.cop;
    if (config_.single_support_mode == SingleSupportMode::cop) {
      typename IntegralCopLaw<Scalar>::Input li;
      li.q = q.support_ankle;
      li.qdot = qd.support_ankle;
      li.q_d = ss_q0_.support_ankle;
      li.error = cop_error(config_.support_cop_target, p_in);  // Eq. (17): integral of p_d - p
      li.dt = m.dt;
      li.integrate = integrate && est.foot_loaded[static_cast<std::size_t>(sf)];
      li.tau_limit = ankle_cap;
      const auto lo = ss_law_.update(li);
      cmd.law_status = lo.status;
      tq.support_ankle = lo.tau;
    } else {
      const Scalar target = ss_q0_.support_ankle + config_.experiment_ankle.value(t);
      tq.support_ankle = clamp_abs(Scalar(config_.experiment_kp * (target - q.support_ankle) -
                                          config_.experiment_kd * qd.support_ankle),
                                   ankle_cap);
    }
    // Hips.
    Scalar hs_ref = q.support_hip, hw_ref = q.swing_hip;
    Vec2 target = pose.swing_ankle;
    if (config_.swing_mode == SwingMode::task_space) {
      const Scalar nominal = Scalar(2) * config_.model.half_stance;
      const Scalar blend = cosine_blend(Scalar(t / config_.lift.rise_time));
      target(0) = swing_start_(0) + (nominal - swing_start_(0)) * blend + swing_integral_;
      target(1) = swing_start_(1) + config_.lift.value(t);
      swing_integral_ += config_.swing_width_gain * (nominal - pose.swing_ankle(0)) * m.dt;
      const Scalar lim = config_.model.half_foot_width;
      swing_integral_ = clamp_abs(swing_integral_, lim);
      kin_.swing_ik(q.support_ankle, target, hs_ref, hw_ref);
    } else {
      Scalar ext = config_.hip_extension.value(t);
      const Scalar t_end = config_.hip_extension.total_time();
      if (t > t_end) {
        ext = -config_.lift.landing_speed / (Scalar(2) * config_.model.half_hip_width) * (t - t_end);
        if (ext < Scalar(-0.1)) ext = Scalar(-0.1);
      }
      hs_ref = ss_q0_.support_hip + ext;
      hw_ref = ss_q0_.swing_hip - ext;  // keeps the swing leg's tilt: legs stay parallel
    }
    cmd.swing_target = target;
    cmd.swing_position = pose.swing_ankle;
    tq.support_hip = config_.hip_kp * (hs_ref - q.support_hip) - config_.hip_kd * qd.support_hip;
    tq.swing_hip = config_.hip_kp * (hw_ref - q.swing_hip) - config_.hip_kd * qd.swing_hip;
    if (config_.hip_gravity_compensation) {
      Scalar gs, gw;
      kin_.gravity_torques(q, config_.gravity, gs, gw);
      tq.support_hip += gs;
      tq.swing_hip += gw;
    }
    // Swing ankle: keep the sole parallel to the ground (psi - a_w -> 0).
    const Scalar psi_dot = qd.swing_hip - qd.support_ankle + qd.support_hip;
    tq.swing_ankle = config_.swing_ankle_kp * pose.swing_sole_tilt +
                     config_.swing_ankle_kd * (psi_dot - qd.swing_ankle);
    return from_support(tq, left);
  }

  Config config_;
  ValidationReport validation_;
  Estimator estimator_;
  Monitor monitor_;
  typename Monitor::Check check_{};
  bool have_check_ = false;
  ClosedChain<Scalar> chain_;
  SingleSupportKinematics<Scalar> kin_;
  Allocator allocator_;
  IntegralCopLaw<Scalar> ds_law_;
  IntegralCopLaw<Scalar> ss_law_;
  Machine machine_;
  StaticMap<Scalar> static_map_;

  Duration time_{};      ///< since reset, exact
  Duration phase_t0_{};  ///< time_ when the current phase's control began
  SmoothRamp<Scalar> ramp_{};
  bool ds_started_ = false;
  bool have_last_ = false;
  Vec4 last_tau_ = Vec4::Zero();
  Vec4 prev_tau_ = Vec4::Zero();
  Scalar last_cop_ = Scalar(0);
  Scalar prev_cop_ = Scalar(0);
  Scalar last_phi_ = Scalar(0);
  Vec4 snapshot_tau_ = Vec4::Zero();
  Scalar snapshot_cop_ = Scalar(0);
  bool snapshot_valid_ = false;
  Vec4 blend_offset_ = Vec4::Zero();
  bool blending_ = false;       ///< a switch's torque offset is fading out
  Duration blend_start_{};      ///< time_ of that switch
  Duration blend_duration_{};   ///< config_.blend_time as a threshold
  bool landed_ = false;         ///< a touchdown happened (landing protection may be active)
  Duration touchdown_at_{};     ///< time_ of the last touchdown
  Duration landing_active_{};   ///< config_.landing_active_time as a threshold
  Duration landing_end_{};      ///< active + fade time
  Side landing_side_ = Side::left;
  SupportJoints<Scalar> ss_q0_{};
  Vec2 swing_start_ = Vec2::Zero();
  Scalar swing_integral_ = Scalar(0);
  Vec4 safe_posture_ = Vec4::Zero();
  bool entry_pending_ = false;  ///< a phase entered on a bad tick: entry action not run yet
  Phase pending_before_ = Phase::balance;  ///< the phase before that transition
};

}  // namespace poise
