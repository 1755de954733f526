// SPDX-License-Identifier: MIT
#pragma once

/// @file sensor_monitor.hpp
/// Per-sensor validation of the contact-point force readings, run before the CoP estimator
/// (eqs. 16, 18, 19 need every loaded point). Stateful, allocation-free, noexcept.
///
/// Checks, per point i and per tick, on the raw reading r_i [N]:
/// - range: r_i non-finite, below -negative_limit or above max_force (Status::sensor_fault,
///   plus non_finite_input for NaN/Inf). Cleared as soon as the reading is in range again.
///   Readings in [-negative_limit, 0) (an unloaded cell's noise or offset) are passed on as 0
///   with Status::negative_force.
/// - stuck: |r_i - r_i(previous tick)| <= stuck_tolerance on stuck_ticks consecutive ticks
///   while some other point changed by more than change_tolerance on at least half of them.
///   A reading inside the zero band (|r_i| <= zero_band: an unloaded point legitimately reads
///   a constant zero) counts as stuck only while the sum of the readings lies below the
///   weight estimate for stuck_ticks / 5 ticks in a row (a dead cell under a loaded foot, not a
///   one-tick contact artefact) and no other point has failed, one point at a time. Every
///   verdict holds until the reading changes.
/// - jump (spike, dead or biased cell from one tick to the next): the point's change since its
///   last accepted value exceeds jump_threshold, the sum of the readings leaves the weight
///   estimate by more than consistency_band in the same direction (a redistribution of load
///   between points keeps the sum and is never flagged; several points jumping together are
///   all flagged). While another point has failed, the sum is explained by the missing load:
///   no weight-based verdict (jump, zero-band stuck) is given to the other points then. Cleared once the reading agrees with its reconstruction
///   (below) within consistency_band: a spike is dropped, a dead or biased cell stays out
///   until it reads right again.
/// - points whose bit in the caller's valid_mask is clear count as failed too.
///
/// What replaces a failed point (the "fallback ladder"):
/// 1. exactly one failed point and a valid weight estimate W: the point is rebuilt from the
///    weight, r_i := clamp(W - sum of the others, 0, max_force) (Status::reconstructed). The
///    CoP is then exact for a quasi-static robot of constant mass, whatever the geometry.
/// 2. otherwise (two or more failed, or no weight yet): each failed point holds its last
///    accepted value (Status::cop_held), at most hold_time seconds in a row;
/// 3. beyond hold_time: the failed points are excluded (valid_mask bit cleared) and
///    Status::sensor_lost is set; the stepping controller treats that as invalid input and
///    latches its safe state after its safety guard's invalid_ticks.
///
/// The weight estimate W is a first-order low-pass (time constant weight_time_constant) of
/// the sum of the readings on ticks with no failed point, a sum of at least min_weight and a
/// sum within the consistency band of W (or outside it, with no verdict, for longer than
/// relearn_time: a real change of load), except below W while the caller flags a suspect point
/// (set_suspects: a reading inside the zero band under a loaded foot, which may be a dead cell
/// the tests have not failed yet); it is valid after weight_warmup seconds of loaded
/// ticks, during which it follows the sum with a time constant of weight_warmup / 5 (the robot
/// settling on its feet) and no check uses it. It assumes the robot's mass does not
/// change (picking up a payload: reset() the monitor). A small bias (below jump_threshold at
/// its onset) is not detectable from the readings; its effect on the CoP is documented in
/// docs/robustness.md.

#include <poise/core/duration.hpp>
#include <poise/core/scalar.hpp>
#include <poise/core/status.hpp>
#include <poise/core/validation.hpp>

#include <Eigen/Core>

#include <cstdint>

