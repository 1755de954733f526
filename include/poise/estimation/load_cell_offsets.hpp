// SPDX-License-Identifier: MIT
#pragma once

/// @file load_cell_offsets.hpp
/// Online estimate of each load cell's offset (zero error), subtracted from the readings
/// before the sensor monitor and the CoP of eqs. (18)-(19) see them. A cell's offset moves
/// the measured CoP by about 3 mm/N on this robot, and the single-support switch tolerates
/// only a few millimetres (docs/robustness.md), so an offset must be known before its foot
/// next unloads. Three sources, all allocation-free and fixed-size:
///
/// 1. **Tare** (`tare()`): the mean of readings taken while the robot is held in the air,
///    before it is put down: the power-on offsets.
/// 2. **In-swing re-zeroing** (`update()` with the swing foot's mask): a swinging foot carries
///    nothing, so the mean of its cells over a window in mid-swing is their offset (slow drift).
///    A window whose readings spread more than `swing_spread` (a scuff, a contact) is dropped.
///    Later in the air (until `air_end`, the start of the approach to the ground) a step of a
///    swing cell that the force sum follows in the same tick (a contact moves load off the
///    support foot instead) is taken as an offset once the cell and the sum have stayed off by
///    it, on average, over `step_window` ticks: a foot that touches down before the approach
///    (a robot heavier than its model sags lower) raises both for a few ticks of impact only.
/// 3. **Steps between swings**: the robot's weight does not change, so a one-tick change of one
///    cell that the force sum shares (a load moving between cells leaves the sum alone), after
///    which the sum stays off by that change (on three ticks in four of the second half of
///    `confirm_time`), is an offset of that cell. A transient (a contact spike of the
///    simulator, an impact) leaves the sum where it was and is rejected, and a step that steps
///    back (cell and sum, the other cells changing less) before its confirmation is dropped.
///    A step onto a zero reading is a dead cell or an offset as large as the cell's load: it
///    is taken only once the cell reads a load again. A step of more than half of the cells
///    (more than one foot's) in one tick, all in one direction, that the sum follows (the
///    other cells flat) is a shift of every
///    one's zero (a shared amplifier or reference): an offset of each, confirmed the same way
///    (its own candidate slot). Changes are taken over
///    one tick and over `step_window` ticks, and up to eight candidates are followed at once, so
///    a transient that coincides with a step does not hide it. Under noise a one-tick change
///    must clear `noise_factor` standard deviations of the cell's one-tick change (8.5 N at
///    1 N of noise), which hides a 3 N offset; so on such noisy cells changes are also taken
///    between the means of blocks of `block_ticks` ticks, where the noise is
///    sqrt(block_ticks) times smaller: a step inside one block, the cell and the sum flat in
///    the blocks before and after it, confirmed over `block_confirm_time`
///    (accumulate_block; docs/robustness.md, "An offset under noise").
///    Around the switches (docs/robustness.md, "Contact transients at the switches"): while
///    a swing foot is being lifted only the support cells' one-tick steps are taken, and held;
///    a single-reading step judged in single support on anything but every tick good (the
///    sum swings with the swing leg there) is held, and judged again in the next double
///    support against the weight; of two candidates of about the same size on different cells
///    one waits for the other, the later one if the sum held the earlier one's step until it
///    came or that was a swing cell's step in the air, and none is taken within `step_window`
///    ticks of such a rival; one-tick changes are also taken against each cell's trend (a
///    load rolling fast between a foot's cells); the swing foot's re-zeroing keeps the support
///    cells' candidates and a spread cell's in-air step, and moves the history by its
///    correction (a step just after it is seen); a swing cell's failure or suspicion in the
///    air, and a cell's own suspicion after its step, stop no verdict; a held step, or a swing
///    cell's step taken just before its touchdown, that fails in the touchdown is judged once
///    more if the sum held it; a step is taken for one already followed only within
///    `step_window` ticks of it. `pending()` tells the controller a step of the foot about to
///    lift is being followed (its lift-off waits on it), `pending_followed()` one the sum has
///    held (the lift-off waits on it longer); `followed_step()` gives a step the sum has held,
///    which the controller's zero-cell scan discounts (a foot-mate reading zero beside it is
///    no suspect); `step_applied()` and `weight_at_step()` let the caller put its weight
///    estimate back to the one at a learned step's onset.
///
/// Offsets beyond `max_offset` are not applied: such a cell is a fault, left to the monitor;
/// so are cells the monitor failed (`failed_mask`) and steps onto a zero reading while the
/// cell stays at zero (a dead cell).
/// Units: N. Frames and cell order: docs/conventions.md (RO, RI, LI, LO).

#include <poise/core/duration.hpp>
#include <poise/core/scalar.hpp>
#include <poise/core/validation.hpp>

#include <Eigen/Core>

#include <cstdint>

namespace poise {

template <typename Scalar>
struct LoadCellOffsetConfig {
  /// On by default ("Load-cell offsets, noise, latency and the safe state" in
  /// docs/robustness.md has what it does and where it still fails). Off (ideal cells): the
  /// readings pass through, less the tare if one was taken.
  bool enabled = true;
  Scalar swing_settle = Scalar(0.25);   ///< [s] into single support before the swing foot's cells are averaged
  Scalar swing_window = Scalar(0.15);   ///< [s] averaging window, > 0
  Scalar swing_spread = Scalar(1.5);    ///< [N] max - min of a cell in the window above which the window is dropped
  Scalar max_offset = Scalar(10);       ///< [N] |offset| beyond this is not applied (a fault, not an offset)
  bool step_detection = true;           ///< source 3 on/off
  Scalar step_fraction = Scalar(0.02);  ///< a step is at least this fraction of the weight estimate ...
  Scalar min_step = Scalar(1.0);        ///< [N] ... and at least this
  /// ... and at least this many times the cell's noise (the standard deviation of its one-tick
  /// changes, estimated online): with noisy cells only steps well above the noise count.
  Scalar noise_factor = Scalar(6);
  Scalar step_share = Scalar(0.25);     ///< the sum's one-tick change matches the step within this fraction
  Scalar confirm_time = Scalar(0.1);    ///< [s] the sum must stay off this long, > 0
  /// [N] allowance, on top of confirm_tolerance, for the force sum's swing about the weight
  /// while the robot moves, >= 0. Off by default: at 1.5 N nominal Box2D runs learned false
  /// offsets of -1.75 N and fell (docs/robustness.md).
  Scalar sum_swing = Scalar(0);
  Scalar confirm_tolerance = Scalar(0.35);  ///< accepted when |sum change - step| < this fraction of the step
  /// Steps are seen over this many ticks (>= 1): a contact transient of a few ticks that
  /// coincides with a step then does not hide it, and a step in the air must last this long
  /// (1: taken on the tick it is seen).
  int step_window = 8;
  /// Ticks per block of the block-mean step test (>= 1; 0 turns it off). At 16, the change of
  /// a block mean carries a quarter of the noise of a one-tick change.
  int block_ticks = 16;
  /// [s] how long the sum must stay off after a step seen in block means, > 0: longer than
  /// confirm_time, as slow load changes look like steps there (a heavier robot than its model
  /// with 1 N of noise learned a false -2.4 N in 0.1 s: the force sum dips 2 N for more than
  /// 0.1 s in its single support).
  Scalar block_confirm_time = Scalar(0.5);

