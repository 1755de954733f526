// SPDX-License-Identifier: MIT
#pragma once

/// @file stepping_runner.hpp
/// Closed-loop scenario runner: poise::LateralSteppingController (or the trajectory-replay
/// baseline) driving a plant (plant.hpp: Box2D or MuJoCo, SteppingScenario::engine) on a
/// slope, with a summary of the run. One runner for every engine: the scenario (slope
/// schedule, faults, noise, latency, pushes), the metrics, the summary and the CSV are the
/// same whichever engine simulates. Linked by the CLI `poise-lateral-stepping`, the stepping
/// tests (tests/box2d, tests/mujoco) and benchmarks. SI units and the signs of
/// docs/conventions.md throughout.
///
/// Controllers (SteppingController):
/// - `cop`: LateralSteppingConfig defaults, single support by law (17) on the support
///   foot's CoP (the paper's method).
/// - `experiment`: the same with `single_support_mode = SingleSupportMode::experiment`
///   (support ankle position-controlled, Section V.B).
/// - `replay`: the conventional method the paper argues against. The `cop` controller is
///   first run on flat ground (alpha = 0, same robot, duration, seed) and theta(t),
///   thetadot(t) are recorded every tick; then, on the requested slope, that trajectory is
///   played back by a joint PD (SteppingScenario::replay_gains), with no CoP feedback. The
///   flat recording is cached for the life of the process (keyed by everything it depends
///   on), so a second replay of the same robot does not pay for it again.
///
/// What the controller is told of the robot: the plant's own dimensions and masses
/// (`robot.to_closed_chain_params(true)`, mass_scale applied), each replaced by its
/// SteppingScenario::model override when one is given (a plant the controller does not know
/// exactly). The controller's settings are built from that model by
/// poise::make_stepping_config, then `configure` is applied. (Before the builder, the
/// controller was always told the nominal mass_scale 1 and x_f = 0.07 m, so `mass_scale`
/// and `half_stance` were plant-only mismatches; use the overrides for that now.) The slope
/// is never given to any controller.
///
/// Disturbances (disturbances.hpp): load-cell noise and faults, latency and dropout act on
/// the measurement given to the controller (replay: latency and dropout on its joint
/// readings; the load cells are only logged); pushes act on the plant; `torque_limit` caps
/// the controller's per-joint limits and the plant's actuator limit. The replay's flat
/// recording is made without faults, pushes, latency or dropout (same noise and seed).

#include <poise_sim/plant.hpp>
#include <poise_sim/disturbances.hpp>
#include <poise_sim/robot_model.hpp>
#include <poise_sim/scenario.hpp>

#include <poise/control/lateral_stepping_controller.hpp>
#include <poise/control/phase_machine.hpp>
#include <poise/analysis/stepping_config_builder.hpp>

#include <array>
#include <cstdint>
#include <functional>
#include <map>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace poise_sim {

/// Which controller drives the plant.
enum class SteppingController : std::uint8_t { cop = 0, experiment = 1, replay = 2 };

/// The scalar type of the controller (cop / experiment): what a PC runs (double) or what a
/// microcontroller runs (float). The plant, the channel and the metrics stay double; a float
/// controller gets the measurement rounded to float and its command is widened back.
enum class SteppingScalar : std::uint8_t { double_precision = 0, single_precision = 1 };
/// "double" / "float".
const char* scalar_name(SteppingScalar s) noexcept;
/// Inverse of scalar_name (exact); std::nullopt otherwise.
std::optional<SteppingScalar> parse_scalar(std::string_view name) noexcept;

/// "cop", "experiment", "replay".
const char* controller_name(SteppingController c) noexcept;
/// Inverse of controller_name (exact, lower case); std::nullopt otherwise.
std::optional<SteppingController> parse_controller(std::string_view name) noexcept;

