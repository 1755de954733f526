// SPDX-License-Identifier: MIT
#pragma once

/// @file lateral_stepping_controller.hpp
/// The complete in-place lateral stepping controller (Sections III-V): an immutable model
/// (stepping_model.hpp) and the mutable state of a run, advanced by `update` once every
/// control period in four stages (docs/architecture.md has the picture):
///
/// ```
/// Measurement{theta, theta_dot, corner forces, dt}
///  1 sense   SensorMonitor -> CopEstimator: total CoP, each foot's load  eqs. (16), (18), (19)
///            ClosedChain: phi, phi_dot                                    eqs. (25), (28)
///  2 phase   PhaseMachine (guards of the bundle); on a switch, the new phase's `enter`
///            (SteppingPhaseState: one state type per phase behaviour)     Sec. IV.B, IV.D
///  3 torque  double support: P_d(t) -> law (26) on phi -> TorqueAllocator eqs. (25)-(39)
///            (null-space policy, blended with the landing protection after a touchdown)
///            single support: law (17) on the support ankle, hips PD + gravity compensation
///            safe: the swing foot put down (if entered in single support), then
///            law (26) toward the midpoint (or a joint hold)
///  4 limit   bumpless blend of a switch, then the one per-joint torque clamp
///  -> Command{tau, phase, status, diagnostics}
/// ```
///
/// What the controller needs to know of the robot: the kinematic lengths L, l_B, l_f, x_f
/// (phi, J, swing-foot kinematics) and, only for the optional parts, the masses M, m, m_f
/// and the leg CoM l: the hips' gravity compensation in single support (the paper's
/// "nonlinear compensation"), the sideways-force estimate of the load-aware split, and the
/// level-ground feedforward of law (26). It never needs inertias, the slope, or the CoM.

#include <poise/contact/double_support.hpp>
#include <poise/control/integral_cop_law.hpp>
#include <poise/control/landing_protection.hpp>
#include <poise/control/phase_machine.hpp>
#include <poise/control/references.hpp>
#include <poise/control/stepping_model.hpp>
#include <poise/control/stepping_phases.hpp>
#include <poise/control/stepping_policies.hpp>
#include <poise/control/stepping_settings.hpp>
#include <poise/core/duration.hpp>
#include <poise/core/scalar.hpp>
#include <poise/core/status.hpp>
#include <poise/estimation/contact_sensing.hpp>
#include <poise/estimation/cop_estimator.hpp>
#include <poise/estimation/load_cell_offsets.hpp>
#include <poise/estimation/sensor_monitor.hpp>
#include <poise/model/closed_chain.hpp>
#include <poise/model/single_support.hpp>

#include <Eigen/Core>

#include <cstdint>
#include <variant>

namespace poise {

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
  /// sensing.model on (else 0): the model's CoP [m] (its corrected forces, before the low-pass),
  /// its standard deviation [m], and whether the estimate is settled (no change under test,
  /// every offset known within its settle_std)
  Scalar cop_model = Scalar(0);
  Scalar cop_std = Scalar(0);
  bool sensing_settled = false;
  Scalar cop_ref = Scalar(0);    ///< [m] CoP reference P_d in double support (else the CoP)
  Scalar phi = Scalar(0);        ///< [rad] eq. (25)
  Scalar phi_dot = Scalar(0);    ///< [rad/s] eq. (28)
  Scalar tau_phi = Scalar(0);    ///< [N m] generalized force of law (26) in double support, else 0
  Eigen::Matrix<Scalar, 2, 1> foot_load = Eigen::Matrix<Scalar, 2, 1>::Zero();  ///< [N] right, left
  Scalar support_cop = Scalar(0);      ///< [m] support foot's CoP, inward positive (single support, else 0)
  Eigen::Matrix<Scalar, 2, 1> swing_target = Eigen::Matrix<Scalar, 2, 1>::Zero();    ///< [m] support frame (single support)
  Eigen::Matrix<Scalar, 2, 1> swing_position = Eigen::Matrix<Scalar, 2, 1>::Zero();  ///< [m] support frame (single support)
  Scalar time = Scalar(0);             ///< [s] since construction/reset (from `elapsed`)
  Duration elapsed{};                  ///< since construction/reset, exactly (integer ns)
};

/// The composed stepping controller over a policy bundle (stepping_policies.hpp): the
/// one-sole geometry `Policies::Foot` (both feet use it, TwoFeet layout), the phase machine's
/// guards and the allocator's generalized inverse and null-space policy.
template <typename Scalar, typename Policies = DefaultSteppingPolicies<Scalar>>
class LateralSteppingController {
 public:
  using Model = SteppingModel<Scalar, Policies>;
  template <typename S>
  using Foot = typename Model::template Foot<S>;
  template <typename S>
  using Layout = typename Model::template Layout<S>;
  using Config = LateralSteppingConfig<Scalar, Policies>;
  using Geometry = typename Model::Geometry;
  using Estimator = typename Model::Estimator;
  using Allocator = typename Model::Allocator;
  static constexpr int points = Model::points;
  using Monitor = SensorMonitor<Scalar, points>;
  using Offsets = LoadCellOffsets<Scalar, points>;
  using Sensing = ContactSensing<Scalar, Layout>;
  using SensingEstimate = typename Sensing::Estimate;
  using Forces = Eigen::Matrix<Scalar, points, 1>;
  using Measurement = SteppingMeasurement<Scalar, points>;
  using Command = SteppingCommand<Scalar>;
  using Machine = PhaseMachine<Scalar, typename Policies::ShiftGuard, typename Policies::TouchdownGuard,
                               typename Policies::SafetyGuard>;
  using PhaseState = SteppingPhaseState<Scalar>;
  using Vec2 = Eigen::Matrix<Scalar, 2, 1>;
  using Vec4 = Eigen::Matrix<Scalar, 4, 1>;

  /// Configure with a given two-foot sensor layout.
  LateralSteppingController(const Config& config, const Geometry& geometry) : model_(config, geometry) {
    configure();
  }
  /// Configure with both soles built from l_f when Foot<Scalar> is constructible from it
  /// (EdgePair), else default-constructed, at +-x_f of the robot.
  explicit LateralSteppingController(const Config& config = Config()) : model_(config) { configure(); }

  /// The immutable model (settings, validation, kinematics, allocator, static map).
  const Model& model() const noexcept { return model_; }
  const Config& config() const noexcept { return model_.config(); }
  /// The validation of the configuration given at construction.
  const ValidationReport& validation() const noexcept { return model_.validation(); }
  bool valid() const noexcept { return model_.valid(); }

  /// Start-up tare (load_cell_offsets.hpp): call every tick for a while (say 0.2 s) with
  /// the raw readings while the robot is held in the air, before the first update(); the
  /// mean becomes each cell's offset. Kept by reset().
  void tare(const Forces& raw) noexcept {
    offsets_.tare(raw);
    sensing_.tare(raw);
  }
  /// The load-cell offsets estimated so far [N] (subtracted from every reading).
  const Offsets& load_cell_offsets() const noexcept { return offsets_; }
  /// The model-based contact sensing (sensing.model) and its last estimate.
  const Sensing& contact_sensing() const noexcept { return sensing_; }
  const SensingEstimate& sensing_estimate() const noexcept { return sensing_est_; }

  /// Back to the initial balance (integrators zero, no steps; the tare is kept).
  void reset() noexcept {
    machine_.reset();
    monitor_.reset();
    offsets_.reset();
    sensing_.reset();
    sensing_est_ = SensingEstimate();
    applied_ = sensing_.state().template head<points>();  // the tare, if any
    model_wait_ = 0;
    filtered_.setZero();
    unfiltered_.setZero();
    have_filter_ = false;
    have_check_ = false;
    ds_law_.reset();
    ss_law_.reset();
    time_ = Duration();
    state_ = StartupState{};
    state_phase_ = Phase::balance;
    have_last_ = false;
    last_tau_.setZero();
    prev_tau_.setZero();
    prev2_tau_.setZero();
    tau_ticks_ = 0;
    fault_set_ = 0;
    fault_changed_at_ = Duration();
    last_cop_ = prev_cop_ = last_phi_ = Scalar(0);
    blend_offset_.setZero();
    blending_ = false;
    restart_blend_ = false;
    lift_off_wait_ = 0;
    offset_wait_ = offset_wait_followed_ = 0;
    zero_mask_ = dead_mask_ = loaded_mask_ = suspect_mask_ = 0;
    before_zero_.setZero();
    for (int& n : dead_ticks_) n = 0;
  }

  /// One control tick: noexcept, allocation-free, fixed-size.
  Command update(const Measurement& m) noexcept {
    Command cmd;
    update(m, cmd);
    return cmd;
  }

  /// The same into caller-owned storage (no copy of the command).
  void update(const Measurement& m, Command& cmd) noexcept {
    if (!model_.valid()) {
      cmd = Command();
      cmd.status = Status::invalid_config | Status::safe_state;
      cmd.phase = Phase::safe;
      return;
    }
    Status st = sense(m, cmd);                        // 1
    advance_phase(cmd);                               // 2
    if (!control_ok_) return hold_last(st, cmd);
    const bool entered = enter_phase(m);              // 2 (entry action of a new phase)
    Vec4 tau;
    st |= phase_torque(m, cmd, tau);                  // 3
    blend_and_limit(entered, tau, st, cmd);           // 4
  }

