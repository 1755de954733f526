// SPDX-License-Identifier: MIT
#pragma once

/// @file stepping_config_builder.hpp
/// Working default settings for a robot from its dimensions: `make_stepping_config(robot)`.
///
/// Every setting of LateralSteppingConfig that depends on the robot is expressed relative to
/// its geometry or its weight, or derived from the double-support model; the rest is
/// robot-independent (timing, angles, sensor properties). The rules are anchored at the
/// robot the defaults were tuned on, the Box2D model of the paper's robot
/// (`stepping_reference_robot()`: L = 0.20, l = 0.10, l_B = 0.07, l_f = 0.02, x_f = 0.07 m,
/// M = 2.5, m = 1.25, m_f = 0.08 kg, g = 9.81 m/s^2), where they give the shipped defaults
/// of LateralSteppingConfig (the law (26) gains to about 1e-5, see below). With
///   W = (M + 2 m + 2 m_f) g              the robot's weight [N],
///   s_W = W / W_ref,  s_T = W L / (W_ref L_ref),  s_A = W l_f / (W_ref l_f,ref),
///   s_t = sqrt((L / g) / (L_ref / g_ref))  (the pendulum time scale),
/// the rules are (docs/robustness.md, "Any robot from its dimensions", has the reasons):
///
/// | setting | rule | at the reference |
/// |---|---|---|
/// | shift guard threshold | x_f - 0.2 l_f (on the support sole, 0.2 l_f before the ankle) | 0.066 m |
/// | shift guard hysteresis | 0.1 l_f | 0.002 m |
/// | shift target inset | 0 (the CoP ends over the support ankle) | 0 |
/// | law (26) gains | pole placement on DoubleSupportModel at P_d = x_f / 2, flat, rods: poles omega (-1.5138 +- 0.7959 j, -0.5537), omega = sqrt(-G'/Mbar) | (40, 5, 600) |
/// | law (26) limits | 12 N m s_T | 12 N m |
/// | law (17) (K_p, K_d, K_f), limits | (100 s_T, 2 s_T s_t, 300 s_W / s_t), 2 N m s_A | (100, 2, 300), 2 |
/// | experiment ankle (kp, kd) | (100 s_T, 2 s_T s_t) | (100, 2) |
/// | swing hips (kp, kd) | (200 s_T, 5 s_T s_t), placed again for the loop delay (below) | (163.75, 2.025) |
/// | lift height | 0.075 L | 0.015 m |
/// | touchdown force threshold | 1.5 N s_W (2.96 % of W) | 1.5 N |
/// | safety min_total_load | 2 N s_W | 2 N |
/// | landing min_load | 4 N s_W | 4 N |
/// | CoP min_force, min_foot_force | 2 N s_W, 0.5 N s_W | 2, 0.5 N |
/// | monitor min_weight | 2 N s_W | 2 N |
/// | force low-pass | 20 Hz / s_t (the same lag in pendulum time) | 20 Hz |
/// | split torque_scale, load_epsilon | 1 N m s_T, 0.5 N s_W | 1 N m, 0.5 N |
/// | joint torque limits RA, RH, LH, LA | 2 N m s_A, 8 N m s_T, 8 N m s_T, 2 N m s_A | 2, 8, 8, 2 |
/// | safe hold (kp, kd) | (30 s_T, 1 s_T s_t) | (30, 1) |
///
/// Robot-independent (kept at LateralSteppingConfig's defaults): every time (shift, balance,
/// hold, dwell, lift profile times, blend, landing protection times, timeouts): the cycle is
/// a choice, and a 3 s shift is quasi-static for every robot of the family (s_t 0.87-1.22);
/// the angles (phi_limit, hip extension, experiment ankle profile, max_joint_angle); the
/// fractions already relative (ankle_load_fraction, landing.cop_fraction,
/// ankle_limit_fraction, the shift guard's max_load_deviation); the landing approach (touch
/// and floor heights, speed: the ground's uncertainty and the impact, not the robot's size); the swing ankle's PD (the foot's
/// inertia and its actuator, which the chain model does not describe); the swing width gain;
/// the sensor properties (CoP negative tolerance and range, every SensorMonitor threshold
/// except min_weight: noise, offsets, range are the load cells'; the offset estimation's
/// thresholds in N, its step fraction being of the measured weight already); the split's
/// weights.
///
/// Off the hot path: called once, before the controller is built. It does not allocate.
/// The gain design is done in double (design_pole_placement is for real scalars) and
/// converted to Scalar.

