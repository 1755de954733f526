// SPDX-License-Identifier: MIT
#include <poise_sim/stepping_runner.hpp>

#include <poise_sim/engines.hpp>

#include <poise/model/closed_chain.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <exception>
#include <map>
#include <memory>
#include <mutex>
#include <random>
#include <utility>
#include <vector>

namespace poise_sim {

namespace {

using Controller = poise::LateralSteppingController<double>;
using Clock = std::chrono::steady_clock;

bool finite_positive(double v) { return std::isfinite(v) && v > 0.0; }
bool finite_non_negative(double v) { return std::isfinite(v) && v >= 0.0; }

void require(std::string& out, bool ok, const char* field, const std::string& reason) {
  if (ok) return;
  out += field;
  out += ": ";
  out += reason;
  out += '\n';
}

/// The flat-ground recording replayed by the `replay` controller.
struct Recording {
  std::vector<std::array<double, 4>> theta;
  std::vector<std::array<double, 4>> theta_dot;
  std::vector<std::array<double, 4>> tau;
  std::vector<poise::Phase> phase;
  std::vector<double> cop_ref;
  std::vector<int> steps_completed;
  bool fell = false;
  int steps = 0;
  double wall_time = 0.0;
  std::size_t size() const noexcept { return theta.size(); }
};

std::mutex& cache_mutex() {
  static std::mutex m;
  return m;
}
std::map<std::string, std::shared_ptr<const Recording>>& cache() {
  static std::map<std::string, std::shared_ptr<const Recording>> c;
  return c;
}

/// Everything the flat recording depends on (scenarios with a `configure` hook are not
/// cached: a std::function cannot be compared).
std::string recording_key(const SteppingScenario& sc) {
  const RobotParams& r = sc.robot;
  const SimConfig& s = sc.sim;
  const MujocoSettings& mj = s.mujoco;
  char buf[1536];
  std::snprintf(buf, sizeof buf,
                "%s | %.17g %.17g %.17g %.17g %.17g %.17g %.17g %.17g %.17g %.17g %.17g %.17g %.17g "
                "%.17g %.17g | %.17g %.17g %d %d %.17g %.17g %.17g %.17g %.17g %.17g | %.17g %llu "
                "%.17g %.17g | %d %d %.17g %d %d %.17g %.17g %.17g %.17g %.17g %.17g %.17g %.17g %.17g %d",
                engine_name(sc.engine), r.body_mass, r.leg_mass, r.foot_mass, r.mass_scale, r.leg_length,
                r.leg_com, r.half_hip_width, r.body_height, r.half_foot_width, r.foot_height, r.half_stance,
                r.armature, r.friction, r.torque_limit, sc.torque_limit ? *sc.torque_limit : 0.0,
                s.box2d.scale, s.dt, s.box2d.velocity_iterations, s.box2d.position_iterations, s.gravity,
                s.initial_lift, s.ground_half_length, s.fall_tilt_limit, s.fall_com_height, 0.0, sc.duration,
                static_cast<unsigned long long>(sc.seed), sc.initial_phi_spread, sc.force_noise, mj.substeps,
                mj.elliptic_cone ? 1 : 0, mj.impratio, mj.noslip_iterations, mj.iterations, mj.tolerance,
                mj.solref[0], mj.solref[1], mj.solimp[0], mj.solimp[1], mj.solimp[2], mj.solimp[3],
                mj.solimp[4], mj.edge_radius, static_cast<int>(mj.armature));
  // The controller's model (the flat run's settings are built from it) and gain rule.
  const poise::ClosedChainParams<double> m = controller_model(sc.robot, sc.model);
  char model_buf[512];
  std::snprintf(model_buf, sizeof model_buf, " | %.17g %.17g %.17g %.17g %.17g %.17g %.17g %.17g %d %d", m.body_mass,
                m.leg_mass, m.foot_mass, m.leg_length, m.leg_com, m.half_hip_width, m.half_foot_width,
                m.half_stance, static_cast<int>(sc.gain_rule), sc.ideal_sensors ? 1 : 0);
  if (sc.sensing_model) std::strncat(model_buf, " model", sizeof model_buf - std::strlen(model_buf) - 1);
  return std::string(buf) + model_buf;
}

template <typename T>
void apply_configure(const SteppingScenario& sc, poise::LateralSteppingConfig<T>& cfg);
template <>
void apply_configure(const SteppingScenario& sc, poise::LateralSteppingConfig<double>& cfg) {
  if (sc.configure) sc.configure(cfg);
}
template <>
void apply_configure(const SteppingScenario& sc, poise::LateralSteppingConfig<float>& cfg) {
  if (sc.configure_float) sc.configure_float(cfg);
}

/// The controller configuration for scalar T: make_stepping_config for the model the
/// controller is told (controller_model), then the scenario's configure and the controller
/// kind's settings.
template <typename T>
poise::LateralSteppingConfig<T> controller_config_for(const SteppingScenario& sc, SteppingController kind) {
  const poise::ClosedChainParams<double> model = controller_model(sc.robot, sc.model);
  poise::ClosedChainParams<T> chain;
  chain.body_mass = T(model.body_mass);
  chain.leg_mass = T(model.leg_mass);
  chain.foot_mass = T(model.foot_mass);
  chain.leg_length = T(model.leg_length);
  chain.leg_com = T(model.leg_com);
  chain.half_hip_width = T(model.half_hip_width);
  chain.half_foot_width = T(model.half_foot_width);
  chain.half_stance = T(model.half_stance);
  poise::SteppingDesign<T> design;
  design.gain_rule = sc.gain_rule;
  design.latency = T(sc.model_latency_ticks * sc.sim.dt);
  design.control_period = T(sc.sim.dt);
  // The library's defaults include the estimators for a real robot's sensors; --ideal-sensors
  // turns the three off (the settings before they became the default).
  if (sc.ideal_sensors) design.latency_margin = T(0);
  poise::LateralSteppingConfig<T> cfg = poise::make_stepping_config(chain, T(9.81), design);
  if (sc.ideal_sensors) {
    cfg.sensing.offsets.enabled = false;
    cfg.sensing.force_filter_hz = T(0);
  }
  if (sc.sensing_model) {
    cfg.sensing.model.enabled = true;
    cfg.sensing.offsets.enabled = false;
  }
  apply_configure(sc, cfg);
  if (kind == SteppingController::experiment && sc.experiment_ankle) {
    const auto& e = *sc.experiment_ankle;
    cfg.single_support.experiment.ankle.amplitude = T(e[0]);
    cfg.single_support.experiment.ankle.up_time = T(e[1]);
    cfg.single_support.experiment.ankle.hold_time = T(e[2]);
    cfg.single_support.experiment.ankle.down_time = T(e[3]);
  }
  cfg.single_support.mode = kind == SteppingController::experiment
                                ? poise::SingleSupportMode::experiment
                                : poise::SingleSupportMode::cop;
  if (sc.torque_limit) {
    for (int i = 0; i < 4; ++i) cfg.limits.torque(i) = std::min(cfg.limits.torque(i), T(*sc.torque_limit));
  }
  return cfg;
}

/// The cop / experiment controller in the scenario's scalar: double as it is, float fed the
/// measurement rounded to float, its command widened back to double for the runner.
class ScenarioController {
 public:
  ScenarioController(const SteppingScenario& sc, SteppingController kind) {
    if (sc.scalar == SteppingScalar::single_precision) {
      single_ = std::make_unique<poise::LateralSteppingController<float>>(
          controller_config_for<float>(sc, kind));
    } else {
      double_ = std::make_unique<Controller>(controller_config_for<double>(sc, kind));
    }
  }
  bool valid() const { return single_ ? single_->valid() : double_->valid(); }
  void tare(const SteppingInput& m) {
    if (double_) double_->tare(m.forces);
    else single_->tare(m.forces.cast<float>());
  }
  std::array<double, 4> offsets() const {
    std::array<double, 4> o{};
    for (int i = 0; i < 4; ++i)
      o[static_cast<std::size_t>(i)] =
          double_ ? (double_->config().sensing.model.enabled ? double_->sensing_estimate().offsets(i)
                                                             : double_->load_cell_offsets().offsets()(i))
                  : double(single_->config().sensing.model.enabled ? single_->sensing_estimate().offsets(i)
                                                                   : single_->load_cell_offsets().offsets()(i));
    return o;
  }
  int offset_steps() const {
    if (double_ && double_->config().sensing.model.enabled) return double_->sensing_estimate().changes;
    if (single_ && single_->config().sensing.model.enabled) return single_->sensing_estimate().changes;
    return double_ ? double_->load_cell_offsets().steps_detected() : single_->load_cell_offsets().steps_detected();
  }
  std::string validation() const {
    return single_ ? single_->validation().to_string() : double_->validation().to_string();
  }
  poise::SteppingCommand<double> update(const SteppingInput& m) {
    if (double_) return double_->update(m);
    poise::LateralSteppingController<float>::Measurement mf;
    mf.theta = m.theta.cast<float>();
    mf.theta_dot = m.theta_dot.cast<float>();
    mf.forces = m.forces.cast<float>();
    mf.valid_mask = m.valid_mask;
    mf.dt = float(m.dt);
    mf.stale = m.stale;
    const poise::SteppingCommand<float> f = single_->update(mf);
    poise::SteppingCommand<double> c;
    c.tau = f.tau.cast<double>();
    c.phase = f.phase;
    c.support = f.support;
    c.transition = f.transition;
    c.steps_completed = f.steps_completed;
    c.status = f.status;
    c.cop_status = f.cop_status;
    c.sensor_status = f.sensor_status;
    c.failed_points = f.failed_points;
    c.law_status = f.law_status;
    c.allocator_status = f.allocator_status;
    c.cop = f.cop;
    c.cop_model = f.cop_model;
    c.cop_std = f.cop_std;
    c.sensing_settled = f.sensing_settled;
    c.cop_ref = f.cop_ref;
    c.phi = f.phi;
    c.phi_dot = f.phi_dot;
    c.tau_phi = f.tau_phi;
    c.foot_load = f.foot_load.cast<double>();
    c.support_cop = f.support_cop;
    c.swing_target = f.swing_target.cast<double>();
    c.swing_position = f.swing_position.cast<double>();
    c.time = f.time;
    c.elapsed = f.elapsed;
    return c;
  }