  const Machine& phase_machine() const noexcept { return machine_; }
  const Estimator& estimator() const noexcept { return model_.estimator(); }
  const Monitor& sensor_monitor() const noexcept { return monitor_; }
  const IntegralCopLaw<Scalar>& double_support_law() const noexcept { return ds_law_; }
  const IntegralCopLaw<Scalar>& single_support_law() const noexcept { return ss_law_; }
  const StaticMap<Scalar>& static_map() const noexcept { return model_.static_map(); }
  /// The current phase behaviour's state.
  const PhaseState& phase_state() const noexcept { return state_; }

  /// True when every internal state value (time, integrators, references, held torques,
  /// blend, phase state) is finite: the invariant docs/robustness.md promises for any input.
  bool internal_state_finite() const noexcept {
    const Scalar values[] = {last_cop_, prev_cop_, last_phi_, ds_law_.integral_torque(), ds_law_.last_torque(),
                             ss_law_.integral_torque(), ss_law_.last_torque()};
    for (const Scalar& v : values)
      if (!is_finite(v)) return false;
    if (!is_finite(monitor_.weight())) return false;
    if (!(all_finite(last_tau_) && all_finite(prev_tau_) && all_finite(prev2_tau_) && all_finite(blend_offset_))) return false;
    if (const auto* d = ds_state()) {
      if (!is_finite(d->ramp.start) || !is_finite(d->ramp.target) || !is_finite(d->ramp.duration)) return false;
    } else if (const auto* s = std::get_if<StepState<Scalar>>(&state_)) {
      if (!all_finite(s->swing_start) || !is_finite(s->swing_integral) || !all_finite(s->contact_tau) || !all_finite(s->air_tau) ||
          !is_finite(s->contact_cop) || !is_finite(s->q0.support_ankle) || !is_finite(s->q0.support_hip) ||
          !is_finite(s->q0.swing_hip) || !is_finite(s->q0.swing_ankle))
        return false;
    } else if (const auto* f = std::get_if<SafeState<Scalar>>(&state_)) {
      if (!all_finite(f->posture) || !is_finite(f->ramp.start) || !is_finite(f->ramp.target) ||
          !all_finite(f->swing_start) || !is_finite(f->ground) || !is_finite(f->q0.support_ankle))
        return false;
    }
    return true;
  }

 private:
  const Config& cfg() const noexcept { return model_.config(); }

  void configure() {
    offsets_.set_config(cfg().sensing.offsets);
    ContactSensingConfig<Scalar> sc = cfg().sensing.model;
    sc.gravity = cfg().robot.gravity;  // one g for the robot
    sensing_ = Sensing(model_.estimator().geometry(), sc);
    monitor_.set_config(cfg().sensing.sensors);
    ds_law_.set_config(cfg().double_support.law);
    ss_law_.set_config(cfg().single_support.law);
    machine_.set_config(cfg().phases);
    reset();
  }

  DoubleSupportState<Scalar>* ds_state() noexcept {
    if (auto* b = std::get_if<BalanceShiftState<Scalar>>(&state_)) return b;
    return std::get_if<TouchdownState<Scalar>>(&state_);
  }
  const DoubleSupportState<Scalar>* ds_state() const noexcept {
    if (const auto* b = std::get_if<BalanceShiftState<Scalar>>(&state_)) return b;
    return std::get_if<TouchdownState<Scalar>>(&state_);
  }

  // ---- stage 1: sense --------------------------------------------------------------------
  /// Validates the input, advances the clock, runs the sensor monitor and the CoP estimator,
  /// computes phi and phi_dot. Returns the controller's input status bits.
  Status sense(const Measurement& m, Command& cmd) noexcept {
    Status st = Status::ok;
    // |theta| within max_joint_angle (false for NaN) and finite rates, in one pass.
    const Scalar max_angle = cfg().sensing.max_joint_angle;
    bool input_ok = true;
    for (int i = 0; i < 4; ++i) {
      const Scalar a = abs_value(m.theta(i));
      input_ok = input_ok && a <= max_angle && is_finite(m.theta_dot(i));
    }
    if (!input_ok) st |= Status::non_finite_input;
    const bool dt_ok = is_finite(m.dt) && m.dt > Scalar(0) && !(cfg().sensing.max_dt < m.dt);
    if (!dt_ok) st |= Status::invalid_dt;
    if (m.stale) st |= Status::stale_input;
    const Scalar dt = dt_ok ? m.dt : Scalar(0);
    step_ = dt_ok ? Duration::from_seconds(m.dt) : Duration();
    time_ += step_;  // exact: integer nanoseconds (core/duration.hpp)

    // Offsets: learned from fresh frames (the swing foot's cells in single support), then
    // subtracted. Per-sensor validation; a stale frame repeats the previous verdict.
    // Without estimation and tare every offset is 0: the readings pass as they are.
    if (!m.stale) scan_zero_cells(m);
    if (model_on()) {
      sense_model(m, dt_ok);
      cmd.cop_model = sensing_est_.cop;
      cmd.cop_std = sensing_est_.cop_std;
      cmd.sensing_settled = sensing_est_.settled;
    }
    if (model_corrects()) {
      for (int i = 0; i < points; ++i) forces_(i) = is_finite(m.forces(i)) ? Scalar(m.forces(i) - applied_(i)) : m.forces(i);
    } else if (offsets_.active()) {
      if (!m.stale && dt_ok) {
        const Phase ph = machine_.phase();
        const std::uint32_t swing = is_single_support(ph) ? foot_mask(foot_index(other(machine_.support()))) : 0u;
        // A suspect cell (zero under a loaded foot) may be dead: the sum misses its load, so no
        // sum-based offset verdict, as for a failed one, but on its own step onto zero.
        const Forces before = offsets_.offsets();
        offsets_.update(m.forces, swing, machine_.phase_time(), model_.air_end(), m.dt, monitor_.weight(),
                        monitor_.weight_valid(), have_check_ ? check_.failed_mask : 0u, suspect_mask_);
        // A changed offset moves the corrected readings by its change at once: so does the
        // low-pass's state (a bias taken out of its input from the start would have left it
        // there). Else the filtered readings carry the old error for the filter's time
        // constant, and a lift-off decided then acts on it (measured with a first version of
        // rule 22 there: -3 N on LO learned 2 ms before a lift-off that the filtered CoP, still
        // 6 mm off, allowed; the robot fell back onto the swing foot; docs/robustness.md,
        // "Contact transients at the switches", 23).
        if (have_filter_) filtered_ -= offsets_.offsets() - before;
        // The weight estimate followed the offset from its step on; the step taken out, the
        // sum is the weight as it was then (the same section, 25).
        if (offsets_.step_applied()) monitor_.restore_weight(offsets_.weight_at_step());
      }
      offsets_.correct(m.forces, forces_);
    } else {
      forces_ = m.forces;
    }
    if (!m.stale || !have_check_) {
      // Before the low-pass: the landing friction limit's load, and the monitor's tests on one
      // reading (a dead cell's step, a stuck cell's constant value), which the filter blunts.
      unfiltered_ = forces_;
      const std::uint32_t usable = m.valid_mask & ~dead_mask_;
      if (filter_forces(m)) {
        monitor_.update(forces_, unfiltered_, usable, dt, step_, check_);
      } else {
        monitor_.update(forces_, usable, dt, step_, check_);  // no low-pass: one set of readings
      }
      have_check_ = true;
      if (!m.stale) track_dead_cells(m);
    }
    if ((check_.failed_mask | dead_mask_) != fault_set_) {  // for load_deviation()
      fault_set_ = check_.failed_mask | dead_mask_;
      fault_changed_at_ = time_;
    }
    cmd.sensor_status = check_.status;
    cmd.failed_points = check_.failed_mask;
    sensors_ok_ = !has(check_.status, Status::sensor_lost);
    if (!sensors_ok_) st |= Status::sensor_lost;
    model_.estimator().update(check_.forces, est_, check_.valid_mask);
    cmd.cop_status = est_.status;
    cmd.cop = est_.cop;
    cmd.foot_load = est_.foot_force;
    cop_ok_ = est_.loaded && !has(est_.status, Status::invalid_config) && sensors_ok_;

    phi_ = input_ok ? ClosedChain<Scalar>::phi(m.theta) : last_phi_;           // Eq. (25)
    phi_dot_ = input_ok ? ClosedChain<Scalar>::phi_rate(m.theta_dot) : Scalar(0);  // Eq. (28)
    cmd.phi = phi_;
    cmd.phi_dot = phi_dot_;
    control_ok_ = input_ok && dt_ok;
    integrate_ = cop_ok_ && !m.stale;
    return st;
  }

  bool model_on() const noexcept { return cfg().sensing.model.enabled; }
  bool model_corrects() const noexcept { return model_on() && cfg().sensing.model_offsets; }
  /// The offsets the controller subtracts (the model's or LoadCellOffsets').
  Scalar offset_of(int i) const noexcept { return model_corrects() ? applied_(i) : offsets_.offsets()(i); }
  Scalar noise_of(int i) const noexcept { return model_corrects() ? sensing_est_.noise_std(i) : offsets_.noise_std(i); }

