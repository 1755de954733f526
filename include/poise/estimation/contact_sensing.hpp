// SPDX-License-Identifier: MIT
#pragma once

/// @file contact_sensing.hpp
/// ContactSensing: a Kalman filter over the load cells' offsets and the robot's normal load,
/// every fusion gated, with a change test for offset jumps; it returns the corrected forces
/// and the CoP with its standard deviation. Allocation-free, fixed-size, noexcept. The model,
/// its observability, the measured parameters and where it fails: docs/robustness.md, "A
/// stated model of the load cells".
///
/// **Model.** Per cell i of P, at tick k:
///   r_i = f_i + b_i + v_i      reading = true force + offset + white noise of std sigma_i
///                              (estimated from the second differences, >= cell_noise_floor:
///                              a plain mean until noise_time's worth of ticks, then an
///                              exponential one over noise_time)
///   b_i(k+1) = b_i(k) + w_i    offsets: a random walk (drift_std) and rare jumps
///   sum_i f_i = N (1 + a / g) + d
///                              N = W cos(alpha), the normal load (unknown: the mass may be
///                              wrong, the slope is unknown; a random walk of
///                              weight_walk_fraction N); a the CoG's acceleration along the
///                              ground normal, from the caller's CoG velocity (the
///                              kinematics: Newton's law normal to the ground); d what that
///                              leaves, std kinematic_fraction N. Without the CoG's velocity
///                              a = 0 and d is the whole dynamic term, std
///                              sum_dynamic_fraction N, lift_dynamic_fraction N for lift_time
///                              after a lift-off
///   f_i = 0                    for the cells of a foot in the air (the caller's `air_mask`)
/// State x = [b_1 .. b_P, N]. The moment balance (sum x_i f_i = N x_G) is not an observation
/// (1 mm of CoG model error is worth ~0.3 N of offset), but locates jumps (below).
///
/// **Observations**, once per block of block_time (d is correlated over tens of ms: its block
/// mean is as uncertain as a sample, the noise averages down), each a scalar Kalman update in
/// Joseph form (P stays symmetric positive definite in float):
///   air cell i:  mean of r_i = b_i            R = air_std^2 + sigma_i^2 / n
///   force sum:   mean of sum r - N^ a/g = N + sum b
///                                            R = d^2 + (N / (g T))^2 2 cog_velocity_std^2
///                                                + (a/g)^2 P_NN + sum sigma_i^2 / n
///                (a: the block's mean acceleration, the CoG velocity's change over the block
///                of length T over T, the velocity a median of three ticks; N^ the estimate:
///                N is not learned from the accelerations, whose model error would pull it)
/// Observable: a foot in the air gives its cells' offsets, the sum gives N + sum b; over the
/// two single supports of a cycle every offset and N. In double support a jump shows in the
/// sum, and where it is only through its step signature.
///
/// **Gate**: an innovation nu with nu^2 > gate^2 S (chi-square, one degree of freedom) is not
/// fused (a transient, an impact, a scuff). **Change test**: every observation's z = nu /
/// sqrt(S), gated or not, drives a two-sided CUSUM (cusum_drift, cusum_threshold); the block
/// that raises an alarm is the change's, not fused. Without the CoG's velocity the sum's test
/// does not run in a lift-off's window (d is a transient of one sign there, not white).
///
/// **A sum alarm** is a jump Delta (that block's innovation) of one of: cell j (prior
/// (1 - load_change_prior - estimate_off_prior) / P each), N (load_change_prior), or no jump
/// at all, the estimate having been off (estimate_off_prior; Delta then has the innovation's
/// variance, a jump has jump_std^2 more). A cell's evidence is its step signature at every
/// tick since the sum was last quiet (the ring of raw readings; a uniform prior over the
/// ticks): the second difference s_i of the block means of step_window ticks before and
/// after the tick, through y = (sum_i s_i, sum_i x_i s_i), the step of the force sum and of
/// its moment, less the CoG acceleration's part (N a / g, and that times the CoP). A load
/// moving between cells while the CoG stays keeps both (no evidence); the dynamics moves them
/// by sum_flow_fraction N and cop_flow_std N (with a tail: tail_factor times, with probability
/// tail_probability); a step of cell j at tick t moves them by Delta (1, x_j) at t, by
/// (m - m/2) / m of that m/2 ticks before and by minus that m ticks after (m = step_window),
/// and the evidence of "cell j stepped at t" is the likelihood ratio at those three ticks (a
/// transient that fits a step at one tick only does not locate one). The state takes the posterior mixture's mean and covariance: a jump that cannot be
/// located raises every candidate's uncertainty until the next swings resolve it.
/// **An air cell's alarm** is a contact if the reading rose and the support foot lost at least
/// half of it (that foot is then not in the air until the next single support), else a jump
/// of that cell if the force sum moved with it, else an error of the estimate (fused through
/// the covariance, ungated). A jump to more than max_offset is a fault, not an offset.
///
/// **Output** per tick: the corrected forces r - b, the CoP of eqs. (16), (18), (19) over the
/// valid cells and its standard deviation, sigma_CoP^2 = g^T (P_bb + diag sigma^2) g with
/// g_i = (x_i - CoP) / F; the offsets, N, their standard deviations; `testing` (a test above
/// half its threshold) and `settled` (not testing, every offset's std below settle_std).
/// A dead or stuck cell is not an offset jump: the SensorMonitor tests those, the caller
/// passes its verdict in `valid_mask`; the blocks take each tick before's readings, so a
/// verdict that comes a tick late (the stepping controller's) still keeps a reading out.
/// Units: N, m, s. Cell order, frames: docs/conventions.md.

#include <poise/contact/concepts.hpp>
#include <poise/core/scalar.hpp>
#include <poise/core/validation.hpp>

#include <Eigen/Core>

#include <cstdint>