 private:
  std::unique_ptr<Controller> double_;
  std::unique_ptr<poise::LateralSteppingController<float>> single_;
};

/// The plant's parameters: the scenario's robot with the torque cap applied.
RobotParams plant_params(const SteppingScenario& sc) {
  RobotParams r = sc.robot;
  if (sc.torque_limit) r.torque_limit = std::min(r.torque_limit, *sc.torque_limit);
  return r;
}

const char* transition_name(poise::Transition t) noexcept {
  switch (t) {
    case poise::Transition::none: return "none";
    case poise::Transition::start_stepping: return "start_stepping";
    case poise::Transition::cop_threshold: return "cop_threshold";
    case poise::Transition::touchdown: return "touchdown";
    case poise::Transition::hold_elapsed: return "hold_elapsed";
    case poise::Transition::safety: return "safety";
    case poise::Transition::timeout: return "timeout";
    case poise::Transition::steps_done: return "steps_done";
  }
  return "unknown";
}

/// CSV output with a large buffer; rows every `every` ticks.
class CsvWriter {
 public:
  CsvWriter() = default;
  CsvWriter(const CsvWriter&) = delete;
  CsvWriter& operator=(const CsvWriter&) = delete;
  ~CsvWriter() { close(); }

  bool open(const std::string& path, std::string& error) {
    file_ = std::fopen(path.c_str(), "w");
    if (file_ == nullptr) {
      error = "cannot open the CSV file \"" + path + "\" for writing";
      return false;
    }
    std::setvbuf(file_, nullptr, _IOFBF, 1 << 16);
    std::fprintf(file_, "%s\n", csv_header());
    return true;
  }
  bool is_open() const noexcept { return file_ != nullptr; }
  void row(const SteppingTick& t, const RobotParams& rp, bool stale, std::uint32_t status) {
    const Sensors& s = *t.sensors;
    const SteppingInput& m = *t.measurement;
    const GroundTruth& g = s.truth;
    const double lb = rp.half_hip_width;
    const double c = std::cos(g.body_tilt);
    const double sn = std::sin(g.body_tilt);
    std::fprintf(file_,
                 "%.4f,%s,%.6g,%.6g,%.6g,%.6g,%.6g,%.5g,%.5g,%.5g,%.5g,%.5g,%.5g,%.5g,%.5g,%.6g,"
                 "%d,%d,%d,%.6g,%.6g,%.6g,%.6g,%.6g,%.6g,%.6g,%.6g,%.6g,%.6g,%.6g,%d,%d,%.6g,%.6g,"
                 "%.5g,%.5g,%.5g,%.5g,%d,%u,%.6g,%.6g,%.7g,%.7g,%.8g,%.8g,%.8g,%.8g,%.6g,%.6g,%.6g,%.6g,%.6g,%.6g\n",
                 t.time, poise::phase_name(t.phase), t.cop_ref, t.cop, t.phi, g.com_x, g.com_y,
                 t.tau[0], t.tau[1], t.tau[2], t.tau[3], s.force[0], s.force[1], s.force[2],
                 s.force[3], t.slope, static_cast<int>(t.phase), t.steps_completed,
                 t.fallen ? 1 : 0, g.ankle_x[0], g.ankle_y[0], g.ankle_x[1], g.ankle_y[1],
                 g.foot_angle[0], g.foot_angle[1], g.hip_mid_x - lb * c, g.hip_mid_y - lb * sn,
                 g.hip_mid_x + lb * c, g.hip_mid_y + lb * sn, g.body_tilt, g.contact_points[0],
                 g.contact_points[1], rp.half_foot_width, rp.foot_height, m.forces(0), m.forces(1),
                 m.forces(2), m.forces(3), stale ? 1 : 0, status, g.foot_lateral_force[0],
                 g.foot_lateral_force[1], t.command ? t.command->swing_target(0) : 0.0,
                 t.command ? t.command->swing_position(0) : 0.0, m.theta(0), m.theta(1), m.theta(2), m.theta(3),
                 m.theta_dot(0), m.theta_dot(1), m.theta_dot(2), m.theta_dot(3), t.command ? t.command->cop_model : 0.0,
                 t.command ? t.command->cop_std : 0.0);
  }
  bool close() {
    if (file_ == nullptr) return true;
    const bool ok = std::ferror(file_) == 0;
    const bool closed = std::fclose(file_) == 0;
    file_ = nullptr;
    return ok && closed;
  }