namespace poise {

/// Thresholds of the SensorMonitor. Forces in [N], times in [s]. Properties of the load
/// cells (noise, offsets, range), so robot-independent, except `min_weight`, which
/// make_stepping_config sets relative to the weight (3.95 %).
template <typename Scalar>
struct SensorMonitorConfig {
  bool enabled = true;                   ///< false: readings pass through untouched
  /// [N] readings below -negative_limit are out of range (a sensor fault); readings in
  /// [-negative_limit, 0) are an unloaded cell's noise or offset and are passed on as 0
  /// (Status::negative_force). Set it to a few times the cells' noise.
  Scalar negative_limit = Scalar(5.0);
  Scalar max_force = Scalar(1.0e4);      ///< [N] readings above are out of range
  int stuck_ticks = 100;                 ///< consecutive unchanged ticks for a stuck verdict (>= 2)
  Scalar stuck_tolerance = Scalar(0);    ///< [N] a change this small counts as "unchanged"
  Scalar change_tolerance = Scalar(0.01);///< [N] another point "changes" above this
  Scalar zero_band = Scalar(0.5);        ///< [N] readings this close to 0 may be legitimately constant
  Scalar jump_fraction = Scalar(0.2);    ///< jump threshold = max(min_jump, fraction * W)
  Scalar min_jump = Scalar(2.0);         ///< [N]
  Scalar band_fraction = Scalar(0.1);    ///< consistency band = max(min_band, fraction * W)
  Scalar min_band = Scalar(1.0);         ///< [N]
  Scalar min_weight = Scalar(2.0);       ///< [N] the weight estimate learns only above this
  Scalar weight_time_constant = Scalar(2.0);  ///< [s] low-pass of the weight estimate
  Scalar weight_warmup = Scalar(0.5);    ///< [s] of loaded ticks (W tracking the sum) before W is used
  Scalar relearn_time = Scalar(1.0);     ///< [s] an unexplained departure of the sum this long is learned
  Scalar hold_time = Scalar(0.2);        ///< [s] longest hold of last good values

  ValidationReport validate() const noexcept {
    ValidationReport r;
    auto pos = [](const Scalar& v) { return is_finite(v) && v > Scalar(0); };
    auto nonneg = [](const Scalar& v) { return is_finite(v) && !(v < Scalar(0)); };
    r.require(nonneg(negative_limit), "sensors.negative_limit", "must be finite and >= 0");
    r.require(pos(max_force), "sensors.max_force", "must be finite and > 0");
    r.require(stuck_ticks >= 2, "sensors.stuck_ticks", "must be >= 2");
    r.require(nonneg(stuck_tolerance), "sensors.stuck_tolerance", "must be finite and >= 0");
    r.require(nonneg(change_tolerance) && !(change_tolerance < stuck_tolerance),
              "sensors.change_tolerance", "must be finite and >= stuck_tolerance");
    r.require(nonneg(zero_band), "sensors.zero_band", "must be finite and >= 0");
    r.require(nonneg(jump_fraction), "sensors.jump_fraction", "must be finite and >= 0");
    r.require(pos(min_jump), "sensors.min_jump", "must be finite and > 0");
    r.require(nonneg(band_fraction), "sensors.band_fraction", "must be finite and >= 0");
    r.require(pos(min_band), "sensors.min_band", "must be finite and > 0");
    r.require(pos(min_weight), "sensors.min_weight", "must be finite and > 0");
    r.require(pos(weight_time_constant), "sensors.weight_time_constant", "must be finite and > 0");
    r.require(nonneg(weight_warmup), "sensors.weight_warmup", "must be finite and >= 0");
    r.require(nonneg(relearn_time), "sensors.relearn_time", "must be finite and >= 0");
    r.require(nonneg(hold_time), "sensors.hold_time", "must be finite and >= 0");
    return r;
  }
};

/// Output of SensorMonitor::update. `forces` and `valid_mask` go to CopEstimator::update.
template <typename Scalar, int Points>
struct SensorCheck {
  Eigen::Matrix<Scalar, Points, 1> forces = Eigen::Matrix<Scalar, Points, 1>::Zero();  ///< [N] cleaned readings (finite)
  std::uint32_t valid_mask = 0;     ///< bit i set: the estimator may use point i
  std::uint32_t failed_mask = 0;    ///< bit i set: point i failed (any reason below, or the caller's mask)
  std::uint32_t range_mask = 0;     ///< non-finite or out of range this tick
  std::uint32_t stuck_mask = 0;     ///< stuck verdict
  std::uint32_t jump_mask = 0;      ///< rejected jump (spike, dead or biased cell)
  std::uint32_t held_mask = 0;      ///< holding its last accepted value
  int reconstructed = -1;           ///< index rebuilt from the weight estimate, -1 if none
  Scalar weight = Scalar(0);        ///< [N] weight estimate W
  bool weight_valid = false;        ///< W is usable
  Scalar held_time = Scalar(0);     ///< [s] how long the hold has lasted
  Status status = Status::ok;
};

/// Per-sensor validation for `Points` contact points (any geometry: the checks use only the
/// readings and their sum).
template <typename Scalar, int Points>
class SensorMonitor {
  static_assert(Points >= 1 && Points <= 32, "poise::SensorMonitor: 1 to 32 points");