  ValidationReport validate() const noexcept {
    ValidationReport r;
    auto pos = [](const Scalar& v) { return is_finite(v) && v > Scalar(0); };
    auto nonneg = [](const Scalar& v) { return is_finite(v) && !(v < Scalar(0)); };
    r.require(nonneg(swing_settle), "offsets.swing_settle", "must be finite and >= 0");
    r.require(pos(swing_window), "offsets.swing_window", "must be finite and > 0");
    r.require(pos(swing_spread), "offsets.swing_spread", "must be finite and > 0");
    r.require(pos(max_offset), "offsets.max_offset", "must be finite and > 0");
    r.require(nonneg(step_fraction), "offsets.step_fraction", "must be finite and >= 0");
    r.require(pos(min_step), "offsets.min_step", "must be finite and > 0");
    r.require(nonneg(noise_factor), "offsets.noise_factor", "must be finite and >= 0");
    r.require(pos(step_share) && step_share < Scalar(1), "offsets.step_share", "must be in (0, 1)");
    r.require(pos(confirm_time), "offsets.confirm_time", "must be finite and > 0");
    r.require(nonneg(sum_swing), "offsets.sum_swing", "must be finite and >= 0");
    r.require(pos(confirm_tolerance) && confirm_tolerance < Scalar(1), "offsets.confirm_tolerance",
              "must be in (0, 1)");
    r.require(step_window >= 1 && step_window < 64, "offsets.step_window", "must be in 1..63");
    r.require(block_ticks >= 0 && block_ticks <= 1000, "offsets.block_ticks", "must be in 0..1000");
    r.require(pos(block_confirm_time), "offsets.block_confirm_time", "must be finite and > 0");
    return r;
  }
};

template <typename Scalar, int Points>
class LoadCellOffsets {
 public:
  using Config = LoadCellOffsetConfig<Scalar>;
  using Forces = Eigen::Matrix<Scalar, Points, 1>;

  LoadCellOffsets() noexcept { reset(); }
  void set_config(const Config& c) noexcept {
    config_ = c;
    config_ok_ = c.validate().ok();
    reset();
  }
  const Config& config() const noexcept { return config_; }

  /// True when correct() can change a reading: the estimation is enabled (and its
  /// configuration valid) or a tare was taken. Otherwise every offset is 0, correct() is the
  /// identity and update() does nothing, so a caller may skip both.
  bool active() const noexcept { return (config_ok_ && config_.enabled) || tared_; }

  /// Back to the tare (the learned offsets and any pending step are dropped).
  void reset() noexcept {
    offsets_ = tare_;
    clear_history();
    noise_.setZero();
    noise_ticks_ = 0;
    window_count_ = 0;
    window_done_ = false;
    steps_ = rezeroed_ = 0;
  }
  /// Start-up tare: one reading of the robot held in the air (nothing on the feet). Call it
  /// every tick for a while (say 0.2 s) before the first update(); the tare is the mean of
  /// the finite readings. It survives reset(); clear_tare() drops it.
  void tare(const Forces& raw) noexcept {
    for (int i = 0; i < Points; ++i)
      if (is_finite(raw(i))) {
        tare_sum_(i) += raw(i);
        ++tare_count_[i];
        tare_(i) = tare_sum_(i) / Scalar(tare_count_[i]);
        tared_ = true;
      }
    offsets_ = tare_;
  }
  void clear_tare() noexcept {
    tare_.setZero();
    tare_sum_.setZero();
    for (int& c : tare_count_) c = 0;
    tared_ = false;
    offsets_.setZero();
  }

  /// out = raw - offset (non-finite readings pass through for the monitor to flag).
  void correct(const Forces& raw, Forces& out) const noexcept {
    for (int i = 0; i < Points; ++i) out(i) = is_finite(raw(i)) ? Scalar(raw(i) - offsets_(i)) : raw(i);
  }

  /// Learn from this tick's raw reading. `swing_mask`: the cells of a foot in the air (0 in
  /// double support), `in_swing`: how long it has been in the air; `weight`: the monitor's
  /// weight estimate (valid or not). `failed_mask`: cells the monitor failed; `suspect_mask`:
  /// cells reading zero while another cell of their foot is loaded (maybe dead, maybe an
  /// offset that took the reading to zero). Both stop every sum-based verdict but one: a
  /// suspect's own step onto zero, followed until the cell reads a load again (see
  /// consider()). Stale frames must not be passed.
  void update(const Forces& raw, std::uint32_t swing_mask, Duration in_swing, Duration air_end, const Scalar& dt,
              const Scalar& weight, bool weight_valid, std::uint32_t failed_mask = 0u,
              std::uint32_t suspect_mask = 0u) noexcept {
    step_applied_ = false;
    if (!config_ok_ || !config_.enabled) return;
    failed_ = failed_mask | suspect_mask;
    suspect_ = suspect_mask;
    Forces c;
    correct(raw, c);
    bool finite = true;
    for (int i = 0; i < Points; ++i) finite = finite && is_finite(c(i));
    if (!finite || !is_finite(dt) || !(dt > Scalar(0))) {  // no history across a bad reading
      clear_history();
      return;
    }
    // A re-zeroing changes the correction: this tick's reading too (else the next tick's
    // would differ from it by the correction, a step the sum follows: taken back as an offset).
    if (rezero(c, swing_mask, in_swing)) correct(raw, c);
    // In the air (after the settle time, before the approach to the ground) a swing cell's
    // step that the sum follows is an offset once it has stayed for step_window ticks (not
    // the between-swings confirm_time: the touchdown comes sooner).
    const bool in_air = swing_mask != 0u && !(in_swing < Duration::from_seconds(config_.swing_settle)) &&
                        in_swing < air_end;
    // With a failed cell the sum misses that cell's load: no sum-based verdict then.
    // (A swing cell reading its offset exactly constant in the air may be flagged stuck: only
    // the support foot's failures count here.)
    if (in_air && weight_valid && (failed_ & ~swing_mask) == 0u) {
      // (A re-zeroing just cleared the history: no new step this tick; the pending ones go on.)
      const Forces& prev_ = history_[(head_ + config_.step_window) % (config_.step_window + 1)];  // last tick
      // A contact moves load from the support foot (the sum stays); an offset adds to the sum.
      Scalar stepped = Scalar(0);
      for (int i = 0; i < Points && history_count_ > 0; ++i)
        if ((swing_mask & bit(i)) && !(air_pending_ & bit(i)) && !(abs_value(raw(i)) < config_.min_step) &&
            step_threshold(weight, i) < abs_value(Scalar(c(i) - prev_(i))))
          stepped += c(i) - prev_(i);
      const Scalar sum_change = c.sum() - prev_.sum();
      const bool follows = history_count_ > 0 &&
                           abs_value(Scalar(sum_change - stepped)) < config_.confirm_tolerance * abs_value(stepped);
      for (int i = 0; i < Points && follows; ++i) {
        if (!(swing_mask & bit(i)) || (air_pending_ & bit(i)) || abs_value(raw(i)) < config_.min_step) continue;
        const Scalar d = c(i) - prev_(i);
        if (step_threshold(weight, i) < abs_value(d)) {  // a candidate: it must stay (below)
          air_delta_(i) = d;
          air_base_(i) = prev_(i);
          air_base_sum_(i) = prev_.sum();
          air_step_sum_(i) = stepped;  // the sum follows all of this tick's steps
          air_acc_(i) = Scalar(0);
          air_acc_sum_(i) = Scalar(0);
          air_n_[i] = 0;
          air_pending_ |= bit(i);
        }
      }
      // An offset stays; a touchdown's impact (the foot down before the approach, e.g. a
      // heavier robot than the model sags lower) also raises a swing cell and the sum
      // together, but for a few ticks only. Over step_window ticks from the step, the cell's
      // mean and the sum's mean must both still be off by the step.
      std::uint32_t changed = 0u;
      const Scalar offsets_before = offsets_.sum();
      for (int i = 0; i < Points; ++i) {
        if (!(air_pending_ & bit(i))) continue;
        air_acc_(i) += c(i);
        air_acc_sum_(i) += c.sum();
        if (++air_n_[i] < config_.step_window) continue;
        const Scalar n = Scalar(air_n_[i]);
        const Scalar d = air_delta_(i);
        const Scalar tol = config_.confirm_tolerance * abs_value(d);
        const bool stayed = abs_value(Scalar(air_acc_(i) / n - air_base_(i) - d)) < tol &&
                            abs_value(Scalar(air_acc_sum_(i) / n - air_base_sum_(i) - air_step_sum_(i))) <
                                config_.confirm_tolerance * abs_value(air_step_sum_(i));
        air_pending_ &= ~bit(i);
        air_n_[i] = 0;
        if (stayed) {
          apply(i, d);
          ++steps_;
          changed |= bit(i);
        }
      }
      if (changed != 0u) {
        correct(raw, c);
        clear_history(swing_mask, Scalar(offsets_.sum() - offsets_before), air_pending_ & ~changed);
      }
    } else {
      clear_air_pending();
    }
    // The lift of a swing foot moves the force sum by itself: the swing leg's upward
    // acceleration (measured: +4.3 N, 4 % of the weight, peaking 85 ms after the lift-off, back
    // within 0.17 s, on the family's heaviest, longest-legged robot). A step judged across it
    // takes that rise for an offset (a false +3.3 N on the support foot's LO from a contact
    // glitch 20 ms before the lift-off; the robot fell at the next lift-off,
    // docs/robustness.md, "Contact transients at the switches", 1). Until swing_settle into the swing
    // the support cells' candidates' clocks stand still, so that their judgement rests on the
    // sum after it; the swing cells' are dropped (the foot leaves the ground: the re-zeroing,
    // source 2, measures those cells next, in the window after swing_settle, which a step of
    // theirs judged in it would corrupt: measured, a false +1.27 N on RO then 0.85 N after
    // the re-zeroing, and a fall 11 s later); a support cell's step taken then is held for
    // the next double support (detect_step).
    const std::uint32_t lifting = swing_mask != 0u && in_swing < Duration::from_seconds(config_.swing_settle)
                                      ? swing_mask : 0u;
    if (config_.step_detection) detect_step(c, dt, weight, weight_valid, lifting, swing_mask);
  }