  /// The model's tick: the raw readings of the cells the monitor passed (last tick's verdict)
  /// and the contact state, the swing foot's cells from air_settle into single support until
  /// SteppingModel::air_end. A stale frame or a bad dt leaves it as it was.
  void sense_model(const Measurement& m, bool dt_ok) noexcept {
    typename Sensing::Input in;
    in.forces = m.forces;
    in.valid_mask = m.valid_mask & ~dead_mask_ & ~(have_check_ ? check_.failed_mask : 0u);
    const Phase ph = machine_.phase();
    in.single_support = is_single_support(ph);
    const Duration t = machine_.phase_time();
    if (in.single_support && !(t < Duration::from_seconds(cfg().sensing.air_settle)) && t < model_.air_end())
      in.air_mask = foot_mask(foot_index(other(machine_.support())));
    if (cfg().sensing.model_cog && all_finite(m.theta) && all_finite(m.theta_dot)) {
      // The CoG's velocity along the ground normal, from the support foot's kinematics (in
      // double support either foot's: both stand): a central difference along theta_dot.
      const bool left = machine_.support() == Side::left;
      const Scalar h = Scalar(0.01);  // [s] exact to O(h^2 |qd|^3); float-safe
      const SupportJoints<Scalar> qp = to_support(Vec4(m.theta + h * m.theta_dot), left);
      const SupportJoints<Scalar> qm = to_support(Vec4(m.theta - h * m.theta_dot), left);
      const SingleSupportKinematics<Scalar>& kin = model_.kinematics();
      in.cog_velocity = (kin.pose(qp).com(1) - kin.pose(qm).com(1)) / (Scalar(2) * h);
      in.cog_known = is_finite(in.cog_velocity);
    }
    sensing_.update(in, (m.stale || !dt_ok) ? Scalar(0) : m.dt, sensing_est_);
    // The offsets subtracted follow the model's in steps of at least sensing.model_quantum,
    // so that a stuck cell's corrected reading stays constant (the monitor's stuck test); a
    // changed offset moves the low-pass's state by its change at once (as for LoadCellOffsets).
    if (!model_corrects()) return;
    for (int i = 0; i < points; ++i) {
      const Scalar change = sensing_est_.offsets(i) - applied_(i);
      if (!(abs_value(change) < cfg().sensing.model_quantum)) {
        applied_(i) = sensing_est_.offsets(i);
        if (have_filter_) filtered_(i) -= change;
      }
    }
  }

  // ---- stage 2: phase --------------------------------------------------------------------
  void advance_phase(Command& cmd) noexcept {
    GuardInput<Scalar> gi;
    gi.cop = est_.cop;
    gi.cop_valid = cop_ok_ && !lift_off_suspect() && !lift_off_offset_pending();
    gi.swing_load = touchdown_load();
    gi.swing_load_noise = touchdown_noise();
    gi.total_load = est_.total_force;
    gi.load_deviation = load_deviation();
    gi.input_valid = control_ok_ && sensors_ok_;  // sensor_lost latches safe like bad input
    gi.phi = phi_;
    const Transition tr = machine_.update(gi, step_);
    // Keep the last sample before contact: on the first tick of a touchdown run, the
    // previous tick's values are the pre-contact sample (the torques at detection, after the
    // landing transient, made the new foot unload in Box2D).
    if (machine_.first_contact()) {
      if (auto* s = std::get_if<StepState<Scalar>>(&state_)) {
        s->contact_tau = prev_tau_;
        s->contact_cop = prev_cop_;
        s->contact_valid = have_last_;
      }
    }
    cmd.transition = tr;
    cmd.phase = machine_.phase();
    cmd.support = machine_.support();
    cmd.steps_completed = machine_.steps_completed();
  }

  /// A cell that drops to zero under a loaded foot (docs/robustness.md, "A dead cell under a
  /// loaded foot"). The monitor's own dead-cell verdict needs the force sum below the weight
  /// by its consistency band (10 % of W), so a cell carrying less than that dies unseen, and
  /// its lost load moves the measured CoP: under the foot about to lift, 4 N of 50 N moved it
  /// 14 mm, past the lift-off threshold. Here, per cell, from the raw readings (before the
  /// low-pass, which would turn the step into a slow decay): a cell whose reading is inside
  /// the monitor's zero band, while another cell of its foot carries load, and whose last
  /// reading before that (less its offset) is matched by the sum's deficit below the weight
  /// (within half of it, and above the monitor's minimum band), on stuck_ticks / 5 fresh ticks
  /// in a row, is failed for the monitor (its caller mask): the monitor then reconstructs its
  /// load from the weight (eq. 19). It is released when its reading leaves the zero band. At
  /// most one cell, and only while no other cell has failed (the reconstruction must be
  /// unique). Cost while no cell reads zero: one pass over the readings.
  void track_dead_cells(const Measurement& m) noexcept {
    const SensorMonitorConfig<Scalar>& sc = cfg().sensing.sensors;
    if (!sc.enabled) {
      dead_mask_ = 0;
      return;
    }
    const Scalar band = sc.zero_band;
    dead_mask_ &= zero_mask_;  // a failed cell that reads again is released
    if (zero_mask_ == 0u) {
      before_zero_ = m.forces;
      return;
    }
    const Scalar w = monitor_.weight();
    const bool w_ok = monitor_.weight_valid();
    const std::uint32_t failed = check_.failed_mask & ~dead_mask_;  // the monitor's own verdicts
    Scalar sum = Scalar(0);
    loaded_mask_ = 0;  // cells the monitor passes that carry load
    for (int i = 0; i < points; ++i) {
      if ((check_.failed_mask >> i) & 1u) continue;
      sum += check_.forces(i);
      if (band < check_.forces(i)) loaded_mask_ |= std::uint32_t{1} << i;
    }
    const Scalar deficit = w - sum;
    const int confirm = dead_confirm_ticks();
    for (int i = 0; i < points; ++i) {
      const std::uint32_t b = std::uint32_t{1} << i;
      if (!(zero_mask_ & b)) {
        before_zero_(i) = m.forces(i);
        dead_ticks_[i] = 0;
        continue;
      }
      if (dead_mask_ & b) continue;
      const bool foot_loaded = (loaded_mask_ & foot_mask(Geometry::foot_of(i)) & ~b) != 0u;
      const Scalar lost = before_zero_(i) - offset_of(i);
      const bool consistent = w_ok && foot_loaded && failed == 0u && dead_mask_ == 0u && sc.min_band < deficit &&
                              !(deficit < Scalar(0.5) * lost) && !(Scalar(1.5) * lost < deficit);
      dead_ticks_[i] = consistent ? dead_ticks_[i] + 1 : 0;
      if (dead_ticks_[i] >= confirm) {
        dead_mask_ |= b;
        dead_ticks_[i] = 0;
      }
    }
  }

  /// This frame's zero readings (raw, inside the monitor's zero band; NaN is not zero) and
  /// the suspects: a cell whose raw reading or reading less its offset (the offsets before
  /// this frame's update) is inside the band while another cell of its foot carries load
  /// (its reading less its offset above the band). The corrected reading counts too because
  /// a stuck cell read constant in the air and was re-zeroed to that value: it then reads 0
  /// under the landed foot like a dead one (measured: 8 of 200 stuck-cell runs fell without
  /// it). A suspect may be a dead cell that no test has failed yet (its load
  /// below the monitor's consistency band, or its foot in the air when it died): its missing
  /// load then looks like a drop of the force sum. So while any cell is a suspect, the
  /// monitor's weight does not learn a sum below it (SensorMonitor::set_suspects) and the
  /// offset estimation gives no sum-based verdict (a dead cell under the landing foot makes
  /// the unloading foot's cell step down with the sum: measured, a false 1.9 N offset and a
  /// fall, docs/robustness.md). A foot on its edge (lift-off, touchdown) has a suspect for a
  /// few ticks; nothing else waits on it. With the monitor disabled: none.
  void scan_zero_cells(const Measurement& m) noexcept {
    const SensorMonitorConfig<Scalar>& sc = cfg().sensing.sensors;
    zero_mask_ = suspect_mask_ = 0;
    if (sc.enabled) {
      std::uint32_t zero = 0, loaded = 0;
      const bool corrected = offsets_.active() || model_corrects();  // else every offset is 0
      for (int i = 0; i < points; ++i) {
        const Scalar r = m.forces(i);
        zero_mask_ |= std::uint32_t(abs_value(r) <= sc.zero_band) << i;  // NaN: neither
        if (corrected) {
          const Scalar c = r - offset_of(i);
          zero |= std::uint32_t(abs_value(c) <= sc.zero_band) << i;
          // A step followed as a possible offset carries no load (LoadCellOffsets::followed_step).
          const Scalar followed = model_corrects() ? Scalar(0) : offsets_.followed_step(i);
          loaded |= std::uint32_t(sc.zero_band < Scalar(c - followed)) << i;
        } else {
          loaded |= std::uint32_t(sc.zero_band < r) << i;
        }
      }
      zero |= zero_mask_;
      if (zero != 0u) {
        for (int i = 0; i < points; ++i) {
          const std::uint32_t b = std::uint32_t{1} << i;
          if ((zero & b) && (loaded & foot_mask(Geometry::foot_of(i)) & ~b)) suspect_mask_ |= b;
        }
      }
    }
    monitor_.set_suspects(suspect_mask_);
  }