namespace poise {

/// Noise parameters and thresholds of ContactSensing. Cell properties are robot-independent
/// (datasheet values); the dynamic terms are fractions of the normal load (measured on the
/// plants, docs/robustness.md); the test thresholds are in standard deviations.
template <typename Scalar>
struct ContactSensingConfig {
  bool enabled = false;  ///< the stepping controller runs it (sensing.model); ContactSensing itself runs whenever updated
  Scalar cell_noise_floor = Scalar(0.05);      ///< [N] smallest noise std of a cell (its resolution)
  Scalar noise_time = Scalar(2.0);             ///< [s] time constant of each cell's noise estimate
  bool noise_adapt = true;                     ///< estimate each cell's noise (false: hold it at cell_noise_floor, a known noise)
  Scalar drift_std = Scalar(0.05);             ///< [N/sqrt(s)] random walk of an offset
  Scalar weight_walk_fraction = Scalar(1e-3);  ///< [1/sqrt(s)] random walk of N, fraction of N
  Scalar sum_dynamic_fraction = Scalar(0.01);  ///< [-] std of the force sum's block mean about N, fraction of N
  Scalar lift_dynamic_fraction = Scalar(0.05); ///< [-] the same in the first lift_time of a single support
  Scalar lift_time = Scalar(0.5);              ///< [s] how long a lift-off's dynamic term lasts
  /// With the CoG's velocity (ContactSensingInput::cog_known): the std of the force sum's
  /// block mean about N (1 + a/g), fraction of N, in every phase: what the kinematics leave.
  /// A 10 % error of the model's vertical CoG motion (its mass ratios) on the largest
  /// dynamic term, 4 % of N at a lift-off, is a bias of 0.4 % of N, and the CUSUM ignores a
  /// bias below cusum_drift (0.5) sigma: 0.8 %. (In Box2D the kinematics leave ~1e-4 N.)
  Scalar kinematic_fraction = Scalar(0.008);
  /// [m/s] the noise of the caller's CoG velocity (the measured joint rates through the
  /// kinematics); it enters the sum's R as (N / (g T))^2 2 cog_velocity_std^2
  Scalar cog_velocity_std = Scalar(1e-4);
  Scalar gravity = Scalar(9.81);               ///< [m/s^2] g (the stepping controller uses robot.gravity)
  Scalar air_std = Scalar(0.05);               ///< [N] a cell of a foot in the air: reading beyond offset and noise
  /// The step signature of the force sum and of its moment without a step (the dynamics):
  /// std of the sum's, fraction of N, and of the moment's over N [m] (a CoP signature).
  Scalar sum_flow_fraction = Scalar(0.006);
  Scalar cop_flow_std = Scalar(0.00075);
  /// Their heavy tail (impacts, contact transients): with this probability a signature is
  /// drawn from tail_factor times the std instead.
  Scalar tail_probability = Scalar(0.02);
  Scalar tail_factor = Scalar(4);
  Scalar block_time = Scalar(0.025);           ///< [s] observations are block means over this long
  int step_window = 16;                        ///< [ticks] m, the block of the step signature (1..40)
  Scalar gate = Scalar(3.5);                   ///< [sigma] innovations beyond are not fused
  Scalar cusum_drift = Scalar(0.5);            ///< [sigma] kappa of the CUSUM
  Scalar cusum_threshold = Scalar(6.0);        ///< [sigma] h of the CUSUM
  Scalar load_change_prior = Scalar(0.05);     ///< prior probability that a change is a jump of the normal load
  Scalar estimate_off_prior = Scalar(0.3);     ///< ... that it is an error of the estimate (not a new jump)
  Scalar jump_std = Scalar(2.0);               ///< [N] prior std of an offset jump (the cells' zero shift)
  Scalar initial_offset_std = Scalar(2.0);     ///< [N] prior std of each offset (no tare)
  Scalar tare_offset_std = Scalar(0.2);        ///< [N] prior std of each offset after a tare
  Scalar initial_load_fraction = Scalar(0.5);  ///< [-] prior std of N, fraction of the first sum
  Scalar settle_std = Scalar(0.3);             ///< [N] settled: every offset's std below this
  Scalar max_offset = Scalar(10);              ///< [N] a jump to a larger offset is a fault, not an offset (the cells' zero tolerance)

  ValidationReport validate() const noexcept {
    ValidationReport r;
    auto pos = [](const Scalar& v) { return is_finite(v) && v > Scalar(0); };
    auto nonneg = [](const Scalar& v) { return is_finite(v) && !(v < Scalar(0)); };
    r.require(pos(cell_noise_floor), "model.cell_noise_floor", "must be finite and > 0");
    r.require(pos(noise_time), "model.noise_time", "must be finite and > 0");
    r.require(nonneg(drift_std), "model.drift_std", "must be finite and >= 0");
    r.require(nonneg(weight_walk_fraction), "model.weight_walk_fraction", "must be finite and >= 0");
    r.require(pos(sum_dynamic_fraction), "model.sum_dynamic_fraction", "must be finite and > 0");
    r.require(pos(lift_dynamic_fraction), "model.lift_dynamic_fraction", "must be finite and > 0");
    r.require(nonneg(lift_time), "model.lift_time", "must be finite and >= 0");
    r.require(pos(kinematic_fraction), "model.kinematic_fraction", "must be finite and > 0");
    r.require(nonneg(cog_velocity_std), "model.cog_velocity_std", "must be finite and >= 0");
    r.require(pos(gravity), "model.gravity", "must be finite and > 0");
    r.require(pos(air_std), "model.air_std", "must be finite and > 0");
    r.require(nonneg(sum_flow_fraction), "model.sum_flow_fraction", "must be finite and >= 0");
    r.require(nonneg(cop_flow_std), "model.cop_flow_std", "must be finite and >= 0");
    r.require(nonneg(tail_probability) && tail_probability < Scalar(1), "model.tail_probability", "must be in [0, 1)");
    r.require(is_finite(tail_factor) && !(tail_factor < Scalar(1)), "model.tail_factor", "must be finite and >= 1");
    r.require(pos(block_time) && block_time < Scalar(1), "model.block_time", "must be in (0, 1) s");
    r.require(step_window >= 1 && step_window <= 40, "model.step_window", "must be in 1..40");
    r.require(pos(gate), "model.gate", "must be finite and > 0");
    r.require(nonneg(cusum_drift), "model.cusum_drift", "must be finite and >= 0");
    r.require(pos(cusum_threshold), "model.cusum_threshold", "must be finite and > 0");
    r.require(pos(load_change_prior) && pos(estimate_off_prior) && load_change_prior + estimate_off_prior < Scalar(1),
              "model.load_change_prior", "must be > 0, with estimate_off_prior > 0, summing below 1");
    r.require(pos(initial_offset_std), "model.initial_offset_std", "must be finite and > 0");
    r.require(pos(tare_offset_std), "model.tare_offset_std", "must be finite and > 0");
    r.require(pos(initial_load_fraction), "model.initial_load_fraction", "must be finite and > 0");
    r.require(pos(settle_std), "model.settle_std", "must be finite and > 0");
    r.require(pos(max_offset), "model.max_offset", "must be finite and > 0");
    r.require(pos(jump_std), "model.jump_std", "must be finite and > 0");
    return r;
  }
};

/// One tick's input: the raw readings, which cells to use, which foot is in the air.
template <typename Scalar, int Points>
struct ContactSensingInput {
  Eigen::Matrix<Scalar, Points, 1> forces = Eigen::Matrix<Scalar, Points, 1>::Zero();  ///< [N] raw readings
  std::uint32_t valid_mask = ~0u;  ///< bit i clear: cell i failed (SensorMonitor) or is masked; not used
  std::uint32_t air_mask = 0u;     ///< bit i set: cell i's foot is in the air (carries nothing)
  bool single_support = false;     ///< one foot carries the robot (the larger dynamic term)
  /// [m/s] the CoG's velocity along the ground normal (+ up), from the kinematics; used when
  /// cog_known (the force sum's dynamic term is then predicted, not only allowed for)
  Scalar cog_velocity = Scalar(0);
  bool cog_known = false;
};

/// One tick's estimate. Every value finite for any input.
template <typename Scalar, int Points>
struct ContactSensingEstimate {
  using Vec = Eigen::Matrix<Scalar, Points, 1>;
  Vec forces = Vec::Zero();         ///< [N] r - b (a failed or non-finite cell: 0)
  Vec offsets = Vec::Zero();        ///< [N] b
  Vec offset_std = Vec::Zero();     ///< [N] std of b
  Vec noise_std = Vec::Zero();      ///< [N] sigma_i
  Scalar load = Scalar(0);          ///< [N] N = W cos(alpha), the normal load
  Scalar load_std = Scalar(0);      ///< [N]
  Scalar cop = Scalar(0);           ///< [m] CoP of the corrected forces of the valid cells
  Scalar cop_std = Scalar(0);       ///< [m] its standard deviation (a large value when unloaded)
  Scalar total = Scalar(0);         ///< [N] sum of the corrected forces of the valid cells
  bool loaded = false;              ///< total above a tenth of N (else cop is the cells' mean position)
  bool settled = false;             ///< no change under test, every offset known within settle_std
  bool testing = false;             ///< a change under test: a CUSUM above half its threshold
  bool load_known = false;          ///< N has been initialised from the readings
  int changes = 0;                  ///< jumps taken so far (saturates)
};

/// The estimator. Geometry: a contact geometry (contact/concepts.hpp) giving each cell's
/// position; its foot_of is not needed (the caller's air_mask says which cells are in the air).
template <typename Scalar, template <typename> class Geometry>
class ContactSensing {
 public:
  using GeometryType = Geometry<Scalar>;
  static_assert(ContactGeometryCheck<GeometryType>::value, "");
  static constexpr int points = GeometryType::points;
  static_assert(points >= 1 && points <= 31, "poise::ContactSensing: 1 to 31 cells");
  static constexpr int states = points + 1;
  static constexpr int ring = 768;  ///< [ticks] raw readings kept for locating a jump (more than lift_time)
  using Config = ContactSensingConfig<Scalar>;
  using Input = ContactSensingInput<Scalar, points>;
  using Estimate = ContactSensingEstimate<Scalar, points>;
  using Vec = Eigen::Matrix<Scalar, points, 1>;
  using StateVec = Eigen::Matrix<Scalar, states, 1>;
  using StateMat = Eigen::Matrix<Scalar, states, states>;