  const Forces& offsets() const noexcept { return offsets_; }
  /// True while a one-cell step of a cell in `mask` is being followed (seen, not yet judged,
  /// not held for a later double support): an offset of that cell may be being learned. A
  /// foot lifted now loses it (a candidate of a lifting cell is dropped at the lift), and
  /// its cells' error moves the measured CoP by about 3 mm/N: the controller's lift-off waits
  /// on it, for a bounded time (LateralSteppingController, docs/robustness.md, "Contact
  /// transients at the switches", 11). Every such step counts, also one the sum has not
  /// followed since: counting only followed ones (rule 14 there, withdrawn) saved two runs
  /// whose wait the unloading foot's transients had used up, and felled the wide robot
  /// (x_f/L = 0.45) on +-0.15 rad in 7 of 20 runs, where the wait had held it.
  bool pending(std::uint32_t mask) const noexcept {
    for (int j = 0; j < max_candidates; ++j) {
      if (pending_step(candidates_[j], mask)) return true;
    }
    return false;
  }
  /// True while a one-cell step of a cell in `mask` is being followed, as for pending(), that is
  /// passing its judgement so far: at least step_window ticks old, the force sum held it on three
  /// ticks in four since it was seen (followed_step) and on three in four of the ticks judged (if
  /// any), before its confirm time. The controller's lift-off waits on such a step after its wait
  /// on every pending step has run out (LateralSteppingController; measured: a lifting foot's
  /// transients used that wait up, -3 N on LO came 52 ms before the lift-off and was dropped in
  /// it, and the robot fell in that swing; docs/robustness.md, "Contact transients at the
  /// switches", 22). A transient's fresh candidate does not count: counting every step with no
  /// tick judged yet, the lift-off waited a tick or two on transients about 50 times in each 120
  /// s run, and the wide robot (x_f/L = 0.45) fell in 16 of 100 runs on +-0.15 rad (5 without
  /// that wait, 7 before rules 20-23); from step_window ticks, no such wait came in 13 runs of
  /// the wide robot and 3 of the reference robot (no offset).
  bool pending_followed(std::uint32_t mask) const noexcept {
    for (int j = 0; j < max_candidates; ++j) {
      const Candidate& k = candidates_[j];
      if (pending_step(k, mask) && followed(k) && k.life_ticks >= config_.step_window && 4 * k.good >= 3 * k.seen &&
          k.time < k.confirm)
        return true;
    }
    return false;
  }
  /// [N] The step of cell `i` being followed as a possible offset, one the force sum has held
  /// on three ticks in four since it was seen (held ones too), 0 if none: the controller's zero-cell scan discounts it, so that a foot-mate
  /// reading zero beside a cell that reads only such a step is not a suspect (measured: +3 N
  /// on RO in the air 57 ms before the touchdown; the foot bounced off, RI read 0 beside RO's
  /// 3 N, the suspect blocked RO's candidate until it was dropped, and the robot, its CoP
  /// measured 8 mm off, tipped over the support foot, docs/robustness.md, "Contact transients
  /// at the switches", 17).
  Scalar followed_step(int i) const noexcept {
    for (int j = 0; j < max_candidates; ++j) {
      const Candidate& k = candidates_[j];
      if (followed(k) && k.cell == i) return k.delta;
    }
    return Scalar(0);
  }
  /// True when this tick's update() applied a step between swings (source 3);
  /// weight_at_step() is then the weight estimate passed on the tick the step was seen. The
  /// robot's weight does not change, so the caller's weight estimate, which followed the
  /// offset in the sum from then on, belongs back there (SensorMonitor::restore_weight;
  /// measured: a -3 N offset of RI learned 1.8 s after its step, the estimate 1.8 N low by
  /// then; a contact transient's +2.0 N on RO 0.5 s later was confirmed against it, a false
  /// offset, and the robot fell at RO's next lift-off; docs/robustness.md, "Contact
  /// transients at the switches", 25).
  bool step_applied() const noexcept { return step_applied_; }
  const Scalar& weight_at_step() const noexcept { return weight_at_step_; }
  const Forces& tare_offsets() const noexcept { return tare_; }
  int steps_detected() const noexcept { return steps_; }
  int rezeroed() const noexcept { return rezeroed_; }
  /// [N] standard deviation of cell i's reading noise, from its one-tick changes (their mean
  /// absolute value times 1.25, the standard deviation of a change for Gaussian noise, over
  /// sqrt 2 for white noise; time constant 0.5 s, tracked while step_detection is on; 0
  /// until then). Includes the load's own one-tick change, negligible at 1 kHz except at
  /// impacts.
  Scalar noise_std(int i) const noexcept { return Scalar(0.88388347648318440) * noise_(i); }  // 1.25 / sqrt(2)

 private:
  static constexpr std::uint32_t bit(int i) noexcept { return std::uint32_t{1} << i; }
  template <typename K>  // Candidate (declared below)
  static bool pending_step(const K& k, std::uint32_t mask) noexcept {
    return k.cell >= 0 && k.cell < Points && !k.held && !k.averaged && (mask & bit(k.cell));
  }

  Scalar step_threshold(const Scalar& weight) const noexcept {
    return config_.step_fraction * weight > config_.min_step ? Scalar(config_.step_fraction * weight)
                                                             : config_.min_step;
  }
  /// Cell i's threshold: the fixed one, or noise_factor standard deviations of its one-tick
  /// change (1.25 times the mean absolute change, for Gaussian noise), the larger; for the
  /// change of a mean of k ticks, the noise part over sqrt(k) (`averaged`).
  Scalar step_threshold(const Scalar& weight, int i, const Scalar& averaged = Scalar(1)) const noexcept {
    const Scalar fixed = step_threshold(weight);
    const Scalar noisy = config_.noise_factor * Scalar(1.25) * noise_(i) / averaged;
    return fixed < noisy ? noisy : fixed;
  }
  /// Standard deviation of the noise in the change of the sum of every cell but `skip` (-1:
  /// none) between two readings, or two means of `averaged` squared ticks each.
  Scalar change_noise(int skip, const Scalar& averaged) const noexcept {
    using std::sqrt;
    Scalar var = Scalar(0);
    for (int j = 0; j < Points; ++j)
      if (j != skip) var += noise_(j) * noise_(j);
    return Scalar(1.25) * Scalar(sqrt(var)) / averaged;
  }
  /// Tracks each cell's mean absolute one-tick change (time constant 0.5 s). From the start
  /// (or a reset) it is the plain mean of the changes so far, until that mean weighs a new
  /// change less than the low-pass does: an estimate started at 0 would still be 37 % short
  /// after 0.5 s and let noise pass the step threshold (measured: a false 1.5 N offset at
  /// 0.13 s with 0.5-2 N of noise on the cells).
  void track_noise(const Forces& c, const Forces& prev, const Scalar& dt) noexcept {
    if (noise_ticks_ < noise_warm_ticks) ++noise_ticks_;
    const Scalar mean = Scalar(1) / Scalar(noise_ticks_);
    const Scalar lp = dt / (Scalar(0.5) + dt);
    const Scalar a = lp < mean ? mean : lp;
    for (int i = 0; i < Points; ++i) noise_(i) += a * (abs_value(Scalar(c(i) - prev(i))) - noise_(i));
  }