#include <poise/analysis/gain_design.hpp>
#include <poise/control/phase_machine.hpp>
#include <poise/control/stepping_policies.hpp>
#include <poise/control/stepping_settings.hpp>
#include <poise/core/scalar.hpp>
#include <poise/core/status.hpp>
#include <poise/model/closed_chain.hpp>
#include <poise/model/double_support_dynamics.hpp>

#include <Eigen/Core>

#include <cmath>
#include <complex>
#include <cstdint>
#include <type_traits>

namespace poise {

/// How the builder sets the gains of law (26).
enum class DoubleSupportGainRule : std::uint8_t {
  /// Pole placement on the double-support model (design_pole_placement), poles at
  /// omega * SteppingDesign::normalized_poles; falls back to `scaled` if the design fails.
  pole_placement = 0,
  /// (40 s_T, 5 s_T s_t, 600 s_W / s_t): the reference gains scaled by the weight, the leg
  /// length and the pendulum time (the same as pole placement for a geometrically similar
  /// robot; it ignores proportions).
  scaled = 1,
};

/// The builder's design specification (defaults documented in the file comment).
template <typename Scalar>
struct SteppingDesign {
  DoubleSupportGainRule gain_rule = DoubleSupportGainRule::pole_placement;
  /// Closed-loop poles of law (26) in units of omega = sqrt(-G'/Mbar) [-]: those that the
  /// reference gains (40, 5, 600) give the reference robot at P_d = x_f / 2 (computed with
  /// check_gains: -11.0783 +- 5.8249 j, -4.0523 1/s; omega = 7.3183 1/s).
  Eigen::Matrix<std::complex<double>, 3, 1> normalized_poles =
      (Eigen::Matrix<std::complex<double>, 3, 1>() << std::complex<double>(-1.513774, 0.795942),
       std::complex<double>(-1.513774, -0.795942), std::complex<double>(-0.553721, 0.0))
          .finished();
  /// P_d / x_f [-] of the design's operating point (flat ground), in (0, 1).
  Scalar design_cop_fraction = Scalar(0.5);
  LinkInertia inertia = LinkInertia::uniform_rod;  ///< link inertias of the design model
  /// [s] the measurement delay the robot is known to have (a sensor bus), >= 0: the hips'
  /// PD is designed for it (below). (Predicting the joints forward by theta_dot * latency
  /// instead was tried and did not help: docs/robustness.md.)
  Scalar latency = Scalar(0);
  /// [s] delay tolerated on top of `latency` without being told (untold bus delays), >= 0.
  /// 0.003 s by default (three periods of the default 1 ms loop, docs/robustness.md): the
  /// hips' PD is (164, 2.03) instead of (200, 5) on the reference robot. 0: the hips' PD as
  /// tuned for an ideal loop (200, 5).
  Scalar latency_margin = Scalar(0.003);
  Scalar control_period = Scalar(0.001);  ///< [s] the loop's period (a hold of one period adds dt/2)
  /// [rad] the hips' PD loop: the phase margin at the delay tau (latency + latency_margin +
  /// 1.5 control_period), 25 degrees by default, >= 0 ...
  Scalar hip_phase_margin = Scalar(0.436332);
  /// [rad] ... and the delay's phase lag at the crossover, omega_c tau, at most 0.55 by default
  /// (measured: docs/robustness.md, "Latency"); margin + delay phase < pi/2.
  Scalar hip_delay_phase = Scalar(0.55);
};

/// What the builder did with the gains of law (26).
struct SteppingBuildInfo {
  bool gains_from_model = false;  ///< the pole placement succeeded and was used
  Status design_status = Status::ok;  ///< the design's status (no_solution: fell back to scaled)
  double omega = 0.0;             ///< [1/s] sqrt(-G'/Mbar) at the design point (0 if not designed)
};

/// The robot the defaults were tuned on (the Box2D model of the paper's robot, x_f = 0.07 m,
/// feet of 0.08 kg): make_stepping_config of it gives LateralSteppingConfig's defaults.
template <typename Scalar>
ClosedChainParams<Scalar> stepping_reference_robot() noexcept {
  ClosedChainParams<Scalar> p;
  p.foot_mass = Scalar(0.08);
  return p;
}

namespace detail {
namespace builder {

/// The scale factors of the file comment, for one robot.
struct Scales {
  double weight = 1;  ///< s_W
  double torque = 1;  ///< s_T
  double ankle = 1;   ///< s_A
  double time = 1;    ///< s_t
};

/// [1/s] the crossover of a PD (kd, kp) on a pure inertia I: |kd j w + kp| = I w^2, i.e.
/// w^2 = (kd^2 + sqrt(kd^4 + 4 I^2 kp^2)) / (2 I^2); 0 for a zero PD.
inline double pd_crossover(double inertia, double kd, double kp) noexcept {
  using std::sqrt;
  const double i2 = inertia * inertia;
  return sqrt((kd * kd + sqrt(kd * kd * kd * kd + 4.0 * i2 * kp * kp)) / (2.0 * i2));
}

template <typename Scalar>
double real(const Scalar& v) noexcept {
  return static_cast<double>(value_of(v));
}

template <typename Scalar>
Scales scales(const ClosedChainParams<Scalar>& robot, double g) noexcept {
  using std::sqrt;
  const ClosedChainParams<double> ref = stepping_reference_robot<double>();
  const double g_ref = 9.81;
  const double w_ref = (ref.body_mass + 2.0 * ref.leg_mass + 2.0 * ref.foot_mass) * g_ref;
  const double w = (real(robot.body_mass) + 2.0 * real(robot.leg_mass) + 2.0 * real(robot.foot_mass)) * g;
  const double len = real(robot.leg_length);
  Scales s;
  s.weight = w / w_ref;
  s.torque = (w * len) / (w_ref * ref.leg_length);
  s.ankle = (w * real(robot.half_foot_width)) / (w_ref * ref.half_foot_width);
  s.time = sqrt((len / g) / (ref.leg_length / g_ref));
  return s;
}

}  // namespace builder
}  // namespace detail

/// Designs law (26)'s gains for `robot` by the specification (pole placement at P_d =
/// design_cop_fraction * x_f on flat ground). `omega` receives sqrt(-G'/Mbar) there [1/s].
template <typename Scalar>
GainDesign<double> design_stepping_gains(const ClosedChainParams<Scalar>& robot, const Scalar& gravity,
                                         const SteppingDesign<Scalar>& design, double* omega = nullptr) noexcept {
  using std::sqrt;
  using detail::builder::real;
  DoubleSupportModelConfig<double> mc;
  mc.chain.body_mass = real(robot.body_mass);
  mc.chain.leg_mass = real(robot.leg_mass);
  mc.chain.foot_mass = real(robot.foot_mass);
  mc.chain.leg_length = real(robot.leg_length);
  mc.chain.leg_com = real(robot.leg_com);
  mc.chain.half_hip_width = real(robot.half_hip_width);
  mc.chain.half_foot_width = real(robot.half_foot_width);
  mc.chain.half_stance = real(robot.half_stance);
  mc.gravity = real(gravity);
  mc.inertia = design.inertia;
  GainDesign<double> out;
  if (omega != nullptr) *omega = 0.0;
  const double frac = real(design.design_cop_fraction);
  if (!mc.validate().ok() || !(frac > 0.0 && frac < 1.0)) {
    out.status = Status::invalid_config;
    return out;
  }
  const DoubleSupportModel<double> model(mc);
  const DoubleSupportStationary<double> s = model.stationary(frac * mc.chain.half_stance);
  if (has(s.status, Status::no_solution)) {
    out.status = s.status;
    return out;
  }
  const DoubleSupportLinearization<double> lin = model.linearize(s);
  if (!(lin.mass > 0.0) || !(lin.d_gravity_torque < 0.0)) {
    out.status = lin.status | Status::no_solution;
    return out;
  }
  const double w = sqrt(-lin.d_gravity_torque / lin.mass);  // the chain's falling rate
  if (omega != nullptr) *omega = w;
  const Eigen::Matrix<std::complex<double>, 3, 1> poles = design.normalized_poles * w;
  out = design_pole_placement(lin, poles);
  if (!out.check.left_half_plane || !(out.gains.kp > 0.0) || !(out.gains.kd > 0.0) || !(out.gains.kf > 0.0))
    out.status |= Status::no_solution;
  return out;
}

/// Working default settings for `robot` (lengths [m], masses [kg]) under `gravity` [m/s^2]:
/// every robot-dependent setting by the rules of the file comment, the rest at
/// LateralSteppingConfig's defaults. Settings of a guard or split policy other than the
/// shipped ones are left at their defaults. `info`, if given, receives what the gain design
/// did.
template <typename Scalar, typename Policies = DefaultSteppingPolicies<Scalar>>
LateralSteppingConfig<Scalar, Policies> make_stepping_config(
    const ClosedChainParams<Scalar>& robot, const Scalar& gravity = Scalar(9.81),
    const SteppingDesign<Scalar>& design = SteppingDesign<Scalar>(),
    SteppingBuildInfo* info = nullptr) noexcept {
  using Config = LateralSteppingConfig<Scalar, Policies>;
  using detail::builder::real;
  const double g = real(gravity);  // the scale factors are computed in double
  const detail::builder::Scales k = detail::builder::scales(robot, g);
  const auto S = [](double v) { return Scalar(v); };
  const Scalar l_f = robot.half_foot_width;
  const Scalar x_f = robot.half_stance;

  Config c;
  c.robot.chain = robot;
  c.robot.gravity = gravity;

  // Sensing: the "loaded" thresholds are fractions of the weight; the rest are the cells'.
  c.sensing.cop.min_force = S(2.0 * k.weight);
  c.sensing.cop.min_foot_force = S(0.5 * k.weight);
  c.sensing.sensors.min_weight = S(2.0 * k.weight);
  // The force low-pass delays the CoP by 1 / (2 pi f): the same fraction of the pendulum
  // time the CoP loops run at.
  c.sensing.force_filter_hz = S(20.0 / k.time);

  // Double support: law (26).
  bool designed = false;
  double omega = 0.0;
  GainDesign<double> d;
  if (design.gain_rule == DoubleSupportGainRule::pole_placement) {
    d = design_stepping_gains(robot, gravity, design, &omega);
    designed = !has(d.status, Status::no_solution) && !has(d.status, Status::invalid_config);
  }
  auto& law = c.double_support.law;
  if (designed) {
    law.kp = S(d.gains.kp);
    law.kd = S(d.gains.kd);
    law.kf = S(d.gains.kf);
  } else {
    law.kp = S(40.0 * k.torque);
    law.kd = S(5.0 * k.torque * k.time);
    law.kf = S(600.0 * k.weight / k.time);
  }
  law.tau_limit = S(12.0 * k.torque);
  law.integral_limit = S(12.0 * k.torque);
  c.double_support.shift_target_inset = Scalar(0) * l_f;  // the CoP ends over the support ankle
  c.double_support.landing.min_load = S(4.0 * k.weight);
  if constexpr (std::is_same<typename Config::NullSpace, LoadAwareSplit<Scalar>>::value) {
    c.double_support.split.torque_scale = S(1.0 * k.torque);
    c.double_support.split.load_epsilon = S(0.5 * k.weight);
  }

  // Single support: law (17) on the support ankle, the experiment variant, the swing.
  auto& ss = c.single_support;
  ss.law.kp = S(100.0 * k.torque);
  ss.law.kd = S(2.0 * k.torque * k.time);
  ss.law.kf = S(300.0 * k.weight / k.time);
  ss.law.tau_limit = S(2.0 * k.ankle);
  ss.law.integral_limit = S(2.0 * k.ankle);
  ss.support_cop_target = Scalar(0) * l_f;
  ss.experiment.kp = S(100.0 * k.torque);
  ss.experiment.kd = S(2.0 * k.torque * k.time);
  ss.swing.hip_kp = S(200.0 * k.torque);
  ss.swing.hip_kd = S(5.0 * k.torque * k.time);
  {
    // The hips' PD drives a light leg, I_leg: the leg as a rod about the hip plus the foot at
    // its end. The loop's delay tau is the latency, the untold margin and the hold of one
    // period plus the computation (1.5 dt). On the pure inertia with delay the loop is
    // L(s) = (kd s + kp) e^(-s tau) / (I_leg s^2): at its crossover omega_c the PD leads by
    // atan(kd omega_c / kp) and the delay lags by omega_c tau. Measured in Box2D
    // (docs/robustness.md, "Latency"), the hips stand where omega_c tau <= about 0.6 rad and
    // the phase margin is >= about 15 degrees, and not by the margin alone. So the ideal
    // gains are kept where they meet omega_c tau <= hip_delay_phase and the margin
    // >= hip_phase_margin at tau; otherwise the PD is placed at omega_c = hip_delay_phase /
    // tau (at most the ideal gains' crossover) with the lead lambda = margin + delay phase:
    // kd = I_leg omega_c sin(lambda), kp = I_leg omega_c^2 cos(lambda) (|kd j w + kp| =
    // I_leg w^2 and arg = lambda at w = omega_c), kp at most the ideal kp.
    const double L = double(robot.leg_length), l = double(robot.leg_com);
    const double inertia = double(robot.leg_mass) * ((L - l) * (L - l) + L * L / 12.0) +
                           double(robot.foot_mass) * L * L;
    const double tau = double(design.latency) + double(design.latency_margin) + 1.5 * double(design.control_period);
    const double beta = double(design.hip_delay_phase), margin = double(design.hip_phase_margin);
    const double kd0 = double(ss.swing.hip_kd), kp0 = double(ss.swing.hip_kp);
    if (tau > 0.0 && inertia > 0.0 && beta > 0.0) {
      const double w0 = detail::builder::pd_crossover(inertia, kd0, kp0);
      const bool ideal_ok = w0 * tau <= beta && std::atan2(kd0 * w0, kp0) - w0 * tau >= margin;
      if (!ideal_ok) {
        const double wc = std::fmin(beta / tau, w0);
        // In [0, 1.5] (< pi/2: kp > 0; a negative margin gives no negative kd).
        const double lead = std::fmax(0.0, std::fmin(margin + wc * tau, 1.5));
        ss.swing.hip_kd = S(inertia * wc * std::sin(lead));
        // kp at most the ideal one: a lower kp only adds lead and lowers the crossover.
        ss.swing.hip_kp = S(std::fmin(kp0, inertia * wc * wc * std::cos(lead)));
      }
    }
  }
  ss.swing.lift.height = Scalar(0.075) * robot.leg_length;

  // Phases: the guards of the shipped policies.
  if constexpr (std::is_same<typename Config::ShiftGuard, CopThresholdGuard<Scalar>>::value) {
    c.phases.shift.threshold = x_f - Scalar(0.2) * l_f;  // 0.2 l_f before the support ankle
    c.phases.shift.hysteresis = Scalar(0.1) * l_f;
  }
  if constexpr (std::is_same<typename Config::TouchdownGuard, DebouncedTouchdownGuard<Scalar>>::value) {
    c.phases.touchdown.force_threshold = S(1.5 * k.weight);
  }
  if constexpr (std::is_same<typename Config::SafetyGuard, DefaultSafetyGuard<Scalar>>::value) {
    c.phases.safety.min_total_load = S(2.0 * k.weight);
  }

  // Limits.
  c.limits.torque << S(2.0 * k.ankle), S(8.0 * k.torque), S(8.0 * k.torque), S(2.0 * k.ankle);
  c.limits.safe_kp = S(30.0 * k.torque);
  c.limits.safe_kd = S(1.0 * k.torque * k.time);

  if (info != nullptr) {
    info->gains_from_model = designed;
    info->design_status = d.status;
    info->omega = omega;
  }
  return c;
}

}  // namespace poise