 private:
  std::FILE* file_ = nullptr;
};

/// Foot contact bookkeeping from the ground truth: observed steps and slip.
struct FootTracker {
  static constexpr int kDebounce = 30;  // ticks (30 ms at 1 kHz)
  int airborne_run = 0;
  int contact_run = 0;
  bool lifted = false;
  double anchor_x = 0.0;
  /// Returns true when a step (lift-off then a confirmed touchdown) completes this tick.
  bool update(bool contact, double ankle_x, double& max_slip) {
    if (!contact) {
      ++airborne_run;
      contact_run = 0;
      if (airborne_run >= kDebounce) lifted = true;
      return false;
    }
    airborne_run = 0;
    if (contact_run == 0) anchor_x = ankle_x;
    ++contact_run;
    max_slip = std::max(max_slip, std::fabs(ankle_x - anchor_x));
    if (lifted && contact_run >= kDebounce) {
      lifted = false;
      return true;
    }
    return false;
  }
};

double percentile(std::vector<double>& v, std::size_t n, double q) {
  if (n == 0) return 0.0;
  const auto k = static_cast<std::size_t>(std::floor(q * static_cast<double>(n - 1) + 0.5));
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(k),
                   v.begin() + static_cast<std::ptrdiff_t>(n));
  return v[k];
}

/// The closed loop shared by all controllers. `record` (optional) receives the flat
/// recording; `replay` (optional) is played back instead of running the controller.
SteppingSummary run_loop(const SteppingScenario& sc, SteppingController kind,
                         Recording* record, const Recording* replay) {
  SteppingSummary out;
  out.engine = engine_name(sc.engine);
  if (sc.engine == Engine::mujoco) out.mujoco_settings = to_string(sc.sim.mujoco);
  out.controller = controller_name(kind);
  out.scalar = kind == SteppingController::replay ? "double" : scalar_name(sc.scalar);
  out.duration_s = sc.duration;
  out.seed = sc.seed;
  out.robot = sc.robot;
  out.model = controller_model(sc.robot, sc.model);

  std::mt19937_64 rng(sc.seed);
  SimConfig sim = sc.sim;
  sim.initial_slope = sc.slope.at(0.0);
  sim.phi0 = 0.0;
  if (sc.seed != 0 && sc.initial_phi_spread > 0.0) {
    std::uniform_real_distribution<double> u(-sc.initial_phi_spread, sc.initial_phi_spread);
    sim.phi0 = u(rng);
  }
  out.initial_phi = sim.phi0;
  out.force_noise = sc.seed != 0 ? sc.force_noise : 0.0;
  out.faults = sc.faults;
  out.pushes = sc.pushes;
  out.latency_ticks = sc.latency_ticks;
  out.model_latency_ticks = sc.model_latency_ticks;
  out.tare = sc.tare;
  out.ideal_sensors = sc.ideal_sensors;
  out.sensing_model = sc.sensing_model;
  out.dropout = sc.dropout;
  out.torque_limit = sc.torque_limit;
  // The measurement path: noise from the main stream (after the initial sway angle, as
  // before faults existed), then faults, latency, dropout.
  MeasurementChannelConfig channel_config;
  channel_config.force_noise = out.force_noise;
  channel_config.faults = sc.faults;
  channel_config.latency_ticks = sc.latency_ticks;
  channel_config.dropout = sc.seed != 0 ? sc.dropout : 0.0;
  channel_config.dt = sim.dt;
  MeasurementChannel channel(channel_config, rng, sc.seed);
  // Pushes in time order (stable for equal times).
  std::vector<LateralPush> pushes = sc.pushes;
  std::stable_sort(pushes.begin(), pushes.end(),
                   [](const LateralPush& a, const LateralPush& b) { return a.time < b.time; });
  std::size_t next_push = 0;
  std::optional<double> first_fault;
  for (const SensorFault& f : sc.faults) first_fault = std::min(first_fault.value_or(f.start), f.start);
  for (const LateralPush& p : sc.pushes) first_fault = std::min(first_fault.value_or(p.time), p.time);
  out.first_fault_time_s = first_fault;

  std::unique_ptr<Plant> robot = make_plant(sc.engine, plant_params(sc), sim, &out.error);
  if (!robot) {
    if (out.error.empty()) out.error = "the robot could not be built";
    return out;
  }

  const poise::LateralSteppingConfig<double> cfg = controller_config_for<double>(sc, kind);
  out.shift_threshold = cfg.phases.shift.threshold;
  std::unique_ptr<ScenarioController> ctl;
  if (replay == nullptr) {
    ctl = std::make_unique<ScenarioController>(sc, kind);
    if (!ctl->valid()) {
      out.error = "controller configuration: " + ctl->validation();
      out.config_refused = true;
      return out;
    }
  }
  if (ctl && sc.tare) {  // the robot held in the air: zero force through the same path
    MeasurementChannelConfig air = channel_config;
    air.latency_ticks = 0;
    air.dropout = 0.0;
    MeasurementChannel held(air, std::mt19937_64(mix_seed(sc.seed ^ 0x7a7eULL)), sc.seed);
    Sensors zero = robot->sensors();
    zero.time = 0.0;
    zero.force = {0.0, 0.0, 0.0, 0.0};
    for (int i = 0; i < 200; ++i) ctl->tare(held.process(zero));
  }
  // The CoP as the controller's sensors see it (nominal geometry), for replay's log.
  const Controller::Estimator estimator(
      Controller::Geometry(cfg.robot.chain.half_stance, poise::EdgePair<double>(cfg.robot.chain.half_foot_width)),
      cfg.sensing.cop);

  CsvWriter csv;
  if (!sc.csv_path.empty() && !csv.open(sc.csv_path, out.error)) return out;

  const double dt = sim.dt;
  const auto ticks = static_cast<long long>(std::llround(sc.duration / dt));
  const auto post_fall_ticks = static_cast<long long>(std::llround(std::max(0.0, sc.post_fall_time) / dt));
  std::vector<double> update_ns(static_cast<std::size_t>(std::max(0LL, ticks)));
  std::size_t n_ns = 0;
  if (record != nullptr) {
    const auto n = static_cast<std::size_t>(std::max(0LL, ticks));
    record->theta.reserve(n);
    record->theta_dot.reserve(n);
    record->tau.reserve(n);
    record->phase.reserve(n);
    record->cop_ref.reserve(n);
    record->steps_completed.reserve(n);
  }

  const PdGains& g = sc.replay_gains;
  const std::array<double, 2> ankle0 = robot->sensors().truth.ankle_x;
  std::array<FootTracker, 2> feet;
  double max_slip = 0.0;
  double max_drift = 0.0;  // [m] over the ticks a foot is on the ground
  double err_sq = 0.0;
  double err_max = 0.0;
  long long covered_ticks = 0;       // sensing_model: the calibration (SteppingSummary)
  std::vector<float> cop_stds;
  long long err_n = 0;
  double phi_sum = 0.0;
  long long phi_n = 0;
  double phi_max = 0.0;
  long long saturated_ticks = 0;
  long long metric_ticks = 0;
  int steps = 0;
  int replay_planned = 0;            // replay: the recording's step count played back so far
  bool replay_swing_lifted = false;  // replay: the swing foot left the ground in this single support
  poise::Phase prev_phase = poise::Phase::balance;
  std::array<double, 4> tau{};
  bool fell = false;
  long long end = ticks;
  SteppingTick tick;
  poise::SteppingCommand<double> cmd;
  bool fault_seen = false;
  int steps_at_fault = 0;

  const auto start = Clock::now();
  long long k = 0;
  for (; k < end; ++k) {
    const double alpha = sc.slope.at(robot->time());
    robot->set_slope(alpha);
    // Pushes whose time falls in this step's interval [t, t + dt).
    const double t_now = static_cast<double>(k) * dt;
    while (next_push < pushes.size() && pushes[next_push].time < t_now + dt - 1e-12) {
      robot->apply_impulse(pushes[next_push].impulse);
      ++next_push;
    }
    const Sensors& s = robot->step(tau);
    const SteppingInput& m = channel.process(s);
    if (first_fault && !fault_seen && s.time >= *first_fault - 1e-9) {
      fault_seen = true;
      steps_at_fault = steps;
    }
    double cop = 0.0;
    double cop_ref = 0.0;
    poise::Phase phase = poise::Phase::balance;
    std::uint32_t status_bits = 0;
    if (ctl) {
      if (sc.on_measurement) sc.on_measurement(m);
      const auto t0 = Clock::now();
      cmd = ctl->update(m);
      const auto t1 = Clock::now();
      update_ns[n_ns++] = static_cast<double>(
          std::chrono::duration_cast<std::chrono::nanoseconds>(t1 - t0).count());
      for (int i = 0; i < 4; ++i) tau[static_cast<std::size_t>(i)] = cmd.tau(i);
      cop = cmd.cop;
      cop_ref = cmd.cop_ref;
      phase = cmd.phase;
      status_bits = static_cast<std::uint32_t>(cmd.status) | static_cast<std::uint32_t>(cmd.cop_status) |
                    static_cast<std::uint32_t>(cmd.sensor_status);
      if (!fell) out.status_seen |= status_bits;
      if (phase == poise::Phase::safe && !out.reached_safe_state) {
        out.reached_safe_state = true;
        out.safe_state_time_s = s.time;
        out.safe_state_transition = transition_name(cmd.transition);
        out.safe_state_status = status_bits;
      }
      if (!fell && cmd.steps_completed > steps) {
        if (prev_phase == poise::Phase::single_right) ++out.steps_right_support;
        if (prev_phase == poise::Phase::single_left) ++out.steps_left_support;
      }
      if (!fell) steps = cmd.steps_completed;
    } else {
      const std::size_t last = replay->size() - 1;
      const std::size_t j = std::min(static_cast<std::size_t>(k + 1), last);
      const std::size_t jr = std::min(static_cast<std::size_t>(k), last);
      const auto t0 = Clock::now();
      for (std::size_t i = 0; i < 4; ++i) {
        const int mi = static_cast<int>(i);
        tau[i] = g.kp[i] * (replay->theta[j][i] - m.theta(mi)) +
                 g.kd[i] * (replay->theta_dot[j][i] - m.theta_dot(mi));
        if (sc.replay_feedforward) tau[i] += replay->tau[jr][i];
      }
      const auto t1 = Clock::now();
      update_ns[n_ns++] = static_cast<double>(
          std::chrono::duration_cast<std::chrono::nanoseconds>(t1 - t0).count());
      cop = estimator.update(m.forces).cop;
      cop_ref = replay->cop_ref[jr];
      phase = replay->phase[jr];
      // A step of the recording counts once its touchdown is played back before any fall,
      // and only if the swing foot really left the ground during its single support.
      if (poise::is_single_support(phase)) {
        if (phase != prev_phase) replay_swing_lifted = false;
        const std::size_t swing = phase == poise::Phase::single_left ? 0 : 1;
        if (feet[swing].airborne_run >= FootTracker::kDebounce) replay_swing_lifted = true;
      }
      const int planned = replay->steps_completed[jr];
      if (!fell && planned > replay_planned) {
        replay_planned = planned;
        if (replay_swing_lifted) {
          if (prev_phase == poise::Phase::single_right) ++out.steps_right_support;
          if (prev_phase == poise::Phase::single_left) ++out.steps_left_support;
          ++steps;
        }
        replay_swing_lifted = false;
      }
    }
    // The true sway angle (the measurement may be late or stale).
    const Eigen::Vector4d theta_true(s.theta[0], s.theta[1], s.theta[2], s.theta[3]);
    const double phi = poise::ClosedChain<double>::phi(theta_true);

    const bool fallen_now = robot->fallen();
    if (!fell && !fallen_now) {
      ++metric_ticks;
      if (phase == poise::Phase::shift_to_left || phase == poise::Phase::shift_to_right) {
        const double e = cop_ref - cop;
        err_sq += e * e;
        err_max = std::max(err_max, std::fabs(e));
        ++err_n;
      }
      phi_sum += phi;
      ++phi_n;
      phi_max = std::max(phi_max, std::fabs(phi));
      for (std::size_t f = 0; f < 2; ++f) {
        if (feet[f].update(s.truth.contact_points[f] > 0, s.truth.ankle_x[f], max_slip)) {
          ++out.steps_observed;
        }
        if (s.truth.contact_points[f] > 0) max_drift = std::max(max_drift, std::fabs(s.truth.ankle_x[f] - ankle0[f]));
      }
      for (std::size_t i = 0; i < 4; ++i) {
        out.max_abs_tau_nm[i] = std::max(out.max_abs_tau_nm[i], std::fabs(s.tau[i]));
      }
      if (s.saturated != 0) ++saturated_ticks;
    }
    prev_phase = phase;

    if (record != nullptr) {
      record->theta.push_back(s.theta);
      record->theta_dot.push_back(s.theta_dot);
      record->tau.push_back(tau);
      record->phase.push_back(phase);
      record->cop_ref.push_back(cop_ref);
      record->steps_completed.push_back(steps);
    }

    if (ctl && sc.sensing_model && !fell && !fallen_now && poise::is_double_support(phase) && s.time > 1.0) {
      // Calibration of the model's CoP standard deviation against the plant's true CoP.
      const double xf = sc.robot.half_stance, lf = sc.robot.half_foot_width;
      const double pos[4] = {-(xf + lf), -(xf - lf), xf - lf, xf + lf};
      double f_sum = 0.0, moment = 0.0;
      for (std::size_t i = 0; i < 4; ++i) {
        f_sum += s.force[i];
        moment += s.force[i] * pos[i];
      }
      if (f_sum > 0.0) {
        const double truth = moment / f_sum;
        ++out.calibration_ticks;
        if (std::fabs(truth - cmd.cop_model) <= 2.0 * cmd.cop_std) ++covered_ticks;
        cop_stds.push_back(static_cast<float>(cmd.cop_std));
      }
    }
    if (csv.is_open() || sc.on_tick) {
      tick.index = k;
      tick.time = s.time;
      tick.slope = alpha;
      tick.sensors = &s;
      tick.command = ctl ? &cmd : nullptr;
      tick.tau = tau;
      tick.phase = phase;
      tick.cop = cop;
      tick.cop_ref = cop_ref;
      tick.phi = phi;
      tick.steps_completed = steps;
      tick.fallen = fallen_now;
      tick.measurement = &m;
      if (csv.is_open() && k % sc.csv_every == 0) csv.row(tick, sc.robot, m.stale, status_bits);
      if (sc.on_tick) sc.on_tick(*robot, tick);
    }

    if (fallen_now && !fell) {
      fell = true;
      out.fall_phase = poise::phase_name(phase);
      end = std::min(ticks, k + 1 + post_fall_ticks);
    }
  }
  const auto stop = Clock::now();
  if (!csv.close()) out.error = "writing the CSV file \"" + sc.csv_path + "\" failed";

  out.ticks = k;
  out.dropped_frames = channel.dropped_frames();
  if (fault_seen) {
    out.steps_before_first_fault = steps_at_fault;
    out.steps_after_first_fault = steps - steps_at_fault;
  }
  out.fell = robot->fallen();
  if (out.fell) out.fall_time_s = robot->fall_time();
  out.fall_reason = robot->fall_reason();
  out.steps_completed = steps;
  out.sim_time_s = robot->time();
  out.wall_time_s = std::chrono::duration<double>(stop - start).count();
  out.realtime_factor = out.wall_time_s > 0.0 ? out.sim_time_s / out.wall_time_s : 0.0;
  out.cop_tracking_ticks = err_n;
  out.cop_tracking_rms_mm = err_n > 0 ? 1e3 * std::sqrt(err_sq / static_cast<double>(err_n)) : 0.0;
  out.cop_tracking_max_mm = 1e3 * err_max;
  out.mean_phi_rad = phi_n > 0 ? phi_sum / static_cast<double>(phi_n) : 0.0;
  out.max_abs_phi_rad = phi_max;
  out.max_foot_slip_mm = 1e3 * max_slip;
  out.max_foot_drift_mm = 1e3 * max_drift;
  if (out.calibration_ticks > 0) {
    out.calibration_coverage = static_cast<double>(covered_ticks) / static_cast<double>(out.calibration_ticks);
    std::nth_element(cop_stds.begin(), cop_stds.begin() + static_cast<std::ptrdiff_t>(cop_stds.size() / 2), cop_stds.end());
    out.median_cop_std = cop_stds[cop_stds.size() / 2];
  }
  if (ctl) {
    out.estimated_offsets_n = ctl->offsets();
    out.offset_steps_detected = ctl->offset_steps();
  }
  const Sensors& s = robot->sensors();
  for (std::size_t f = 0; f < 2; ++f) {
    out.max_ankle_drift_mm =
        std::max(out.max_ankle_drift_mm, 1e3 * std::fabs(s.truth.ankle_x[f] - ankle0[f]));
  }
  out.saturated_fraction =
      metric_ticks > 0 ? static_cast<double>(saturated_ticks) / static_cast<double>(metric_ticks) : 0.0;
  out.controller_update_ns_median = percentile(update_ns, n_ns, 0.5);
  out.controller_update_ns_p99 = percentile(update_ns, n_ns, 0.99);
  out.controller_update_ns_max =
      n_ns > 0 ? *std::max_element(update_ns.begin(), update_ns.begin() + static_cast<std::ptrdiff_t>(n_ns)) : 0.0;

  if (record != nullptr) {
    record->fell = out.fell;
    record->steps = out.steps_completed;
    record->wall_time = out.wall_time_s;
    if (out.fell) {  // keep the trajectory up to the fall; replay holds its last sample
      const std::size_t keep = static_cast<std::size_t>(std::max(1.0, std::floor(*out.fall_time_s / dt)));
      if (keep < record->size()) {
        record->theta.resize(keep);
        record->theta_dot.resize(keep);
        record->tau.resize(keep);
        record->phase.resize(keep);
        record->cop_ref.resize(keep);
        record->steps_completed.resize(keep);
      }
    }
  }
  return out;
}

std::string slope_label(const SteppingScenario& sc, bool& is_schedule, double& value) {
  const auto& pts = sc.slope.points();
  value = sc.slope.at(0.0);
  if (!sc.slope_label.empty()) {
    is_schedule = pts.size() > 1;
    return sc.slope_label;
  }
  if (pts.size() <= 1) {
    is_schedule = false;
    return format_number(value);
  }
  is_schedule = true;
  std::string s;
  for (std::size_t i = 0; i < pts.size(); ++i) {
    if (i > 0) s += ',';
    s += format_number(pts[i].time) + ':' + format_number(pts[i].slope);
  }
  return s;
}

void json_string(std::string& out, const std::string& s) {
  out += '"';
  for (const char ch : s) {
    const auto c = static_cast<unsigned char>(ch);
    if (c == '"' || c == '\\') {
      out += '\\';
      out += ch;
    } else if (c < 0x20) {
      char buf[8];
      std::snprintf(buf, sizeof buf, "\\u%04x", c);
      out += buf;
    } else {
      out += ch;
    }
  }
  out += '"';
}

void json_number(std::string& out, double v) {
  if (!std::isfinite(v)) {
    out += "null";
    return;
  }
  out += format_number(v);
}

class JsonObject {
 public:
  explicit JsonObject(std::string& out, int indent) : out_(out), indent_(indent) { out_ += "{"; }
  void key(const char* k) {
    out_ += first_ ? "\n" : ",\n";
    first_ = false;
    out_.append(static_cast<std::size_t>(indent_ + 2), ' ');
    json_string(out_, k);
    out_ += ": ";
  }
  void num(const char* k, double v) { key(k); json_number(out_, v); }
  void integer(const char* k, long long v) { key(k); out_ += std::to_string(v); }
  void boolean(const char* k, bool v) { key(k); out_ += v ? "true" : "false"; }
  void str(const char* k, const std::string& v) { key(k); json_string(out_, v); }
  void array4(const char* k, const std::array<double, 4>& v) {
    key(k);
    out_ += '[';
    for (std::size_t i = 0; i < 4; ++i) {
      if (i > 0) out_ += ", ";
      json_number(out_, v[i]);
    }
    out_ += ']';
  }
  void close() {
    out_ += '\n';
    out_.append(static_cast<std::size_t>(indent_), ' ');
    out_ += '}';
  }
  std::string& out() { return out_; }
  int indent() const { return indent_; }