  explicit ContactSensing(const GeometryType& geometry = GeometryType(), const Config& config = Config()) noexcept
      : geometry_(geometry) {
    set_config(config);
  }
  void set_config(const Config& c) noexcept {
    config_ = c;
    config_ok_ = c.validate().ok() && all_finite(geometry_.position);
    reset();
  }
  const Config& config() const noexcept { return config_; }
  bool valid() const noexcept { return config_ok_; }
  const GeometryType& geometry() const noexcept { return geometry_; }

  /// Back to the prior (the tare kept).
  void reset() noexcept {
    x_.setZero();
    x_.template head<points>() = tare_;
    P_.setZero();
    const Scalar s = tared_ ? config_.tare_offset_std : config_.initial_offset_std;
    for (int i = 0; i < points; ++i) P_(i, i) = s * s;
    load_known_ = false;
    var_.setConstant(config_.cell_noise_floor * config_.cell_noise_floor);
    prev_.setZero();
    prev2_.setZero();
    history_ = 0;
    for (int& n : noise_n_) n = 0;
    head_ = 0;
    filled_ = 0;
    clear_block();
    contact_mask_ = air_now_ = air_prev_ = 0u;
    quiet_ = onset_ = 0;
    sum_test_ = Cusum{};
    for (Cusum& c : cell_test_) c = Cusum{};
    changes_ = 0;
    ticks_ = 0;
    cog_prev_ = Scalar(0);
    cog_prev_ok_ = false;
    cog_raw_n_ = 0;
    last_sum_ = last_moment_ = Scalar(0);
    last_all_ = false;
  }

  /// Tare: readings of the robot held in the air (mean of the finite ones); the prior of
  /// every offset becomes it, with std tare_offset_std. Call before the first update().
  void tare(const Vec& raw) noexcept {
    for (int i = 0; i < points; ++i)
      if (is_finite(raw(i))) {
        ++tare_count_[i];
        tare_(i) += (raw(i) - tare_(i)) / Scalar(tare_count_[i]);
        tared_ = true;
      }
    reset();
  }

  /// One tick (dt [s] > 0). Writes `out`. A non-finite dt or an invalid configuration leaves
  /// the state alone and passes the readings through, with offsets and std as they are.
  void update(const Input& in, const Scalar& dt, Estimate& out) noexcept {
    const bool dt_ok = is_finite(dt) && dt > Scalar(0) && dt < Scalar(1);
    if (config_ok_ && dt_ok) learn(in, dt);
    write(in, out);
  }

  const StateVec& state() const noexcept { return x_; }
  const StateMat& covariance() const noexcept { return P_; }

 private:
  struct Cusum {
    Scalar up = Scalar(0), down = Scalar(0);  // the two statistics [sigma]
    int n_up = 0, n_down = 0;                         // blocks since each left zero
    std::int64_t start_up = 0, start_down = 0;        // ticks_ at the start of the first such block
    Scalar s = Scalar(1);                             // the last innovation variance [N^2]
    Scalar nu_last = Scalar(0), nu_prev = Scalar(0);  // the last two innovations [N]
    Scalar aux_up = Scalar(0), aux_down = Scalar(0);  // another innovation over the same blocks [N]
    int aux_n_up = 0, aux_n_down = 0;
    Scalar prev_level = Scalar(0);                     // a level (the support load): last block's,
    Scalar base_up = Scalar(0), base_down = Scalar(0); // before each test left zero,
    Scalar level_up = Scalar(0), level_down = Scalar(0);  // its sum since then [N]
  };

  void clear_block() noexcept {
    block_sum_ = Scalar(0);
    block_sum_n_ = 0;
    block_cells_.setZero();
    for (int& n : block_cell_n_) n = 0;
    block_ticks_ = 0;
    block_lift_ = false;
    block_support_ = Scalar(0);
    block_support_n_ = 0;
    block_dt_ = Scalar(0);
    block_start_ = ticks_;
  }

  static bool bit(std::uint32_t m, int i) noexcept { return ((m >> i) & 1u) != 0u; }