  /// Fresh ticks a dead-cell test must hold: the monitor's own count of low-sum ticks for a
  /// zero verdict (stuck_ticks / 5, at least 1).
  int dead_confirm_ticks() const noexcept { return monitor_.zero_confirm_ticks(); }

  /// How long the lift-off waits on a suspect zero reading [ticks]: track_dead_cells'
  /// confirmation, plus three time constants of the force low-pass
  /// (sensing.force_filter_hz), through which the sum's deficit appears, plus one.
  int lift_off_wait_limit() const noexcept {
    int ticks = dead_confirm_ticks() + 1;
    const Scalar f = cfg().sensing.force_filter_hz;
    const Scalar dt = step_.template seconds<Scalar>();
    if (f > Scalar(0) && dt > Scalar(0)) {
      const Scalar lag = Scalar(3) / (Scalar(6.283185307179586) * f * dt);  // 3 tau / dt
      ticks += lag < Scalar(1000) ? static_cast<int>(value_of(lag)) + 1 : 1000;
    }
    return ticks;
  }

  /// A lift-off cannot be undone. In a shift, a cell of the foot about to lift that reads
  /// zero (raw, inside the monitor's zero band) while another cell of that foot still carries
  /// load may be a dead cell not yet failed (track_dead_cells needs stuck_ticks / 5 ticks):
  /// its lost load moves the measured CoP toward the support foot and a lift-off on it comes
  /// too early. While so, the CoP does not count for the switch guards (they wait; see
  /// GuardInput::cop_valid), for at most lift_off_wait_limit() ticks: by then the cell is failed
  /// (its load reconstructed, the CoP right again), or the zero reading was a foot on its
  /// edge and the shift goes on as before. Nominal lift-offs are not delayed: both cells of
  /// the unloading foot still carry a part of its load then.
  bool lift_off_suspect() noexcept {
    const Phase ph = machine_.phase();
    if (zero_mask_ == 0u || !(ph == Phase::shift_to_left || ph == Phase::shift_to_right)) {
      lift_off_wait_ = 0;
      return false;
    }
    // Masks of this frame (track_dead_cells): cells of the lifting foot not failed.
    const std::uint32_t foot = foot_mask(foot_index(other(machine_.support()))) & ~check_.failed_mask;
    const bool zero = (zero_mask_ & foot) != 0u;
    const bool loaded = (loaded_mask_ & ~zero_mask_ & foot) != 0u;
    if (!(zero && loaded)) {
      lift_off_wait_ = 0;
      return false;
    }
    if (lift_off_wait_ >= lift_off_wait_limit()) return false;
    ++lift_off_wait_;
    return true;
  }

  /// In a shift, a one-cell step of the foot about to lift that the offset estimation is
  /// following (LoadCellOffsets::pending) may be an offset not yet confirmed: a lift-off now
  /// drops it (the foot's cells are measured again only in the air), and its error moves the
  /// measured CoP, on which the lift-off is decided, by about 3 mm/N (measured: -3 N on RI
  /// 40 ms before the lift-off, learned only in the swing; the robot fell back onto the
  /// swing foot 1.1 s later, docs/robustness.md, "Contact transients at the switches", 11).
  /// While so the CoP does not count for the switch guards (they wait), for at most twice
  /// the confirmation time (offsets.confirm_time) in all per shift: the longest a one-cell
  /// step is followed unless it waits on a failed cell or a load's return. After that, a step
  /// the force sum has held (LoadCellOffsets::pending_followed) is waited on up to its
  /// judgement, for at most twice the confirmation time more: the unloading foot's transients
  /// had used the first wait up when -3 N on LO came 52 ms before the lift-off (measured, the
  /// same section, 22). The first wait is kept for every pending step: waiting only on those
  /// the sum held (rule 14 there) felled the wide robot, which that wait had held.
  bool lift_off_offset_pending() noexcept {
    const Phase ph = machine_.phase();
    const std::uint32_t foot = foot_mask(foot_index(other(machine_.support())));
    if (!(ph == Phase::shift_to_left || ph == Phase::shift_to_right)) {
      offset_wait_ = offset_wait_followed_ = model_wait_ = 0;  // per shift: candidates one after another wait the bounds once
      return false;
    }
    if (model_corrects()) {  // a change under test waits, at most model_max_wait per shift
      const Scalar dt = step_.template seconds<Scalar>();
      if (sensing_est_.testing && dt > Scalar(0) && Scalar(model_wait_) * dt < cfg().sensing.model_max_wait) {
        ++model_wait_;
        return true;
      }
      return false;
    }
    if (!offsets_.active() || !offsets_.pending(foot)) return false;
    const Scalar dt = step_.template seconds<Scalar>();
    const Scalar limit = Scalar(2) * offsets_.config().confirm_time;
    if (!(dt > Scalar(0))) return false;
    if (Scalar(offset_wait_) * dt < limit) {
      ++offset_wait_;
      return true;
    }
    if (!(Scalar(offset_wait_followed_) * dt < limit) || !offsets_.pending_followed(foot)) return false;
    ++offset_wait_followed_;
    return true;
  }

  /// Bad input or time step: hold the last valid torques (finite); the safety guard latches
  /// safe if it persists. A phase entered on a bad tick runs its entry action on the next
  /// good one (the safe state captures its posture then).
  void hold_last(Status st, Command& cmd) noexcept {
    cmd.tau = last_tau_;
    if (have_last_) {  // the held torque is this tick's too (switch_torque(): the last ticks')
      prev2_tau_ = prev_tau_;
      prev_tau_ = last_tau_;
      if (tau_ticks_ < 3) ++tau_ticks_;
    }
    cmd.status = st | (cmd.phase == Phase::safe ? Status::safe_state : Status::ok);
    clear_phase_diagnostics(cmd);
    cmd.cop_ref = Scalar(0);
    cmd.elapsed = time_;
    cmd.time = time_.seconds<Scalar>();
  }

  /// GuardInput::load_deviation: (|sum of this tick's readings (less offsets, before the
  /// low-pass) - weight| - 4 sigma of the sum's noise, at least 0) / weight; 0 while the
  /// monitor's weight is not valid. Every cell counts, a failed one too, for fault_settle_time after the set of failed (or dead) cells
  /// last changed: a contact glitch read 0 N on a loaded cell for one tick, the monitor failed
  /// it and rebuilt it from the weight, the CoP so rebuilt passed the switch threshold and the
  /// lift-off came amid the transient (docs/robustness.md, "Contact transients at the
  /// switches", 3). Later, with a failed or dead cell (the sum misses its load), 0: a dead cell
  /// delays a lift-off by fault_settle_time at most.
  Scalar load_deviation() const noexcept {
    if (!monitor_.weight_valid() || !have_check_) return Scalar(0);
    const bool settled = !(time_ - fault_changed_at_ < Duration::from_seconds(fault_settle_time));
    if (settled && (check_.failed_mask | dead_mask_) != 0u) return Scalar(0);
    const Scalar w = monitor_.weight();
    if (!(w > Scalar(0)) || !all_finite(unfiltered_)) return Scalar(0);
    // Less four standard deviations of the sum's noise (the offset estimation's per-cell noise
    // estimates; 0 with it off): noise alone is no transient (2 N on each cell of a 25 N
    // robot is 16 % of its weight, one standard deviation).
    using std::sqrt;
    Scalar var = Scalar(0);
    for (int i = 0; i < points; ++i) var += noise_of(i) * noise_of(i);
    const Scalar off = abs_value(Scalar(unfiltered_.sum() - w)) - Scalar(4) * Scalar(sqrt(var));
    return off > Scalar(0) ? Scalar(off / w) : Scalar(0);
  }
  /// [s] see load_deviation(): the contact transient measured lasted 6 ms.
  static constexpr double fault_settle_time = 0.01;