  void apply(int i, const Scalar& delta) noexcept {
    const Scalar next = offsets_(i) + delta;
    if (!(config_.max_offset < abs_value(next))) offsets_(i) = next;
  }

  /// The in-swing re-zeroing (source 2). Returns true when it changed an offset.
  bool rezero(const Forces& c, std::uint32_t swing_mask, Duration in_swing) noexcept {
    if (swing_mask == 0u) {
      window_count_ = 0;
      window_done_ = false;
      return false;
    }
    const Duration start = Duration::from_seconds(config_.swing_settle);
    const Duration end = start + Duration::from_seconds(config_.swing_window);
    if (in_swing < start || window_done_) return false;
    if (window_count_ == 0) {
      window_sum_.setZero();
      window_min_ = c;
      window_max_ = c;
    }
    if (in_swing < end) {
      window_sum_ += c;
      for (int i = 0; i < Points; ++i) {
        if (c(i) < window_min_(i)) window_min_(i) = c(i);
        if (window_max_(i) < c(i)) window_max_(i) = c(i);
      }
      ++window_count_;
      return false;
    }
    window_done_ = true;  // the window is over: each swing cell's residual is its offset
    if (window_count_ == 0) return false;
    std::uint32_t changed = 0u;
    const Forces offsets_before = offsets_;
    for (int i = 0; i < Points; ++i) {
      // A failed swing cell is re-zeroed too: a constant reading in the air is what an offset
      // looks like (max_offset bounds it; a cell stuck at a load is refused there).
      if (!(swing_mask & bit(i))) continue;
      // A scuff spreads the readings more than the cell's noise does (8 standard deviations
      // cover the range of this many Gaussian samples).
      const Scalar noise_spread = Scalar(8) * Scalar(1.25) * noise_(i);
      const Scalar spread_limit = config_.swing_spread < noise_spread ? noise_spread : config_.swing_spread;
      if (spread_limit < window_max_(i) - window_min_(i)) continue;
      apply(i, window_sum_(i) / Scalar(window_count_));
      ++rezeroed_;
      changed |= bit(i);
    }
    window_count_ = 0;
    // The correction changed by what the swing cells carried in the window (they carry nothing
    // there): the history is moved by it, not cleared, so that a step just after is seen
    // (measured: a -3 N offset of the support foot's RI 1 ms after the re-zeroing; the history
    // started anew then held it from its first reading, no step was seen, and the robot fell
    // at RI's next lift-off, docs/robustness.md, "Contact transients at the switches", 16).
    // The support cells' candidates stay (if the shift is small, clear_history()), and so does
    // an in-air step of a cell not re-zeroed (its step in the window spread it: measured, a -3 N
    // offset of LI on the window's last tick; dropped, it was learned only at LI's next swing,
    // 9.8 s later, and the robot fell at the lift-off before it, the same section, 15).
    const Forces change = offsets_ - offsets_before;
    const int kept = history_count_;
    const int head = head_;
    clear_history(swing_mask, Scalar(change.sum()), air_pending_ & ~changed);
    history_count_ = kept;  // the readings of the window, corrected as they would be now
    head_ = head;
    for (int j = 0; j < kept; ++j) history_[j] -= change;
    return changed != 0u;
  }

  /// `swing_mask` (a swing cell's correction changed, by `shift` in all, the sum of its
  /// offsets' changes): a single-reading step of another cell stays if the shift is under
  /// half its confirmation tolerance, so that its judgement on the corrected sum is about
  /// what it was. Dropping them lost a real -3 N offset on a support cell that appeared 67 ms
  /// before the swing foot's re-zeroing, which changed nothing (0.00 N), and the robot fell at
  /// that cell's next lift-off (docs/robustness.md, "Contact transients at the switches", 9).
  /// A larger shift is dropped with it: whether the swing cell's offset was there before the
  /// step is not known (measured: a swing cell's +3 N appeared in the very tick of a support
  /// cell's false +4.3 N candidate; moving that one's sums by the re-zeroing's 3 N confirmed
  /// it). Block-mean candidates, whose sums are averaged over ticks before and after, are
  /// dropped.
  /// `keep_air`: in-air steps (update()) that stay pending, their sums moved by the shift.
  void clear_history(std::uint32_t swing_mask = ~0u, const Scalar& shift = Scalar(0),
                     std::uint32_t keep_air = 0u) noexcept {
    history_count_ = 0;
    head_ = 0;
    block_acc_.setZero();
    block_n_ = 0;
    blocks_ = 0;
    for (Candidate& k : candidates_) {
      const bool small = abs_value(shift) < Scalar(0.5) * config_.confirm_tolerance * abs_value(k.delta);
      if (!(k.cell >= 0 && k.cell < Points && !k.averaged && !(swing_mask & bit(k.cell)) && small)) k.cell = -1;
    }
    keep_air &= air_pending_;
    for (int i = 0; i < Points; ++i) {
      if (!(keep_air & bit(i))) continue;
      air_base_sum_(i) -= shift;  // the corrected sum is lower by the offsets' change
      air_acc_sum_(i) -= shift * Scalar(air_n_[i]);
    }
    clear_air_pending(~keep_air);
  }
  /// Holds a candidate over to the next double support, its judgement there from the start
  /// (also when this is single support's last tick). `doubtful`: it failed here.
  template <typename K>  // Candidate (declared below)
  static void hold_over(K& k, bool doubtful) noexcept {
    k.held = true;
    k.doubtful = k.doubtful || doubtful;
    k.time = Scalar(0);
    k.seen = k.good = 0;
    k.sum_acc = Scalar(0);
    k.ticks = 0;
  }
  /// A one-cell, single-reading step the force sum has held on three in four of its counted
  /// ticks (life_ticks: none while the swing foot is lifted or while it is held in single
  /// support; a step with none counted yet, such as one taken in the lift, counts).
  template <typename K>  // Candidate (declared below)
  static bool followed(const K& k) noexcept {
    return k.cell >= 0 && k.cell < Points && !k.averaged && 4 * k.life_good >= 3 * k.life_ticks;
  }
  /// A held step's first judgement in double support comes in the touchdown, whose impact
  /// and bounce move the sum: one that was good there on at least half of its ticks, or that
  /// the sum held through its life before (followed()), is judged once more, a confirm time
  /// later (measured: +3 N on LI 112 ms before its touchdown, 18 of 25 ticks good, refused;
  /// the robot fell in the next shift; with the foot bouncing, 1 of 25; docs/robustness.md,
  /// "Contact transients at the switches", 19). So is a swing cell's step taken in the air
  /// (`airborne`) too late in the swing to be judged there: its judgement too falls in the
  /// touchdown (measured: +3 N on RO 23 ms before its touchdown, 14 of 27 ticks good, dropped;
  /// the robot fell in the next shift; the same section, 20). A transient's step, held over,
  /// is off the weight on almost none of its ticks, and the sum did not hold it.
  template <typename K>  // Candidate (declared below)
  static bool judge_again(K& k, bool single) noexcept {
    if (!(k.held || k.airborne) || single || k.retried || k.cell >= Points || (2 * k.good < k.seen && !followed(k)))
      return false;
    hold_over(k, k.doubtful);
    k.retried = true;
    return true;
  }
  void clear_air_pending(std::uint32_t mask = ~0u) noexcept {
    air_pending_ &= ~mask;
    for (int i = 0; i < Points; ++i)
      if (mask & bit(i)) air_n_[i] = 0;
  }