 public:
  using Config = SensorMonitorConfig<Scalar>;
  using Forces = Eigen::Matrix<Scalar, Points, 1>;
  using Check = SensorCheck<Scalar, Points>;
  static constexpr std::uint32_t all_points =
      Points == 32 ? 0xFFFFFFFFu : ((std::uint32_t{1} << Points) - 1u);

  explicit SensorMonitor(const Config& config = Config()) noexcept { set_config(config); reset(); }

  const Config& config() const noexcept { return config_; }
  void set_config(const Config& c) noexcept {
    config_ = c;
    warmup_ = Duration::threshold(c.weight_warmup);  // the limits as Durations, once
    hold_limit_ = Duration::threshold(c.hold_time);
    relearn_ = Duration::threshold(c.relearn_time);
    low_ticks_needed_ = c.stuck_ticks / 5 > 1 ? c.stuck_ticks / 5 : 1;
    refresh_weight_ok();
  }
  ValidationReport validate() const noexcept { return config_.validate(); }

  /// Forget the history (weight estimate, counters, last values).
  void reset() noexcept {
    prev_raw_.setZero();
    accepted_.setZero();
    for (int i = 0; i < Points; ++i) {
      same_count_[i] = 0;
      changing_count_[i] = 0;
      ever_accepted_[i] = false;
    }
    have_prev_ = false;
    weight_ = Scalar(0);
    weight_time_ = Duration();
    held_time_ = Duration();
    off_time_ = Duration();
    stuck_prev_ = 0;
    jump_mask_ = 0;
    low_ticks_ = 0;
    suspects_ = 0;
    refresh_weight_ok();
  }

  /// Points the caller suspects of being dead (bit i: point i), for the following updates
  /// until set again (reset() clears it): a reading inside the zero band while another cell
  /// of its foot carries load, which only a caller who knows the feet can tell. A dead cell
  /// carrying less than the consistency band gets no verdict, and its missing load would
  /// otherwise be learned into the weight after relearn_time (then every reconstruction from
  /// the weight is short by that load: measured, a cell of a foot in the air dying before its
  /// touchdown, docs/robustness.md). While any bit is set, a valid weight estimate does not
  /// learn from sums below it (neither the low-pass nor the relearn); sums above it, and the
  /// warm-up, are learned as before.
  void set_suspects(std::uint32_t mask) noexcept { suspects_ = mask; }

  Scalar weight() const noexcept { return weight_; }
  bool weight_valid() const noexcept { return weight_ok_; }
  /// Puts a valid weight estimate back to `w` (finite and > 0; else, or before the warm-up
  /// is over, nothing). For a caller that learns a load-cell offset: the low-pass drew W
  /// toward the offset from its onset (59 % of it in 1.8 s at the 2 s time constant), and
  /// with the offset taken out the sum is W's old value again (LateralSteppingController:
  /// the estimate at the offset's step; docs/robustness.md, "Contact transients at the
  /// switches", 25).
  void restore_weight(const Scalar& w) noexcept {
    if (weight_ok_ && is_finite(w) && w > Scalar(0)) weight_ = w;
  }
  /// Ticks in a row the sum must stay below W - band before a new zero (dead-cell) verdict:
  /// stuck_ticks / 5, at least 1.
  int zero_confirm_ticks() const noexcept { return low_ticks_needed_; }

  /// One tick. `dt` [s] advances the weight filter and the hold timer (non-finite or <= 0:
  /// neither advances).
  Check update(const Forces& raw, std::uint32_t caller_mask, const Scalar& dt) noexcept {
    Check out;
    const bool dt_valid = is_finite(dt) && dt > Scalar(0);
    update(raw, caller_mask, dt, dt_valid ? Duration::from_seconds(dt) : Duration(), out);
    return out;
  }