 private:
  std::string& out_;
  int indent_;
  bool first_ = true;
};

}  // namespace

const char* scalar_name(SteppingScalar s) noexcept {
  return s == SteppingScalar::single_precision ? "float" : "double";
}

std::optional<SteppingScalar> parse_scalar(std::string_view name) noexcept {
  if (name == "double") return SteppingScalar::double_precision;
  if (name == "float") return SteppingScalar::single_precision;
  return std::nullopt;
}

poise::ClosedChainParams<double> controller_model(const RobotParams& plant, const ModelOverrides& model) {
  RobotParams r = plant;
  if (model.body_mass) r.body_mass = *model.body_mass;
  if (model.leg_mass) r.leg_mass = *model.leg_mass;
  if (model.foot_mass) r.foot_mass = *model.foot_mass;
  if (model.mass_scale) r.mass_scale = *model.mass_scale;
  if (model.leg_length) r.leg_length = *model.leg_length;
  if (model.leg_com) r.leg_com = *model.leg_com;
  if (model.half_hip_width) r.half_hip_width = *model.half_hip_width;
  if (model.half_foot_width) r.half_foot_width = *model.half_foot_width;
  if (model.half_stance) r.half_stance = *model.half_stance;
  return r.to_closed_chain_params(true);
}

const char* controller_name(SteppingController c) noexcept {
  switch (c) {
    case SteppingController::cop: return "cop";
    case SteppingController::experiment: return "experiment";
    case SteppingController::replay: return "replay";
  }
  return "unknown";
}