  /// The load the touchdown guard sees in single support: the swing foot's load, but (with
  /// sensing.offsets or the model's offsets) no more than the support foot has lost since the swing foot was in the air (the weight does not
  /// change: a real contact moves load from one foot to the other, a cell offset on the swing
  /// foot does not). Before that reference exists, the swing foot's load alone.
  Scalar touchdown_load() noexcept {
    const int swing = foot_index(other(machine_.support()));
    const Scalar own = swing_load(swing);
    auto* s = std::get_if<StepState<Scalar>>(&state_);
    if (!(cfg().sensing.offsets.enabled || model_corrects()) || s == nullptr || !is_single_support(machine_.phase()))
      return own;
    const int support = 1 - swing;
    const Duration t = machine_.phase_time();
    const bool in_air = !(t < Duration::from_seconds(cfg().sensing.offsets.swing_settle)) && t < model_.air_end();
    if (in_air && foot_readable(support)) {
      // In the flight too, against the support foot's mean load so far: an offset that
      // appears on a swing cell in mid-air is no contact. Under noise the in-air step test
      // cannot take a 3 N offset before the guard's debounce ends (its threshold is 6 noise
      // deviations), and the foot was "down" 20 ms later, 4 mm above the ground (1 N of noise;
      // docs/robustness.md, "An offset in mid-air under noise"). A real early contact (a
      // heavier robot than its model sags lower) takes its load from the support foot: the
      // drop is the contact's load. The mean takes only ticks on which the swing foot reads
      // less than the smallest offset step, so a contact, or an offset, does not pull the
      // reference down with it (at 50 Hz a contact 50 ms into the flight was averaged away
      // before the guard's debounce ended).
      const LoadCellOffsetConfig<Scalar>& oc = cfg().sensing.offsets;
      const Scalar weight_share = oc.step_fraction * monitor_.weight();
      const Scalar quiet = weight_share > oc.min_step ? weight_share : oc.min_step;
      if (own < quiet) {
        ++s->support_air_ticks;
        s->support_air_load += (est_.foot_force(support) - s->support_air_load) / Scalar(s->support_air_ticks);
      }
      if (s->support_air_ticks == 0) return own;
      const Scalar drop = s->support_air_load - est_.foot_force(support);
      return own < drop ? own : drop;
    }
    if (s->support_air_ticks == 0 || !foot_readable(support)) return own;
    const Scalar drop = s->support_air_load - est_.foot_force(support);
    return own < drop ? own : drop;
  }

  /// The standard deviation of the touchdown load's noise while the swing foot is in its
  /// flight (before model_.air_end(), where a contact is not expected): the swing cells'
  /// noise (LoadCellOffsets::noise_std) after the force low-pass, whose first order with
  /// a = dt / (tau + dt) passes sqrt(a / (2 - a)) of white noise (0.243 at 20 Hz and 1 kHz).
  /// In the approach, and without the offset estimation, 0: the guard's plain threshold.
  Scalar touchdown_noise() const noexcept {
    using std::sqrt;
    if (!(offsets_.active() || model_corrects()) || !is_single_support(machine_.phase()) ||
        !(machine_.phase_time() < model_.air_end()))
      return Scalar(0);
    const int swing = foot_index(other(machine_.support()));
    Scalar var = Scalar(0);
    for (int i = 0; i < points; ++i)
      if (Geometry::foot_of(i) == swing) var += noise_of(i) * noise_of(i);
    const Scalar a = force_filter_coefficient(step_.template seconds<Scalar>());
    if (a > Scalar(0)) var *= a / (Scalar(2) - a);
    return sqrt(var);
  }

  /// The swing foot's load for the touchdown guard, from its points that passed the sensor
  /// checks only: a rebuilt or held value (e.g. a biased cell stuck while the foot is in the
  /// air) must not fake a contact. If every point of that foot failed, the foot's total.
  Scalar swing_load(int foot) const noexcept {
    Scalar good = Scalar(0);
    bool any = false;
    for (int i = 0; i < points; ++i) {
      if (Geometry::foot_of(i) != foot || ((check_.failed_mask >> i) & 1u)) continue;
      good += est_.accepted(i);
      any = true;
    }
    return any ? good : est_.foot_force(foot);
  }

  /// A foot's load for the landing friction limit: its cells' readings less their offsets
  /// before the force low-pass (whose lag, 8 ms at 20 Hz, let the landing foot slide before
  /// the limit acted: docs/robustness.md, "Foot drift over 600 s"), negative readings as 0;
  /// with a failed cell on that foot, swing_load (the monitor's reconstruction).
  Scalar landing_load(int foot) const noexcept {
    Scalar v = Scalar(0);
    for (int i = 0; i < points; ++i) {
      if (Geometry::foot_of(i) != foot) continue;
      if ((check_.failed_mask >> i) & 1u) return swing_load(foot);
      const Scalar r = unfiltered_(i);
      if (Scalar(0) < r) v += r;
    }
    return v;
  }

  /// Runs the entry action when the machine is in a phase whose state is not built yet (a
  /// switch this tick, a switch on an earlier bad tick, or the very first good tick).
  /// Returns true when an entry action ran.
  bool enter_phase(const Measurement& m) noexcept {
    last_phi_ = phi_;
    const Phase ph = machine_.phase();
    if (std::holds_alternative<StartupState>(state_)) {
      // Very first good tick: balance from the measured CoP to the midpoint.
      BalanceShiftState<Scalar> b;
      b.t0 = time_;
      b.ramp = SmoothRamp<Scalar>{est_.loaded ? est_.cop : Scalar(0), Scalar(0), cfg().double_support.balance_time};
      const auto fs = model_.static_terms(b.ramp.start);
      ds_law_.initialize_bumpless(Scalar(0) - fs.gravity, phi_, Scalar(0), fs.phi);
      state_ = b;
      state_phase_ = Phase::balance;
      // The machine may leave the balance on this very tick (start_time <= dt, or safe):
      // then that phase's entry action follows.
      if (ph == Phase::balance) return true;
    } else if (ph == state_phase_) {
      return false;
    }
    if (ph == Phase::shift_to_left || ph == Phase::shift_to_right || ph == Phase::balance) {
      enter_balance_shift(ph);
    } else if (ph == Phase::touchdown_hold) {
      enter_touchdown(m);
    } else if (is_single_support(ph)) {
      enter_step(m);
    } else {  // safe
      enter_safe(m);
    }
    state_phase_ = ph;
    return true;
  }

  /// The safe state: from single support the swing foot is put down first; from double
  /// support the hold starts at once.
  void enter_safe(const Measurement& m) noexcept {
    SafeState<Scalar> f;  // the held posture is captured when both feet are down (start_safe_hold)
    if (const auto* s = std::get_if<StepState<Scalar>>(&state_)) {
      const bool left = machine_.support() == Side::left;
      f.landing = true;
      f.support = machine_.support();
      f.landing_t0 = time_;
      f.q0 = to_support(m.theta, left);
      f.swing_start = model_.kinematics().pose(f.q0).swing_ankle;
      f.ground = s->swing_start(1);
    } else {
      start_safe_hold(f, m);
    }
    state_ = f;
  }

  /// Both feet down: hold with law (26) toward the midpoint, bumpless from the torques of
  /// the last tick (eq. 37: tau_phi = J^T tau), or capture the posture for the joint hold.
  void start_safe_hold(SafeState<Scalar>& f, const Measurement& m) noexcept {
    f.posture = m.theta;
    f.t0 = time_;
    // The reference starts at the CoP, or, with no valid CoP, over the support ankle after a
    // landing (the CoM is there), at the midpoint in double support.
    const Scalar bound = cfg().double_support.shift_target(cfg().robot);
    const Scalar fallback = f.landing ? Scalar(side_sign<Scalar>(f.support) * bound) : Scalar(0);
    const bool cop_valid = est_.loaded && cop_ok_;
    const Scalar p0 = clamp_abs(cop_valid ? est_.cop : fallback, bound);
    // With a valid CoP the reference returns to the midpoint; without, it stays: the law then
    // holds the present lean (phi_d constant, the integral frozen at the bumpless value): a
    // PD reference moved along the level-ground map would be wrong on a slope.
    f.ramp = SmoothRamp<Scalar>{p0, cop_valid ? Scalar(0) : p0, cfg().double_support.balance_time};
    const auto fs = model_.static_terms(p0);
    const Scalar tau_phi0 = have_last_ ? Scalar(model_.chain().jacobian(m.theta).j.dot(last_tau_)) : Scalar(0);
    ds_law_.initialize_bumpless(tau_phi0 - fs.gravity, phi_, Scalar(0), fs.phi);
    f.landing = false;
  }

  void enter_balance_shift(Phase ph) noexcept {
    BalanceShiftState<Scalar> b;
    b.t0 = time_;
    const DoubleSupportState<Scalar>* prev = ds_state();
    if (prev) b.landing = prev->landing;
    if (ph == Phase::balance) {  // the final balance: from where the last phase ended
      b.ramp = SmoothRamp<Scalar>{prev ? prev->reference_end() : est_.cop, Scalar(0), cfg().double_support.balance_time};
    } else {  // a shift toward the support foot, from where the balance or hold ended
      const Scalar side = side_sign<Scalar>(machine_.support());
      const Scalar start = prev ? prev->reference_end() : est_.cop;
      b.ramp = SmoothRamp<Scalar>{start, side * cfg().double_support.shift_target(cfg().robot),
                                  cfg().double_support.shift_time};
    }
    state_ = b;
  }

