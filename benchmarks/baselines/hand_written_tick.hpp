// SPDX-License-Identifier: MIT
#pragma once

/// @file hand_written_tick.hpp
/// Baseline "the practical limit": the stepping controller's full tick for the balance
/// configuration (`poise_bench::balance_config()`: phase.steps = 0, so the robot stays in
/// double support unless the safety guard latches the safe state), written by hand with
/// plain doubles and arrays: no templates and no Eigen in the tick, no status bits, no
/// diagnostics, every quantity computed once. It reproduces the torques of
/// `poise::LateralSteppingController<double>::update` on the same input (valid_mask all
/// points, stale false: what TickInput carries), tick by tick from reset.
///
/// What the tick does, in the library's order (equation numbers of the paper):
///  1. input checks: finite angles and rates, |theta| <= max_joint_angle, dt in (0, max_dt];
///  2. per-sensor validation of the four readings (the library's SensorMonitor: range, stuck,
///     jump against the weight estimate, reconstruction of one point, hold, sensors lost);
///  3. CoP of the four edge contacts with the estimator's rejection rules, eqs. (18), (19);
///  4. phi and its rate, eqs. (25), (28);
///  5. phase machine of a balance configuration: only balance -> safe is reachable (safety
///     guard: persistent invalid input or lost sensors, airborne, |phi| beyond its limit);
///  6. balance: the CoP reference ramps from the first measured CoP to the midpoint
///     (SmoothRamp), level-ground feedforward phi_d, G and the reference's lean rate
///     (StaticMap table), law (26) with conditional-integration anti-windup and clamps;
///     safe: joint hold PD;
///  7. Jacobian, eqs. (33)-(36); minimum-norm inverse and the load-aware null-space split of
///     eq. (38) (KKT system, equilibrated, solved as the library does through its Schur
///     complement with an L D L^T factorisation of Q, and the same ankle-limit active set);
///     the landing split is never active without a touchdown;
///  8. bumpless blend after a switch, then the one per-joint torque limit.
/// Every step that carries state (time, ramp, integral, blend, guard counters, the monitor's
/// weight filter) uses the library's floating-point operations in the library's order, so
/// the state is bit-identical to the library's (the stateless split, too, up to the order of
/// a few sums).
///
/// Matched library version: the controller with the SensorMonitor stage (config field
/// `sensing.sensors`, enabled by default), one torque limit after the blend, phi and its
/// rate halved before the difference, the split solved by its Schur complement (4x4
/// L D L^T), the entry action of a switch made on an invalid tick run on the next valid
/// one, and the weight held while a cell is a dead-cell suspect. tests/baselines (CTest
/// baselines_equivalence) fails when the library moves on.
///
/// Setup (make_hand_written_params) may use the library: it validates the configuration with
/// the library's own controller, copies the contact coordinates from its estimator, and
/// rebuilds the StaticMap feedforward table with the library's algorithm (StaticMap::build,
/// same bisection over poise::ClosedChain, so the table is bit-identical; checked against
/// the controller's map, see HandWrittenParams::table_check_error).

#include "../src/bench_inputs.hpp"

#include <poise/control/lateral_stepping_controller.hpp>  // setup only (make_hand_written_params)

#include <cmath>
#include <utility>
#include <cstdint>

namespace poise_bench {

/// Every number the hand-written tick needs, in SI units. Built by make_hand_written_params.
struct HandWrittenParams {
  static constexpr int map_nodes = 65;  ///< nodes of the feedforward table (StaticMap's default)

  bool valid = false;  ///< the library accepts the configuration and it is a balance one (steps == 0)

  // Contacts, eq. (18): coordinates of RO, RI, LI, LO [m] (ankle midpoint origin, +x left).
  double point_x[4] = {0, 0, 0, 0};
  double min_force = 0;           ///< [N] total load below which the CoP is not computed
  double negative_tolerance = 0;  ///< [N] readings in [-tol, 0) are clipped to 0
  double max_force = 0;           ///< [N] readings above are excluded

  // Per-sensor validation (SensorMonitor, run before the CoP).
  bool monitor_enabled = false;
  double monitor_negative_limit = 0;  ///< [N] readings below -limit are out of range; [-limit, 0) -> 0
  double monitor_max_force = 0;           ///< [N] readings above are out of range
  int stuck_ticks = 2;
  double stuck_tolerance = 0;      ///< [N]
  double change_tolerance = 0;     ///< [N]
  double zero_band = 0;            ///< [N]
  double jump_fraction = 0;        ///< jump threshold = max(min_jump, fraction * W)
  double min_jump = 0;             ///< [N]
  double band_fraction = 0;        ///< consistency band = max(min_band, fraction * W)
  double min_band = 0;             ///< [N]
  double min_weight = 0;           ///< [N]
  double weight_time_constant = 1; ///< [s]
  double weight_warmup = 0;        ///< [s]
  double relearn_time = 0;         ///< [s]
  double hold_time = 0;            ///< [s]
  std::int64_t weight_warmup_ns = 0;  ///< the three limits above as exact thresholds [ns]
  std::int64_t relearn_ns = 0;
  std::int64_t hold_ns = 0;

  // Law (26) on phi.
  double kp = 0, kd = 0, kf = 0;  ///< [N m/rad], [N m s/rad], [N m/(m s)]
  double law_tau_limit = 0;       ///< [N m]
  double integral_limit = 0;      ///< [N m]
  double law_max_dt = 0;          ///< [s]

  // Reference and feedforward.
  double balance_time = 1;  ///< [s] CoP reference ramp to the midpoint
  bool feedforward = false; ///< level-ground feedforward (StaticMap)
  double map_p_min = 0;     ///< [m] first node's CoP
  double map_p_step = 1;    ///< [m] node spacing
  double map_phi[map_nodes] = {};      ///< [rad] phi_static at each node
  double map_gravity[map_nodes] = {};  ///< [N m] G(phi_static) at each node (eq. 39)
  double table_check_error = 0;  ///< max |difference| from the library's StaticMap on probes (0: identical)

  // Closed chain, eqs. (33)-(36).
  double leg_length = 0;          ///< L [m]
  double two_half_hip_width = 0;  ///< 2 l_B [m]
  double singular_threshold = 0;  ///< [m] |J_1 + J_3| floor
  double half_foot_width = 0;     ///< l_f [m]