/// What the runner passes to SteppingScenario::on_tick after every control tick.
struct SteppingTick {
  long long index = 0;        ///< tick number, 0 for the first step
  double time = 0.0;          ///< [s] simulated time after the step
  double slope = 0.0;         ///< [rad] alpha applied in this step
  const Sensors* sensors = nullptr;  ///< the plant's readings (truth included)
  /// The controller's command (cop / experiment); nullptr for replay.
  const poise::SteppingCommand<double>* command = nullptr;
  std::array<double, 4> tau{};  ///< [N m] torque commanded for the next step (RA RH LH LA)
  poise::Phase phase = poise::Phase::balance;  ///< controller phase (replay: the recording's)
  double cop = 0.0;           ///< [m] measured total CoP (nominal sensor geometry)
  double cop_ref = 0.0;       ///< [m] CoP reference (replay: the recording's)
  double phi = 0.0;           ///< [rad] eq. (25) from the joint angles
  int steps_completed = 0;    ///< as in SteppingSummary::steps_completed, so far
  bool fallen = false;        ///< Plant::fallen() after this step
  /// The measurement given to the controller this tick (after noise, faults, latency and
  /// dropout; replay: the one its joint PD used).
  const SteppingInput* measurement = nullptr;
};

/// What the controller is told of the robot where it differs from the plant (nullopt: the
/// plant's value). Lengths [m], masses [kg] (before mass_scale), mass_scale [-].
struct ModelOverrides {
  std::optional<double> half_stance;      ///< x_f
  std::optional<double> half_foot_width;  ///< l_f (also the force sensors' geometry)
  std::optional<double> leg_length;       ///< L
  std::optional<double> leg_com;          ///< l
  std::optional<double> half_hip_width;   ///< l_B
  std::optional<double> body_mass;        ///< M
  std::optional<double> leg_mass;         ///< m
  std::optional<double> foot_mass;        ///< m_f
  std::optional<double> mass_scale;       ///< multiplies the three masses
  /// True when any override is set.
  bool any() const noexcept {
    return half_stance || half_foot_width || leg_length || leg_com || half_hip_width || body_mass || leg_mass ||
           foot_mass || mass_scale;
  }
};

/// The model the controller is told: `plant` with mass_scale applied, then each override.
poise::ClosedChainParams<double> controller_model(const RobotParams& plant, const ModelOverrides& model);