std::optional<SteppingController> parse_controller(std::string_view name) noexcept {
  if (name == "cop") return SteppingController::cop;
  if (name == "experiment") return SteppingController::experiment;
  if (name == "replay") return SteppingController::replay;
  return std::nullopt;
}

std::string SteppingScenario::validate() const {
  std::string r = robot.validate();
  const std::string sim_errors = sim.validate();
  if (!sim_errors.empty()) r += sim_errors;
  require(r, finite_positive(duration) && duration <= 1e7, "duration", "must be finite, > 0 and <= 1e7 s");
  require(r, csv_every >= 1, "csv_every", "must be >= 1");
  require(r, finite_non_negative(initial_phi_spread) && initial_phi_spread < 0.2,
          "initial_phi_spread", "must be finite and in [0, 0.2) rad");
  require(r, finite_non_negative(force_noise) && force_noise <= 100.0, "force_noise",
          "must be finite and in [0, 100] N");
  require(r, !(force_noise > 0.0) || seed != 0, "force_noise",
          "needs seed != 0 (seed 0 is the deterministic nominal run)");
  require(r, std::isfinite(dropout) && dropout >= 0.0 && dropout < 1.0, "dropout", "must be in [0, 1)");
  require(r, !(dropout > 0.0) || seed != 0, "dropout",
          "needs seed != 0 (seed 0 is the deterministic nominal run)");
  require(r, latency_ticks >= 0 && latency_ticks <= 10000, "latency_ticks", "must be in 0..10000");
  require(r, model_latency_ticks >= 0 && model_latency_ticks <= 50, "model_latency_ticks", "must be in 0..50");
  if (torque_limit) {
    require(r, finite_positive(*torque_limit) && *torque_limit <= 1000.0, "torque_limit",
            "must be finite and in (0, 1000] N m");
  }
  for (std::size_t i = 0; i < faults.size(); ++i) {
    const std::string e = faults[i].validate();
    require(r, e.empty(), "faults", "fault " + std::to_string(i) + ": " + e);
  }
  for (std::size_t i = 0; i < pushes.size(); ++i) {
    const std::string e = pushes[i].validate();
    require(r, e.empty(), "pushes", "push " + std::to_string(i) + ": " + e);
  }
  require(r, finite_non_negative(post_fall_time), "post_fall_time", "must be finite and >= 0");
  require(r, slope.max_abs() < 1.5707963267948966, "slope", "|alpha| must be below pi/2 rad");
  bool gains_ok = true;
  for (std::size_t i = 0; i < 4; ++i) {
    gains_ok = gains_ok && finite_non_negative(replay_gains.kp[i]) && finite_non_negative(replay_gains.kd[i]);
  }
  require(r, gains_ok, "replay_gains", "must be finite and >= 0");
  if (experiment_ankle) {
    const auto& e = *experiment_ankle;
    require(r, std::isfinite(e[0]) && std::fabs(e[0]) < 1.0 && finite_positive(e[1]) &&
                   finite_non_negative(e[2]) && finite_positive(e[3]),
            "experiment_ankle", "amplitude finite with |a| < 1 rad, up and down > 0, hold >= 0");
  }
  require(r, controller == SteppingController::cop || controller == SteppingController::experiment ||
                 controller == SteppingController::replay,
          "controller", "unknown controller");
  require(r, engine == Engine::box2d || engine == Engine::mujoco, "engine", "unknown engine");
  require(r, engine_available(engine), "engine",
          std::string(engine_name(engine)) + " is not in this build (POISE_BUILD_MUJOCO)");
  return r;
}