  // Sideways-force model of the split (leg moment balance about the hip).
  double leg_weight_lever = 0;  ///< m g (L - l) [N m]
  double foot_weight = 0;       ///< m_f g [N]
  double min_cos = 0.01;        ///< floor of |cos theta_A|

  // Load-aware split of eq. (38).
  double ankle_weight = 1;
  double hip_term = 1;  ///< hip_weight / torque_scale^2 [1/(N m)^2]
  double friction_weight = 1;
  double friction_coefficient = 1;
  double load_epsilon = 0.5;          ///< [N]
  double ankle_limit_fraction = 0.8;  ///< [-]

  // Controller.
  double torque_limit[4] = {0, 0, 0, 0};  ///< [N m] RA, RH, LH, LA
  double blend_time = 0;                  ///< [s]
  std::int64_t blend_ns = 0;              ///< blend_time as an exact threshold [ns]
  double safe_kp = 0, safe_kd = 0;        ///< joint hold in the safe state
  double max_dt = 0;                      ///< [s]
  double max_joint_angle = 0;             ///< [rad]

  // Safety guard.
  int invalid_ticks = 1;
  double min_total_load = 0;  ///< [N]
  int airborne_ticks = 1;
  double phi_limit = 0;       ///< [rad]
};

namespace hand_written_detail {

/// The StaticMap feedforward table, rebuilt with the library's StaticMap::build algorithm.
inline bool build_static_table(const poise::ClosedChain<double>& chain, double g, HandWrittenParams& p) {
  constexpr int nodes = HandWrittenParams::map_nodes;
  const auto cog_x = [&chain](double phi) { return chain.cog(chain.inverse(phi).theta)(0); };  // Eq. (21)
  double hi = 0.9;
  for (int k = 0; k < 40 && (chain.inverse(hi).status != poise::Status::ok); ++k) hi = hi * 0.95;
  if (chain.inverse(hi).status != poise::Status::ok || chain.inverse(-hi).status != poise::Status::ok)
    return false;
  const double p_hi = cog_x(hi);
  const double p_lo = cog_x(-hi);
  if (!(p_lo < p_hi)) return false;
  p.map_p_min = p_lo;
  p.map_p_step = (p_hi - p_lo) / double(nodes - 1);
  for (int i = 0; i < nodes; ++i) {
    const double target = p_lo + p.map_p_step * double(i);
    double a = -hi, b = hi;
    for (int it = 0; it < 60; ++it) {
      const double mid = 0.5 * (a + b);
      if (cog_x(mid) < target) a = mid; else b = mid;
    }
    p.map_phi[i] = 0.5 * (a + b);
    p.map_gravity[i] = chain.gravity_force(chain.inverse(p.map_phi[i]).theta, g);  // Eq. (39): G = dV/dphi
  }
  for (int i = 1; i < nodes; ++i)
    if (!(p.map_phi[i - 1] < p.map_phi[i])) return false;
  for (int i = 0; i < nodes; ++i)
    if (!std::isfinite(p.map_gravity[i]) || !std::isfinite(p.map_phi[i])) return false;
  return true;
}

/// Exact time as the library keeps it (poise::Duration): integer nanoseconds; dt rounded to
/// the nanosecond, configured limits to the microsecond, seconds computed from the integer.
inline std::int64_t ns_of(double seconds) noexcept {
  return seconds > 0.0 ? static_cast<std::int64_t>(seconds * 1e9 + 0.5) : 0;
}
inline std::int64_t threshold_ns(double seconds) noexcept {
  return seconds > 0.0 ? static_cast<std::int64_t>(seconds * 1e6 + 0.5) * 1000 : 0;
}
inline double seconds_of(std::int64_t ns) noexcept {
  return double(ns / 1000000000) + double(ns % 1000000000) * 1e-9;
}

/// Linear interpolation in a table (StaticMap::lookup): segment index and fraction of CoP c.
inline void table_position(const HandWrittenParams& p, double c, int& i, double& f) noexcept {
  double s = (c - p.map_p_min) / p.map_p_step;
  if (s < 0.0) s = 0.0;
  if (s > double(HandWrittenParams::map_nodes - 1)) s = double(HandWrittenParams::map_nodes - 1);
  i = static_cast<int>(s);
  if (i > HandWrittenParams::map_nodes - 2) i = HandWrittenParams::map_nodes - 2;
  f = s - double(i);
}

}  // namespace hand_written_detail

/// Parameters of the hand-written tick from a controller configuration (setup time; uses the
/// library). `valid` is false when the library rejects the configuration or it steps
/// (phase.steps != 0: the baseline implements the balance configuration only); the tick then
/// returns zero torques, as the library does for an invalid configuration.
inline HandWrittenParams make_hand_written_params(const poise::LateralSteppingConfig<double>& c) {
  HandWrittenParams p;
  const poise::LateralSteppingController<double> lib(c);
  // The landing split is inactive as long as since_touchdown (1e9 s after reset) exceeds its window.
  p.valid = lib.valid() && c.phases.steps == 0 && c.double_support.landing.active_time + c.double_support.landing.fade_time < 1e9;
  for (int i = 0; i < 4; ++i) p.point_x[i] = lib.estimator().geometry().position(i);
  p.min_force = c.sensing.cop.min_force;
  p.negative_tolerance = c.sensing.cop.negative_tolerance;
  p.max_force = c.sensing.cop.max_force;

  p.monitor_enabled = c.sensing.sensors.enabled;
  p.monitor_negative_limit = c.sensing.sensors.negative_limit;
  p.monitor_max_force = c.sensing.sensors.max_force;
  p.stuck_ticks = c.sensing.sensors.stuck_ticks;
  p.stuck_tolerance = c.sensing.sensors.stuck_tolerance;
  p.change_tolerance = c.sensing.sensors.change_tolerance;
  p.zero_band = c.sensing.sensors.zero_band;
  p.jump_fraction = c.sensing.sensors.jump_fraction;
  p.min_jump = c.sensing.sensors.min_jump;
  p.band_fraction = c.sensing.sensors.band_fraction;
  p.min_band = c.sensing.sensors.min_band;
  p.min_weight = c.sensing.sensors.min_weight;
  p.weight_time_constant = c.sensing.sensors.weight_time_constant;
  p.weight_warmup = c.sensing.sensors.weight_warmup;
  p.relearn_time = c.sensing.sensors.relearn_time;
  p.hold_time = c.sensing.sensors.hold_time;
  p.weight_warmup_ns = hand_written_detail::threshold_ns(p.weight_warmup);
  p.relearn_ns = hand_written_detail::threshold_ns(p.relearn_time);
  p.hold_ns = hand_written_detail::threshold_ns(p.hold_time);

  p.kp = c.double_support.law.kp;
  p.kd = c.double_support.law.kd;
  p.kf = c.double_support.law.kf;
  p.law_tau_limit = c.double_support.law.tau_limit;
  p.integral_limit = c.double_support.law.integral_limit;
  p.law_max_dt = c.double_support.law.max_dt;

  p.balance_time = c.double_support.balance_time;
  p.feedforward = c.double_support.feedforward && lib.static_map().valid();
  if (p.feedforward) {
    const poise::ClosedChain<double> chain(c.robot.chain);
    if (!hand_written_detail::build_static_table(chain, c.robot.gravity, p)) {
      p.valid = false;
    } else {
      // Probe the copy against the controller's own map (bit-identical expected).
      const poise::StaticMap<double>& map = lib.static_map();
      double err = std::fabs(map.cop_min() - p.map_p_min);
      const double span = map.cop_max() - map.cop_min();
      for (int k = -8; k <= 520; ++k) {
        const double cop = map.cop_min() + span * double(k) / 512.0;
        int i = 0;
        double f = 0;
        hand_written_detail::table_position(p, cop, i, f);
        const double phi = p.map_phi[i] + (p.map_phi[i + 1] - p.map_phi[i]) * f;
        const double grav = p.map_gravity[i] + (p.map_gravity[i + 1] - p.map_gravity[i]) * f;
        err = std::fmax(err, std::fabs(phi - map.phi(cop)));
        err = std::fmax(err, std::fabs(grav - map.gravity(cop)));
      }
      p.table_check_error = err;
    }
  }

  p.leg_length = c.robot.chain.leg_length;
  p.two_half_hip_width = 2.0 * c.robot.chain.half_hip_width;
  p.singular_threshold = poise::ClosedChain<double>(c.robot.chain).singular_threshold();
  p.half_foot_width = c.robot.chain.half_foot_width;

  const auto fm = poise::SidewaysForceModel<double>::from_chain(c.robot.chain, c.robot.gravity, true);
  p.leg_weight_lever = fm.leg_weight * (fm.leg_length - fm.leg_com);
  p.foot_weight = fm.foot_weight;
  p.min_cos = fm.min_cos;

  p.ankle_weight = c.double_support.split.ankle_weight;
  p.hip_term = c.double_support.split.hip_weight / (c.double_support.split.torque_scale * c.double_support.split.torque_scale);
  p.friction_weight = c.double_support.split.friction_weight;
  p.friction_coefficient = c.double_support.split.friction_coefficient;
  p.load_epsilon = c.double_support.split.load_epsilon;
  p.ankle_limit_fraction = c.double_support.split.ankle_limit_fraction;

  for (int i = 0; i < 4; ++i) p.torque_limit[i] = c.limits.torque(i);
  p.blend_time = c.limits.blend_time;
  p.blend_ns = hand_written_detail::threshold_ns(p.blend_time);
  p.safe_kp = c.limits.safe_kp;
  p.safe_kd = c.limits.safe_kd;
  p.max_dt = c.sensing.max_dt;
  p.max_joint_angle = c.sensing.max_joint_angle;

  p.invalid_ticks = c.phases.safety.invalid_ticks;
  p.min_total_load = c.phases.safety.min_total_load;
  p.airborne_ticks = c.phases.safety.airborne_ticks;
  p.phi_limit = c.phases.safety.phi_limit;
  return p;
}

/// The library's per-sensor validation (poise::SensorMonitor of
/// poise/estimation/sensor_monitor.hpp) for the four contact points, every point allowed by
/// the caller, by hand: range, stuck and jump checks against the weight estimate W, and the
/// fallback ladder (one failed point rebuilt from W; else hold the last accepted values for
/// hold_time; then exclude them: sensor lost). Same operations in the same order as the
/// library (its weight filter is state).
class HandWrittenMonitor {
 public:
  void reset() noexcept {
    for (int i = 0; i < 4; ++i) {
      prev_raw_[i] = 0.0;
      accepted_[i] = 0.0;
      same_count_[i] = 0;
      changing_count_[i] = 0;
      ever_accepted_[i] = false;
      jump_[i] = false;
    }
    have_prev_ = false;
    weight_ = 0.0;
    weight_ns_ = 0;
    held_ns_ = 0;
    off_ns_ = 0;
    stuck_prev_ = 0u;
    low_ticks_ = 0;
  }