/// One closed-loop run.
struct SteppingScenario {
  /// The physics engine of the plant (engines.hpp): Box2D by default.
  Engine engine = Engine::box2d;
  /// The plant. Defaults: the paper's robot (robot_model.hpp). See the file comment for
  /// which fields the controller is told.
  RobotParams robot{};
  /// What the controller is told where it differs from `robot` (see the file comment).
  ModelOverrides model{};
  /// How the controller's law (26) gains are set by make_stepping_config (pole placement on
  /// the model by default).
  poise::DoubleSupportGainRule gain_rule = poise::DoubleSupportGainRule::pole_placement;
  /// alpha(t) [rad]. Default: flat.
  SlopeSchedule slope{};
  /// How the slope is reported in the summary ("0.2" or "0:0,30:0.2,..."); empty: derived
  /// from `slope` (one point: the number, else the schedule text).
  std::string slope_label;
  double duration = 120.0;    ///< [s] simulated time (> 0)
  SteppingController controller = SteppingController::cop;
  /// Scalar of the cop / experiment controller (replay ignores it; its flat recording is
  /// always made with the double controller).
  SteppingScalar scalar = SteppingScalar::double_precision;
  /// 0: deterministic nominal run (force_noise and dropout must then be 0). Otherwise the
  /// seed of a std::mt19937_64 that draws the initial sway angle uniformly in
  /// +-initial_phi_spread and then, if force_noise > 0, Gaussian noise on the four measured
  /// forces (four draws per tick); the dropout draws come from a second stream derived from
  /// the seed (MeasurementChannel).
  std::uint64_t seed = 0;
  double initial_phi_spread = 0.005;  ///< [rad] used only with seed != 0
  double force_noise = 0.0;           ///< [N] load-cell noise std (needs seed != 0), <= 100
  /// Load-cell faults on the controller's measurement, after the noise, in this order.
  std::vector<SensorFault> faults;
  /// Measurements reach the controller this many control periods late (ring buffer; the
  /// first frame is repeated until enough have been taken), 0..10000.
  int latency_ticks = 0;
  /// The latency the controller is told (SteppingDesign::latency = ticks * dt), 0..50;
  /// independent of the plant's latency_ticks.
  int model_latency_ticks = 0;
  /// Turns off the estimators for a real robot's sensors that the library uses by default
  /// (docs/robustness.md): load-cell offset estimation, the 20 Hz force low-pass and the
  /// 3 ms untold-latency margin in the hips' design (demo: --ideal-sensors).
  bool ideal_sensors = false;
  /// The model-based contact sensing (poise::ContactSensing, sensing.model) replaces the
  /// rule-based offset estimation (sensing.offsets off): --sensing model.
  bool sensing_model = false;
  /// Start-up tare: before the run the controller is given 200 readings of the robot held in
  /// the air (the measurement path's noise and the faults active at t = 0 on zero force),
  /// LateralSteppingController::tare.
  bool tare = false;
  /// Probability in [0, 1) that a measurement frame is lost: the controller then gets the
  /// previously delivered frame again with `stale = true` (needs seed != 0).
  double dropout = 0.0;
  /// Lateral impulses on the body link (+x toward the left foot).
  std::vector<LateralPush> pushes;
  /// [N m] caps LateralSteppingConfig::torque_limit (each joint: min(limit, cap), applied
  /// after `configure`) and the plant's RobotParams::torque_limit (min) alike; the
  /// generalized limits of the balance laws are unchanged. nullopt: no cap. In (0, 1000].
  std::optional<double> torque_limit;
  /// Replay: keep the flat recording in the process-wide cache (the Monte Carlo turns it
  /// off: every episode has its own robot).
  bool replay_cache = true;
  /// Write one CSV row every `csv_every` ticks to this file (empty: no CSV). Columns:
  /// csv_header().
  std::string csv_path;
  int csv_every = 1;
  /// Keep simulating this long after a fall [s] (for logs and figures; the controller keeps
  /// running, usually in its safe state). The metrics stop at the fall.
  double post_fall_time = 0.5;
  /// Called after every control tick (optional): logging, pushes (robot.apply_impulse).
  std::function<void(Plant&, const SteppingTick&)> on_tick;
  /// Called with the exact measurement given to the controller, just before every update
  /// (cop / experiment): records traces (benchmarks/ replays them for the worst-case mode).
  std::function<void(const poise::SteppingMeasurement<double, 4>&)> on_measurement;
  /// Optional change of the controller configuration (cop / experiment, and the flat run of
  /// replay), applied to the settings make_stepping_config built for the model (see the file
  /// comment); single_support_mode follows `controller` afterwards.
  std::function<void(poise::LateralSteppingConfig<double>&)> configure;
  /// The same for a float controller (scalar == single_precision; `configure` is then not
  /// used: a double configuration cannot be narrowed field by field here).
  std::function<void(poise::LateralSteppingConfig<float>&)> configure_float;
  /// Replay: joint PD gains (RA, RH, LH, LA), tau = kp (theta_rec - theta) + kd (thetadot_rec
  /// - thetadot). Stiffer than run_pd_hold's, ankle damping below 2 I_foot / dt.
  PdGains replay_gains = default_replay_gains();
  /// Replay: also add the recorded torques as feedforward (off: pure position playback,
  /// the conventional method).
  bool replay_feedforward = false;
  /// Experiment controller: support-ankle offset profile (amplitude [rad], up, hold, down
  /// [s]) instead of LateralSteppingConfig::experiment_ankle's default; applied after
  /// `configure`.
  std::optional<std::array<double, 4>> experiment_ankle;
  SimConfig sim{};            ///< plant settings (initial_slope and phi0 are set by the runner)

  static PdGains default_replay_gains() noexcept {
    PdGains g;
    g.kp = {60.0, 200.0, 200.0, 60.0};
    g.kd = {0.8, 5.0, 5.0, 0.8};
    return g;
  }

  /// Empty when valid, otherwise one "field: reason" per line.
  std::string validate() const;
};