  /// The same into caller-owned storage, with the time step also given as a Duration (the
  /// composed controller converts dt once a tick): `step` must be Duration::from_seconds(dt)
  /// for a finite dt > 0 and Duration() otherwise.
  void update(const Forces& raw, std::uint32_t caller_mask, const Scalar& dt, Duration step, Check& out) noexcept {
    run<false>(raw, raw, caller_mask, dt, step, out);
  }

  /// The same for smoothed readings: `raw` are the readings the monitor checks for
  /// consistency with the weight, passes on and reconstructs from (e.g. after a low-pass),
  /// `fresh` the same readings before the smoothing, for the tests on one reading that a
  /// low-pass blunts (a dead cell's step to zero becomes a decay over several time constants,
  /// and a stuck cell's constant reading shows only once the filter has settled): the range
  /// test (both must be in range), each reading's change since the last tick (the stuck test),
  /// the zero band of a dead cell's verdict and the jump test's step against the last accepted
  /// value. Noise in `fresh` does not trip them: it changes the readings (no stuck verdict)
  /// and a jump needs both a step above the jump threshold and the smoothed sum off the weight.
  void update(const Forces& raw, const Forces& fresh, std::uint32_t caller_mask, const Scalar& dt, Duration step,
              Check& out) noexcept {
    run<true>(raw, fresh, caller_mask, dt, step, out);
  }