  /// Cleans the raw readings into `forces` (finite) and `mask` (bit i: point i usable).
  /// Returns false when the sensors are lost (too few good points for longer than hold_time).
  bool update(const HandWrittenParams& p, const double raw[4], double dt, double forces[4],
              unsigned& mask) noexcept {
    mask = 0xFu;
    if (!p.monitor_enabled) {
      for (int i = 0; i < 4; ++i) forces[i] = raw[i];
      return true;
    }
    const bool dt_ok = dt > 0.0 && std::isfinite(dt);
    const double t_step = dt_ok ? dt : 0.0;
    const std::int64_t step = dt_ok ? hand_written_detail::ns_of(dt) : 0;
    const bool w_ok = weight_ns_ >= p.weight_warmup_ns && weight_ > 0.0;
    const double jw = p.jump_fraction * weight_, bw = p.band_fraction * weight_;
    const double jump_th = p.min_jump < jw ? jw : p.min_jump;
    const double band = p.min_band < bw ? bw : p.min_band;

    // Pass 1: range, each reading's change, the total over the points in range.
    bool finite[4];
    double change[4];
    int changed_points = 0;
    unsigned usable = 0u;  // in range (the caller allows every point)
    double sum_raw = 0.0;
    for (int i = 0; i < 4; ++i) {
      const double r = raw[i];
      finite[i] = std::isfinite(r);
      const bool in_range = finite[i] && !(r < -p.monitor_negative_limit) && !(p.monitor_max_force < r);
      if (in_range) {
        usable |= 1u << i;
        sum_raw += r;
      }
      change[i] = in_range && have_prev_ ? std::fabs(r - prev_raw_[i]) : 0.0;
      if (change[i] > p.change_tolerance) ++changed_points;
    }
    const bool sum_off = w_ok && std::fabs(sum_raw - weight_) > band;
    const bool sum_high = sum_raw > weight_;

    // Pass 2: stuck (unchanged for stuck_ticks while others changed on half of them); a
    // flagged jump clears once the reading agrees with its reconstruction; a new jump is
    // flagged while the sum is off in its direction.
    unsigned failed_mask = ~usable & 0xFu;  // range failures
    unsigned carried = failed_mask | stuck_prev_;  // failed before this tick's verdicts
    for (int i = 0; i < 4; ++i)
      if (jump_[i]) carried |= 1u << i;
    // Jumps first.
    for (int i = 0; i < 4; ++i) {
      if (!(usable & (1u << i))) continue;  // a flagged jump stays flagged while unusable
      const double r = raw[i];
      if (jump_[i]) {
        const double recon = weight_ - (sum_raw - r);
        if (!w_ok || !(band < std::fabs(r - recon))) jump_[i] = false;
      } else if (sum_off && (carried & ~(1u << i)) == 0u && ever_accepted_[i]) {
        const double d = r - accepted_[i];
        if ((d > 0.0) == sum_high && std::fabs(d) > jump_th) jump_[i] = true;
      }
    }
    for (int i = 0; i < 4; ++i)
      if (jump_[i]) carried |= 1u << i;
    // Then stuck (zero readings: low sum for stuck_ticks / 5 ticks, one at a time, latched).
    const int low_needed = p.stuck_ticks / 5 > 1 ? p.stuck_ticks / 5 : 1;
    low_ticks_ = (w_ok && sum_raw < weight_ - band) ? (low_ticks_ < low_needed ? low_ticks_ + 1 : low_ticks_) : 0;
    unsigned stuck_now = 0u;
    for (int i = 0; i < 4; ++i) {
      if (!(usable & (1u << i))) {
        same_count_[i] = 0;
        changing_count_[i] = 0;
        continue;
      }
      const double r = raw[i];
      if (!have_prev_ || change[i] > p.stuck_tolerance) {
        same_count_[i] = 0;
        changing_count_[i] = 0;
        continue;
      }
      if (same_count_[i] < p.stuck_ticks) ++same_count_[i];
      if (changed_points > 0 && changing_count_[i] < p.stuck_ticks) ++changing_count_[i];
      const bool long_enough = same_count_[i] >= p.stuck_ticks && 2 * changing_count_[i] >= p.stuck_ticks;
      if (!long_enough) continue;
      const bool zero = !(p.zero_band < std::fabs(r));
      const bool was_stuck = (stuck_prev_ & (1u << i)) != 0u;
      const bool sum_low = was_stuck || low_ticks_ >= low_needed;
      if (!zero || (sum_low && (carried & ~(1u << i)) == 0u)) {
        stuck_now |= 1u << i;
        if (zero) carried |= 1u << i;
      }
    }
    stuck_prev_ = stuck_now;
    failed_mask |= stuck_now;
    int failed = 0;
    int last_failed = -1;
    for (int i = 0; i < 4; ++i) {
      if (jump_[i]) failed_mask |= 1u << i;
      if (failed_mask & (1u << i)) {
        ++failed;
        last_failed = i;
      }
    }

    // Fallback ladder.
    bool lost = false;
    for (int i = 0; i < 4; ++i) {
      forces[i] = finite[i] ? raw[i] : 0.0;
      if (forces[i] < 0.0 && (usable & (1u << i))) forces[i] = 0.0;  // unloaded cell's noise
    }
    if (failed == 0) {
      held_ns_ = 0;
    } else if (failed == 1 && w_ok) {
      const double others = sum_raw - ((usable & (1u << last_failed)) ? raw[last_failed] : 0.0);
      double v = weight_ - others;  // Eq. (19) solved for the missing F_i
      if (v < 0.0) v = 0.0;
      if (p.monitor_max_force < v) v = p.monitor_max_force;
      forces[last_failed] = v;
      held_ns_ = 0;
    } else {
      held_ns_ += step;
      const bool hold = !(p.hold_ns < held_ns_);
      for (int i = 0; i < 4; ++i) {
        if (!(failed_mask & (1u << i))) continue;
        if (hold && ever_accepted_[i]) {
          forces[i] = accepted_[i];
        } else {
          forces[i] = 0.0;
          mask &= ~(1u << i);
        }
      }
      lost = !hold;
    }

    // History.
    for (int i = 0; i < 4; ++i) {
      if (!(failed_mask & (1u << i))) {
        accepted_[i] = raw[i];
        ever_accepted_[i] = true;
      }
      prev_raw_[i] = finite[i] ? raw[i] : 0.0;
    }
    have_prev_ = true;
    const bool warming = !w_ok;
    off_ns_ = (failed == 0 && sum_off) ? off_ns_ + step : 0;
    // The composed controller's dead-cell suspects (scan_zero_cells, SensorMonitor::
    // set_suspects): a reading inside the zero band while the other cell of its foot (RO/RI,
    // LI/LO: index i ^ 1) reads above it. While any, the weight does not learn a sum below it.
    bool suspect = false;
    for (int i = 0; i < 4; ++i)
      suspect = suspect || (std::fabs(raw[i]) <= p.zero_band && p.zero_band < raw[i ^ 1]);
    const bool held = !warming && suspect && sum_raw < weight_;
    const bool learn = (warming || !sum_off || p.relearn_ns < off_ns_) && !held;
    const bool clean = warming ? ((~usable & 0xFu) | stuck_now) == 0u : failed == 0;
    if (clean && learn && !(sum_raw < p.min_weight) && dt_ok) {
      if (weight_ns_ == 0) {
        weight_ = sum_raw;
      } else {
        const double tc = warming ? p.weight_warmup / 5.0 : p.weight_time_constant;
        const double a = t_step / (tc + t_step);
        weight_ += a * (sum_raw - weight_);
      }
      if (weight_ns_ < (std::int64_t(1) << 62)) weight_ns_ += step;
    }
    return !lost;
  }