/// Result of run_stepping().
struct SteppingSummary {
  std::string error;          ///< non-empty: invalid scenario or internal error (nothing ran)
  /// The controller refused the settings built for its model (LateralSteppingConfig::
  /// validate(); `error` says which): nothing ran. A property of the robot, not a failure.
  bool config_refused = false;
  std::string engine;         ///< the plant's engine: "box2d" or "mujoco"
  /// MuJoCo: its settings (to_string(MujocoSettings), parse_mujoco_settings' form); empty
  /// for Box2D.
  std::string mujoco_settings;
  std::string controller;     ///< "cop", "experiment", "replay"
  std::string scalar;         ///< the controller's scalar: "double" or "float" (replay: "double")
  std::string slope;          ///< slope label (number or schedule text)
  bool slope_is_schedule = false;  ///< the label is a schedule, not a number
  double slope_value = 0.0;   ///< [rad] the constant slope (schedule: alpha at t = 0)
  double duration_s = 0.0;    ///< [s] requested
  std::uint64_t seed = 0;
  double force_noise = 0.0;   ///< [N] force noise std used (0 unless seed != 0)
  double initial_phi = 0.0;   ///< [rad] sway angle of the build pose (0 unless seed != 0)
  std::vector<SensorFault> faults;    ///< as given
  std::vector<LateralPush> pushes;    ///< as given
  int latency_ticks = 0;
  double dropout = 0.0;
  long long dropped_frames = 0;       ///< frames lost to dropout (whole run)
  std::optional<double> torque_limit; ///< [N m] the cap, if any
  /// The controller entered its safe state (Phase::safe) at some point of the run (also
  /// after a fall: compare the times). Never for replay.
  bool reached_safe_state = false;
  std::optional<double> safe_state_time_s;  ///< [s] first tick in the safe phase
  std::string safe_state_transition;  ///< "safety" or "timeout" (empty if never)
  std::uint32_t safe_state_status = 0;  ///< Command::status | cop_status | sensor_status on that tick
  /// OR of Command::status, cop_status and sensor_status over every tick before any fall
  /// (e.g. the sensor monitor's sensor_fault / reconstructed / cop_held / sensor_lost bits).
  std::uint32_t status_seen = 0;
  /// Earliest start of a fault or push [s]; nullopt without any.
  std::optional<double> first_fault_time_s;
  /// steps_completed when the first fault / push began, and the steps completed after it
  /// (before any fall); nullopt without faults or pushes, or when the run ended before it.
  std::optional<int> steps_before_first_fault;
  std::optional<int> steps_after_first_fault;
  RobotParams robot{};
  /// The model the controller was told (controller_model) and its shift threshold [m] (the
  /// shipped guard's, from make_stepping_config unless `configure` changed it).
  poise::ClosedChainParams<double> model{};
  double shift_threshold = 0.0;
  /// Experiment controller: the support-ankle profile used (amplitude, up, hold, down).
  std::optional<std::array<double, 4>> experiment_ankle;