  void learn(const Input& in, const Scalar& dt) noexcept {
    using std::sqrt;
    const std::uint32_t all = (std::uint32_t{1} << points) - 1u;
    std::uint32_t good = 0;
    for (int i = 0; i < points; ++i)
      if (bit(in.valid_mask, i) && is_finite(in.forces(i)) && abs_value(in.forces(i)) < max_reading())
        good |= std::uint32_t{1} << i;
    // Each cell's noise from its second difference: var(r(k) - 2 r(k-1) + r(k-2)) = 6 sigma^2
    // for a force smooth over three ticks; an outlier (a transient) is clipped at 4 sigma.
    // An exponential average over noise_time, a plain mean of the samples until it has as
    // many (the prior, cell_noise_floor, would hide a noisy cell from the first tests).
    const Scalar a_slow = dt / (config_.noise_time + dt);
    for (int i = 0; i < points; ++i) {
      if (!bit(good, i) || !config_.noise_adapt) continue;
      if (history_ >= 2 && bit(prev_ok_, i) && bit(prev2_ok_, i)) {
        const Scalar d2 = in.forces(i) - Scalar(2) * prev_(i) + prev2_(i);
        Scalar e = d2 * d2 / Scalar(6);
        const Scalar cap = Scalar(16) * var_(i);
        if (e > cap) e = cap;
        if (noise_n_[i] < 1000000) ++noise_n_[i];
        const Scalar a_mean = Scalar(1) / Scalar(noise_n_[i]);
        var_(i) += (a_mean > a_slow ? a_mean : a_slow) * (e - var_(i));
        const Scalar floor = config_.cell_noise_floor * config_.cell_noise_floor;
        if (var_(i) < floor) var_(i) = floor;
      }
    }
    prev2_ = prev_;
    prev_ = in.forces;
    prev2_ok_ = prev_ok_;
    prev_ok_ = good;
    if (history_ < 2) ++history_;
    // The CoG's acceleration along the normal this tick, from its velocity: the block's mean
    // is the velocity's change over the block (the sum telescopes).
    // A one-tick outlier of the velocity (a contact impulse in the joint rates) is no
    // acceleration of the CoG: the median of the last three velocities, the velocity of the
    // tick before. So the force sum's block and the ring take the tick before's readings too.
    // (A speed of 100 m/s or more is no measurement; an acceleration is bounded by g.)
    const bool raw_kin = in.cog_known && is_finite(in.cog_velocity) && abs_value(in.cog_velocity) < Scalar(100);
    cog_raw_[0] = cog_raw_[1];
    cog_raw_[1] = cog_raw_[2];
    cog_raw_[2] = raw_kin ? in.cog_velocity : Scalar(0);
    cog_raw_n_ = raw_kin ? (cog_raw_n_ < 3 ? cog_raw_n_ + 1 : 3) : 0;
    const bool kin = cog_raw_n_ == 3;
    const Scalar v_now = kin ? median3(cog_raw_[0], cog_raw_[1], cog_raw_[2]) : Scalar(0);
    Scalar accel = kin && cog_prev_ok_ ? Scalar((v_now - cog_prev_) / dt) : Scalar(0);
    if (accel > config_.gravity) accel = config_.gravity;
    if (accel < -config_.gravity) accel = -config_.gravity;
    if (block_ticks_ == 0) {
      block_v0_ = cog_prev_;
      block_kin_ = cog_prev_ok_;
    }
    block_kin_ = block_kin_ && kin;
    cog_prev_ = v_now;
    cog_prev_ok_ = kin;
    // The tick before's sum, taken only if this tick's valid_mask passes every cell too: a
    // caller's validity verdict (SensorMonitor's) on a reading comes a tick late, and a
    // one-tick spike would otherwise move its block's sum by its size / block ticks.
    const Scalar sum = last_sum_, moment = last_moment_;
    const bool sum_ok = last_all_ && good == all;
    {  // the ring keeps the force sum and its moment (all the step evidence needs), less the
       // CoG acceleration's part N a / g (and its moment, that times the CoP)
      const Scalar n_level = load_known_ ? x_(points) : sum;
      const Scalar d = n_level * accel / config_.gravity;
      const Scalar cop = abs_value(sum) > Scalar(1e-6) ? Scalar(moment / sum) : Scalar(0);
      ring_sum_[head_] = sum - d;
      ring_moment_[head_] = moment - d * cop;
      ring_ok_[head_] = sum_ok;
    }
    head_ = (head_ + 1) % ring;
    if (filled_ < ring) ++filled_;
    ++ticks_;
    if (sum_ok) {
      block_sum_ += sum;
      ++block_sum_n_;
    }
    last_sum_ = last_moment_ = Scalar(0);
    for (int i = 0; i < points; ++i)
      if (bit(good, i)) {
        last_sum_ += in.forces(i);
        last_moment_ += in.forces(i) * geometry_.position(i);
      }
    last_all_ = good == all;
    if (!in.single_support) contact_mask_ = 0u;
    air_now_ = in.air_mask & ~contact_mask_;
    // The air cells' and the support's blocks take the tick before's readings as well (prev2_
    // now), with its air mask, under this tick's verdict on them.
    const std::uint32_t air_before = air_prev_ & ~contact_mask_;
    const std::uint32_t ok_before = prev2_ok_ & good;
    air_prev_ = in.air_mask;
    for (int i = 0; i < points; ++i)
      if (bit(ok_before, i) && bit(air_before, i)) {
        block_cells_(i) += prev2_(i);
        ++block_cell_n_[i];
      }
    if (air_before != 0u && (ok_before | air_before) == all) {
      Scalar support = Scalar(0);
      for (int i = 0; i < points; ++i)
        if (!bit(air_before, i)) support += prev2_(i);
      block_support_ += support;
      ++block_support_n_;
    }
    // The lift-off's dynamic term: from the first tick of a single support, for lift_time.
    if (!in.single_support) {
      lift_ticks_ = 0;
    } else if (Scalar(lift_ticks_) * dt < config_.lift_time) {
      ++lift_ticks_;
      block_lift_ = true;
    }
    block_dt_ += dt;  // at most one block of ticks: reset at every block's end
    ++block_ticks_;
    block_v1_ = cog_prev_;
    if (block_dt_ + Scalar(0.5) * dt < config_.block_time) return;  // the tick nearest block_time ends it
    last_block_ = block_ticks_;
    fuse_block();
    clear_block();
  }