 private:
  double prev_raw_[4] = {0, 0, 0, 0};
  double accepted_[4] = {0, 0, 0, 0};
  int same_count_[4] = {0, 0, 0, 0};
  int changing_count_[4] = {0, 0, 0, 0};
  bool ever_accepted_[4] = {false, false, false, false};
  bool jump_[4] = {false, false, false, false};
  bool have_prev_ = false;
  unsigned stuck_prev_ = 0u;  ///< last tick's stuck verdicts (they hold until a change)
  int low_ticks_ = 0;         ///< consecutive ticks with the sum below W - band
  double weight_ = 0.0;       ///< [N] weight estimate W
  std::int64_t weight_ns_ = 0;  ///< [ns] of learning
  std::int64_t held_ns_ = 0;    ///< [ns] of holding
  std::int64_t off_ns_ = 0;     ///< [ns] the sum has been off W with no verdict
};

/// The full controller tick for a balance configuration, by hand (see the file comment).
class HandWrittenTick {
 public:
  explicit HandWrittenTick(const HandWrittenParams& params) : p_(params) { reset(); }

  /// Back to the state after construction, as LateralSteppingController::reset().
  void reset() noexcept {
    monitor_.reset();
    time_ns_ = 0;
    ds_started_ = false;
    have_last_ = false;
    tau_ticks_ = 0;
    safe_ = false;
    integral_ = 0.0;
    law_last_tau_ = 0.0;
    blending_ = false;
    invalid_count_ = 0;
    airborne_count_ = 0;
    entry_pending_ = false;
    for (int i = 0; i < 4; ++i) {
      last_tau_[i] = 0.0;
      prev_tau_[i] = 0.0;
      prev2_tau_[i] = 0.0;
      blend_offset_[i] = 0.0;
    }
  }