SteppingSummary run_stepping(const SteppingScenario& scenario) {
  SteppingSummary out;
  try {
    const std::string errors = scenario.validate();
    bool is_schedule = false;
    double value = 0.0;
    const std::string label = slope_label(scenario, is_schedule, value);
    const auto fill = [&](SteppingSummary& s) {
      s.slope = label;
      s.slope_is_schedule = is_schedule;
      s.slope_value = value;
      s.controller = controller_name(scenario.controller);
      s.scalar = scenario.controller == SteppingController::replay ? "double" : scalar_name(scenario.scalar);
      s.duration_s = scenario.duration;
      s.seed = scenario.seed;
      s.robot = scenario.robot;
      if (scenario.controller == SteppingController::experiment) {
        const poise::LateralSteppingConfig<double> cfg = controller_config_for<double>(scenario, scenario.controller);
        s.experiment_ankle = std::array<double, 4>{cfg.single_support.experiment.ankle.amplitude, cfg.single_support.experiment.ankle.up_time,
                                                   cfg.single_support.experiment.ankle.hold_time, cfg.single_support.experiment.ankle.down_time};
      }
    };
    if (!errors.empty()) {
      fill(out);
      out.error = "invalid scenario:\n" + errors;
      return out;
    }
    if (scenario.controller != SteppingController::replay) {
      out = run_loop(scenario, scenario.controller, nullptr, nullptr);
      fill(out);
      return out;
    }

    // Replay: the flat cop recording first (cached per process).
    std::shared_ptr<const Recording> rec;
    bool from_cache = false;
    const bool cacheable = !scenario.configure && scenario.replay_cache;
    const std::string key = recording_key(scenario);
    if (cacheable) {
      std::lock_guard<std::mutex> lock(cache_mutex());
      const auto it = cache().find(key);
      if (it != cache().end()) {
        rec = it->second;
        from_cache = true;
      }
    }
    if (!rec) {
      SteppingScenario flat = scenario;
      flat.controller = SteppingController::cop;
      flat.scalar = SteppingScalar::double_precision;  // the recording is always double's
      flat.slope = SlopeSchedule::constant(0.0);
      flat.slope_label.clear();
      flat.csv_path.clear();
      flat.on_tick = nullptr;
      flat.on_measurement = nullptr;
      flat.faults.clear();
      flat.pushes.clear();
      flat.latency_ticks = 0;
      flat.dropout = 0.0;
      auto fresh = std::make_shared<Recording>();
      const SteppingSummary flat_summary = run_loop(flat, SteppingController::cop, fresh.get(), nullptr);
      if (!flat_summary.error.empty()) {
        fill(out);
        out.error = "replay: the flat recording failed: " + flat_summary.error;
        return out;
      }
      if (fresh->size() == 0) {
        fill(out);
        out.error = "replay: the flat recording is empty";
        return out;
      }
      rec = fresh;
      if (cacheable) {
        std::lock_guard<std::mutex> lock(cache_mutex());
        cache()[key] = rec;
      }
    }
    out = run_loop(scenario, SteppingController::replay, nullptr, rec.get());
    fill(out);
    out.replay.used = true;
    out.replay.reference_fell = rec->fell;
    out.replay.reference_steps = rec->steps;
    out.replay.reference_wall_time_s = from_cache ? 0.0 : rec->wall_time;
    out.replay.from_cache = from_cache;
    out.replay.feedforward = scenario.replay_feedforward;
    out.replay.gains = scenario.replay_gains;
  } catch (const std::exception& e) {
    out.error = std::string("internal error: ") + e.what();
  } catch (...) {
    out.error = "internal error";
  }
  return out;
}