  /// Start double support from the last sample before contact: the CoP then as the held
  /// reference, and the integrator from the phi-torque of the torques then (no rate term).
  void enter_touchdown(const Measurement& m) noexcept {
    const auto* s = std::get_if<StepState<Scalar>>(&state_);
    const bool sample = s != nullptr && s->contact_valid;
    const Vec4 tau0 = sample ? s->contact_tau : last_tau_;
    // The sample can be a glitch (a contact point dropping out for one tick reads as the
    // sole's edge); the CoM at touchdown is over the support foot, so the held reference is
    // kept between the ankles.
    const Scalar p_raw = sample ? s->contact_cop : est_.cop;
    const Scalar p0 = clamp_abs(p_raw, Scalar(cfg().double_support.shift_target(cfg().robot)));
    TouchdownState<Scalar> t;
    t.t0 = time_;
    t.ramp = SmoothRamp<Scalar>{p0, p0, cfg().double_support.shift_time};
    const auto fs = model_.static_terms(p0);
    const Scalar tau_phi0 = model_.chain().jacobian(m.theta).j.dot(tau0);  // Eq. (37): tau_phi = J^T tau
    ds_law_.initialize_bumpless(tau_phi0 - fs.gravity, phi_, Scalar(0), fs.phi);
    t.landing.active = true;
    t.landing.at = time_;
    t.landing.side = other(machine_.support());  // support() flips only after the hold
    state_ = t;
  }

  void enter_step(const Measurement& m) noexcept {
    const bool left = machine_.support() == Side::left;
    StepState<Scalar> s;
    s.t0 = time_;
    const SupportJoints<Scalar> q = to_support(m.theta, left);
    s.q0 = q;
    s.swing_start = model_.kinematics().pose(q).swing_ankle;
    s.swing_integral = Scalar(0);
    // Bumpless: the ankle law starts from the torque the support ankle had.
    const Scalar tau_a = last_tau_(left ? left_ankle : right_ankle);
    const SupportJoints<Scalar> qd = to_support(m.theta_dot, left);
    ss_law_.initialize_bumpless(tau_a, q.support_ankle, qd.support_ankle, q.support_ankle);
    state_ = s;
  }

  // ---- stage 3: torque of the phase ------------------------------------------------------
  /// The command's fields that only some phases write (a reused command must not carry the
  /// previous phase's values).
  static void clear_phase_diagnostics(Command& cmd) noexcept {
    cmd.law_status = Status::ok;
    cmd.allocator_status = Status::ok;
    cmd.tau_phi = Scalar(0);
    cmd.support_cop = Scalar(0);
    cmd.swing_target.setZero();
    cmd.swing_position.setZero();
  }

  /// The phase's torque, always finite.
  Status phase_torque(const Measurement& m, Command& cmd, Vec4& tau) noexcept {
    clear_phase_diagnostics(cmd);
    if (DoubleSupportState<Scalar>* d = ds_state()) {
      double_support_torque(*d, m, cmd, tau);  // finite: the allocator's solve guarantees it
      return Status::ok;
    }
    Status st = Status::ok;
    if (auto* s = std::get_if<StepState<Scalar>>(&state_)) {
      step_torque(*s, m, cmd, tau);
    } else {
      if (auto* f = std::get_if<SafeState<Scalar>>(&state_)) safe_torque(*f, m, cmd, tau);
      else tau.setZero();  // (unreachable: enter_phase built the phase's state)
      st = Status::safe_state;
    }
    // A non-finite joint-space torque (huge finite rates times the gains) must not reach the
    // blend offset (internal state).
    for (int i = 0; i < 4; ++i) {
      if (!is_finite(tau(i))) {
        tau(i) = Scalar(0);
        st |= Status::non_finite_input;
      }
    }
    return st;
  }

  void safe_torque(SafeState<Scalar>& f, const Measurement& m, Command& cmd, Vec4& tau) noexcept {
    if (f.landing) {
      // Both feet down and the CoP valid: the double-support hold. Down but no valid CoP (the
      // landed foot's cells failed): the landing control stays on, the support ankle on its
      // own CoP and the landed foot held on the floor (law (26) would need the loads).
      const bool down = safe_landing_torque(f, m, cmd, tau);
      if (!down || !(est_.loaded && cop_ok_)) return;
      start_safe_hold(f, m);
      restart_blend_ = true;
    }
    if (cfg().limits.safe_hold == SafeHold::joint) {
      tau = cfg().limits.safe_kp * (f.posture - m.theta) - cfg().limits.safe_kd * m.theta_dot;
      cmd.cop_ref = est_.cop;
      return;
    }
    double_support_torque(f, m, cmd, tau);  // the integral is frozen while the CoP is invalid
  }

  /// Puts the swing foot down: back to the nominal stance width and down to the ground it
  /// lifted off from along the lift profile's descent (lower_time, then landing_speed), then
  /// held where contact was seen. Returns true once the foot is down: it carries more than
  /// 5 % of the weight estimate (at least min_foot_force) on 10 consecutive ticks (seen on
  /// its own cells or as load leaving the support foot), or, with neither readable, the
  /// target has been on the ground for 0.2 s.
  bool safe_landing_torque(SafeState<Scalar>& f, const Measurement& m, Command& cmd, Vec4& tau) noexcept {
    const SingleSupportSettings<Scalar>& ss = cfg().single_support;
    const LiftProfile<Scalar>& lift = ss.swing.lift;
    const ClosedChainParams<Scalar>& robot = cfg().robot.chain;
    const bool left = f.support == Side::left;
    const int sf = left ? 1 : 0;
    const Scalar t = (time_ - f.landing_t0).template seconds<Scalar>();
    const SupportJoints<Scalar> q = to_support(m.theta, left);
    const SupportJoints<Scalar> qd = to_support(m.theta_dot, left);
    const SingleSupportPose<Scalar> pose = model_.kinematics().pose(q);
    const Scalar blend = cosine_blend(Scalar(t / lift.lower_time));
    Vec2 target;
    target(0) = f.swing_start(0) + (Scalar(2) * robot.half_stance - f.swing_start(0)) * blend;
    const Scalar h0 = f.swing_start(1) - f.ground;
    const Scalar h_end = h0 < lift.touch_height ? h0 : lift.touch_height;
    Scalar h = h0 + (h_end - h0) * blend;
    if (t > lift.lower_time) {  // the final approach stops at the ground: pressing the foot
      h = h_end - lift.landing_speed * (t - lift.lower_time);  // below it tips the robot
      if (h < Scalar(0)) h = Scalar(0);
    }
    target(1) = f.down ? f.down_height : Scalar(f.ground + h);
    SupportJoints<Scalar> tq;
    // The support foot's own CoP needs only its own cells (the safe state is often entered
    // because the other foot's failed).
    const int swing_foot = left ? 0 : 1;
    const bool support_readable = foot_readable(sf) && est_.foot_loaded[static_cast<std::size_t>(sf)];
    if (support_readable) {
      tq.support_ankle = support_ankle_law(q, qd, f.q0.support_ankle, m, cmd, !m.stale);
    } else {  // no CoP: hold the support ankle's angle (Section V.B's position control)
      const Scalar lim = cfg().limits.torque(left ? left_ankle : right_ankle);
      tq.support_ankle = clamp_abs(Scalar(ss.experiment.kp * (f.q0.support_ankle - q.support_ankle) -
                                          ss.experiment.kd * qd.support_ankle), lim);
    }
    Scalar hs_ref = q.support_hip, hw_ref = q.swing_hip;
    model_.kinematics().swing_ik(q.support_ankle, target, hs_ref, hw_ref);
    swing_leg_torques(q, qd, pose, hs_ref, hw_ref, tq);
    cmd.swing_target = target;
    cmd.swing_position = pose.swing_ankle;
    cmd.cop_ref = est_.cop;
    tau = from_support(tq, left);
    // Down yet? The swing foot's cells carry load, or the support foot's lost it (the weight
    // does not change): either by more than 5 % of the weight estimate, at least
    // min_foot_force.
    const bool weight_known = monitor_.weight_valid();
    const Scalar w = monitor_.weight();
    const Scalar min_load = cfg().sensing.cop.min_foot_force;
    const Scalar threshold = Scalar(0.05) * w > min_load ? Scalar(Scalar(0.05) * w) : min_load;
    const bool swing_readable = foot_readable(swing_foot);
    const bool loaded = (swing_readable && swing_load(swing_foot) > threshold) ||
                        (support_readable && weight_known && est_.foot_force(sf) < w - threshold);
    f.contact_ticks = loaded ? f.contact_ticks + 1 : 0;
    if (!f.down && f.contact_ticks >= 10) {
      f.down = true;
      f.down_height = pose.swing_ankle(1);
    }
    const Scalar ground_time = lift.lower_time + h_end / lift.landing_speed + Scalar(0.2);
    const bool blind = !swing_readable && !(support_readable && weight_known);
    return f.down || (blind && t > ground_time);
  }

  /// sensing.force_filter_hz: a first-order low-pass of each corrected reading, before the
  /// monitor, whose consistency checks, reconstruction and output then do not follow the
  /// noise (its tests on one reading take the unfiltered readings too: SensorMonitor::update
  /// with `fresh`). A non-finite reading passes through (for the monitor) and leaves the
  /// state as it was; the output snaps to a constant input once within 1 mN. Returns whether
  /// it filtered (force_filter_hz > 0 and a valid dt).
  bool filter_forces(const Measurement& m) noexcept {
    const Scalar a = force_filter_coefficient(m.dt);
    if (!(a > Scalar(0))) return false;
    for (int i = 0; i < points; ++i) {
      const Scalar x = forces_(i);
      if (!is_finite(x)) continue;
      if (!have_filter_) {
        filtered_(i) = x;
      } else {
        filtered_(i) += a * (x - filtered_(i));
        const Scalar d = filtered_(i) - x;
        if (d < Scalar(1e-3) && Scalar(-1e-3) < d) filtered_(i) = x;
      }
      forces_(i) = filtered_(i);
    }
    have_filter_ = true;
    return true;
  }