  /// One tick: joint torques [N m] (RA, RH, LH, LA) into tau_out.
  void update(const TickInput& in, double tau_out[4]) noexcept {
    if (!p_.valid) {
      for (int i = 0; i < 4; ++i) tau_out[i] = 0.0;
      return;
    }
    // ---- input checks (a NaN fails every comparison)
    bool input_ok = true;
    for (int i = 0; i < 4; ++i)
      input_ok = input_ok && std::fabs(in.theta[i]) <= p_.max_joint_angle && std::isfinite(in.theta_dot[i]);
    const bool dt_ok = in.dt > 0.0 && in.dt <= p_.max_dt;
    const bool valid = input_ok && dt_ok;
    const double dt = dt_ok ? in.dt : 0.0;
    time_ns_ += dt_ok ? hand_written_detail::ns_of(in.dt) : 0;

    // ---- per-sensor validation, every tick (its history advances on invalid frames too)
    double forces[4];
    unsigned mask = 0xFu;
    const bool sensors_ok = monitor_.update(p_, in.forces, dt, forces, mask);
    const bool guard_valid = valid && sensors_ok;  // a lost sensor set counts as invalid input

    if (!valid) {
      // Safety guard: persistent invalid input latches the safe state; its entry action (safe
      // posture) and the blend wait for the next valid tick.
      if (!safe_) {
        airborne_count_ = 0;
        if (invalid_count_ < p_.invalid_ticks) ++invalid_count_;
        if (invalid_count_ >= p_.invalid_ticks) safe_ = entry_pending_ = true;
      }
      for (int i = 0; i < 4; ++i) tau_out[i] = last_tau_[i];  // hold the last valid torques
      if (have_last_) {  // the held torque is this tick's too (the switch's median)
        for (int i = 0; i < 4; ++i) {
          prev2_tau_[i] = prev_tau_[i];
          prev_tau_[i] = last_tau_[i];
        }
        if (tau_ticks_ < 3) ++tau_ticks_;
      }
      return;
    }

    // ---- CoP: rejection rules of the estimator, eqs. (18), (19)
    double foot_load[2] = {0.0, 0.0};
    double moment[2] = {0.0, 0.0};
    for (int i = 0; i < 4; ++i) {
      const double f = forces[i];
      // Accepted: usable, finite, in [0, max_force]; [-tol, 0) is clipped to 0; the rest excluded.
      const double a = (mask >> i & 1u) != 0u && f >= 0.0 && f <= p_.max_force ? f : 0.0;
      foot_load[i >> 1] += a;
      moment[i >> 1] += a * p_.point_x[i];  // Eq. (18): sum F_i x_i
    }
    const double total = foot_load[0] + foot_load[1];  // Eq. (19): F_all
    const bool loaded = !(total < p_.min_force);
    const double cop = loaded ? (moment[0] + moment[1]) / total : 0.0;  // Eq. (18): CoP (midpoint if unloaded)

    // Halved first, as the library: finite for any finite angles and rates.
    const double phi = in.theta[0] / 2.0 - in.theta[3] / 2.0;              // Eq. (25): sway angle
    const double phi_dot = in.theta_dot[0] / 2.0 - in.theta_dot[3] / 2.0;  // Eq. (28): its rate

    // ---- safety guard (balance configuration: balance -> safe is the only transition)
    bool entered_safe = false;
    if (!safe_) {
      if (guard_valid) {
        invalid_count_ = 0;
        if (total < p_.min_total_load) {
          if (airborne_count_ < p_.airborne_ticks) ++airborne_count_;
        } else {
          airborne_count_ = 0;
        }
      } else {
        airborne_count_ = 0;
        if (invalid_count_ < p_.invalid_ticks) ++invalid_count_;
      }
      const bool fell = guard_valid && p_.phi_limit < std::fabs(phi);
      if (invalid_count_ >= p_.invalid_ticks || airborne_count_ >= p_.airborne_ticks || fell)
        safe_ = entered_safe = true;
    }

    // ---- entry actions (also those of a switch made on an invalid tick)
    const bool pending = entry_pending_ && !entered_safe;
    if (!ds_started_) {
      // First valid tick: the reference ramps from the measured CoP, the law starts bumpless
      // from zero torque.
      ds_started_ = true;
      ramp_start_ = loaded ? cop : 0.0;
      phase_t0_ns_ = time_ns_;
      double phi_d = 0.0, ff = 0.0;
      if (p_.feedforward) {
        int i = 0;
        double f = 0.0;
        hand_written_detail::table_position(p_, ramp_start_, i, f);
        phi_d = p_.map_phi[i] + (p_.map_phi[i + 1] - p_.map_phi[i]) * f;
        ff = p_.map_gravity[i] + (p_.map_gravity[i + 1] - p_.map_gravity[i]) * f;
      }
      initialize_law(0.0 - ff, phi, phi_d);
      if (safe_) capture_safe_posture(in);
    } else if (entered_safe || pending) {
      capture_safe_posture(in);
    }
    entry_pending_ = false;

    double tau[4];
    if (safe_) {
      for (int i = 0; i < 4; ++i)
        tau[i] = p_.safe_kp * (safe_posture_[i] - in.theta[i]) - p_.safe_kd * in.theta_dot[i];
    } else {
      balance(in, cop, loaded && sensors_ok, foot_load, phi, phi_dot, tau);
    }

    // ---- bumpless blend (a non-finite phase torque is zeroed first: the offset is state),
    // then the one torque limit
    for (int i = 0; i < 4; ++i)
      if (!std::isfinite(tau[i])) tau[i] = 0.0;
    if ((entered_safe || pending) && have_last_) {
      // From the median of the last three ticks' torques (the last one until three exist).
      for (int i = 0; i < 4; ++i) {
        double from = last_tau_[i];
        if (tau_ticks_ >= 3) {
          double v[3] = {prev2_tau_[i], prev_tau_[i], last_tau_[i]};
          if (v[1] < v[0]) std::swap(v[0], v[1]);
          if (v[2] < v[1]) std::swap(v[1], v[2]);
          if (v[1] < v[0]) std::swap(v[0], v[1]);
          from = v[1];
        }
        blend_offset_[i] = from - tau[i];
      }
      blend_start_ns_ = time_ns_;
      blending_ = true;
    }
    if (blending_) {
      const std::int64_t since = time_ns_ - blend_start_ns_;
      if (since < p_.blend_ns) {
        const double w = 1.0 - hand_written_detail::seconds_of(since) / p_.blend_time;
        for (int i = 0; i < 4; ++i) tau[i] = tau[i] + blend_offset_[i] * w;
      } else {
        blending_ = false;
      }
    }
    for (int i = 0; i < 4; ++i) tau[i] = limit(tau[i], p_.torque_limit[i]);
    for (int i = 0; i < 4; ++i) {
      prev2_tau_[i] = prev_tau_[i];
      prev_tau_[i] = last_tau_[i];
      last_tau_[i] = tau[i];
      tau_out[i] = tau[i];
    }
    if (tau_ticks_ < 3) ++tau_ticks_;
    have_last_ = true;
  }