  bool fell = false;
  std::optional<double> fall_time_s;  ///< [s]
  std::uint32_t fall_reason = fall_none;  ///< FallReason bits
  std::string fall_phase;     ///< controller phase (replay: the recording's) at the fall
  /// cop / experiment: Command::steps_completed (single-support phases ended by touchdown).
  /// replay: the recording's steps whose touchdown was played back before any fall and whose
  /// swing foot really left the ground (>= 30 ms; compare steps_observed: extra lift-offs
  /// show as steps_observed > steps_completed).
  int steps_completed = 0;
  int steps_right_support = 0;  ///< of those, steps on the right foot (left foot swung)
  int steps_left_support = 0;
  /// From the ground truth, for every controller: a foot left the ground for >= 30 ms and
  /// came back for >= 30 ms while the robot had not fallen.
  int steps_observed = 0;
  double sim_time_s = 0.0;    ///< [s] simulated (post-fall time included)
  double wall_time_s = 0.0;   ///< [s] wall clock of the loop (plant + controller + logging)
  double realtime_factor = 0.0;  ///< sim_time_s / wall_time_s
  /// RMS of cop_ref - cop over every tick of the shift_to_left / shift_to_right phases
  /// before any fall [mm] (replay: the recording's phases and reference).
  double cop_tracking_rms_mm = 0.0;
  double cop_tracking_max_mm = 0.0;  ///< max |cop_ref - cop| over the same ticks [mm]
  long long cop_tracking_ticks = 0;
  double mean_phi_rad = 0.0;      ///< mean of phi over all ticks before any fall
  double max_abs_phi_rad = 0.0;   ///< max |phi| over the same ticks
  /// Median / 99th percentile / max of the wall time of one controller update
  /// (steady_clock around update(); replay: around the PD) [ns].
  double controller_update_ns_median = 0.0;
  double controller_update_ns_p99 = 0.0;
  double controller_update_ns_max = 0.0;
  /// Largest sideways slide of a foot while it stayed on the ground [mm] (truth).
  double max_foot_slip_mm = 0.0;
  /// [mm] largest horizontal displacement of either foot's ankle from its start position
  /// over the run, on the ticks that foot touches the ground (a swing in the air is not
  /// drift).
  double max_foot_drift_mm = 0.0;
  /// The controller's load-cell offsets at the end of the run [N], RO RI LI LO (replay: 0).
  bool tare = false;  ///< the start-up tare ran (SteppingScenario::tare)
  bool ideal_sensors = false;  ///< SteppingScenario::ideal_sensors
  bool sensing_model = false;  ///< SteppingScenario::sensing_model
  /// sensing_model: the double-support ticks (after 1 s, not fallen) on which the true CoP
  /// (the plant's forces) lay within 2 sigma of the model's CoP, their count, the median sigma [m]
  long long calibration_ticks = 0;
  double calibration_coverage = 0.0;
  double median_cop_std = 0.0;
  int model_latency_ticks = 0;  ///< the latency the controller was told [ticks]
  std::array<double, 4> estimated_offsets_n{};
  int offset_steps_detected = 0;  ///< offsets taken from steps the force sum followed
  /// Final ankle positions minus the initial ones, max over both feet [mm] (in-place drift).
  double max_ankle_drift_mm = 0.0;
  std::array<double, 4> max_abs_tau_nm{};  ///< applied torques, RA RH LH LA [N m]
  double saturated_fraction = 0.0;  ///< ticks with any plant torque clamp / ticks
  long long ticks = 0;
  /// Replay only: the flat recording's outcome and cost.
  struct Replay {
    bool used = false;
    bool reference_fell = false;      ///< the flat cop run fell (its last sample is held)
    int reference_steps = 0;          ///< steps of the flat cop run
    double reference_wall_time_s = 0.0;  ///< 0 when the recording came from the cache
    bool from_cache = false;
    bool feedforward = false;
    PdGains gains{};
  } replay;
};

/// "fell" (the robot fell), "safe" (no fall, the controller reached its safe state) or
/// "stepping" (neither).
const char* outcome_name(const SteppingSummary& summary) noexcept;

/// Run one scenario. Never throws; on invalid input or an internal error the summary's
/// `error` is set.
SteppingSummary run_stepping(const SteppingScenario& scenario);

/// The first interval [start, end) [s] of each phase entered in a run of `scenario` (its
/// on_tick is replaced), e.g. to time a fault or a push in a given phase.
struct PhaseIntervals {
  std::map<poise::Phase, std::pair<double, double>> first;
  SteppingSummary summary;  ///< of that run
};
PhaseIntervals first_phase_intervals(SteppingScenario scenario);

/// Drop the cached flat recordings of replay.
void clear_replay_cache();

/// The summary as one JSON object (keys as the field names; fall_time_s null if none,
/// `slope` a number or the schedule string, non-finite numbers as null).
std::string to_json(const SteppingSummary& summary);

/// The CSV header line (no newline). Required columns first: t, phase, cop_ref, cop, phi,
/// com_x, com_y, tau_RA, tau_RH, tau_LH, tau_LA, F_RO, F_RI, F_LI, F_LO, slope; then
/// phase_id, steps, fallen, and the truth needed to draw the robot: ankle_R_x, ankle_R_y,
/// ankle_L_x, ankle_L_y, foot_R_angle, foot_L_angle, hip_R_x, hip_R_y, hip_L_x, hip_L_y,
/// body_tilt, contact_R, contact_L, plus half_foot_width, foot_height (constant columns);
/// then what the controller was given: meas_RO, meas_RI, meas_LI, meas_LO [N] (after noise,
/// faults, latency, dropout; nan for a nan fault), stale (0/1), status (Command::status |
/// cop_status | sensor_status bits; replay 0), H_R, H_L, swing_target_x, swing_x, and the
/// joint angles and rates given to the controller: meas_theta_RA..LA [rad],
/// meas_thetadot_RA..LA [rad/s]. `phase` is the name (poise::phase_name), `phase_id` its
/// number.
const char* csv_header() noexcept;

}  // namespace poise_sim