  /// The force low-pass's coefficient a = dt / (tau + dt), tau = 1 / (2 pi force_filter_hz),
  /// for a time step dt [s]; 0 when the low-pass is off or dt is not finite and > 0.
  Scalar force_filter_coefficient(const Scalar& dt) const noexcept {
    const Scalar f = cfg().sensing.force_filter_hz;
    if (!(f > Scalar(0)) || !is_finite(dt) || !(dt > Scalar(0))) return Scalar(0);
    const Scalar tau = Scalar(1) / (Scalar(6.283185307179586) * f);
    return dt / (tau + dt);
  }

  /// The contact points of one foot, as a bit mask.
  static std::uint32_t foot_mask(int foot) noexcept {
    std::uint32_t mask = 0;
    for (int i = 0; i < points; ++i)
      if (Geometry::foot_of(i) == foot) mask |= std::uint32_t{1} << i;
    return mask;
  }

  /// Every contact point of the foot passed the sensor checks this tick.
  bool foot_readable(int foot) const noexcept { return (check_.failed_mask & foot_mask(foot)) == 0u; }

  /// Law (17) on the support ankle (CoP form), limited to what the support foot can carry.
  Scalar support_ankle_law(const SupportJoints<Scalar>& q, const SupportJoints<Scalar>& qd, const Scalar& q_ref,
                           const Measurement& m, Command& cmd, bool integrate) noexcept {
    const SingleSupportSettings<Scalar>& ss = cfg().single_support;
    const bool left = machine_.support() == Side::left;
    const int sf = left ? 1 : 0;
    const Scalar load = est_.foot_force(sf);
    const Scalar ankle_cap =
        ss.ankle_load_fraction * cfg().robot.chain.half_foot_width * (load > Scalar(0) ? load : Scalar(0));
    const Scalar p_in = left ? Scalar(-est_.foot_cop_local(1)) : est_.foot_cop_local(0);  // inward
    cmd.support_cop = p_in;
    typename IntegralCopLaw<Scalar>::Input li;
    li.q = q.support_ankle;
    li.qdot = qd.support_ankle;
    li.q_d = q_ref;
    li.error = cop_error(ss.support_cop_target, p_in);  // Eq. (17): integral of p_d - p
    li.dt = m.dt;
    li.integrate = integrate && est_.foot_loaded[static_cast<std::size_t>(sf)];
    li.tau_limit = ankle_cap;
    const auto lo = ss_law_.update(li);
    cmd.law_status = lo.status;
    return lo.tau;
  }

  /// Hips (PD to the references plus the optional gravity compensation) and the swing ankle
  /// (sole kept parallel to the ground) in single support.
  void swing_leg_torques(const SupportJoints<Scalar>& q, const SupportJoints<Scalar>& qd,
                         const SingleSupportPose<Scalar>& pose, const Scalar& hs_ref, const Scalar& hw_ref,
                         SupportJoints<Scalar>& tq) const noexcept {
    const SwingSettings<Scalar>& sw = cfg().single_support.swing;
    tq.support_hip = sw.hip_kp * (hs_ref - q.support_hip) - sw.hip_kd * qd.support_hip;
    tq.swing_hip = sw.hip_kp * (hw_ref - q.swing_hip) - sw.hip_kd * qd.swing_hip;
    if (sw.hip_gravity_compensation) {
      Scalar gs, gw;
      model_.kinematics().gravity_torques(q, cfg().robot.gravity, gs, gw);
      tq.support_hip += gs;
      tq.swing_hip += gw;
    }
    // Swing ankle: keep the sole parallel to the ground (psi - a_w -> 0).
    const Scalar psi_dot = qd.swing_hip - qd.support_ankle + qd.support_hip;
    tq.swing_ankle = sw.ankle_kp * pose.swing_sole_tilt + sw.ankle_kd * (psi_dot - qd.swing_ankle);
  }

  void double_support_torque(const DoubleSupportState<Scalar>& d, const Measurement& m, Command& cmd,
                             Vec4& tau) noexcept {
    const Scalar t = (time_ - d.t0).template seconds<Scalar>();
    Scalar p_ref, p_rate;
    d.ramp.value_and_rate(t, p_ref, p_rate);
    // Level-ground feedforward (zero without): phi_d = phi_static(P_d), G(phi_d) (eq. 39).
    const auto fs = model_.static_terms(p_ref);
    const Scalar phi_d = fs.phi, ff = fs.gravity;
    typename IntegralCopLaw<Scalar>::Input li;
    li.q = phi_;
    // Damping acts on the rate relative to the reference's own lean rate (feedforward only).
    const Scalar phi_d_rate = fs.phi_slope * p_rate;  // 0 without feedforward
    li.qdot = phi_dot_ - phi_d_rate;
    li.q_d = phi_d;
    li.error = cop_error(p_ref, est_.cop);  // Eq. (26): integral of P_d - P_CoP
    li.dt = m.dt;
    li.integrate = integrate_;
    const auto lo = ds_law_.update(li);
    const Scalar tau_phi = lo.tau + ff;  // Eq. (26) plus the optional level-ground feedforward
    cmd.law_status = lo.status;
    cmd.cop_ref = p_ref;
    cmd.tau_phi = tau_phi;
    typename Allocator::Input ai;
    ai.theta = m.theta;
    ai.tau_phi = tau_phi;
    ai.foot_load = est_.foot_force;
    // Protect the newly landed foot right after touchdown (full weight for
    // landing.active_time, then faded out linearly over landing.fade_time).
    LandingRequest<Scalar> rq;
    const Duration since_touchdown = time_ - d.landing.at;
    if (d.landing.active && since_touchdown < model_.landing_end()) {
      const Scalar fade = cfg().double_support.landing.fade_time;
      rq.weight = Scalar(1);
      if (since_touchdown > model_.landing_active())
        rq.weight = Scalar(1) - (since_touchdown - model_.landing_active()).template seconds<Scalar>() /
                                    (fade > Scalar(0) ? fade : Scalar(1));
      rq.new_foot = foot_index(d.landing.side);
      rq.cop = est_.cop;
      rq.total_load = est_.total_force;
    }
    cmd.allocator_status = model_.allocator().solve(ai, &rq, workspace_, tau);  // Eq. (38)
  }

  void step_torque(StepState<Scalar>& s, const Measurement& m, Command& cmd, Vec4& tau) noexcept {
    const SingleSupportSettings<Scalar>& ss = cfg().single_support;
    const SwingSettings<Scalar>& sw = ss.swing;
    const ClosedChainParams<Scalar>& robot = cfg().robot.chain;
    const SingleSupportKinematics<Scalar>& kin = model_.kinematics();
    const bool left = machine_.support() == Side::left;
    const int sf = left ? 1 : 0;
    const Scalar t = (time_ - s.t0).template seconds<Scalar>();
    const SupportJoints<Scalar> q = to_support(m.theta, left);
    const SupportJoints<Scalar> qd = to_support(m.theta_dot, left);
    const SingleSupportPose<Scalar> pose = kin.pose(q);
    SupportJoints<Scalar> tq;
    cmd.cop_ref = est_.cop;
    if (ss.mode == SingleSupportMode::cop) {
      tq.support_ankle = support_ankle_law(q, qd, s.q0.support_ankle, m, cmd, integrate_);
    } else {
      const Scalar load = est_.foot_force(sf);
      const Scalar ankle_cap = ss.ankle_load_fraction * robot.half_foot_width * (load > Scalar(0) ? load : Scalar(0));
      cmd.support_cop = left ? Scalar(-est_.foot_cop_local(1)) : est_.foot_cop_local(0);  // inward
      const Scalar target = s.q0.support_ankle + ss.experiment.ankle.value(t);
      tq.support_ankle = clamp_abs(
          Scalar(ss.experiment.kp * (target - q.support_ankle) - ss.experiment.kd * qd.support_ankle), ankle_cap);
    }
    // Hips.
    Scalar hs_ref = q.support_hip, hw_ref = q.swing_hip;
    Vec2 target = pose.swing_ankle;
    if (sw.mode == SwingMode::task_space) {
      const Scalar nominal = Scalar(2) * robot.half_stance;
      const Scalar blend = cosine_blend(Scalar(t / sw.lift.rise_time));
      target(0) = s.swing_start(0) + (nominal - s.swing_start(0)) * blend + s.swing_integral;
      target(1) = s.swing_start(1) + sw.lift.value(t);
      // After the rise only: the integral is for the steady error at landing, not the transit.
      if (!(t < sw.lift.rise_time)) s.swing_integral += sw.width_gain * (nominal - pose.swing_ankle(0)) * m.dt;
      const Scalar lim = robot.half_foot_width;
      s.swing_integral = clamp_abs(s.swing_integral, lim);
      kin.swing_ik(q.support_ankle, target, hs_ref, hw_ref);
    } else {
      Scalar ext = sw.hip_extension.value(t);
      const Scalar t_end = sw.hip_extension.total_time();
      if (t > t_end) {
        ext = -sw.lift.landing_speed / (Scalar(2) * robot.half_hip_width) * (t - t_end);
        if (ext < Scalar(-0.1)) ext = Scalar(-0.1);
      }
      hs_ref = s.q0.support_hip + ext;
      hw_ref = s.q0.swing_hip - ext;  // keeps the swing leg's tilt: legs stay parallel
    }
    cmd.swing_target = target;
    cmd.swing_position = pose.swing_ankle;
    swing_leg_torques(q, qd, pose, hs_ref, hw_ref, tq);
    tau = from_support(tq, left);
    // Landing: from the first contact of the approach on, the swing foot's sideways force is
    // kept within the friction cone, relative to the last unloaded tick's torques (H = 0).
    const int wf = 1 - sf;
    const Scalar v = landing_load(wf);
    // Touched: a load above landing.min_load (7.9 % of W from make_stepping_config), read
    // before the low-pass, once the foot is surely past its flight. Load-cell noise passes it
    // in the air now and then (with 1 N of noise the feet slide more: docs/robustness.md,
    // "Foot drift over 600 s", "What is left").
    if (!(time_ - s.t0 < model_.air_end()) && cfg().double_support.landing.min_load < v) s.touched = true;
    if (!s.touched && !(cfg().sensing.cop.min_foot_force < v) && all_finite(tau)) {
      s.air_tau = tau;
      s.air_valid = true;
    } else if (s.touched && s.air_valid) {
      // A bounce (unloaded again after the touchdown) that lasts: the reference follows the
      // swing PD (stepping_settings.hpp, bounce_hold_time).
      if (cfg().sensing.cop.min_foot_force < v) {
        s.unloaded = false;
      } else if (!s.unloaded) {
        s.unloaded = true;
        s.unloaded_since = time_;
      }
      if (s.unloaded && !(time_ - s.unloaded_since < model_.bounce_hold()))
        release_air_reference(s.air_tau, tau, m.dt, sw.bounce_release_time);
      tau(wf == 0 ? right_hip : left_hip) = friction_limited_hip_torque(
          model_.allocator().force_model(), m.theta, wf, tau, s.air_tau, v, sw.landing_friction_use * sw.friction_coefficient);
    }
  }