 private:
  static constexpr double pi_ = 3.14159265358979323846264338327950288;

  /// Entry action of the safe state: hold the posture of this tick.
  void capture_safe_posture(const TickInput& in) noexcept {
    phase_t0_ns_ = time_ns_;
    for (int i = 0; i < 4; ++i) safe_posture_[i] = in.theta[i];
  }

  /// Per-joint limit: clamped to +-lim, a non-finite torque becomes 0.
  static double limit(double t, double lim) noexcept {
    t = t < -lim ? -lim : (lim < t ? lim : t);
    return std::isfinite(t) ? t : 0.0;
  }

  /// IntegralCopLaw::initialize_bumpless with qdot = 0 (arguments finite on a valid tick).
  void initialize_law(double tau_now, double q, double q_d) noexcept {
    const double pd = -p_.kd * 0.0 + p_.kp * (q_d - q);
    const double wanted = tau_now - pd;
    if (!std::isfinite(wanted)) return;
    const double il = p_.integral_limit, tl = p_.law_tau_limit;
    if (il < wanted || wanted < -il) {
      integral_ = wanted < -il ? -il : il;
      const double raw = pd + integral_;
      const double t = raw < -tl ? -tl : (tl < raw ? tl : raw);
      law_last_tau_ = std::isfinite(t) ? t : 0.0;
    } else {
      integral_ = wanted;
      law_last_tau_ = tau_now < -tl ? -tl : (tl < tau_now ? tl : tau_now);
    }
  }

  /// Balance phase: reference, feedforward, law (26), Jacobian and eq. (38) with the split.
  void balance(const TickInput& in, double cop, bool integrate, const double foot_load[2], double phi,
               double phi_dot, double tau[4]) noexcept {
    // CoP reference: SmoothRamp from ramp_start_ to the midpoint over balance_time.
    const double s = hand_written_detail::seconds_of(time_ns_ - phase_t0_ns_) / p_.balance_time;
    double blend = 1.0, blend_rate = 0.0;
    if (!(s > 0.0)) {
      blend = 0.0;
    } else if (s < 1.0) {
      const double a = pi_ * s;
      blend = 0.5 * (1.0 - std::cos(a));
      blend_rate = 0.5 * pi_ * std::sin(a);
    }
    const double span = 0.0 - ramp_start_;
    const double p_ref = ramp_start_ + span * blend;
    double phi_d = 0.0, ff = 0.0, phi_d_rate = 0.0;
    if (p_.feedforward) {  // level-ground feedforward: phi_d = phi_static(P_d), G(phi_d), dphi_d/dt
      int i = 0;
      double f = 0.0;
      hand_written_detail::table_position(p_, p_ref, i, f);
      const double dphi = p_.map_phi[i + 1] - p_.map_phi[i];
      phi_d = p_.map_phi[i] + dphi * f;
      ff = p_.map_gravity[i] + (p_.map_gravity[i + 1] - p_.map_gravity[i]) * f;
      phi_d_rate = dphi / p_.map_p_step * (span * blend_rate / p_.balance_time);
    }

    // Law (26): tau_phi = -K_d phidot + K_p (phi_d - phi) + K_f * integral(P_d - P_CoP) dt.
    const double qdot = phi_dot - phi_d_rate;
    double tau_law = law_last_tau_;  // a non-finite rate: the law holds its last torque
    if (std::isfinite(qdot)) {
      const double pd = -p_.kd * qdot + p_.kp * (phi_d - phi);
      const double lim = p_.law_tau_limit;
      if (integrate && !(p_.law_max_dt < in.dt)) {
        const double step = p_.kf * (p_ref - cop) * in.dt;  // Eq. (26): K_f * integral(P_d - P_CoP) dt
        const double unsat = pd + integral_;
        const bool pushes_up = step > 0.0 && !(unsat < lim);
        const bool pushes_down = step < 0.0 && !(-lim < unsat);
        if (!(pushes_up || pushes_down)) integral_ += step;  // anti-windup: conditional integration
      }
      const double il = p_.integral_limit;
      if (il < integral_ || integral_ < -il) integral_ = integral_ < -il ? -il : il;
      const double raw = pd + integral_;
      tau_law = raw < -lim ? -lim : (lim < raw ? lim : raw);
      law_last_tau_ = tau_law;
    }
    const double tau_phi = tau_law + ff;  // Eq. (26) plus the level-ground feedforward

    // Jacobian dtheta/dphi, eqs. (33)-(36).
    const double j1 = p_.two_half_hip_width * std::sin(in.theta[2]);         // Eq. (34)
    const double j2 = p_.leg_length * std::sin(in.theta[2] + in.theta[1]);   // Eq. (35)
    const double j3 = p_.two_half_hip_width * std::sin(in.theta[1]);         // Eq. (36)
    double den = j1 + j3;
    const double thr = p_.singular_threshold;
    if (!(thr < den) && !(den < -thr)) den = den < 0.0 ? -thr : thr;
    const double k = 2.0 / den;
    const double j[4] = {k * j1, k * (j1 - j2), k * (j2 - j3), -k * j3};  // Eq. (33)
    // Minimum-norm inverse of J^T, eq. (38): G = J / (J^T J) (floored at 2: singular band only).
    const double jtj = (j[0] * j[0] + j[2] * j[2]) + (j[1] * j[1] + j[3] * j[3]);
    const double jden = jtj < 2.0 ? 2.0 : jtj;
    double pv[4] = {0.0, 0.0, 0.0, 0.0};
    split(in, j, tau_phi, foot_load, pv);
    const double jp = (j[0] * pv[0] + j[2] * pv[2]) + (j[1] * pv[1] + j[3] * pv[3]);
    for (int i = 0; i < 4; ++i) {
      const double g = j[i] / jden;
      tau[i] = g * tau_phi + (pv[i] - g * jp);  // Eq. (38): G tau_phi + (I - G J^T) p
    }
  }