  void fuse_block() noexcept {
    using std::sqrt;
    // Predict: offsets and N random walks over the block.
    for (int i = 0; i < points; ++i) P_(i, i) += config_.drift_std * config_.drift_std * block_dt_;
    const Scalar n_level = load_known_ ? abs_value(x_(points)) : Scalar(0);
    const Scalar walk = config_.weight_walk_fraction * n_level;
    P_(points, points) += walk * walk * block_dt_;
    const bool have_sum = block_sum_n_ * 2 >= block_ticks_ && block_sum_n_ > 0;
    const Scalar y_raw = have_sum ? Scalar(block_sum_ / Scalar(block_sum_n_)) : Scalar(0);
    // The dynamic term N a / g (a: the block's mean acceleration of the CoG along the normal,
    // when the caller gives its velocity) is subtracted with the current N, its error in R: N
    // is not learned from the accelerations (where an error of the kinematics would pull it).
    Scalar a_over_g = block_kin_ ? Scalar((block_v1_ - block_v0_) / block_dt_ / config_.gravity) : Scalar(0);
    if (!(abs_value(a_over_g) < Scalar(0.5))) {  // beyond g / 2 over a block: no kinematics for it
      a_over_g = Scalar(0);
      block_kin_ = false;
    }
    if (have_sum && !load_known_) {  // N from the first block, with a wide prior
      x_(points) = (y_raw - x_.template head<points>().sum()) / (Scalar(1) + a_over_g);
      const Scalar s0 = config_.initial_load_fraction * abs_value(y_raw);
      P_.row(points).setZero();
      P_.col(points).setZero();
      P_(points, points) = s0 * s0 + Scalar(1e-6);
      load_known_ = true;
    }
    const Scalar y = y_raw - x_(points) * a_over_g;
    const StateVec ones = StateVec::Ones();
    // The sum's innovation before this block's fusions: what an air cell's jump must share;
    // the support foot's load (the cells not in the air): what a contact takes load from.
    const Scalar sum_nu = have_sum ? Scalar(y - x_.sum()) : Scalar(0);
    const Scalar support_load = block_support_n_ > 0 ? Scalar(block_support_ / Scalar(block_support_n_)) : Scalar(0);
    // Air cells first: a jump in the air is located there, and then explains the sum's.
    for (int i = 0; i < points; ++i) {
      if (block_cell_n_[i] * 2 < block_ticks_ || block_cell_n_[i] == 0) continue;
      const Scalar yi = block_cells_(i) / Scalar(block_cell_n_[i]);
      const Scalar r = config_.air_std * config_.air_std + var_(i) / Scalar(block_cell_n_[i]);
      StateVec h = StateVec::Zero();
      h(i) = Scalar(1);
      const Scalar nu = yi - x_(i);
      const Scalar s = P_(i, i) + r;
      // The change test first: a block that raises an alarm is the change's, not fused.
      if (!test(cell_test_[i], nu, s, have_sum, sum_nu, support_load)) {
        fuse(h, nu, r, s);
        continue;
      }
      // Three hypotheses. A contact (the foot touching down early, a scuff) raises the cell
      // and takes its load from the support foot; a new offset jump moves the force sum with
      // it; else the estimate was off (a jump earlier taken for another component), and the
      // innovation is fused through the covariance, correlations and all.
      Scalar delta = Scalar(0), var = Scalar(0), shared = Scalar(0), support = Scalar(0);
      const bool corroborated = take_change(cell_test_[i], delta, var, &shared, &support);
      const bool contact = delta > Scalar(0) && Scalar(2) * support > delta;
      const bool plausible = abs_value(Scalar(x_(i) + delta)) < config_.max_offset;
      if (contact || !plausible) {
        contact_mask_ |= air_now_;  // that foot is not in the air: no more air fusion this support
        continue;
      }
      StateVec w = StateVec::Zero();
      const bool jump = corroborated && abs_value(Scalar(shared - delta)) < abs_value(shared);
      if (jump) w(i) = Scalar(1);
      apply_mixture(w, jump ? Scalar(0) : Scalar(1), h, delta, var);
      sum_test_ = Cusum{};
    }
    if (!have_sum) return;
    Scalar noise = Scalar(0);
    for (int i = 0; i < points; ++i) noise += var_(i);
    const Scalar level = abs_value(x_(points));
    const bool lift = block_lift_ && !block_kin_;  // a lift-off's transient not predicted
    const Scalar dyn = (block_kin_ ? config_.kinematic_fraction
                                   : (block_lift_ ? config_.lift_dynamic_fraction : config_.sum_dynamic_fraction)) *
                       level;
    const Scalar v_noise = block_kin_ ? Scalar(level / (config_.gravity * block_dt_) * config_.cog_velocity_std) : Scalar(0);
    const Scalar r = dyn * dyn + Scalar(2) * v_noise * v_noise + a_over_g * a_over_g * P_(points, points) +
                     noise / Scalar(block_sum_n_) + Scalar(1e-9);
    const Scalar nu = y - x_.sum();  // after this block's air fusions: what they left unexplained
    const Scalar s = ones.dot(P_ * ones) + r;
    // In a lift-off's window the force sum's dynamic term is a transient of one sign (the body
    // accelerating up), not white: no change test on the sum there (the air cells' run), and a
    // jump in it is located once the window has passed, from the ring.
    if (!lift && test(sum_test_, nu, s, false, Scalar(0), Scalar(0))) {
      locate_and_apply(nu, s);
    } else {
      fuse(ones, nu, r, s);
    }
    if (!lift && !(sum_test_.up > Scalar(0)) && !(sum_test_.down > Scalar(0))) quiet_ = ticks_;
  }

  /// Scalar Kalman update in Joseph form, when the innovation passes the gate.
  bool fuse(const StateVec& h, const Scalar& nu, const Scalar& r, const Scalar& s) noexcept {
    if (!(s > Scalar(0)) || !is_finite(nu)) return false;
    if (nu * nu > config_.gate * config_.gate * s) return false;  // chi-square, one dof
    const StateVec k = P_ * h / s;
    x_ += k * nu;
    const StateMat a = StateMat::Identity() - k * h.transpose();
    P_ = a * P_ * a.transpose() + (k * r) * k.transpose();
    P_ = Scalar(0.5) * (P_ + P_.transpose());
    const Scalar tiny = Scalar(1e-8);
    for (int i = 0; i < states; ++i)
      if (P_(i, i) < tiny) P_(i, i) = tiny;
    return true;
  }

  /// CUSUM on z = nu / sqrt(s); true at an alarm. Gated innovations count too: a jump
  /// coinciding with a transient is not lost.
  bool test(Cusum& c, const Scalar& nu, const Scalar& s, bool have_aux, const Scalar& aux,
            const Scalar& level) noexcept {
    using std::sqrt;
    if (!(s > Scalar(0)) || !is_finite(nu)) return false;
    const Scalar z = nu / sqrt(s);
    const Scalar k = config_.cusum_drift;
    if (c.up <= Scalar(0)) {
      c.aux_up = c.level_up = Scalar(0);
      c.n_up = c.aux_n_up = 0;
      c.start_up = block_start_;
      c.base_up = c.prev_level;
    }
    if (c.down <= Scalar(0)) {
      c.aux_down = c.level_down = Scalar(0);
      c.n_down = c.aux_n_down = 0;
      c.start_down = block_start_;
      c.base_down = c.prev_level;
    }
    c.prev_level = level;
    c.s = s;
    c.nu_prev = c.nu_last;
    c.nu_last = nu;
    c.up += z - k;
    c.down += -z - k;
    if (c.up < Scalar(0)) c.up = Scalar(0);
    if (c.down < Scalar(0)) c.down = Scalar(0);
    if (c.up > Scalar(0)) {
      c.level_up += level;
      ++c.n_up;
      if (have_aux) {
        c.aux_up += aux;
        ++c.aux_n_up;
      }
    }
    if (c.down > Scalar(0)) {
      c.level_down += level;
      ++c.n_down;
      if (have_aux) {
        c.aux_down += aux;
        ++c.aux_n_down;
      }
    }
    return c.up > config_.cusum_threshold || c.down > config_.cusum_threshold;
  }