 private:
  /// The update; with Fresh false `fresh` is `raw` and its second range test is skipped.
  template <bool Fresh>
  void run(const Forces& raw, const Forces& fresh, std::uint32_t caller_mask, const Scalar& dt, Duration step,
           Check& out) noexcept {
    out = Check();
    if (!config_.enabled) {
      out.forces = raw;
      out.valid_mask = caller_mask & all_points;
      out.status = Status::ok;
      return;
    }
    const bool dt_ok = is_finite(dt) && dt > Scalar(0);
    const Scalar t_step = dt_ok ? dt : Scalar(0);
    // The timers are exact (integer nanoseconds, core/duration.hpp): no float sum of dt.
    if (!dt_ok) step = Duration();
    const bool w_ok = weight_valid();
    const Scalar jump_th = max_of(config_.min_jump, Scalar(config_.jump_fraction * weight_));
    const Scalar band = max_of(config_.min_band, Scalar(config_.band_fraction * weight_));
    Status st = Status::ok;

    // Pass 1: range, each reading's change since the previous tick, and the consistency
    // checks' total over points in range that the caller lets us use.
    bool finite[Points];
    Scalar change[Points];
    int changed_points = 0;
    std::uint32_t usable = 0;
    Scalar sum_raw = Scalar(0);
    for (int i = 0; i < Points; ++i) {
      const Scalar r = raw(i);
      const Scalar rf = fresh(i);
      finite[i] = is_finite(r);
      bool in_range = finite[i] && !(r < Scalar(-config_.negative_limit)) && !(config_.max_force < r);
      if constexpr (Fresh) {
        finite[i] = finite[i] && is_finite(rf);
        in_range = in_range && finite[i] && !(rf < Scalar(-config_.negative_limit)) && !(config_.max_force < rf);
      }
      if (!in_range) {
        out.range_mask |= bit(i);
        st |= Status::sensor_fault | (finite[i] ? Status::ok : Status::non_finite_input);
      } else if ((caller_mask >> i) & 1u) {
        usable |= bit(i);
        sum_raw += r;
      }
      change[i] = in_range && have_prev_ ? abs_value(Scalar(rf - prev_raw_(i))) : Scalar(0);
      if (change[i] > config_.change_tolerance) ++changed_points;
    }
    const bool sum_off = w_ok && abs_value(Scalar(sum_raw - weight_)) > band;
    const bool sum_high = sum_raw > weight_;

    // Pass 2, jumps: a flagged jump clears once the reading agrees with its reconstruction; a
    // new jump is flagged while the sum is off in the jump's direction. While another point
    // has failed, the sum says nothing about this one (the missing load explains the
    // departure): no weight-based verdict then.
    std::uint32_t carried = (~caller_mask & all_points) | out.range_mask | stuck_prev_ | jump_mask_;
    for (int i = 0; i < Points; ++i) {
      if (!(usable & bit(i))) continue;  // a flagged jump stays flagged while unusable
      const Scalar r = raw(i);
      if (jump_mask_ & bit(i)) {
        const Scalar recon = Scalar(weight_ - (sum_raw - r));
        if (!w_ok || !(band < abs_value(Scalar(r - recon)))) jump_mask_ &= ~bit(i);
      } else if (sum_off && (carried & ~bit(i)) == 0u && ever_accepted_[i]) {
        const Scalar d = fresh(i) - accepted_(i);
        if ((d > Scalar(0)) == sum_high && abs_value(d) > jump_th) jump_mask_ |= bit(i);
      }
    }
    out.jump_mask = jump_mask_;
    carried |= jump_mask_;
    const int low_ticks_needed = low_ticks_needed_;
    low_ticks_ = (w_ok && sum_raw < weight_ - band) ? (low_ticks_ < low_ticks_needed ? low_ticks_ + 1 : low_ticks_) : 0;
    // Pass 3, stuck. A reading inside the zero band can only explain a sum below the weight
    // (a dead cell's missing load), and only while no other point has failed (this tick's
    // jumps included); a verdict on it holds while the sum stays below W - band / 2.
    for (int i = 0; i < Points; ++i) {
      if (!(usable & bit(i))) {
        same_count_[i] = 0;
        changing_count_[i] = 0;
        continue;
      }
      const Scalar r = fresh(i);
      if (!have_prev_ || change[i] > config_.stuck_tolerance) {
        same_count_[i] = 0;
        changing_count_[i] = 0;
        continue;
      }
      if (same_count_[i] < config_.stuck_ticks) ++same_count_[i];
      if (changed_points > 0 && changing_count_[i] < config_.stuck_ticks) ++changing_count_[i];
      const bool long_enough = same_count_[i] >= config_.stuck_ticks &&
                               2 * changing_count_[i] >= config_.stuck_ticks;
      if (!long_enough) continue;
      const bool zero = !(config_.zero_band < abs_value(r));
      const bool was_stuck = (stuck_prev_ & bit(i)) != 0u;
      // New zero verdicts need the sum low for low_ticks in a row (a one-tick contact
      // artefact is not a dead cell), and at most one point gets one.
      const bool sum_low = was_stuck || low_ticks_ >= low_ticks_needed;
      if (!zero || (sum_low && (carried & ~bit(i)) == 0u)) {
        out.stuck_mask |= bit(i);
        if (zero) carried |= bit(i);
      }
    }
    stuck_prev_ = out.stuck_mask;

    // The verdict and the fallback ladder.
    const std::uint32_t user_failed = ~caller_mask & all_points;
    out.failed_mask = user_failed | out.range_mask | out.stuck_mask | out.jump_mask;
    if ((out.range_mask | out.stuck_mask | out.jump_mask) != 0u) st |= Status::sensor_fault;
    int failed = 0;
    int last_failed = -1;
    for (int i = 0; i < Points; ++i)
      if (out.failed_mask & bit(i)) {
        ++failed;
        last_failed = i;
      }
    out.valid_mask = all_points;
    for (int i = 0; i < Points; ++i) {
      out.forces(i) = finite[i] ? raw(i) : Scalar(0);
      if (out.forces(i) < Scalar(0) && (usable & bit(i))) {  // an unloaded cell's noise: 0
        out.forces(i) = Scalar(0);
        st |= Status::negative_force;
      }
    }
    if (failed == 0) {
      held_time_ = Duration();
    } else if (failed == 1 && w_ok && Points > 1) {
      const Scalar others = sum_raw - ((usable & bit(last_failed)) ? raw(last_failed) : Scalar(0));
      Scalar v = weight_ - others;  // Reconstruction from the weight (eq. 19 solved for F_i)
      if (v < Scalar(0)) v = Scalar(0);
      if (config_.max_force < v) v = config_.max_force;
      out.forces(last_failed) = v;
      out.reconstructed = last_failed;
      st |= Status::reconstructed;
      held_time_ = Duration();
    } else {
      held_time_ += step;
      const bool hold = !(hold_limit_ < held_time_);
      for (int i = 0; i < Points; ++i) {
        if (!(out.failed_mask & bit(i))) continue;
        if (hold && ever_accepted_[i]) {
          out.forces(i) = accepted_(i);
          out.held_mask |= bit(i);
        } else {
          out.forces(i) = Scalar(0);
          out.valid_mask &= ~bit(i);
        }
      }
      st |= hold ? Status::cop_held : Status::sensor_lost;
      if (!hold) st |= Status::point_excluded;
      out.held_time = held_time_.seconds<Scalar>();  // 0 (from Check()) in the other branches
    }

    // History: accepted values, weight estimate, previous raw readings.
    for (int i = 0; i < Points; ++i) {
      if (!(out.failed_mask & bit(i))) {
        accepted_(i) = raw(i);
        ever_accepted_[i] = true;
      }
      prev_raw_(i) = finite[i] ? fresh(i) : Scalar(0);
    }
    have_prev_ = true;
    // Warm-up (the first weight_warmup seconds of loaded ticks): W follows the sum with a
    // short time constant (the robot settling on its feet) and no verdict uses it. Then W
    // learns only from consistent sums, so the ticks before a stuck verdict do not pull it
    // toward a faulty sum; a departure with no verdict at all that lasts relearn_time is taken
    // as a real change of the load (the robot's weight or the slope) and learned.
    const bool warming = !w_ok;
    off_time_ = (failed == 0 && sum_off) ? off_time_ + step : Duration();
    const bool held = !warming && suspects_ != 0u && sum_raw < weight_;  // a suspect's deficit is no new weight
    const bool learn = (warming || !sum_off || relearn_ < off_time_) && !held;
    const bool clean = warming ? (out.range_mask | out.stuck_mask | user_failed) == 0u : failed == 0;
    if (clean && learn && !(sum_raw < config_.min_weight) && dt_ok) {
      if (weight_time_.ns() == 0) {
        weight_ = sum_raw;
      } else {
        const Scalar tc = warming ? Scalar(config_.weight_warmup / Scalar(5)) : config_.weight_time_constant;
        const Scalar a = t_step / (tc + t_step);
        weight_ += a * (sum_raw - weight_);
      }
      weight_time_ += step;  // saturates (Duration), never overflows
    }
    refresh_weight_ok();
    out.weight = weight_;
    out.weight_valid = weight_ok_;
    out.status = st;
    return;
  }