  /// LoadAwareSplit::null_space_vector: p = tau*, the load-aware split with J^T tau* = tau_phi.
  void split(const TickInput& in, const double j[4], double tau_phi, const double foot_load[2],
             double pv[4]) const noexcept {
    double j_scale = 0.0;
    for (int i = 0; i < 4; ++i) {
      const double a = std::fabs(j[i]);
      if (j_scale < a) j_scale = a;
    }
    const double band = std::fabs(j[0] - j[3] - 2.0);
    if (!(1e-12 < j_scale) || !(band < 1e-3)) return;  // singular band: p = 0
    double jn[4];
    for (int i = 0; i < 4; ++i) jn[i] = j[i] / j_scale;
    const double tau_phi_n = tau_phi / j_scale;

    // Sideways force on each foot, H = r (tau_A + tau_H) + off (leg moment balance about the hip).
    double r[2], off[2];
    {
      const double c0 = std::cos(in.theta[0]), s0 = std::sin(in.theta[0]);
      const double c1 = std::cos(in.theta[3]), s1 = std::sin(in.theta[3]);
      const double mc = p_.min_cos;
      const double cf0 = !(mc < c0) && !(c0 < -mc) ? (c0 < 0.0 ? -mc : mc) : c0;
      const double cf1 = !(mc < c1) && !(c1 < -mc) ? (c1 < 0.0 ? -mc : mc) : c1;
      const double den0 = p_.leg_length * cf0, den1 = p_.leg_length * cf1;
      r[0] = 1.0 / den0;
      r[1] = -1.0 / den1;
      off[0] = (p_.leg_length * s0 * (foot_load[0] - p_.foot_weight) - p_.leg_weight_lever * s0) / den0;
      off[1] = (-p_.leg_length * s1 * (foot_load[1] - p_.foot_weight) + p_.leg_weight_lever * s1) / den1;
    }

    // Cost tau^T Q tau + 2 q^T tau: ankle use, hip effort, friction use (Q is 2x2 block-diagonal).
    double q[4][4] = {{0, 0, 0, 0}, {0, p_.hip_term, 0, 0}, {0, 0, p_.hip_term, 0}, {0, 0, 0, 0}};
    double qv[4];
    for (int f = 0; f < 2; ++f) {
      const int a = f == 0 ? 0 : 3;  // ankle joint
      const int h = f == 0 ? 1 : 2;  // hip joint
      const double load = foot_load[f] + p_.load_epsilon;
      const double cap = p_.half_foot_width * load;
      const double fric = p_.friction_coefficient * load;
      q[a][a] += p_.ankle_weight / (cap * cap);
      const double wf = p_.friction_weight / (fric * fric);
      const double wg = (wf * r[f]) * r[f];
      q[a][a] += wg;
      q[a][h] += wg;
      q[h][a] += wg;
      q[h][h] += wg;
      qv[a] = qv[h] = (wf * off[f]) * r[f];
    }
    double q_scale = 0.0;
    for (int i = 0; i < 4; ++i)
      if (q_scale < q[i][i]) q_scale = q[i][i];

    // KKT system [Q J; J^T 0] [tau; nu] = [-q; tau_phi], equilibrated, kept as its blocks.
    Kkt kkt;
    for (int i = 0; i < 4; ++i) {
      for (int c = 0; c < 4; ++c) kkt.q[i][c] = q[i][c] / q_scale;
      kkt.b[i] = -(qv[i] / q_scale);
      kkt.j[i] = jn[i];
    }
    kkt.t = tau_phi_n;

    double limit[4] = {0.0, 0.0, 0.0, 0.0};
    limit[0] = p_.ankle_limit_fraction * p_.half_foot_width * (foot_load[0] < 0.0 ? 0.0 : foot_load[0]);
    limit[3] = p_.ankle_limit_fraction * p_.half_foot_width * (foot_load[1] < 0.0 ? 0.0 : foot_load[1]);

    bool fixed[4] = {false, false, false, false};
    double fixed_value[4] = {0.0, 0.0, 0.0, 0.0};
    double t[4];
    if (!solve(kkt, fixed, fixed_value, t)) return;  // numerically singular: p = 0
    // Active set: an ankle beyond f l_f V is clamped there and the system re-solved (<= 2 passes).
    static constexpr int ankles[2] = {0, 3};
    for (int pass = 0; pass < 2; ++pass) {
      bool want[4] = {fixed[0], fixed[1], fixed[2], fixed[3]};
      double want_value[4] = {fixed_value[0], fixed_value[1], fixed_value[2], fixed_value[3]};
      bool any = false;
      for (int i : ankles) {
        if (!want[i] && limit[i] < std::fabs(t[i])) {
          want[i] = true;
          want_value[i] = t[i] < 0.0 ? -limit[i] : limit[i];
          any = true;
        }
      }
      if (!any) break;
      double free_j = 0.0;
      for (int i = 0; i < 4; ++i)
        if (!want[i] && free_j < std::fabs(jn[i])) free_j = std::fabs(jn[i]);
      if (!(1e-3 < free_j)) {
        // Keep only the ankle whose violation is larger, if that one alone is feasible.
        int keep = -1;
        double worst = 0.0;
        for (int i : ankles) {
          if (want[i] && !fixed[i]) {
            const double excess = std::fabs(t[i]) - limit[i];
            if (keep < 0 || worst < excess) {
              keep = i;
              worst = excess;
            }
          }
        }
        for (int i : ankles)
          if (!fixed[i] && i != keep) want[i] = false;
        free_j = 0.0;
        for (int i = 0; i < 4; ++i)
          if (!want[i] && free_j < std::fabs(jn[i])) free_j = std::fabs(jn[i]);
        if (!(1e-3 < free_j)) break;
      }
      double next[4];
      if (!solve(kkt, want, want_value, next)) break;
      for (int i = 0; i < 4; ++i) {
        fixed[i] = want[i];
        fixed_value[i] = want_value[i];
        t[i] = next[i];
      }
    }
    for (int i = 0; i < 4; ++i) pv[i] = t[i];
  }