  /// `aux`: the mean of the other innovation over the same blocks; `drop`: how much the level
  /// fell from the block before the test left zero to its mean since. Returns whether `aux`
  /// had any block.
  bool take_change(Cusum& c, Scalar& delta, Scalar& var, Scalar* aux = nullptr, Scalar* drop = nullptr) noexcept {
    // The size: the mean of the last two blocks' innovations (the test's first blocks may
    // precede the step), of variance s / 2.
    const bool up = c.up > c.down;
    const int n = up ? c.n_up : c.n_down;
    delta = n >= 2 ? Scalar(Scalar(0.5) * (c.nu_last + c.nu_prev)) : c.nu_last;
    onset_ = up ? c.start_up : c.start_down;
    var = n >= 2 ? Scalar(Scalar(0.5) * c.s) : c.s;
    const int na = up ? c.aux_n_up : c.aux_n_down;
    if (aux != nullptr) *aux = na > 0 ? (up ? c.aux_up : c.aux_down) / Scalar(na) : Scalar(0);
    if (drop != nullptr)
      *drop = n > 0 ? Scalar((up ? c.base_up : c.base_down) - (up ? c.level_up : c.level_down) / Scalar(n)) : Scalar(0);
    c = Cusum{};
    return na > 0;
  }

  /// The sum's alarm: which component jumped, by the GLR over the cells' step signatures.
  /// `nu`, `s`: this block's innovation of the sum and its variance, the jump's size.
  void locate_and_apply(const Scalar& nu, const Scalar& s) noexcept {
    using std::exp;
    using std::sqrt;
    Scalar delta = Scalar(0), var = Scalar(0);
    take_change(sum_test_, delta, var);
    delta = nu;  // the size: what is still unexplained now (an air cell may have explained part)
    var = s;
    if (delta * delta < var) return;  // explained within one sigma: no jump
    const int m = config_.step_window;
    // Hypotheses: "cell j stepped at the tick `age` ticks ago", for every tick from a block
    // before the test left zero until now (a uniform prior over them), "the normal load
    // changed" and "the estimate was off".
    // The evidence of a tick is the step signature of the force sum and of its moment,
    // y = (sum_i s_i, sum_i x_i s_i): a load moving between cells while the CoG stays (the
    // closed chain's internal force, a foot's roll) keeps both and is no evidence; what moves
    // them without a step is the dynamics (std sum_flow_fraction N and cop_flow_std N, with a
    // heavy tail) and the cells' noise. A step of cell j gives y = Delta (1, x_j); relative to
    // "no step here" its log-likelihood ratio is log p(y - Delta h_j) - log p(y). Each cell's
    // posterior sums over the ticks (log-sum-exp).
    const Scalar level = abs_value(x_(points));
    const Scalar sum_flow = config_.sum_flow_fraction * level + Scalar(1e-6);
    const Scalar mom_flow = config_.cop_flow_std * level + Scalar(1e-9);
    Eigen::Matrix<Scalar, 2, 2> noise = Eigen::Matrix<Scalar, 2, 2>::Zero();  // H diag(6 sigma^2 / m) H^T
    for (int i = 0; i < points; ++i) {
      const Scalar v = Scalar(6) * var_(i) / Scalar(m);
      const Scalar xi = geometry_.position(i);
      noise(0, 0) += v;
      noise(0, 1) += v * xi;
      noise(1, 1) += v * xi * xi;
    }
    noise(1, 0) = noise(0, 1);
    Eigen::Matrix<Scalar, 2, 2> core = noise, wide = noise;
    const Scalar t2 = config_.tail_factor * config_.tail_factor;
    core(0, 0) += sum_flow * sum_flow;
    core(1, 1) += mom_flow * mom_flow;
    wide(0, 0) += t2 * sum_flow * sum_flow;
    wide(1, 1) += t2 * mom_flow * mom_flow;
    const Gauss2 g_core(core), g_wide(wide);
    // A step at tick s moves the signature at s by Delta h_j, at s + m/2 (older) by kappa Delta
    // h_j with kappa = (m - m/2) / m, at s - m (more recent) by -Delta h_j, and nowhere else
    // by other than a straight line between: the evidence of "cell j stepped at s" is taken at
    // these three ticks (a disturbance that only one of them sees does not locate a step).
    // With the step's size uncertain (var), each adds var kappa^2 h_j h_j^T ([0]: |kappa| = 1).
    const int half = m / 2;
    const Scalar kappa = Scalar(m - half) / Scalar(m);
    Gauss2 j_core[2][points], j_wide[2][points];
    for (int j = 0; j < points; ++j) {
      Eigen::Matrix<Scalar, 2, 1> hj;
      hj << Scalar(1), geometry_.position(j);
      const Eigen::Matrix<Scalar, 2, 2> add = var * hj * hj.transpose();
      j_core[0][j] = Gauss2(core + add);
      j_wide[0][j] = Gauss2(wide + add);
      j_core[1][j] = Gauss2(core + kappa * kappa * add);
      j_wide[1][j] = Gauss2(wide + kappa * kappa * add);
    }
    // From a block before the test left zero, or before the sum was last quiet (the test does
    // not run in a lift-off's window), whichever is earlier.
    const std::int64_t since = onset_ < quiet_ ? onset_ : quiet_;
    const std::int64_t age_start = ticks_ - since;
    Scalar log_w[states + 1];  // the cells, the load, "the estimate was off"
    for (int j = 0; j < states; ++j) log_w[j] = Scalar(-1e30);
    log_w[points] = log_of(config_.load_change_prior);
    // "The estimate was off" explains delta as an innovation of variance 1^T P 1 + var; a jump
    // (of any component) as one of jump_std^2 more: the ratio of the two densities of delta.
    {
      const StateVec ones = StateVec::Ones();
      const Scalar v_off = ones.dot(P_ * ones) + var;
      const Scalar v_jump = v_off + config_.jump_std * config_.jump_std;
      log_w[states] = log_of(config_.estimate_off_prior) + Scalar(0.5) * (log_of(v_jump) - log_of(v_off)) -
                      Scalar(0.5) * delta * delta * (Scalar(1) / v_off - Scalar(1) / v_jump);
    }
    const Scalar cell_prior =
        log_of((Scalar(1) - config_.load_change_prior - config_.estimate_off_prior) / Scalar(points));
    int candidates = 0;
    const int oldest = int(age_start < ring ? age_start : ring) + last_block_;  // the first tick searched
    int first = oldest < filled_ - 2 * m ? oldest : filled_ - 2 * m;
    if (first >= m) candidates = first - m + 1;
    if (candidates > 0) {
      // Three windows slide down from the oldest candidate, one per tick of the evidence:
      // at the step (w0), m/2 before it (w1, once its windows are in the ring) and m after
      // it (w2, while it is at least m ticks old).
      const int oldest_sig = filled_ - 2 * m;  // the oldest age whose three blocks are in the ring
      Slide w0, w1, w2;
      slide_init(w0, first, m);
      if (first - m >= m) slide_init(w2, first - m, m);
      const Scalar prior = cell_prior - log_of(Scalar(candidates));
      const Slide* at[3] = {&w0, &w1, &w2};
      const Scalar gain[3] = {Scalar(1), kappa, Scalar(-1)};
      for (int age = first;; --age) {
        if (w1.age < 0 && age + half <= oldest_sig) slide_init(w1, age + half, m);
        Eigen::Matrix<Scalar, 2, 1> y[3] = {Eigen::Matrix<Scalar, 2, 1>::Zero(), Eigen::Matrix<Scalar, 2, 1>::Zero(),
                                            Eigen::Matrix<Scalar, 2, 1>::Zero()};
        Scalar base[3] = {Scalar(0), Scalar(0), Scalar(0)};
        bool have[3] = {false, false, false};
        for (int p = 0; p < 3; ++p) {
          have[p] = at[p]->age >= m && at[p]->bad == 0;
          if (!have[p]) continue;
          y[p] << (at[p]->a_s - Scalar(2) * at[p]->b_s + at[p]->e_s) / Scalar(m),
              (at[p]->a_m - Scalar(2) * at[p]->b_m + at[p]->e_m) / Scalar(m);
          base[p] = mixture_log(g_core, g_wide, y[p]);
        }
        if (have[0]) {
          for (int j = 0; j < points; ++j) {
            Scalar lr = Scalar(0);
            for (int p = 0; p < 3; ++p) {
              if (!have[p]) continue;
              Eigen::Matrix<Scalar, 2, 1> d = y[p];
              d(0) -= gain[p] * delta;
              d(1) -= gain[p] * delta * geometry_.position(j);
              const int k = p == 1 ? 1 : 0;
              lr += mixture_log(j_core[k][j], j_wide[k][j], d) - base[p];
            }
            log_w[j] = log_add(log_w[j], prior + lr);
          }
        }
        if (age == m) break;
        slide_step(w0);
        if (w1.age > m) slide_step(w1);
        if (w2.age > m) {
          slide_step(w2);
        } else {
          w2.age = -1;
        }
      }
    }
    if (candidates == 0)  // the onset is out of the ring: nothing locates the step
      for (int j = 0; j < points; ++j) log_w[j] = cell_prior;
    for (int j = 0; j < points; ++j)  // an offset beyond max_offset is a fault, not this
      if (!(abs_value(Scalar(x_(j) + delta)) < config_.max_offset)) log_w[j] = Scalar(-1e30);
    StateVec w = StateVec::Zero();
    Scalar top = log_w[states];
    for (int j = 0; j < states; ++j)
      if (log_w[j] > top) top = log_w[j];
    Scalar total = exp(log_w[states] - top);
    for (int j = 0; j < states; ++j) {
      w(j) = exp(log_w[j] - top);
      total += w(j);
    }
    w /= total;
    const Scalar w_e = exp(log_w[states] - top) / total;
    apply_mixture(w, w_e, StateVec::Ones(), delta, var);
    for (Cusum& c : cell_test_) c = Cusum{};
  }