  /// Step candidates: over the last `step_window` ticks one cell changed by d and the force
  /// sum by about d. Each is confirmed when, `confirm_time` later, the sum still differs by
  /// about d from the sum before the step (block candidates: `block_confirm_time` later, the
  /// sum averaged over that time).
  /// `lifting`: the swing cells while the swing foot is being lifted (update()), else 0.
  /// `swing`: the swing foot's cells in single support (0 in double support). There the sum
  /// swings with the swing leg (measured: 50.1 to 56.2 N about a weight of 53.2 N in one
  /// single support of the reference robot), so a single-reading step judged there on
  /// anything but every tick good is held, not applied or dropped: judged again, on the sum
  /// against the weight alone, from the next double support's first tick (`Candidate::held`;
  /// docs/robustness.md, "Contact transients at the switches", 5 and 10). One good on every
  /// tick is applied at once: a single support lasts up to 2 s, and a real -3 N offset held
  /// so long was lost in the touchdown (measured).
  void detect_step(const Forces& c, const Scalar& dt, const Scalar& weight, bool weight_valid,
                   std::uint32_t lifting = 0u, std::uint32_t swing = 0u) noexcept {
    const bool single = swing != 0u;
    swing_ = swing;
    // A failed cell of the swing foot in the air (a cell reading its offset exactly constant
    // there may be flagged stuck) reads what it carries, nothing: it does not corrupt the sum,
    // and stops no verdict on the support foot's cells (measured: RO flagged in the air
    // dropped a real -3 N offset of the support foot's LI, and the robot fell at LI's next
    // lift-off; docs/robustness.md, "Contact transients at the switches", 8).
    failed_support_ = failed_ & ~swing;
    const std::uint32_t failed_support = failed_support_;
    const int n = config_.step_window;
    if (history_count_ > 0) track_noise(c, history_[(head_ + n) % (n + 1)], dt);
    history_[head_] = c;
    head_ = (head_ + 1) % (n + 1);
    if (history_count_ < n + 1) ++history_count_;
    // The oldest reading of the window (n ticks ago) is at head_ once the ring is full.
    const bool full = history_count_ == n + 1;
    const Forces& old = history_[head_];
    for (Candidate& k : candidates_) {
      if (k.cell < 0) continue;
      if (k.age < config_.step_window) ++k.age;
      if (lifting != 0u) {  // the lift's transient: no time, no tick counted (see update())
        if (k.cell == common_step || (lifting & bit(k.cell))) {
          k.cell = -1;
          continue;
        }
        if (k.confirm / Scalar(2) < k.time) k.time = k.confirm / Scalar(2);
        k.seen = k.good = 0;
        k.sum_acc = Scalar(0);
        k.ticks = 0;
        continue;
      }
      if (single && k.held) {  // judged again in double support, from its first tick
        hold_over(k, false);
        continue;
      }
      k.time += dt;
      k.sum_acc += c.sum();
      ++k.ticks;
      const Scalar tol = config_.confirm_tolerance * abs_value(k.delta);
      // Its whole life (for the wait on a rival, below): the ticks the sum held the step.
      ++k.life_ticks;
      if (abs_value(Scalar(c.sum() - k.sum_before - k.delta)) < tol) ++k.life_good;
      // It moved by the step and stayed; before, the sum agreed with the weight, and after it
      // is off by the step (the weight does not change), both up to the sum's dynamic swing
      // while the robot moves (sum_swing).
      const Scalar tol_w = tol + config_.sum_swing;
      // Single-reading steps: over the second half of the confirm time, the ticks on which the
      // sum is off the weight, and off the sum before, by the step. A contact transient moves
      // the sum for a few ticks; one at the confirmation refused a +3 N offset on LO (the
      // 8-tick mean 5 N above W then) and the robot fell (docs/robustness.md). The weight is
      // the estimate at the step: the monitor's drifts toward an offset the sum carries (a
      // candidate waiting on its cell's return from zero saw it at 49.5 N 0.4 s after the step,
      // the sum then 47.1 N for a robot of about 50 N).
      // A cell that reads inside the zero band after its own step (a -3 N offset on a cell
      // carrying 1.7 N: -1.3 N, then the load rising to 2.2 N, -0.8 N) is a suspect by that
      // step itself: its own suspicion stops no verdict on it (measured: such a candidate waited
      // on it and was dropped, and the robot fell at that foot's next lift-off; the same
      // section, 8). A step onto zero waits for a load (below).
      const std::uint32_t blocking =
          (k.cell < Points && !k.onto_zero) ? (failed_support & ~(suspect_ & bit(k.cell))) : failed_;
      if (!k.averaged && !(k.time < k.confirm / Scalar(2)) && blocking == 0u) {
        const Scalar sum = c.sum();
        ++k.seen;
        // (A held step: against the weight alone; its sum before is a single support's.)
        if (abs_value(Scalar(sum - k.weight - k.delta)) < tol_w &&
            (k.held || abs_value(Scalar(sum - k.sum_before - k.delta)) < tol))
          ++k.good;
        // Beyond saving: with enough ticks seen that it will be judged at the confirm time
        // (no wait for more, below), even all ticks left until then good would leave fewer
        // than three in four. Its slot is freed now: a contact transient makes several
        // candidates at once, and held to their confirm time they filled every slot, so an
        // offset that appeared 87 ms after one was not followed and the robot fell at the
        // next lift-off (docs/robustness.md, "A step hidden by a transient's candidates").
        if (!k.onto_zero && !(Scalar(k.seen) * dt < k.confirm / Scalar(4)) && k.time < k.confirm) {
          const Scalar left = (k.confirm - k.time) / dt + Scalar(1);  // ticks until the judgement, at most
          if (left < Scalar(3 * k.seen - 4 * k.good)) {
            if (single && k.cell < Points) {  // judged again in double support (below)
              hold_over(k, true);
              continue;
            }
            if (judge_again(k, single)) continue;
            k.cell = -1;
            continue;
          }
        }
      }
      if (k.time < k.confirm) continue;
      // A later step of another cell, still followed and about as large, moves the sum by
      // about as much: judged now, the sum would confirm this one by that one's change
      // (measured: a contact transient's candidate, +3.1 N on LO, taken on the sum of a real
      // +3 N offset on RO that appeared 24 ms later; the confirmation cleared RO's candidate
      // and the robot fell 2.6 s later, docs/robustness.md, "Contact transients at the switches", 4).
      // Wait until it is resolved, up to twice the confirm time. A later step of another size
      // does not wait it: the sum tells the two apart (waiting on a contact transient's
      // +9.5 N, a real -3 N offset was dropped at twice the confirm time, measured). Single
      // readings only: under noise, block-mean candidates come one after another, and a real
      // +3 N offset waiting on them was dropped (1 N of noise, the robot fell).
      // Which of the two is the step is told by the earlier one's record until the later one
      // came: if the sum held its step until then (`prior_held`, set when the later one was
      // taken) and its cell did not step back (`shared_return`: a step back with the sum that
      // other cells' changes shared, as in the trace above), the later one's change of the sum
      // was a transient's, and it is the later one that waits (measured: a real -3 N offset on
      // LO, and 73 ms later a contact transient's -3.0 N on RO, its window ending on the sum's
      // return from a 3.6 N spike; LO waited, RO took LO's offset and the robot fell at the
      // next lift-off, docs/robustness.md, "Contact transients at the switches", 6). Else, as
      // above, the earlier one waits. One of the two waits, never both.
      bool later = false;
      for (const Candidate& j : candidates_) {
        if (k.averaged || j.averaged || &j == &k || j.cell < 0 || j.cell == k.cell ||
            !(abs_value(Scalar(j.delta - k.delta)) < tol))
          continue;
        const bool k_first = j.time < k.time;
        const Candidate& first = k_first ? k : j;
        // A step of a swing cell in the air stands too: that foot carries nothing, so the
        // step is no load's (measured: +3 N on LI 37 ms before its touchdown, and 27 ms later,
        // in the touchdown, RO's +2.8 N; RO was confirmed, LI never learned, and the robot
        // fell in the next shift; docs/robustness.md, "Contact transients at the switches",
        // 13).
        const bool first_stands = (first.prior_held || first.airborne) && !first.shared_return;
        later = later || (k_first ? !first_stands : first_stands);
      }
      if (later) {
        if (!(k.time < Scalar(2) * k.confirm)) k.cell = -1;
        continue;
      }
      if (k.onto_zero) {
        // A step onto a zero reading is a dead cell or an offset as large as the cell's load:
        // only a cell that reads a load again is alive. Wait for that, and for no cell to be
        // failed or suspect, however long (its own foot's next re-zeroing, in that foot's
        // swing, drops a dead cell's candidate; the other foot's keeps it, clear_history());
        // the count above starts again from then.
        if (failed_ != 0u || abs_value(Scalar(c(k.cell) + offsets_(k.cell))) < config_.min_step) {
          k.time = k.confirm / Scalar(2);
          k.seen = k.good = 0;
          continue;
        }
      } else if (blocking != 0u) {
        // While the monitor fails a cell the sum misses that cell's load: wait (its brief
        // verdicts on contact transients pass), and give up after twice the confirm time.
        if (!(k.time < Scalar(2) * k.confirm)) k.cell = -1;
        continue;
      }
      // Ticks with a failed cell are not counted: at least half of that half must be (a
      // candidate that waited on a failure and was judged on the one tick after it took a
      // false 4.4 N, measured), else wait, up to twice the confirm time.
      if (!k.averaged && Scalar(k.seen) * dt < k.confirm / Scalar(4)) {
        if (!(k.time < Scalar(2) * k.confirm)) k.cell = -1;
        continue;
      }
      bool confirmed = false;
      if (!k.averaged) {
        // Three in four of those ticks: a transient of up to a quarter of that time passes.
        confirmed = (k.held || abs_value(Scalar(k.sum_before - k.weight)) < tol_w) && 4 * k.good >= 3 * k.seen;
        if (confirmed && single && k.good < k.seen) {  // held until double support (above)
          hold_over(k, false);
          continue;
        }
      } else {
        // A step seen in block means (noisy cells): the same tests on the sum averaged over
        // the whole confirm time, and the last block's mean (up to two of its noise's standard
        // deviations) still off by the step, against the weight as it was at the step (the
        // monitor's estimate drifts toward an offset the sum carries: 0.6 N in 0.5 s for 3 N).
        using std::sqrt;
        const Scalar after = k.sum_acc / Scalar(k.ticks);
        Scalar window = Scalar(0);  // the sum over the last step_window ticks, averaged
        for (int j = 0; j < history_count_; ++j) window += history_[j].sum();
        window /= Scalar(history_count_);
        const Scalar recent = blocks_ > 0 ? Scalar(block_mean_[0].sum()) : window;
        const Scalar recent_ticks = Scalar(blocks_ > 0 ? config_.block_ticks : history_count_);
        const Scalar recent_noise = change_noise(-1, Scalar(sqrt(Scalar(2) * recent_ticks)));
        const Scalar w = k.weight;
        confirmed = abs_value(Scalar(k.sum_before - w)) < tol_w && abs_value(Scalar(after - w - k.delta)) < tol_w &&
                    abs_value(Scalar(after - k.sum_before - k.delta)) < tol &&
                    abs_value(Scalar(recent - w - k.delta)) < tol_w + Scalar(2) * recent_noise;
      }
      if (confirmed) {
        if (k.cell == common_step) {
          for (int i = 0; i < Points; ++i)
            if (k.deltas(i) != Scalar(0)) apply(i, k.deltas(i));
        } else {
          apply(k.cell, k.delta);
        }
        ++steps_;
        step_applied_ = true;
        weight_at_step_ = k.weight;
        clear_history();  // the corrected readings change: start the history anew
        return;
      }
      // In single support the sum swings with the swing leg by more than the step's tolerance
      // (measured: 46.3 to 52.5 N about 50.7 N within 0.1 s of a real -3 N offset on the
      // support foot's RO, which no tick then confirmed; the robot fell at that foot's next
      // lift-off): a one-cell step the sum followed in its tick is judged again in double
      // support, against the weight (docs/robustness.md, "Contact transients at the switches",
      // 10). There a transient's step, which did not stay, fails.
      if (single && !k.averaged && k.cell < Points) {
        hold_over(k, true);
        continue;
      }
      if (judge_again(k, single)) continue;
      k.cell = -1;
    }
    // No step before the noise estimate has min_noise_ticks changes to go on (its error then
    // about 8 %): its threshold would be too low.
    // With a failed cell, nothing; with suspects, only their own steps onto zero.
    if (!weight_valid || history_count_ < 2 || (failed_support & ~suspect_) != 0u || noise_ticks_ < min_noise_ticks)
      return;
    // While a foot is being lifted the sum is no measure of the weight (a contact transient
    // 0.22 s into a swing left a +2.2 N candidate on the support foot's RO, judged after the
    // lift on the single support's swinging sum: a false offset, and a fall 5.5 s later). A
    // support cell's one-tick step that the sum follows is still taken then, but held: judged
    // only in the next double support, against the weight (taking none lost a real -3 N
    // offset on the support foot's LI 0.2 s into the swing, and the robot fell at that foot's
    // next lift-off; docs/robustness.md, "Contact transients at the switches", 12). No step
    // of the lifting foot, of several cells or in block means then.
    // (A swing cell reading zero while its foot-mate reads an offset in the air is no suspect:
    // that foot carries nothing. Measured: +3 N on RO 87 ms before its touchdown made RI a
    // suspect, so RO's step was not taken, and the robot fell in the next shift.)
    const std::uint32_t suspect_support = suspect_ & ~swing;
    std::uint32_t allowed = suspect_support != 0u ? suspect_support : ~0u;
    allowed &= ~lifting;
    const bool hold = lifting != 0u;
    // Over one tick (a step amid fast load changes) and over the whole window (a step amid a
    // contact transient of a few ticks).
    const Forces& last = history_[(head_ + n - 1) % (n + 1)];  // the previous tick
    consider(c, last, weight, Scalar(1), allowed, hold);
    // And over one tick against each cell's trend (the reading two ticks ago extrapolated
    // through the last): under a load rolling fast between a foot's cells a step's one-tick
    // change differs from the sum's by that roll (measured: -3 N on LI in a lift, LI's load
    // rising 0.6 N a tick, so LI changed by -2.40 N and the sum by -3.03 N, missing the 25 %
    // share; the robot fell at LI's next lift-off; docs/robustness.md, "Contact transients at
    // the switches", 12). The change against the trend carries the noise of three readings.
    // Only where the trend held over the ticks before (its change between them under half the
    // cell's step threshold): a step inside the two readings extrapolated would be seen again,
    // backwards, a tick or two after it.
    if (n > 2 && history_count_ > 3) {
      const Forces& last2 = history_[(head_ + n - 2) % (n + 1)];
      const Forces& last3 = history_[(head_ + n - 3) % (n + 1)];
      std::uint32_t steady = 0u;
      for (int i = 0; i < Points; ++i)
        if (abs_value(Scalar(last(i) - Scalar(2) * last2(i) + last3(i))) < Scalar(0.5) * step_threshold(weight, i))
          steady |= bit(i);
      const Forces trend = Scalar(2) * last - last2;
      consider(c, trend, weight, Scalar(1), allowed & steady, hold, true);
    }
    if (full && n > 1) consider(c, old, weight, Scalar(1), allowed, hold);
    if (config_.block_ticks > 0 && failed_ == 0u && !hold) accumulate_block(c, weight);
  }