 private:
  void refresh_weight_ok() noexcept { weight_ok_ = weight_time_ >= warmup_ && weight_ > Scalar(0); }
  static constexpr std::uint32_t bit(int i) noexcept { return std::uint32_t{1} << i; }
  static Scalar max_of(const Scalar& a, const Scalar& b) noexcept { return a < b ? b : a; }

  Config config_;
  Forces prev_raw_;
  Forces accepted_;
  int same_count_[Points];
  int changing_count_[Points];
  bool ever_accepted_[Points];
  std::uint32_t jump_mask_ = 0;  // points with a jump verdict (bit i: point i)
  bool weight_ok_ = false;       // weight_valid(): W has learned for weight_warmup and is > 0
  int low_ticks_needed_ = 1;     // stuck_ticks / 5, at least 1 (set_config)
  bool have_prev_ = false;
  Scalar weight_ = Scalar(0);
  Duration warmup_{};       ///< config_.weight_warmup as a threshold
  Duration hold_limit_{};   ///< config_.hold_time as a threshold
  Duration relearn_{};      ///< config_.relearn_time as a threshold
  Duration weight_time_{};  ///< loaded, consistent time the weight has learned from
  Duration held_time_{};    ///< how long the current hold has lasted
  Duration off_time_{};     ///< how long the sum has been off the weight with no verdict
  std::uint32_t stuck_prev_ = 0;
  std::uint32_t suspects_ = 0;  ///< set_suspects: points that may be dead (the weight holds below)
  int low_ticks_ = 0;
};

}  // namespace poise