const char* outcome_name(const SteppingSummary& summary) noexcept {
  if (summary.fell) return "fell";
  if (summary.reached_safe_state) return "safe";
  return "stepping";
}

void clear_replay_cache() {
  std::lock_guard<std::mutex> lock(cache_mutex());
  cache().clear();
}

std::string to_json(const SteppingSummary& s) {
  std::string out;
  JsonObject o(out, 0);
  o.str("engine", s.engine);
  if (!s.mujoco_settings.empty()) o.str("mujoco", s.mujoco_settings);
  o.str("controller", s.controller);
  o.str("scalar", s.scalar);
  o.key("slope");
  if (s.slope_is_schedule) {
    json_string(out, s.slope);
  } else {
    json_number(out, s.slope_value);
  }
  o.boolean("slope_is_schedule", s.slope_is_schedule);
  o.num("duration_s", s.duration_s);
  o.integer("seed", static_cast<long long>(s.seed));
  o.num("force_noise_n", s.force_noise);
  o.num("initial_phi_rad", s.initial_phi);
  o.boolean("fell", s.fell);
  o.key("fall_time_s");
  if (s.fall_time_s) {
    json_number(out, *s.fall_time_s);
  } else {
    out += "null";
  }
  o.integer("fall_reason", s.fall_reason);
  o.key("fall_phase");
  if (s.fell) {
    json_string(out, s.fall_phase);
  } else {
    out += "null";
  }
  o.integer("steps_completed", s.steps_completed);
  o.integer("steps_right_support", s.steps_right_support);
  o.integer("steps_left_support", s.steps_left_support);
  o.integer("steps_observed", s.steps_observed);
  o.num("sim_time_s", s.sim_time_s);
  o.num("wall_time_s", s.wall_time_s);
  o.num("realtime_factor", s.realtime_factor);
  o.num("cop_tracking_rms_mm", s.cop_tracking_rms_mm);
  o.num("cop_tracking_max_mm", s.cop_tracking_max_mm);
  o.integer("cop_tracking_ticks", s.cop_tracking_ticks);
  o.num("mean_phi_rad", s.mean_phi_rad);
  o.num("max_abs_phi_rad", s.max_abs_phi_rad);
  o.num("controller_update_ns_median", s.controller_update_ns_median);
  o.num("controller_update_ns_p99", s.controller_update_ns_p99);
  o.num("controller_update_ns_max", s.controller_update_ns_max);
  o.num("max_foot_slip_mm", s.max_foot_slip_mm);
  o.num("max_foot_drift_mm", s.max_foot_drift_mm);
  o.array4("estimated_offsets_n", s.estimated_offsets_n);
  o.integer("offset_steps_detected", s.offset_steps_detected);
  o.num("max_ankle_drift_mm", s.max_ankle_drift_mm);
  o.array4("max_abs_tau_nm", s.max_abs_tau_nm);
  o.num("saturated_fraction", s.saturated_fraction);
  o.integer("ticks", s.ticks);
  o.str("outcome", outcome_name(s));
  o.boolean("reached_safe_state", s.reached_safe_state);
  o.key("safe_state_time_s");
  if (s.safe_state_time_s) {
    json_number(out, *s.safe_state_time_s);
  } else {
    out += "null";
  }
  o.key("safe_state_transition");
  if (s.reached_safe_state) {
    json_string(out, s.safe_state_transition);
  } else {
    out += "null";
  }
  o.integer("safe_state_status", s.safe_state_status);
  o.integer("status_seen", s.status_seen);
  o.key("first_fault_time_s");
  if (s.first_fault_time_s) {
    json_number(out, *s.first_fault_time_s);
  } else {
    out += "null";
  }
  o.key("steps_before_first_fault");
  if (s.steps_before_first_fault) {
    out += std::to_string(*s.steps_before_first_fault);
  } else {
    out += "null";
  }
  o.key("steps_after_first_fault");
  if (s.steps_after_first_fault) {
    out += std::to_string(*s.steps_after_first_fault);
  } else {
    out += "null";
  }
  o.key("faults");
  out += '[';
  for (std::size_t i = 0; i < s.faults.size(); ++i) {
    const SensorFault& f = s.faults[i];
    out += i > 0 ? ",\n    " : "\n    ";
    JsonObject r(out, 4);
    r.str("spec", f.to_string());
    r.str("kind", fault_kind_name(f.kind));
    r.str("target", corner_name(f.corner));
    r.num("time_s", f.start);
    r.key("duration_s");
    if (f.duration) {
      json_number(out, *f.duration);
    } else {
      out += "null";
    }
    r.num("magnitude_n", f.magnitude);
    r.close();
  }
  out += s.faults.empty() ? "]" : "\n  ]";
  o.key("pushes");
  out += '[';
  for (std::size_t i = 0; i < s.pushes.size(); ++i) {
    out += i > 0 ? ",\n    " : "\n    ";
    JsonObject r(out, 4);
    r.num("impulse_ns", s.pushes[i].impulse);
    r.num("time_s", s.pushes[i].time);
    r.close();
  }
  out += s.pushes.empty() ? "]" : "\n  ]";
  o.integer("latency_ticks", s.latency_ticks);
  o.integer("model_latency_ticks", s.model_latency_ticks);
  o.boolean("tare", s.tare);
  o.boolean("real_robot", !s.ideal_sensors);  // the estimators were on (now the default)
  o.boolean("ideal_sensors", s.ideal_sensors);
  o.str("sensing", s.sensing_model ? "model" : "rules");
  if (s.sensing_model) {
    o.integer("calibration_ticks", s.calibration_ticks);
    o.num("calibration_coverage", s.calibration_coverage);
    o.num("median_cop_std_mm", s.median_cop_std * 1e3);
  }
  o.num("dropout", s.dropout);
  o.integer("dropped_frames", s.dropped_frames);
  o.key("torque_limit_nm");
  if (s.torque_limit) {
    json_number(out, *s.torque_limit);
  } else {
    out += "null";
  }
  o.key("robot");
  {
    JsonObject r(out, 2);
    r.num("mass_scale", s.robot.mass_scale);
    r.num("body_mass", s.robot.body_mass);
    r.num("leg_mass", s.robot.leg_mass);
    r.num("foot_mass", s.robot.foot_mass);
    r.num("half_foot_width", s.robot.half_foot_width);
    r.num("half_stance", s.robot.half_stance);
    r.num("leg_length", s.robot.leg_length);
    r.num("leg_com", s.robot.leg_com);
    r.num("half_hip_width", s.robot.half_hip_width);
    r.close();
  }
  o.key("model");
  {
    JsonObject r(out, 2);
    r.num("body_mass", s.model.body_mass);
    r.num("leg_mass", s.model.leg_mass);
    r.num("foot_mass", s.model.foot_mass);
    r.num("half_foot_width", s.model.half_foot_width);
    r.num("half_stance", s.model.half_stance);
    r.num("leg_length", s.model.leg_length);
    r.num("leg_com", s.model.leg_com);
    r.num("half_hip_width", s.model.half_hip_width);
    r.num("shift_threshold", s.shift_threshold);
    r.close();
  }
  o.key("experiment_ankle");
  if (s.experiment_ankle) {
    JsonObject r(out, 2);
    r.num("amplitude_rad", (*s.experiment_ankle)[0]);
    r.num("up_time_s", (*s.experiment_ankle)[1]);
    r.num("hold_time_s", (*s.experiment_ankle)[2]);
    r.num("down_time_s", (*s.experiment_ankle)[3]);
    r.close();
  } else {
    out += "null";
  }
  o.key("replay");
  if (s.replay.used) {
    JsonObject r(out, 2);
    r.boolean("reference_fell", s.replay.reference_fell);
    r.integer("reference_steps", s.replay.reference_steps);
    r.num("reference_wall_time_s", s.replay.reference_wall_time_s);
    r.boolean("from_cache", s.replay.from_cache);
    r.boolean("feedforward", s.replay.feedforward);
    r.array4("kp", s.replay.gains.kp);
    r.array4("kd", s.replay.gains.kd);
    r.close();
  } else {
    out += "null";
  }
  o.key("error");
  if (s.error.empty()) {
    out += "null";
  } else {
    json_string(out, s.error);
  }
  o.close();
  out += '\n';
  return out;
}