  /// The block-mean test: the means of the last five blocks of block_ticks ticks, newest
  /// first m0..m4. At each block's end, a step inside m2 is m1 - m3 (whole), taken when the
  /// cell and the force sum were flat before it (m4 to m3) and after it (m1 to m0), each
  /// within confirm_tolerance of the step plus two standard deviations of the noise of a
  /// block mean's change: a slow load change (the force sum's dip in a heavier robot's
  /// single support, a load moving off a stuck cell) is no step. The noise of a block mean's
  /// change is 1/sqrt(block_ticks) of a one-tick change's.
  void accumulate_block(const Forces& c, const Scalar& weight) noexcept {
    block_acc_ += c;
    if (++block_n_ < config_.block_ticks) return;
    for (int b = block_count - 1; b > 0; --b) block_mean_[b] = block_mean_[b - 1];
    block_mean_[0] = block_acc_ / Scalar(block_n_);
    block_acc_.setZero();
    block_n_ = 0;
    if (blocks_ < block_count) ++blocks_;
    if (blocks_ < block_count) return;
    using std::sqrt;
    const Scalar averaged = sqrt(Scalar(config_.block_ticks));
    const Forces& m0 = block_mean_[0];
    const Forces& m1 = block_mean_[1];
    const Forces& m3 = block_mean_[3];
    const Forces& m4 = block_mean_[4];
    const Scalar sum_step = abs_value(Scalar(m1.sum() - m3.sum()));
    const Scalar sum_tol = config_.confirm_tolerance * sum_step + Scalar(2) * change_noise(-1, averaged);
    if (!(abs_value(Scalar(m3.sum() - m4.sum())) < sum_tol) || !(abs_value(Scalar(m0.sum() - m1.sum())) < sum_tol)) return;
    std::uint32_t flat = 0u;
    for (int i = 0; i < Points; ++i) {
      const Scalar tol = config_.confirm_tolerance * abs_value(Scalar(m1(i) - m3(i))) +
                         Scalar(2) * Scalar(1.25) * noise_(i) / averaged;
      if (abs_value(Scalar(m3(i) - m4(i))) < tol && abs_value(Scalar(m0(i) - m1(i))) < tol) flat |= bit(i);
    }
    consider(m1, m3, weight, averaged, flat);
  }