  /// Mixture update, collapsed to its mean and covariance: with probability w_j component j
  /// (a cell, or the load at index `points`) jumped by delta (+- sqrt(var)); with probability
  /// w_e the estimate was off instead, and delta is an innovation of the observation h with
  /// variance var, which the filter spreads by its covariance (a Kalman update, ungated).
  void apply_mixture(const StateVec& w, const Scalar& w_e, const StateVec& h, const Scalar& delta,
                     const Scalar& var) noexcept {
    if (!is_finite(delta) || !all_finite(w) || !is_finite(w_e)) return;
    const Scalar s = h.dot(P_ * h) + var;
    const bool have_e = w_e > Scalar(0) && s > Scalar(0);
    const StateVec k = have_e ? StateVec(P_ * h / s) : StateVec(StateVec::Zero());
    const StateVec m_e = x_ + k * delta;
    StateVec mean = (have_e ? w_e : Scalar(0)) * m_e;
    for (int j = 0; j < states; ++j) {
      mean += w(j) * x_;
      mean(j) += w(j) * delta;
    }
    StateMat out = StateMat::Zero();
    for (int j = 0; j < states; ++j) {
      if (!(w(j) > Scalar(0))) continue;
      StateVec d = x_ - mean;
      d(j) += delta;
      StateMat pj = P_;
      pj(j, j) += var;
      out += w(j) * (pj + d * d.transpose());
    }
    if (have_e) {
      const StateMat a = StateMat::Identity() - k * h.transpose();
      const StateVec d = m_e - mean;
      out += w_e * (a * P_ * a.transpose() + (k * var) * k.transpose() + d * d.transpose());
    }
    x_ = mean;
    P_ = Scalar(0.5) * (out + out.transpose());
    if (changes_ < 1000000) ++changes_;
  }

  /// The ring index of the reading `age` ticks ago (age 1: the newest).
  /// The step signature's three blocks of m ticks at one age of the ring (A the most recent,
  /// then B, then E), their sums of the force sum and of its moment, and how many ticks in
  /// them had a cell not valid. age -1: not in use.
  struct Slide {
    Scalar a_s = Scalar(0), b_s = Scalar(0), e_s = Scalar(0), a_m = Scalar(0), b_m = Scalar(0), e_m = Scalar(0);
    int bad = 0, age = -1, m = 1;
  };
  void slide_init(Slide& w, int age, int m) const noexcept {
    w = Slide{};
    w.age = age;
    w.m = m;
    for (int t = 0; t < m; ++t) {
      const int ia = index_of(age - t), ib = index_of(age + 1 + t), ie = index_of(age + 1 + m + t);
      w.a_s += ring_sum_[ia];
      w.b_s += ring_sum_[ib];
      w.e_s += ring_sum_[ie];
      w.a_m += ring_moment_[ia];
      w.b_m += ring_moment_[ib];
      w.e_m += ring_moment_[ie];
      w.bad += (ring_ok_[ia] ? 0 : 1) + (ring_ok_[ib] ? 0 : 1) + (ring_ok_[ie] ? 0 : 1);
    }
  }
  /// age -> age - 1 (age > m): A gains age - m, loses age; B gains age, loses age + m; E gains
  /// age + m, loses age + 2m.
  void slide_step(Slide& w) const noexcept {
    const int age = w.age, m = w.m;
    const int i_new = index_of(age - m), i_a = index_of(age), i_b = index_of(age + m), i_e = index_of(age + 2 * m);
    w.a_s += ring_sum_[i_new] - ring_sum_[i_a];
    w.b_s += ring_sum_[i_a] - ring_sum_[i_b];
    w.e_s += ring_sum_[i_b] - ring_sum_[i_e];
    w.a_m += ring_moment_[i_new] - ring_moment_[i_a];
    w.b_m += ring_moment_[i_a] - ring_moment_[i_b];
    w.e_m += ring_moment_[i_b] - ring_moment_[i_e];
    w.bad += (ring_ok_[i_new] ? 0 : 1) - (ring_ok_[i_e] ? 0 : 1);
    --w.age;
  }
  int index_of(int age) const noexcept {
    int i = head_ - age;
    while (i < 0) i += ring;
    return i % ring;
  }
  static Scalar median3(const Scalar& a, const Scalar& b, const Scalar& c) noexcept {
    const Scalar lo = a < b ? a : b, hi = a < b ? b : a;
    return c < lo ? lo : (c > hi ? hi : c);
  }
  /// A zero-mean normal density in two dimensions: its inverse and log-determinant.
  struct Gauss2 {
    Eigen::Matrix<Scalar, 2, 2> inv;
    Scalar log_det = Scalar(0);
    Gauss2() noexcept : inv(Eigen::Matrix<Scalar, 2, 2>::Identity()) {}
    explicit Gauss2(const Eigen::Matrix<Scalar, 2, 2>& c) noexcept {
      using std::log;
      const Scalar det = c(0, 0) * c(1, 1) - c(0, 1) * c(1, 0);
      const Scalar safe = det > Scalar(1e-30) ? det : Scalar(1e-30);
      inv << c(1, 1) / safe, -c(0, 1) / safe, -c(1, 0) / safe, c(0, 0) / safe;
      log_det = log(safe);
    }
    Scalar log_density(const Eigen::Matrix<Scalar, 2, 1>& y) const noexcept {
      return Scalar(-0.5) * (y.dot(inv * y) + log_det);  // less the common log(2 pi)
    }
  };
  /// log of (1 - tail_probability) N(y; core) + tail_probability N(y; wide).
  Scalar mixture_log(const Gauss2& core, const Gauss2& wide, const Eigen::Matrix<Scalar, 2, 1>& y) const noexcept {
    const Scalar e = config_.tail_probability;
    const Scalar a = log_of(Scalar(1) - e) + core.log_density(y);
    if (!(e > Scalar(0))) return a;
    return log_add(a, log_of(e) + wide.log_density(y));
  }
  /// log(exp(a) + exp(b)) without overflow.
  static Scalar log_add(const Scalar& a, const Scalar& b) noexcept {
    using std::exp;
    using std::log;
    const Scalar hi = a > b ? a : b;
    const Scalar lo = a > b ? b : a;
    if (lo < hi - Scalar(60)) return hi;
    return hi + Scalar(log(Scalar(1) + exp(lo - hi)));
  }
  static Scalar log_of(const Scalar& v) noexcept {
    using std::log;
    return log(v);
  }