  /// The KKT system [Q J; J^T 0] [tau; nu] = [b; t] by blocks.
  struct Kkt {
    double q[4][4];
    double b[4];
    double j[4];
    double t;
  };

  /// The KKT system with the marked joints fixed to the given values, as the library's
  /// LoadAwareSplit: Q (symmetric positive definite, fixed rows and columns replaced by the
  /// identity) is factorised as L D L^T, and with a = Q^-1 b, c = Q^-1 J:
  ///   nu = (J . a - t) / (J . c),  tau = a - nu c.
  /// False when Q is not positive definite, no free joint moves phi, or the result is not finite.
  static bool solve(const Kkt& kkt, const bool fixed[4], const double value[4], double x[4]) noexcept {
    Kkt s = kkt;
    for (int i = 0; i < 4; ++i) {
      if (!fixed[i]) continue;
      for (int r = 0; r < 4; ++r) s.b[r] -= s.q[r][i] * value[i];
      s.t -= s.j[i] * value[i];
      for (int c = 0; c < 4; ++c) {
        s.q[i][c] = 0.0;
        s.q[c][i] = 0.0;
      }
      s.q[i][i] = 1.0;
      s.b[i] = 0.0;
      s.j[i] = 0.0;
    }
    double l[4][4] = {};
    double d[4];
    for (int c0 = 0; c0 < 4; ++c0) {
      double dj = s.q[c0][c0];
      for (int k = 0; k < c0; ++k) dj -= l[c0][k] * l[c0][k] * d[k];
      if (!(0.0 < dj)) return false;  // not positive definite (NaN included)
      d[c0] = dj;
      for (int r = c0 + 1; r < 4; ++r) {
        double v = s.q[r][c0];
        for (int k = 0; k < c0; ++k) v -= l[r][k] * l[c0][k] * d[k];
        l[r][c0] = v / dj;
      }
    }
    double a[4], c[4];
    for (int r = 0; r < 4; ++r) {
      a[r] = s.b[r];
      c[r] = s.j[r];
    }
    for (int r = 1; r < 4; ++r)
      for (int k = 0; k < r; ++k) {
        a[r] -= l[r][k] * a[k];
        c[r] -= l[r][k] * c[k];
      }
    for (int r = 0; r < 4; ++r) {
      a[r] /= d[r];
      c[r] /= d[r];
    }
    for (int r = 2; r >= 0; --r)
      for (int k = r + 1; k < 4; ++k) {
        a[r] -= l[k][r] * a[k];
        c[r] -= l[k][r] * c[k];
      }
    const double den = (s.j[0] * c[0] + s.j[2] * c[2]) + (s.j[1] * c[1] + s.j[3] * c[3]);
    if (!(1e-12 < std::fabs(den))) return false;
    const double nu = ((s.j[0] * a[0] + s.j[2] * a[2]) + (s.j[1] * a[1] + s.j[3] * a[3]) - s.t) / den;
    bool finite = true;
    for (int i = 0; i < 4; ++i) {
      x[i] = fixed[i] ? value[i] : a[i] - nu * c[i];
      finite = finite && std::isfinite(x[i]);
    }
    return finite;
  }

  HandWrittenParams p_;
  HandWrittenMonitor monitor_;
  std::int64_t time_ns_ = 0;      ///< [ns] since reset (exact, as poise::Duration)
  std::int64_t phase_t0_ns_ = 0;  ///< [ns]
  double ramp_start_ = 0.0;
  bool ds_started_ = false;
  bool have_last_ = false;
  bool safe_ = false;
  bool entry_pending_ = false;  ///< safe latched on an invalid tick: entry action not run yet
  double integral_ = 0.0;      ///< K_f * integral(P_d - P_CoP) dt [N m]
  double law_last_tau_ = 0.0;  ///< the law's last output [N m]
  double last_tau_[4] = {0.0, 0.0, 0.0, 0.0};
  double prev_tau_[4] = {0.0, 0.0, 0.0, 0.0};   ///< the tick before last_tau_'s
  double prev2_tau_[4] = {0.0, 0.0, 0.0, 0.0};  ///< the tick before prev_tau_'s
  int tau_ticks_ = 0;                            ///< ticks of torque history, 0..3
  double blend_offset_[4] = {0.0, 0.0, 0.0, 0.0};
  bool blending_ = false;
  std::int64_t blend_start_ns_ = 0;  ///< [ns]
  double safe_posture_[4] = {0.0, 0.0, 0.0, 0.0};  ///< [rad] held in the safe state
  int invalid_count_ = 0;
  int airborne_count_ = 0;
};

}  // namespace poise_bench