  /// `averaged`: c and old are means of that many ticks squared (1: single readings): the
  /// noise part of the threshold shrinks by it.
  /// `hold`: a candidate taken is held at once (judged only in the next double support).
  /// `trend`: `old` is extrapolated from two readings (the change then carries sqrt 3 times a
  /// one-tick change's noise), and it ends no candidate as a step back: a contact transient's
  /// partial return, against a trend, ended a real offset's candidate (measured).
  void consider(const Forces& c, const Forces& old, const Scalar& weight, const Scalar& averaged,
                std::uint32_t allowed = ~0u, bool hold = false, bool trend = false) noexcept {
    const Scalar noise_scale = trend ? Scalar(1.7320508075688772) : Scalar(1);  // sqrt 3
    const Scalar sum_change = c.sum() - old.sum();
    int best = -1;
    bool best_zero = false;
    Scalar best_miss = Scalar(0);
    for (int i = 0; i < Points; ++i) {
      const Scalar d = c(i) - old(i);
      // (A swing cell failed in the air, where it read a constant: its own step is taken, as
      // it shows the cell alive; measured: +3 N on RO 87 ms before its touchdown was not
      // seen, and the robot fell in the next shift.)
      if ((failed_support_ & ~suspect_ & bit(i)) || !(allowed & bit(i)) || !(step_threshold(weight, i, Scalar(averaged / noise_scale)) < abs_value(d)))
        continue;
      // Block means only where the noise hides a step from the one-tick test: on quiet cells
      // they add nothing but slow load changes taken for steps (false offsets on slopes).
      if (averaged > Scalar(1) && !(step_threshold(weight) < step_threshold(weight, i))) continue;
      // A step onto a zero raw reading is a dead (or unplugged) cell, or an offset that took
      // a lightly loaded cell's reading to zero (measured: -3 N on a cell carrying 3.3 N at
      // the start of a shift, docs/robustness.md). Followed, but confirmed only once the cell
      // reads a load again (detect_step). A suspect's steps are taken only so; not in block
      // means.
      const bool zero = abs_value(Scalar(c(i) + offsets_(i))) < config_.min_step;
      if ((zero && averaged > Scalar(1)) || (!zero && (suspect_ & bit(i)))) continue;
      // A change that would take the offset beyond max_offset is never applied (apply): not
      // followed either (a contact transient's jumps of 20-45 N held candidate slots). Not what
      // freed the slots in the traced run (the early drop above did; its unit test passes
      // without this rule and fails with this rule alone); no test isolates it.
      if (config_.max_offset < abs_value(Scalar(offsets_(i) + d))) continue;
      // In block means the other cells' noise enters the miss too: two of its standard deviations.
      const Scalar miss = abs_value(Scalar(sum_change - d));
      const Scalar allowance = averaged > Scalar(1) ? Scalar(Scalar(2) * change_noise(i, averaged)) : Scalar(0);
      if (!(miss < config_.step_share * abs_value(d) + allowance)) continue;
      if (best < 0 || miss < best_miss) {
        best = i;
        best_zero = zero;
        best_miss = miss;
      }
    }
    if (best < 0) {
      if (averaged == Scalar(1) && !hold) consider_common(c, old, weight, allowed);
      return;
    }
    int free_slot = -1;
    const Scalar delta = c(best) - old(best);
    // A step back of a followed step (the cell and the sum return together) ends it: a
    // contact transient, not an offset, even if the sum then stays off by as much for a while
    // (the robot's vertical motion; measured: a false 2.4 N in a noise-free 120 s run,
    // docs/robustness.md, "Latency").
    // The step back must be mostly the cell's: in a contact transient every cell jumps, and
    // changes of the others that cancel in the sum let one cell's pass for a step back
    // (measured: the others moved 9.1 N against LO's 3.2 N, an LO offset was dropped so,
    // 90 ms after it appeared, and the robot fell). A lift-off's spike that returns moves
    // the others too, by less than the cell (1.4 N against 3.2 N, measured): still a return.
    Scalar others = Scalar(0);
    for (int j = 0; j < Points; ++j)
      if (j != best) others += abs_value(Scalar(c(j) - old(j)));
    const bool alone = others < abs_value(delta);
    bool returned = false;
    for (Candidate& k : candidates_) {
      // (Not a step onto zero: the cell reading its load again is what that waits for, and
      // the sum tells a dead cell's return from an offset's.)
      if (!k.onto_zero && k.cell == best &&
          abs_value(Scalar(k.delta + delta)) < config_.confirm_tolerance * abs_value(delta) && !alone)
        k.shared_return = true;  // not taken for a step back; only weighs against a rival (detect_step)
      // (Nor a held step in single support, where contact transients come and go: it is judged
      // in double support, where the sum tells; measured: a transient's +3 N on LI in a single
      // support ended the held candidate of a real -3 N offset on LI, and the robot fell at
      // LI's next lift-off.)
      if (alone && !trend && !(k.held && swing_ != 0u) && !k.onto_zero && k.cell == best &&
          abs_value(Scalar(k.delta + delta)) < config_.confirm_tolerance * abs_value(delta)) {
        k.cell = -1;
        returned = true;
      }
    }
    if (returned) return;
    for (int j = 0; j < max_candidates; ++j) {
      const Candidate& k = candidates_[j];
      // This step is being followed already (a later window sees the same change): only
      // within step_window ticks of that candidate, the window's reach. An older one about as
      // large is another step (measured: a contact transient's one-tick dip of LO to zero,
      // still followed as a step onto zero 78 ms later, when a real -3 N offset of LO came;
      // taken for it, the offset was not followed, and the robot fell at LO's next lift-off,
      // 7 s later; docs/robustness.md, "Contact transients at the switches", 24).
      if (k.cell == best && k.age < config_.step_window &&
          abs_value(Scalar(k.delta - delta)) < config_.confirm_tolerance * abs_value(delta))
        return;
      if (k.cell < 0 && free_slot < 0) free_slot = j;
    }
    // No slot free: a doubtful held step (failed in single support, below) gives its slot up,
    // the oldest first.
    if (free_slot < 0) {
      for (int j = 0; j < max_candidates; ++j) {
        const Candidate& k = candidates_[j];
        if (k.doubtful && (free_slot < 0 || candidates_[free_slot].life_ticks < k.life_ticks)) free_slot = j;
      }
    }
    if (free_slot < 0) return;
    // The sum before the step: the old reading's, unless that reading was itself off the
    // weight by more than the confirmation allows (a contact transient ended the tick before
    // the step; measured: +3 N on LI at 7.3 s, one tick after the sum dipped 1.3 N below W,
    // was refused and the robot fell, docs/robustness.md). Then the weight stands in for it,
    // and the confirmation rests on the sum after the step: off the weight by the step.
    Scalar before = old.sum();
    if (averaged == Scalar(1) &&
        !(abs_value(Scalar(before - weight)) < config_.confirm_tolerance * abs_value(delta) + config_.sum_swing))
      before = weight;
    // A rival of another cell about as large that came less than step_window ticks ago: the
    // sum's change seen now is that one's, within this window, not a second step (measured:
    // +3 N on LO, and 2 ms later the window test took the same change of the sum for RI's,
    // whose load was rising 3.2 N in the shift; RI's was confirmed, LO never learned, and the
    // robot fell at the next touchdown; docs/robustness.md, "Contact transients at the
    // switches", 7). Its age, not its life: a step held through a single support counts no
    // life there, and it hid a real +3 N offset of LI 1.6 s after it (the same section, 18).
    if (averaged == Scalar(1))
      for (const Candidate& k : candidates_)
        if (k.cell >= 0 && k.cell != best && !k.averaged && k.age < config_.step_window &&
            abs_value(Scalar(k.delta - delta)) < config_.confirm_tolerance * abs_value(k.delta))
          return;
    // Rivals: an earlier single-reading candidate of another cell about as large (at least
    // step_window ticks old, by the return above). Whether the sum held its step until now
    // decides which of the two waits (detect_step).
    if (averaged == Scalar(1))
      for (Candidate& k : candidates_)
        if (k.cell >= 0 && k.cell != best && !k.averaged &&
            abs_value(Scalar(k.delta - delta)) < config_.confirm_tolerance * abs_value(k.delta))
          k.prior_held = 4 * k.life_good >= 3 * k.life_ticks;
    candidates_[free_slot] =
        Candidate{best, delta, before, Scalar(0), Scalar(0), 0,
                  averaged > Scalar(1) ? config_.block_confirm_time : config_.confirm_time, weight,
                  averaged > Scalar(1), best_zero};
    candidates_[free_slot].held = hold;
    candidates_[free_slot].airborne = (swing_ & bit(best)) != 0u;
  }

