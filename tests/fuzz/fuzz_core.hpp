// SPDX-License-Identifier: MIT
#pragma once

/// @file fuzz_core.hpp
/// The byte decoder and the invariant checks of the controller fuzzer (fuzz_controller.cpp).
/// Header-only and independent of libFuzzer, so that tests/unit/test_invariants.cpp runs the
/// same decoder and checks on seeded random inputs in the ordinary test build.
///
/// Input layout (every byte optional: a missing byte reads as 0, which decodes to a plausible
/// value):
///
/// ```
/// byte 0   header: bit 0 scalar (0 double, 1 float); bits 1-2 target (0-2 the controller,
///          3 the components directly); bits 3-4 base configuration (default, paper(),
///          experiment + joint-space swing, fast stepping); bits 5-7 start state (fresh,
///          balance, shift, single support, touchdown hold, second shift, second single
///          support, safe), used only when no field is perturbed.
/// byte 1   bits 0-1 number n of perturbed fields; bit 2 feedforward off; bit 3 the
///          model-based contact sensing (sensing.model) instead of the rule-based offsets.
/// 2n bytes (field selector, value class) per perturbed field, see perturb().
/// frames   frame_bytes each, see FrameDecoder::decode().
/// ```
///
/// The invariant (docs/robustness.md): every output finite and bounded, |tau_i| <=
/// torque_limit(i) for a valid configuration, zero torque and Status::invalid_config for an
/// invalid one, internal state finite after every update, and the status bits report bad
/// input. A violation is passed to `sink.fail(what, line)`.

#include <poise/poise.hpp>

#include "../../examples/scripted_plant.hpp"

#include <Eigen/Core>

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <map>
#include <memory>
#include <utility>
#include <vector>