  void write(const Input& in, Estimate& out) const noexcept {
    using std::sqrt;
    Scalar total = Scalar(0), moment = Scalar(0);
    for (int i = 0; i < points; ++i) {
      const bool ok = bit(in.valid_mask, i) && is_finite(in.forces(i)) && abs_value(in.forces(i)) < max_reading();
      out.forces(i) = ok ? Scalar(in.forces(i) - x_(i)) : Scalar(0);
      out.offsets(i) = x_(i);
      out.offset_std(i) = sqrt(P_(i, i));
      out.noise_std(i) = sqrt(var_(i));
      if (ok) {
        total += out.forces(i);
        moment += out.forces(i) * geometry_.position(i);
      }
    }
    out.load = x_(points);
    out.load_std = sqrt(P_(points, points));
    out.load_known = load_known_;
    out.total = total;
    const Scalar min_total = load_known_ ? Scalar(0.1) * abs_value(x_(points)) : Scalar(1);
    out.loaded = total > min_total && total > Scalar(0);
    if (!out.loaded) {
      out.cop = geometry_.position.mean();
      out.cop_std = geometry_.position.maxCoeff() - geometry_.position.minCoeff();
    } else {
      out.cop = moment / total;
      Vec g = Vec::Zero();
      Scalar noise = Scalar(0);
      for (int i = 0; i < points; ++i)
        if (bit(in.valid_mask, i) && is_finite(in.forces(i))) {
          g(i) = (geometry_.position(i) - out.cop) / total;
          noise += g(i) * g(i) * var_(i);
        }
      const Scalar v = g.dot(P_.template topLeftCorner<points, points>() * g) + noise;
      out.cop_std = v > Scalar(0) ? Scalar(sqrt(v)) : Scalar(0);
    }
    const Scalar half = Scalar(0.5) * config_.cusum_threshold;
    bool testing = sum_test_.up > half || sum_test_.down > half;
    bool known = load_known_;
    for (int i = 0; i < points; ++i) {
      testing = testing || cell_test_[i].up > half || cell_test_[i].down > half;
      known = known && P_(i, i) < config_.settle_std * config_.settle_std;
    }
    out.testing = testing;
    out.settled = known && !testing;
    out.changes = changes_;
  }

  static Scalar max_reading() noexcept { return Scalar(1e6); }  ///< [N] a reading beyond is no force

  GeometryType geometry_;
  Config config_{};
  bool config_ok_ = false;
  StateVec x_ = StateVec::Zero();
  StateMat P_ = StateMat::Zero();
  bool load_known_ = false;
  Vec tare_ = Vec::Zero();
  int tare_count_[points] = {};
  bool tared_ = false;
  Vec var_ = Vec::Zero();
  Vec prev_ = Vec::Zero(), prev2_ = Vec::Zero();
  std::uint32_t prev_ok_ = 0, prev2_ok_ = 0;
  int history_ = 0;
  int noise_n_[points] = {};  // second differences seen per cell
  Scalar ring_sum_[ring] = {};     // the force sum of each tick (its valid cells) [N]
  Scalar ring_moment_[ring] = {};  // its moment about the origin [N m]
  bool ring_ok_[ring] = {};        // every cell valid
  int head_ = 0, filled_ = 0;
  Scalar block_sum_ = Scalar(0);
  int block_sum_n_ = 0;
  Vec block_cells_ = Vec::Zero();
  int block_cell_n_[points] = {};
  int block_ticks_ = 0;
  bool block_lift_ = false;
  int lift_ticks_ = 0;
  Scalar block_support_ = Scalar(0);
  int block_support_n_ = 0;
  std::uint32_t contact_mask_ = 0u;  // cells of a foot found in contact during this single support
  std::uint32_t air_prev_ = 0u;      // the tick before's air_mask
  std::uint32_t air_now_ = 0u;       // this tick's air cells less those
  Scalar block_dt_ = Scalar(0);
  Scalar last_sum_ = Scalar(0), last_moment_ = Scalar(0);  // the tick before's force sum, moment
  bool last_all_ = false;                                  // ... with every cell valid
  Scalar cog_raw_[3] = {};                         // the last three CoG velocities given [m/s]
  int cog_raw_n_ = 0;
  Scalar cog_prev_ = Scalar(0);                    // the last tick's CoG velocity (median) [m/s]
  bool cog_prev_ok_ = false;
  Scalar block_v0_ = Scalar(0), block_v1_ = Scalar(0);  // the velocity before the block, at its end
  bool block_kin_ = false;                         // the velocity known over the whole block
  std::int64_t block_start_ = 0;
  int last_block_ = 0;
  std::int64_t onset_ = 0;
  std::int64_t quiet_ = 0;  // ticks_ at the end of the last block the sum's test ran and was at zero
  Cusum sum_test_{};
  Cusum cell_test_[points] = {};
  int changes_ = 0;
  std::int64_t ticks_ = 0;
};

}  // namespace poise