  /// A step of more than half of the cells in the same tick and the same direction, each above
  /// its threshold, that the force sum follows (the other cells flat): a shift of every cell's
  /// zero at once (a shared amplifier or reference; measured: +-2 N on all four cells in the
  /// last part of a swing made every run fall, docs/robustness.md, "A step of every cell").
  /// Single readings only, never onto a zero reading, not while a cell is failed or suspect;
  /// confirmed like a one-cell step with the sum's change as the step.
  void consider_common(const Forces& c, const Forces& old, const Scalar& weight, std::uint32_t allowed) noexcept {
    if (failed_ != 0u || suspect_ != 0u) return;
    Forces deltas = Forces::Zero();
    int count = 0, sign = 0;
    Scalar total = Scalar(0), size = Scalar(0), others = Scalar(0);
    for (int i = 0; i < Points; ++i) {
      const Scalar d = c(i) - old(i);
      if (!(allowed & bit(i)) || !(step_threshold(weight, i) < abs_value(d))) {
        others += abs_value(d);
        continue;
      }
      if (abs_value(Scalar(c(i) + offsets_(i))) < config_.min_step) return;  // onto zero: a dead cell's look
      const int s = d < Scalar(0) ? -1 : 1;
      if (sign != 0 && s != sign) return;  // load moving between cells, not a shift of zeros
      sign = s;
      deltas(i) = d;
      total += d;
      size += abs_value(d);
      ++count;
    }
    // More than half of the cells, so more than one foot's: a foot landing loads its own cells
    // together with the sum (measured: a false +1.2 N / +1.0 N on RO / RI at a touchdown).
    if (2 * count <= Points) return;
    const Scalar sum_change = c.sum() - old.sum();
    if (!(others < config_.step_share * size) ||
        !(abs_value(Scalar(sum_change - total)) < config_.step_share * size))
      return;
    // Its own slot, one at a time: contact transients often move every cell the same way,
    // and in the shared slots their candidates kept one-cell steps out (measured).
    Candidate& k = candidates_[max_candidates];
    if (k.cell >= 0) return;
    Scalar before = old.sum();
    if (!(abs_value(Scalar(before - weight)) < config_.confirm_tolerance * size + config_.sum_swing)) before = weight;
    k = Candidate{common_step, total, before, Scalar(0), Scalar(0), 0, config_.confirm_time, weight, false, false};
    k.deltas = deltas;
  }

  Config config_{};
  bool config_ok_ = true;
  Forces offsets_ = Forces::Zero();
  Forces tare_ = Forces::Zero();
  Forces tare_sum_ = Forces::Zero();
  int tare_count_[Points] = {};
  bool tared_ = false;  ///< a finite tare reading was taken (since construction or clear_tare)
  struct Candidate {
    int cell = -1;              // -1: free slot
    Scalar delta = Scalar(0);   // [N] the cell's change
    Scalar sum_before = Scalar(0);  // [N] the force sum before it
    Scalar time = Scalar(0);    // [s] since it was seen
    Scalar sum_acc = Scalar(0);  // [N] sum of the force sums since
    int ticks = 0;               // ticks since
    Scalar confirm = Scalar(0);  // [s] confirm_time or block_confirm_time
    Scalar weight = Scalar(0);   // [N] the weight estimate when it was seen
    bool averaged = false;       // seen in block means
    bool onto_zero = false;      // the step took the cell's raw reading to zero (dead or offset)
    bool held = false;           // judged in single support, to be judged again in double support
    bool doubtful = false;       // held although it failed there (its slot may be given up)
    bool retried = false;        // judged once more in double support (judge_again)
    bool airborne = false;       // a swing cell's step, its foot in the air
    int age = 0;                 // ticks since it was seen, up to step_window
    int life_ticks = 0;          // ticks since it was seen (not while lifting or held in single support) ...
    int life_good = 0;           // ... and those on which the sum was off the sum before by the step
    bool prior_held = false;     // when a later rival came: three in four of its ticks good
    bool shared_return = false;  // its cell stepped back with the sum, other cells sharing the change
    int seen = 0;                // ticks counted in the second half of the confirm time ...
    int good = 0;                // ... and those on which the sum was off by the step
    Forces deltas = Forces::Zero();  // [N] each cell's change, for a common step (cell == common_step)
  };
  static constexpr int common_step = Points;  // Candidate::cell of a step of several cells at once
  /// One-cell steps followed at once; one more slot for a common step. A contact transient
  /// makes up to three candidates per cell (over one tick, the window and the trend), at the
  /// lift and again at the touchdown, and a real step may be held between the two: eight hold
  /// them all. With four, a lift's transient on RO held three slots through the single
  /// support, and the touchdown's transient took the fourth from a real -3 N offset of RI held
  /// there; the robot fell at RI's next lift-off (docs/robustness.md, "Contact transients at
  /// the switches", 21).
  static constexpr int max_candidates = 8;
  static constexpr int max_window = 64;
  Forces history_[max_window] = {};
  int head_ = 0;
  int history_count_ = 0;
  Candidate candidates_[max_candidates + 1] = {};
  Forces noise_ = Forces::Zero();  // [N] mean absolute one-tick change of each cell
  static constexpr int noise_warm_ticks = 1 << 20;  // the count saturates here (then the low-pass alone)
  static constexpr int min_noise_ticks = 100;       // changes seen before a step is considered
  int noise_ticks_ = 0;                             // changes tracked since the start or reset()
  Forces block_acc_ = Forces::Zero();  // [N] sum of this block's readings so far
  int block_n_ = 0;                    // ticks in it
  static constexpr int block_count = 5;
  Forces block_mean_[block_count] = {};  // newest first
  int blocks_ = 0;                       // complete blocks since the history began (up to block_count)
  // In-air step candidates (source 2's steps), one per cell, awaiting step_window ticks.
  std::uint32_t air_pending_ = 0u;
  int air_n_[Points] = {};          // ticks accumulated since the step (0: none pending)
  Forces air_delta_ = Forces::Zero();     // [N] the step
  Forces air_base_ = Forces::Zero();      // [N] the cell before it
  Forces air_base_sum_ = Forces::Zero();  // [N] the force sum before it
  Forces air_step_sum_ = Forces::Zero();  // [N] the swing cells' steps of that tick, summed
  Forces air_acc_ = Forces::Zero();       // [N] sum of the cell's readings since
  Forces air_acc_sum_ = Forces::Zero();   // [N] sum of the force sums since
  std::uint32_t failed_ = 0u;      // cells the monitor failed on the previous tick, and the suspects
  std::uint32_t suspect_ = 0u;     // cells reading zero under a loaded foot (this tick)
  Forces window_sum_ = Forces::Zero();
  Forces window_min_ = Forces::Zero();
  Forces window_max_ = Forces::Zero();
  int window_count_ = 0;
  bool window_done_ = false;
  int steps_ = 0;
  int rezeroed_ = 0;
  bool step_applied_ = false;           // update(): this tick applied a step of source 3
  Scalar weight_at_step_ = Scalar(0);   // [N] its weight estimate when it was seen
  std::uint32_t swing_ = 0u;  // detect_step: the swing foot's cells (0 in double support)
  std::uint32_t failed_support_ = 0u;  // detect_step: failed_ less the swing foot's cells
};

}  // namespace poise