#define POISE_FUZZ_EXPECT(sink, cond)                    \
  do {                                                   \
    if (!(cond)) (sink).fail(#cond, __LINE__);           \
  } while (0)

namespace poise_fuzz {

using poise::Status;

/// Sequential reader; reads past the end return 0.
class ByteReader {
 public:
  ByteReader(const std::uint8_t* data, std::size_t size) noexcept : data_(data), size_(size) {}
  bool empty() const noexcept { return pos_ >= size_; }
  std::uint8_t byte() noexcept { return pos_ < size_ ? data_[pos_++] : std::uint8_t{0}; }

 private:
  const std::uint8_t* data_;
  std::size_t size_;
  std::size_t pos_ = 0;
};

/// The special values every decoder mixes in (index modulo 16).
template <typename T>
T special_value(unsigned k) noexcept {
  using L = std::numeric_limits<T>;
  switch (k % 16u) {
    case 0: return L::quiet_NaN();
    case 1: return L::infinity();
    case 2: return -L::infinity();
    case 3: return L::denorm_min();
    case 4: return -L::denorm_min();
    case 5: return L::max();
    case 6: return L::lowest();
    case 7: return T(1e30);
    case 8: return T(-1e30);
    case 9: return T(0);
    case 10: return -T(0);
    case 11: return L::min();  // smallest normal
    case 12: return T(-1);
    case 13: return T(1e6);
    case 14: return T(-1e6);
    default: return -L::quiet_NaN();
  }
}

/// Byte -> value: 0xF0..0xFF are the special values; otherwise a quantized value in
/// [-span, span] around `center`, byte 0 giving `center` exactly (so that short inputs are
/// plausible).
template <typename T>
T centered(std::uint8_t b, double center, double span) noexcept {
  if (b >= 0xF0) return special_value<T>(b - 0xF0u);
  const int k = b <= 0x77 ? int(b) : -(int(b) - 0x77);
  return T(center + span * double(k) / double(0x77));
}

/// The time steps of the special-dt frames.
template <typename T>
T special_dt(unsigned k) noexcept {
  using L = std::numeric_limits<T>;
  switch (k % 16u) {
    case 0: return T(0);
    case 1: return T(-1);
    case 2: return T(1e-9);
    case 3: return T(1);
    case 4: return L::quiet_NaN();
    case 5: return L::infinity();
    case 6: return -L::infinity();
    case 7: return L::denorm_min();
    case 8: return T(0.05);             // the default max_dt exactly
    case 9: return T(0.05000001);       // just above it
    case 10: return -T(0);
    case 11: return T(1e-30);
    case 12: return T(0.1);
    case 13: return L::max();
    case 14: return T(1e6);
    default: return T(0.001);
  }
}

// =========================================================================================
// Configuration
// =========================================================================================

/// Number of configuration fields perturb() knows.
constexpr int field_count = 92;

/// The scalar field with selector `index` (< 82) and the name validate() reports it under;
/// nullptr for the integer and enum fields.
template <typename T>
T* scalar_field(poise::LateralSteppingConfig<T>& c, int index, const char*& name) noexcept {
  switch (index) {
    case 0: name = "model.body_mass"; return &c.robot.chain.body_mass;
    case 1: name = "model.leg_mass"; return &c.robot.chain.leg_mass;
    case 2: name = "model.foot_mass"; return &c.robot.chain.foot_mass;
    case 3: name = "model.leg_length"; return &c.robot.chain.leg_length;
    case 4: name = "model.leg_com"; return &c.robot.chain.leg_com;
    case 5: name = "model.half_hip_width"; return &c.robot.chain.half_hip_width;
    case 6: name = "model.half_foot_width"; return &c.robot.chain.half_foot_width;
    case 7: name = "model.half_stance"; return &c.robot.chain.half_stance;
    case 8: name = "robot.gravity"; return &c.robot.gravity;
    case 9: name = "cop.min_force"; return &c.sensing.cop.min_force;
    case 10: name = "cop.min_foot_force"; return &c.sensing.cop.min_foot_force;
    case 11: name = "cop.negative_tolerance"; return &c.sensing.cop.negative_tolerance;
    case 12: name = "cop.max_force"; return &c.sensing.cop.max_force;
    case 13: name = "law.kp"; return &c.double_support.law.kp;
    case 14: name = "law.kd"; return &c.double_support.law.kd;
    case 15: name = "law.kf"; return &c.double_support.law.kf;
    case 16: name = "law.tau_limit"; return &c.double_support.law.tau_limit;
    case 17: name = "law.integral_limit"; return &c.double_support.law.integral_limit;
    case 18: name = "law.max_dt"; return &c.double_support.law.max_dt;
    case 19: name = "law.kp"; return &c.single_support.law.kp;
    case 20: name = "law.kd"; return &c.single_support.law.kd;
    case 21: name = "law.kf"; return &c.single_support.law.kf;
    case 22: name = "law.tau_limit"; return &c.single_support.law.tau_limit;
    case 23: name = "law.integral_limit"; return &c.single_support.law.integral_limit;
    case 24: name = "law.max_dt"; return &c.single_support.law.max_dt;
    case 25: name = "double_support.shift_time"; return &c.double_support.shift_time;
    case 26: name = "double_support.balance_time"; return &c.double_support.balance_time;
    case 27: name = "double_support.shift_target_inset"; return &c.double_support.shift_target_inset;
    case 28: name = "split.ankle_weight"; return &c.double_support.split.ankle_weight;
    case 29: name = "split.hip_weight"; return &c.double_support.split.hip_weight;
    case 30: name = "split.friction_weight"; return &c.double_support.split.friction_weight;
    case 31: name = "split.torque_scale"; return &c.double_support.split.torque_scale;
    case 32: name = "split.friction_coefficient"; return &c.double_support.split.friction_coefficient;
    case 33: name = "split.load_epsilon"; return &c.double_support.split.load_epsilon;
    case 34: name = "split.ankle_limit_fraction"; return &c.double_support.split.ankle_limit_fraction;
    case 35: name = "double_support.landing.min_load"; return &c.double_support.landing.min_load;
    case 36: name = "double_support.landing.cop_fraction"; return &c.double_support.landing.cop_fraction;
    case 37: name = "double_support.landing.active_time"; return &c.double_support.landing.active_time;
    case 38: name = "double_support.landing.fade_time"; return &c.double_support.landing.fade_time;
    case 39: name = "single_support.support_cop_target"; return &c.single_support.support_cop_target;
    case 40: name = "single_support.ankle_load_fraction"; return &c.single_support.ankle_load_fraction;
    case 41: name = "single_support.experiment.ankle"; return &c.single_support.experiment.ankle.amplitude;
    case 42: name = "single_support.experiment.ankle"; return &c.single_support.experiment.ankle.up_time;
    case 43: name = "single_support.experiment.ankle"; return &c.single_support.experiment.ankle.hold_time;
    case 44: name = "single_support.experiment.ankle"; return &c.single_support.experiment.ankle.down_time;
    case 45: name = "single_support.experiment.kp"; return &c.single_support.experiment.kp;
    case 46: name = "single_support.experiment.kd"; return &c.single_support.experiment.kd;
    case 47: name = "single_support.swing.lift"; return &c.single_support.swing.lift.height;
    case 48: name = "single_support.swing.lift"; return &c.single_support.swing.lift.rise_time;
    case 49: name = "single_support.swing.lift"; return &c.single_support.swing.lift.hold_time;
    case 50: name = "single_support.swing.lift"; return &c.single_support.swing.lift.lower_time;
    case 51: name = "single_support.swing.lift"; return &c.single_support.swing.lift.touch_height;
    case 52: name = "single_support.swing.lift"; return &c.single_support.swing.lift.landing_speed;
    case 53: name = "single_support.swing.lift"; return &c.single_support.swing.lift.floor_height;
    case 54: name = "single_support.swing.hip_extension"; return &c.single_support.swing.hip_extension.amplitude;
    case 55: name = "single_support.swing.hip_extension"; return &c.single_support.swing.hip_extension.up_time;
    case 56: name = "single_support.swing.hip_extension"; return &c.single_support.swing.hip_extension.hold_time;
    case 57: name = "single_support.swing.hip_extension"; return &c.single_support.swing.hip_extension.down_time;
    case 58: name = "single_support.swing.width_gain"; return &c.single_support.swing.width_gain;
    case 59: name = "single_support.swing.hip_kp"; return &c.single_support.swing.hip_kp;
    case 60: name = "single_support.swing.hip_kd"; return &c.single_support.swing.hip_kd;
    case 61: name = "single_support.swing.ankle_kp"; return &c.single_support.swing.ankle_kp;
    case 62: name = "single_support.swing.ankle_kd"; return &c.single_support.swing.ankle_kd;
    case 63: name = "phase.start_time"; return &c.phases.start_time;
    case 64: name = "phase.hold_time"; return &c.phases.hold_time;
    case 65: name = "phase.single_support_timeout"; return &c.phases.single_support_timeout;
    case 66: name = "shift_guard.threshold"; return &c.phases.shift.threshold;
    case 67: name = "shift_guard.hysteresis"; return &c.phases.shift.hysteresis;
    case 68: name = "shift_guard.min_dwell"; return &c.phases.shift.min_dwell;
    case 69: name = "touchdown_guard.force_threshold"; return &c.phases.touchdown.force_threshold;
    case 70: name = "touchdown_guard.min_time"; return &c.phases.touchdown.min_time;
    case 71: name = "safety_guard.min_total_load"; return &c.phases.safety.min_total_load;
    case 72: name = "safety_guard.phi_limit"; return &c.phases.safety.phi_limit;
    case 73: name = "limits.blend_time"; return &c.limits.blend_time;
    case 74: name = "limits.torque"; return &c.limits.torque.coeffRef(0);
    case 75: name = "limits.torque"; return &c.limits.torque.coeffRef(1);
    case 76: name = "limits.torque"; return &c.limits.torque.coeffRef(2);
    case 77: name = "limits.torque"; return &c.limits.torque.coeffRef(3);
    case 78: name = "limits.safe_kp"; return &c.limits.safe_kp;
    case 79: name = "limits.safe_kd"; return &c.limits.safe_kd;
    case 80: name = "sensing.max_dt"; return &c.sensing.max_dt;
    case 81: name = "sensing.max_joint_angle"; return &c.sensing.max_joint_angle;
    default: name = ""; return nullptr;
  }
}

/// New value of a scalar field from a value class (0-15: the special values, 16-31: the
/// current value scaled).
template <typename T>
T perturbed_value(const T& current, unsigned value_class) noexcept {
  const unsigned k = value_class % 32u;
  if (k < 16u) return special_value<T>(k);
  static const double factors[16] = {1e-6, 1e-3, 0.01, 0.1, 0.5, 0.9, 0.99, 1.01,
                                     1.1,  2.0,  10.0, 100.0, 1e3, 1e6, -1.0, -0.5};
  const double base = double(current) == 0.0 ? 0.01 : double(current);
  return T(base * factors[k - 16u]);
}

/// Apply one perturbation: field selector (mod field_count) and value class.
template <typename T>
void perturb(poise::LateralSteppingConfig<T>& c, unsigned selector, unsigned value_class) noexcept {
  const int index = int(selector % unsigned(field_count));
  const char* name = "";
  if (T* f = scalar_field(c, index, name)) {
    *f = perturbed_value(*f, value_class);
    return;
  }
  static const int ints[16] = {0, -1, 1, 2, 3, 5, 10, 50, 1000,
                               std::numeric_limits<int>::max(), std::numeric_limits<int>::min(),
                               -1000, 4, 7, 20, 100};
  const int iv = ints[value_class % 16u];
  switch (index) {
    case 82: c.phases.shift.debounce_ticks = iv; break;
    case 83: c.phases.touchdown.ticks = iv; break;
    case 84: c.phases.safety.invalid_ticks = iv; break;
    case 85: c.phases.safety.airborne_ticks = iv; break;
    case 86: c.phases.steps = iv; break;
    case 87: c.double_support.feedforward = (value_class & 1u) != 0u; break;
    case 88:
      c.single_support.mode = (value_class & 1u) != 0u ? poise::SingleSupportMode::experiment
                                                       : poise::SingleSupportMode::cop;
      break;
    case 89:
      c.single_support.swing.mode = (value_class & 1u) != 0u ? poise::SwingMode::joint_space
                                              : poise::SwingMode::task_space;
      break;
    case 90: c.single_support.swing.hip_gravity_compensation = (value_class & 1u) != 0u; break;
    default: c.phases.first_support = (value_class & 1u) != 0u ? poise::Side::right : poise::Side::left; break;
  }
}

/// The four base configurations of the header.
template <typename T>
poise::LateralSteppingConfig<T> base_config(unsigned which) noexcept {
  using Config = poise::LateralSteppingConfig<T>;
  Config c;
  switch (which % 4u) {
    case 1: c = Config::paper(); break;
    case 2:
      c.single_support.mode = poise::SingleSupportMode::experiment;
      c.single_support.swing.mode = poise::SwingMode::joint_space;
      break;
    case 3:  // fast stepping: every phase within a few ticks of a plausible input
      c.phases.start_time = T(0.01);
      c.phases.hold_time = T(0.01);
      c.phases.single_support_timeout = T(0.5);
      c.phases.shift.min_dwell = T(0);
      c.phases.shift.debounce_ticks = 1;
      c.phases.touchdown.min_time = T(0.01);
      c.phases.touchdown.ticks = 1;
      c.phases.safety.invalid_ticks = 3;
      c.phases.safety.airborne_ticks = 3;
      c.double_support.shift_time = T(0.02);
      c.double_support.balance_time = T(0.02);
      c.limits.blend_time = T(0.01);
      c.double_support.landing.active_time = T(0.02);
      c.double_support.landing.fade_time = T(0.02);
      c.single_support.swing.lift.rise_time = T(0.02);
      c.single_support.swing.lift.hold_time = T(0.01);
      c.single_support.swing.lift.lower_time = T(0.02);
      break;
    default: break;
  }
  return c;
}

// =========================================================================================
// Measurements
// =========================================================================================

constexpr std::size_t frame_bytes = 16;

/// Decodes frames into measurements, remembering the previous one for the stuck readings.
///
/// Frame layout:
///   b0  bits 0-1 theta: 0 standing posture of the sway angle b1, 1 that posture plus
///       per-joint offsets b2..b5 (+-0.3 rad), 2 stuck (previous theta and theta_dot),
///       3 raw angles b2..b5 (+-8 rad); bits 2-3 forces: 0 a load split (CoP position b10,
///       weight b11), 1 per corner b10..b13, 2 stuck (previous forces), 3 all zero;
///       bits 4-5 dt: 0 1 ms, 1 20 ms, 2 quantized b15 in [0, 0.06] s, 3 special b15;
///       bit 6 stale; bit 7 valid_mask from b14 (replicated into every byte).
///   b1  sway angle phi (+-0.4 rad)    b2..b5 theta offsets / raw angles
///   b6..b9 theta_dot (+-3 rad/s)      b10..b13 forces    b14 mask    b15 dt
/// Every value byte >= 0xF0 is a special value (NaN, +-Inf, denormal, +-huge, ...).
template <typename T>
class FrameDecoder {
 public:
  using Controller = poise::LateralSteppingController<T>;
  using Measurement = typename Controller::Measurement;

  Measurement decode(const std::uint8_t (&b)[frame_bytes]) {
    Measurement m;
    const unsigned flags = b[0];
    const double x_f = 0.07, l_f = 0.02;
    switch (flags & 3u) {
      case 0: m.theta = posture(centered<T>(b[1], 0.0, 0.4)); break;
      case 1:
        m.theta = posture(centered<T>(b[1], 0.0, 0.4));
        for (int i = 0; i < 4; ++i) m.theta(i) += centered<T>(b[2 + i], 0.0, 0.3);
        break;
      case 2: m.theta = have_prev_ ? prev_.theta : posture(T(0)); break;
      default:
        for (int i = 0; i < 4; ++i) m.theta(i) = centered<T>(b[2 + i], 0.0, 8.0);
        break;
    }
    if ((flags & 3u) == 2u && have_prev_) {
      m.theta_dot = prev_.theta_dot;
    } else {
      for (int i = 0; i < 4; ++i) m.theta_dot(i) = centered<T>(b[6 + i], 0.0, 3.0);
    }
    switch ((flags >> 2) & 3u) {
      case 0: {
        // Loads with the total CoP at p: both foot CoPs at their ankles while |p| < x_f,
        // beyond that the outer foot's own CoP moves toward its outer edge.
        const T weight = centered<T>(b[11], 49.05, 49.05);
        const double p = std::fmax(-(x_f + l_f), std::fmin(x_f + l_f, double(centered<T>(b[10], 0.0, x_f + l_f))));
        const double s = std::fmax(0.0, std::fmin(1.0, (p + x_f) / (2.0 * x_f)));
        const double c_r = p < -x_f ? (p + x_f) / l_f : 0.0;  // right foot CoP offset in [-1, 0]
        const double c_l = p > x_f ? (p - x_f) / l_f : 0.0;   // left foot CoP offset in [0, 1]
        const T fr = T(1.0 - s) * weight, fl = T(s) * weight;
        m.forces << fr * T(0.5 * (1.0 - c_r)), fr * T(0.5 * (1.0 + c_r)), fl * T(0.5 * (1.0 - c_l)),
            fl * T(0.5 * (1.0 + c_l));
        break;
      }
      case 1:
        for (int i = 0; i < 4; ++i) m.forces(i) = centered<T>(b[10 + i], 12.0, 40.0);
        break;
      case 2:
        if (have_prev_) m.forces = prev_.forces; else m.forces.setConstant(T(12.2625));
        break;
      default: m.forces.setZero(); break;
    }
    switch ((flags >> 4) & 3u) {
      case 0: m.dt = T(0.001); break;
      case 1: m.dt = T(0.02); break;
      case 2: m.dt = b[15] >= 0xF0 ? special_value<T>(b[15] - 0xF0u) : T(0.06 * double(b[15]) / double(0xEF)); break;
      default: m.dt = special_dt<T>(b[15]); break;
    }
    m.stale = (flags & 0x40u) != 0u;
    m.valid_mask = (flags & 0x80u) != 0u ? std::uint32_t(b[14]) * 0x01010101u : 0xFFFFFFFFu;
    prev_ = m;
    have_prev_ = true;
    return m;
  }

  /// Closed-chain posture of a sway angle (the default model), zero when there is none.
  static Eigen::Matrix<T, 4, 1> posture(const T& phi) noexcept {
    static const poise::ClosedChain<T> chain{poise::ClosedChainParams<T>()};
    return chain.inverse(phi).theta;
  }

 private:
  Measurement prev_{};
  bool have_prev_ = false;
};

// =========================================================================================
// Invariants
// =========================================================================================

template <typename T>
T abs_of(const T& x) noexcept {
  return x < T(0) ? T(-x) : x;
}

/// The controller's invariant after one update. `prev` is the previous command of the same
/// controller (`have_prev` false on its first update since construction or reset).
template <typename T, typename Sink>
void check_controller(Sink& sink, const poise::LateralSteppingController<T>& ctl,
                      const typename poise::LateralSteppingController<T>::Measurement& m,
                      const poise::SteppingCommand<T>& cmd, const poise::SteppingCommand<T>& prev,
                      bool have_prev) {
  using poise::all_finite;
  using poise::has;
  using poise::is_finite;
  using poise::Phase;
  const auto& cfg = ctl.config();
  POISE_FUZZ_EXPECT(sink, all_finite(cmd.tau));
  POISE_FUZZ_EXPECT(sink, static_cast<int>(cmd.phase) >= 0 && static_cast<int>(cmd.phase) <= 6);
  if (!ctl.valid()) {
    POISE_FUZZ_EXPECT(sink, cmd.tau.isZero(0));
    POISE_FUZZ_EXPECT(sink, has(cmd.status, Status::invalid_config));
    POISE_FUZZ_EXPECT(sink, cmd.phase == Phase::safe);
    POISE_FUZZ_EXPECT(sink, ctl.validation().size() >= 1);
    for (std::size_t i = 0; i < ctl.validation().size(); ++i)
      POISE_FUZZ_EXPECT(sink, ctl.validation()[i].field[0] != '\0' && ctl.validation()[i].reason[0] != '\0');
    POISE_FUZZ_EXPECT(sink, ctl.internal_state_finite());
    return;
  }
  POISE_FUZZ_EXPECT(sink, cfg.validate().ok());
  POISE_FUZZ_EXPECT(sink, ctl.internal_state_finite());
  POISE_FUZZ_EXPECT(sink, is_finite(cmd.cop) && is_finite(cmd.cop_ref) && all_finite(cmd.foot_load));
  POISE_FUZZ_EXPECT(sink, is_finite(cmd.phi) && is_finite(cmd.phi_dot));
  POISE_FUZZ_EXPECT(sink, is_finite(cmd.tau_phi));
  POISE_FUZZ_EXPECT(sink, is_finite(cmd.support_cop));
  POISE_FUZZ_EXPECT(sink, all_finite(cmd.swing_target) && all_finite(cmd.swing_position));
  POISE_FUZZ_EXPECT(sink, is_finite(cmd.time));
  bool saturated_somewhere = false;
  for (int i = 0; i < 4; ++i) {
    POISE_FUZZ_EXPECT(sink, !(cfg.limits.torque(i) < abs_of(cmd.tau(i))));
    if (abs_of(cmd.tau(i)) == cfg.limits.torque(i)) saturated_somewhere = true;
  }
  if (has(cmd.status, Status::torque_saturated)) POISE_FUZZ_EXPECT(sink, saturated_somewhere);
  // Status bits for the bad input.
  bool theta_ok = all_finite(m.theta) && all_finite(m.theta_dot);
  for (int i = 0; theta_ok && i < 4; ++i) theta_ok = !(cfg.sensing.max_joint_angle < abs_of(m.theta(i)));
  const bool dt_ok = is_finite(m.dt) && m.dt > T(0) && !(cfg.sensing.max_dt < m.dt);
  if (!theta_ok) POISE_FUZZ_EXPECT(sink, has(cmd.status, Status::non_finite_input));
  POISE_FUZZ_EXPECT(sink, has(cmd.status, Status::invalid_dt) == !dt_ok);
  POISE_FUZZ_EXPECT(sink, has(cmd.status, Status::stale_input) == m.stale);
  POISE_FUZZ_EXPECT(sink, has(cmd.status, Status::safe_state) == (cmd.phase == Phase::safe));
  // A non-finite force reading is reported (a stale frame repeats the previous verdict: the
  // controller does not look at its forces).
  bool force_bad = false;
  for (int i = 0; i < 4; ++i)
    if (((m.valid_mask >> i) & 1u) != 0u && !is_finite(m.forces(i))) force_bad = true;
  if (force_bad && !m.stale) {
    const Status all = cmd.status | cmd.cop_status | cmd.sensor_status;
    POISE_FUZZ_EXPECT(sink, has(all, Status::non_finite_input) || has(all, Status::sensor_fault));
  }
  // Bad joint data or dt: the last valid torques are held.
  const Eigen::Matrix<T, 4, 1> held = have_prev ? prev.tau : Eigen::Matrix<T, 4, 1>::Zero();
  if (!theta_ok || !dt_ok) POISE_FUZZ_EXPECT(sink, cmd.tau == held);
  // Time advances by exactly the accepted dt.
  // Exact time: the elapsed integer nanoseconds advance by dt rounded to the nanosecond (a
  // rejected dt: not at all), and the seconds are computed from them.
  if (have_prev)
    POISE_FUZZ_EXPECT(sink, cmd.elapsed == (dt_ok ? prev.elapsed + poise::Duration::from_seconds(m.dt) : prev.elapsed));
  POISE_FUZZ_EXPECT(sink, cmd.time == cmd.elapsed.template seconds<T>());
  POISE_FUZZ_EXPECT(sink, cmd.steps_completed >= 0);
  if (cfg.phases.steps >= 0) POISE_FUZZ_EXPECT(sink, cmd.steps_completed <= cfg.phases.steps);
}

/// A controller with its previous command.
template <typename T>
struct ControllerRun {
  using Controller = poise::LateralSteppingController<T>;
  Controller controller;
  typename Controller::Command previous{};
  bool have_previous = false;

  explicit ControllerRun(const typename Controller::Config& c) : controller(c) {}

  template <typename Sink>
  void step(Sink& sink, const typename Controller::Measurement& m) {
    const auto cmd = controller.update(m);
    check_controller(sink, controller, m, cmd, previous, have_previous);
    previous = cmd;
    have_previous = true;
  }
};

/// Drive a fresh controller with the scripted plant (dt = 50 ms, the default max_dt, so that
/// every phase is reached in about a hundred ticks) until `start` is reached; `start` 7 (safe)
/// is reached with non-finite joint angles. The run's invariant is checked on the way.
template <typename T, typename Sink>
void warm_up(Sink& sink, ControllerRun<T>& run, unsigned start) {
  using poise::Phase;
  if (start == 0u || !run.controller.valid()) return;
  auto& c = run.controller;
  typename ControllerRun<T>::Controller::Measurement m;
  if (start == 7u) {
    m.theta.setConstant(std::numeric_limits<T>::quiet_NaN());
    m.forces.setConstant(T(12.2625));
    for (int k = 0; k < 200 && c.phase_machine().phase() != Phase::safe; ++k) run.step(sink, m);
    return;
  }
  const double dt = std::fmin(0.05, double(c.config().sensing.max_dt));
  poise_examples::ScriptedPlant<T> plant(c.config(), 0.25);
  int shifts = 0, singles = 0;
  Phase last = Phase::safe;
  for (int k = 0; k < 600; ++k) {
    const Phase ph = run.have_previous ? run.previous.phase : Phase::balance;
    if (ph != last) {
      if (ph == Phase::shift_to_left || ph == Phase::shift_to_right) ++shifts;
      if (poise::is_single_support(ph)) ++singles;
      last = ph;
    }
    const bool reached = (start == 1u && ph == Phase::balance && k > 0) ||
                         (start == 2u && shifts == 1) || (start == 3u && singles == 1) ||
                         (start == 4u && ph == Phase::touchdown_hold) ||
                         (start == 5u && shifts == 2) || (start == 6u && singles == 2);
    if (reached || ph == Phase::safe) return;
    run.step(sink, plant.measure(run.previous, dt));
  }
}

/// Components driven directly with the decoded frames: CopEstimator, IntegralCopLaw,
/// TorqueAllocator (load-aware split), ClosedChain, SingleSupportKinematics, PhaseMachine.
template <typename T>
class ComponentRun {
 public:
  using Config = poise::LateralSteppingConfig<T>;
  using Vec4 = Eigen::Matrix<T, 4, 1>;
  using Estimator = poise::CopEstimator<T, poise::DoubleSupportEdges>;
  using Allocator = poise::TorqueAllocator<T, poise::MinimumNormInverse, poise::LoadAwareSplit<T>>;

  explicit ComponentRun(const Config& c)
      : config_(c),
        estimator_(poise::make_double_support_edges(c.robot.chain.half_stance, c.robot.chain.half_foot_width), c.sensing.cop),
        law_(c.double_support.law),
        allocator_(allocator_config(c), poise::MinimumNormInverse(), c.double_support.split),
        chain_(c.robot.chain),
        kin_(c.robot.chain),
        machine_(c.phases) {}

  template <typename Sink>
  void step(Sink& sink, const typename FrameDecoder<T>::Measurement& m) {
    using poise::all_finite;
    using poise::has;
    using poise::is_finite;
    // --- CopEstimator ---------------------------------------------------------------------
    const auto est = estimator_.update(m.forces, m.valid_mask);
    POISE_FUZZ_EXPECT(sink, is_finite(est.cop) && is_finite(est.total_force) && all_finite(est.foot_force) &&
                                all_finite(est.foot_cop) && all_finite(est.foot_cop_local) &&
                                all_finite(est.accepted));
    bool force_bad = false;
    for (int i = 0; i < 4; ++i)
      if (((m.valid_mask >> i) & 1u) != 0u && !is_finite(m.forces(i))) force_bad = true;
    POISE_FUZZ_EXPECT(sink, has(est.status, Status::non_finite_input) == force_bad);
    const bool estimator_ok = estimator_.validate().ok();
    if (estimator_ok) {
      const T reach = abs_of(config_.robot.chain.half_stance) + abs_of(config_.robot.chain.half_foot_width);
      POISE_FUZZ_EXPECT(sink, !(T(reach * T(1.0001)) < abs_of(est.cop)));
      POISE_FUZZ_EXPECT(sink, !(est.total_force < T(0)));
      POISE_FUZZ_EXPECT(sink, est.loaded == !has(est.status, Status::unloaded));
    }
    // --- IntegralCopLaw -------------------------------------------------------------------
    typename poise::IntegralCopLaw<T>::Input li;
    li.q = poise::ClosedChain<T>::phi(m.theta);
    li.qdot = poise::ClosedChain<T>::phi_rate(m.theta_dot);
    li.q_d = m.theta(right_hip_index) - poise::pi<T>() / T(2);
    li.error = T(0) - est.cop;
    li.dt = m.dt;
    li.integrate = est.loaded && !m.stale;
    li.tau_limit = m.forces(2);
    const T integral_before = law_.integral_torque();
    const T tau_before = law_.last_torque();
    const auto lo = law_.update(li);
    POISE_FUZZ_EXPECT(sink, is_finite(lo.tau) && is_finite(lo.integral_torque));
    POISE_FUZZ_EXPECT(sink, is_finite(law_.integral_torque()) && is_finite(law_.last_torque()));
    const bool law_in_ok = is_finite(li.q) && is_finite(li.qdot) && is_finite(li.q_d) && is_finite(li.error);
    if (!law_.validate().ok()) {
      POISE_FUZZ_EXPECT(sink, lo.tau == T(0) && has(lo.status, Status::invalid_config));
    } else {
      const auto& lc = law_.config();
      POISE_FUZZ_EXPECT(sink, !(lc.tau_limit < abs_of(lo.tau)));
      POISE_FUZZ_EXPECT(sink, !(lc.integral_limit < abs_of(law_.integral_torque())));
      if (!law_in_ok) {
        POISE_FUZZ_EXPECT(sink, has(lo.status, Status::non_finite_input));
        POISE_FUZZ_EXPECT(sink, lo.tau == tau_before && law_.integral_torque() == integral_before);
      } else {
        const bool dt_ok = is_finite(li.dt) && li.dt > T(0) && !(lc.max_dt < li.dt);
        POISE_FUZZ_EXPECT(sink, has(lo.status, Status::invalid_dt) == !dt_ok);
        if (!(li.tau_limit < T(0)) && li.tau_limit < lc.tau_limit)
          POISE_FUZZ_EXPECT(sink, !(li.tau_limit < abs_of(lo.tau)));
      }
    }
    // --- TorqueAllocator ------------------------------------------------------------------
    typename Allocator::Input ai;
    ai.theta = m.theta;
    ai.tau_phi = lo.tau * (T(1) + m.theta_dot(2));
    ai.foot_load << m.forces(0) + m.forces(1), m.forces(2) + m.forces(3);
    const auto ao = allocator_.update(ai);
    POISE_FUZZ_EXPECT(sink, all_finite(ao.tau) && all_finite(ao.jacobian) &&
                                all_finite(ao.generalized_inverse) && all_finite(ao.null_space_vector) &&
                                all_finite(ao.foot_cop_local) && all_finite(ao.foot_cop_inward) &&
                                all_finite(ao.sideways_force) && is_finite(ao.tau_phi_achieved));
    if (!allocator_.validate().ok()) {
      POISE_FUZZ_EXPECT(sink, ao.tau.isZero(0) && has(ao.status, Status::invalid_config));
    } else {
      for (int i = 0; i < 4; ++i)
        POISE_FUZZ_EXPECT(sink, !(allocator_.config().torque_limit(i) < abs_of(ao.tau(i))));
      const bool in_ok = all_finite(ai.theta) && is_finite(ai.tau_phi) && all_finite(ai.foot_load);
      if (!in_ok) POISE_FUZZ_EXPECT(sink, ao.tau.isZero(0) && has(ao.status, Status::non_finite_input));
    }
    // --- ClosedChain and single-support kinematics --------------------------------------
    const auto jac = chain_.jacobian(m.theta);
    POISE_FUZZ_EXPECT(sink, all_finite(jac.j) && is_finite(jac.j1) && is_finite(jac.j2) && is_finite(jac.j3));
    if (chain_.validate().ok())
      POISE_FUZZ_EXPECT(sink, has(jac.status, Status::non_finite_input) == !all_finite(m.theta));
    else
      POISE_FUZZ_EXPECT(sink, has(jac.status, Status::invalid_config) && jac.j.isZero(0));
    const auto post = chain_.inverse(li.q);
    POISE_FUZZ_EXPECT(sink, all_finite(post.theta));
    if (!is_finite(li.q)) POISE_FUZZ_EXPECT(sink, has(post.status, Status::no_solution));
    // Single-support kinematics on the angles the controller lets through (|theta| below a
    // max_joint_angle; sums of angles near the float range overflow, which is not a fault).
    bool kin_range = all_finite(m.theta);
    for (int i = 0; kin_range && i < 4; ++i) kin_range = abs_of(m.theta(i)) < T(1e6);
    if (kin_range && config_.robot.chain.validate().ok()) {
      const auto q = poise::to_support(m.theta, (m.valid_mask & 1u) != 0u);
      Eigen::Matrix<T, 2, 1> target;
      target << T(2) * config_.robot.chain.half_stance + m.theta_dot(0) * T(0.01), m.theta_dot(1) * T(0.01);
      T hs = T(0), hw = T(0);
      kin_.swing_ik(q.support_ankle, target, hs, hw);
      if (all_finite(target)) POISE_FUZZ_EXPECT(sink, is_finite(hs) && is_finite(hw));
      const auto pose = kin_.pose(q);
      POISE_FUZZ_EXPECT(sink, all_finite(pose.swing_ankle) && all_finite(pose.com) && is_finite(pose.swing_sole_tilt));
    }
    // --- PhaseMachine ---------------------------------------------------------------------
    poise::GuardInput<T> gi;
    gi.cop = est.cop;
    gi.cop_valid = est.loaded;
    gi.swing_load = est.foot_force(poise::foot_index(poise::other(machine_.support())));
    gi.total_load = est.total_force;
    gi.input_valid = !m.stale && all_finite(m.theta);
    gi.phi = li.q;
    const poise::Phase before = machine_.phase();
    const poise::Duration t_before = machine_.phase_time();
    const poise::Transition tr = machine_.update(gi, m.dt);
    const T t = machine_.time_in_phase();
    POISE_FUZZ_EXPECT(sink, is_finite(t) && !(t < T(0)));
    POISE_FUZZ_EXPECT(sink, static_cast<int>(machine_.phase()) <= 6);
    if (tr == poise::Transition::none) {
      POISE_FUZZ_EXPECT(sink, machine_.phase() == before);
      const bool dt_ok = is_finite(m.dt) && m.dt > T(0);
      // Exact time: dt rounded to the nanosecond, saturating; a bad dt does not advance it.
      const poise::Duration expected = dt_ok ? t_before + poise::Duration::from_seconds(m.dt) : t_before;
      POISE_FUZZ_EXPECT(sink, machine_.phase_time() == expected);
      POISE_FUZZ_EXPECT(sink, t == expected.template seconds<T>());
    } else {
      POISE_FUZZ_EXPECT(sink, t == T(0));
      POISE_FUZZ_EXPECT(sink, before != poise::Phase::safe);
    }
  }

 private:
  static constexpr int right_hip_index = 1;
  static typename Allocator::Config allocator_config(const Config& c) {
    typename Allocator::Config ac;
    ac.model = c.robot.chain;
    ac.torque_limit = c.limits.torque;
    ac.gravity = c.robot.gravity;
    return ac;
  }

  Config config_;
  Estimator estimator_;
  poise::IntegralCopLaw<T> law_;
  Allocator allocator_;
  poise::ClosedChain<T> chain_;
  poise::SingleSupportKinematics<T> kin_;
  poise::PhaseMachine<T> machine_;
};

/// Constructed (and warmed-up) controllers, keyed by the configuration bytes. Building a
/// controller with the feedforward on tabulates its static map (milliseconds under the
/// sanitizers), so the fuzzer copies cached prototypes instead; a copy behaves exactly like
/// the original. The key is the configuration bytes packed into one integer (at most 8 of
/// them: header, extra, and up to three field/value pairs; the pair count is in `extra`, so
/// the zero padding is unambiguous). A std::map keyed by std::vector<std::uint8_t> made GCC 12
/// report a false -Wstringop-overread in the inlined memcmp of its lexicographic comparison
/// (Release, C++20: "__builtin_memcmp specified bound [2^63, 2^64-1] exceeds maximum object
/// size"); an integer key has no such comparison.
template <typename T>
class PrototypeCache {
 public:
  using Run = ControllerRun<T>;

  template <typename Sink>
  const Run& get(Sink& sink, const std::vector<std::uint8_t>& bytes,
                 const poise::LateralSteppingConfig<T>& config, unsigned start) {
    const std::uint64_t key = pack(bytes);
    auto it = cache_.find(key);
    if (it != cache_.end()) return *it->second;
    if (cache_.size() >= max_entries) cache_.clear();
    std::unique_ptr<Run> run(new Run(config));
    warm_up(sink, *run, start);
    return *cache_.emplace(key, std::move(run)).first->second;
  }

 private:
  static std::uint64_t pack(const std::vector<std::uint8_t>& bytes) {
    std::uint64_t key = 0;
    for (std::size_t i = 0; i < bytes.size() && i < 8; ++i) key |= std::uint64_t(bytes[i]) << (8 * i);
    return key;
  }

  static constexpr std::size_t max_entries = 8192;
  std::map<std::uint64_t, std::unique_ptr<Run>> cache_;
};

/// Run one input for scalar T. `cache` may be null (every controller is then built afresh).
template <typename T, typename Sink>
void run_input(const std::uint8_t* data, std::size_t size, Sink& sink, PrototypeCache<T>* cache,
               std::size_t max_frames = 256) {
  ByteReader in(data, size);
  const unsigned header = in.byte();
  const unsigned extra = in.byte();
  const unsigned n = extra & 3u;
  std::vector<std::uint8_t> key;
  key.push_back(std::uint8_t(header & 0xF9u));  // the target bits do not change the configuration
  key.push_back(std::uint8_t(extra & 15u));
  poise::LateralSteppingConfig<T> config = base_config<T>((header >> 3) & 3u);
  for (unsigned i = 0; i < n; ++i) {
    const std::uint8_t field = in.byte(), value = in.byte();
    key.push_back(field);
    key.push_back(value);
    perturb(config, field, value);
  }
  // Tabulating the static map is the costly part of a construction: with several perturbed
  // fields (a large key space) the feedforward is switched off.
  if ((extra & 4u) != 0u || n >= 2u) config.double_support.feedforward = false;
  if ((extra & 8u) != 0u) {
    config.sensing.model.enabled = true;
    config.sensing.offsets.enabled = false;
  }
  const unsigned start = n == 0u ? (header >> 5) & 7u : 0u;

  // Every scalar field set to a non-finite value is named by validate().
  for (unsigned i = 0; i < n; ++i) {
    const char* name = "";
    const T* f = scalar_field(config, int(key[2 + 2 * i] % unsigned(field_count)), name);
    if (f != nullptr && !poise::is_finite(*f)) POISE_FUZZ_EXPECT(sink, config.validate().mentions(name));
  }

  FrameDecoder<T> decoder;
  std::uint8_t frame[frame_bytes];
  if (((header >> 1) & 3u) == 3u) {
    ComponentRun<T> components(config);
    for (std::size_t k = 0; k < max_frames && !in.empty(); ++k) {
      for (std::size_t i = 0; i < frame_bytes; ++i) frame[i] = in.byte();
      components.step(sink, decoder.decode(frame));
    }
    return;
  }
  const bool cacheable = config.double_support.feedforward || start != 0u;
  std::unique_ptr<ControllerRun<T>> run;
  if (cacheable && cache != nullptr) {
    run.reset(new ControllerRun<T>(cache->get(sink, key, config, start)));
  } else {
    run.reset(new ControllerRun<T>(config));
    warm_up(sink, *run, start);
  }
  if (!config.validate().ok()) POISE_FUZZ_EXPECT(sink, !run->controller.valid());
  for (std::size_t k = 0; k < max_frames && !in.empty(); ++k) {
    for (std::size_t i = 0; i < frame_bytes; ++i) frame[i] = in.byte();
    run->step(sink, decoder.decode(frame));
  }
}

/// Run one input for the scalar type its header selects.
template <typename Sink>
void run_any(const std::uint8_t* data, std::size_t size, Sink& sink, PrototypeCache<double>* cache_d,
             PrototypeCache<float>* cache_f, std::size_t max_frames = 256) {
  if (size > 0 && (data[0] & 1u) != 0u)
    run_input<float>(data, size, sink, cache_f, max_frames);
  else
    run_input<double>(data, size, sink, cache_d, max_frames);
}

}  // namespace poise_fuzz