  // ---- stage 4: blend and limit ----------------------------------------------------------
  /// `tau`: the phase's torque, finite (phase_torque).
  void blend_and_limit(bool entered, Vec4& tau, Status st, Command& cmd) noexcept {
    if ((entered || restart_blend_) && have_last_) {
      blend_offset_ = switch_torque() - tau;  // this tick's torque continues the last ones
      blend_start_ = time_;
      blending_ = true;
    }
    restart_blend_ = false;
    if (blending_) {
      // The offset fades linearly from 1 at the switch to 0 after blend_time.
      const Duration since = time_ - blend_start_;
      if (since < model_.blend_time()) {
        tau += blend_offset_ * (Scalar(1) - since.seconds<Scalar>() / cfg().limits.blend_time);
        // In double support the blend must not take an ankle past its sole: after a touchdown
        // it added the single-support ankle torque to the landing protection's, the old
        // support foot rolled over its outer edge and the robot fell (2 N noise, 0.15 rad;
        // docs/robustness.md, "The blend past the sole"). The allocator's J is this tick's.
        // (No status bit: like the split's own ankle bound, an allocation bound, not a joint
        // limit; Status::torque_saturated means a torque at its joint limit.)
        if (ds_state() != nullptr)
          limit_ankles_to_soles(tau, workspace_.ns.jacobian, est_.foot_force, cfg().robot.chain.half_foot_width,
                                cfg().limits.blend_sole_fraction);
      } else {
        blending_ = false;
      }
    }
    // The one torque clamp of the tick. No NaN reaches it: the phase torque is finite
    // (phase_torque) and the blend adds a finite offset times a weight in (0, 1], which can at most
    // overflow to +-inf; the clamp bounds that too.
    for (int i = 0; i < 4; ++i) {
      const Scalar lim = cfg().limits.torque(i);
      if (!(tau(i) < lim) || !(Scalar(-lim) < tau(i))) {  // at or beyond the limit
        tau(i) = clamp_abs(tau(i), lim);
        st |= Status::torque_saturated;
      }
    }
    prev2_tau_ = prev_tau_;
    prev_tau_ = last_tau_;
    prev_cop_ = last_cop_;
    last_tau_ = tau;
    if (tau_ticks_ < 3) ++tau_ticks_;
    last_cop_ = est_.cop;
    have_last_ = true;
    cmd.tau = tau;
    cmd.status = st;
    cmd.elapsed = time_;
    cmd.time = time_.seconds<Scalar>();
  }

  /// The torque a phase switch continues from (the blend's start): per joint, the median of
  /// the last three ticks' torques (the last one until three exist). A one-tick outlier is
  /// not carried into the new phase for blend_time: a contact glitch of Box2D jolted the joint
  /// rates for one tick, the law's damping turned it into a 4 N m jump of tau_phi on the tick
  /// before a lift-off, and the single support, blended from it, started with its hips 2.9 N m
  /// off and the swing foot pressed down (4 ticks of latency; docs/robustness.md, "Contact
  /// transients at the switches", 2). For a smooth torque it is one tick older than the last.
  Vec4 switch_torque() const noexcept {
    if (tau_ticks_ < 3) return last_tau_;
    Vec4 out;
    for (int i = 0; i < 4; ++i) {
      const Scalar a = prev2_tau_(i), b = prev_tau_(i), c = last_tau_(i);
      const Scalar lo = a < b ? a : b, hi = a < b ? b : a;
      out(i) = c < lo ? lo : (hi < c ? hi : c);  // the median of a, b, c
    }
    return out;
  }

  // The immutable model.
  Model model_;
  // The state of a run.
  Offsets offsets_;
  Sensing sensing_;
  SensingEstimate sensing_est_{};
  Forces applied_ = Forces::Zero();  // the model's offsets as subtracted (sensing.model_quantum)
  int model_wait_ = 0;
  Forces forces_ = Forces::Zero();  // this tick's readings less the offsets
  Forces filtered_ = Forces::Zero();  // the low-pass state (sensing.force_filter_hz)
  Forces unfiltered_ = Forces::Zero();  // this frame's readings less offsets, before the low-pass
  bool have_filter_ = false;
  Monitor monitor_;
  typename Monitor::Check check_{};
  bool have_check_ = false;
  IntegralCopLaw<Scalar> ds_law_;
  IntegralCopLaw<Scalar> ss_law_;
  Machine machine_;
  Duration time_{};  ///< since reset, exact
  PhaseState state_{};           ///< the current phase behaviour's state
  Phase state_phase_ = Phase::balance;  ///< the phase `state_` was built for
  // What stage 1 measured this tick (member storage, written in place).
  typename Estimator::Estimate est_{};
  Duration step_{};
  Scalar phi_ = Scalar(0);
  Scalar phi_dot_ = Scalar(0);
  bool control_ok_ = false, sensors_ok_ = false, cop_ok_ = false, integrate_ = false;
  int lift_off_wait_ = 0;  ///< ticks the shift guard has waited on a suspect zero reading
  int offset_wait_ = 0;    ///< ticks the shift guard has waited on an offset step of the lifting foot
  int offset_wait_followed_ = 0;  ///< ... and, after that, on one the force sum held (pending_followed)
  std::uint32_t zero_mask_ = 0;  ///< cells whose raw reading is inside the zero band (this frame)
  std::uint32_t suspect_mask_ = 0;  ///< zero cells of a foot with another loaded cell (scan_zero_cells)
  std::uint32_t dead_mask_ = 0;  ///< cells track_dead_cells failed (given to the monitor as unusable)
  std::uint32_t loaded_mask_ = 0;  ///< cells the monitor passes that carry load (valid while zero_mask_ != 0)
  Forces before_zero_ = Forces::Zero();  ///< each cell's last raw reading outside the zero band [N]
  int dead_ticks_[points] = {};  ///< consecutive ticks a cell's dead-cell test held
  typename Allocator::Workspace workspace_{};
  // History for the bumpless switches.
  bool have_last_ = false;
  Vec4 last_tau_ = Vec4::Zero();
  Vec4 prev_tau_ = Vec4::Zero();
  Vec4 prev2_tau_ = Vec4::Zero();  ///< the torque of the tick before prev_tau_'s
  int tau_ticks_ = 0;             ///< ticks of torque history (0..3; switch_torque())
  std::uint32_t fault_set_ = 0;   ///< failed or dead cells as of the last tick (load_deviation())
  Duration fault_changed_at_{};   ///< time_ when fault_set_ last changed
  Scalar last_cop_ = Scalar(0);
  Scalar prev_cop_ = Scalar(0);
  Scalar last_phi_ = Scalar(0);
  Vec4 blend_offset_ = Vec4::Zero();
  bool restart_blend_ = false;  // a behaviour change inside a phase (the safe landing's end)
  bool blending_ = false;   ///< a switch's torque offset is fading out
  Duration blend_start_{};  ///< time_ of that switch
};

}  // namespace poise