const char* csv_header() noexcept {
  return "t,phase,cop_ref,cop,phi,com_x,com_y,tau_RA,tau_RH,tau_LH,tau_LA,F_RO,F_RI,F_LI,F_LO,"
         "slope,phase_id,steps,fallen,ankle_R_x,ankle_R_y,ankle_L_x,ankle_L_y,foot_R_angle,"
         "foot_L_angle,hip_R_x,hip_R_y,hip_L_x,hip_L_y,body_tilt,contact_R,contact_L,"
         "half_foot_width,foot_height,meas_RO,meas_RI,meas_LI,meas_LO,stale,status,H_R,H_L,swing_target_x,swing_x,"
         "meas_theta_RA,meas_theta_RH,meas_theta_LH,meas_theta_LA,meas_thetadot_RA,meas_thetadot_RH,"
         "meas_thetadot_LH,meas_thetadot_LA,cop_model,cop_std";
}

PhaseIntervals first_phase_intervals(SteppingScenario scenario) {
  PhaseIntervals out;
  poise::Phase current = poise::Phase::balance;
  double since = 0.0;
  scenario.on_tick = [&](Plant&, const SteppingTick& t) {
    if (t.phase != current) {
      if (out.first.find(current) == out.first.end()) out.first[current] = {since, t.time};
      current = t.phase;
      since = t.time;
    }
  };
  out.summary = run_stepping(scenario);
  return out;
}

}  // namespace poise_sim
