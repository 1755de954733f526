// SPDX-License-Identifier: MIT
#pragma once

/// @file integral_cop_law.hpp
/// The integral-CoP balance law of eqs. (4), (17) and (26):
///
///   tau = -K_d qdot + K_p (q_d - q) + K_f * integral(e) dt
///
/// where e is the CoP error P_d - P (eqs. 17, 26; orientation fixed by docs/conventions.md)
/// or the force difference F_H - F_T (eq. 4). The same class serves the single-link ankle
/// (q = theta) and the double-support sway coordinate (q = phi, tau = tau_phi).
///
/// The integral is stored as its torque contribution u_i = K_f * integral(e) dt [N m], so a
/// gain change does not make the output jump.
///
/// Integrator rules, in this order, every update:
/// 1. non-finite q, qdot, q_d or e: Status::non_finite_input, the state is untouched and the
///    output is the last valid torque (zero before the first valid update);
/// 2. dt non-finite, <= 0 or > max_dt: Status::invalid_dt, no integration, the output is
///    computed from the current state (no jump);
/// 3. `integrate == false` (e.g. the foot is unloaded): Status::integrator_frozen;
/// 4. anti-windup by conditional integration: while the output is saturated, the integral
///    does not move further in the saturating direction (Status::integrator_frozen);
/// 5. the integral torque is clamped to +-integral_limit (Status::integrator_clamped);
/// 6. the output is clamped to +-tau_limit, or to the tighter per-tick `Input::tau_limit`
///    (Status::torque_saturated).

#include <poise/core/scalar.hpp>
#include <poise/core/status.hpp>
#include <poise/core/validation.hpp>

namespace poise {

/// Gains and limits of the integral-CoP law. Units are for the CoP form (e in m); for the
/// force form (e in N) read [N m/(N s)] for kf.
template <typename Scalar>
struct IntegralCopLawConfig {
  Scalar kp = Scalar(10);    ///< K_p [N m/rad] proportional gain on q_d - q
  Scalar kd = Scalar(5);     ///< K_d [N m s/rad] damping on qdot
  Scalar kf = Scalar(100);   ///< K_f [N m/(m s)] integral gain on e (>= 0; sign per conventions)
  Scalar tau_limit = Scalar(10);       ///< [N m] output torque limit, > 0
  Scalar integral_limit = Scalar(10);  ///< [N m] limit of the integral torque u_i, > 0
  Scalar max_dt = Scalar(0.1);         ///< [s] larger time steps are rejected, > 0

  ValidationReport validate() const noexcept {
    ValidationReport r;
    r.require(is_finite(kp), "law.kp", "must be finite");
    r.require(is_finite(kd) && !(kd < Scalar(0)), "law.kd", "must be finite and >= 0");
    r.require(is_finite(kf) && !(kf < Scalar(0)), "law.kf", "must be finite and >= 0");
    r.require(is_finite(tau_limit) && tau_limit > Scalar(0), "law.tau_limit",
              "must be finite and > 0");
    r.require(is_finite(integral_limit) && integral_limit > Scalar(0), "law.integral_limit",
              "must be finite and > 0");
    r.require(is_finite(max_dt) && max_dt > Scalar(0), "law.max_dt", "must be finite and > 0");
    return r;
  }

  /// Gains and limits set by name, chainable (C++17 has no designated initialisers):
  /// `IntegralCopLawConfig<double>().with_kp(40).with_kd(5).with_kf(600)`.
  IntegralCopLawConfig with_kp(Scalar v) const noexcept { auto c = *this; c.kp = v; return c; }
  IntegralCopLawConfig with_kd(Scalar v) const noexcept { auto c = *this; c.kd = v; return c; }
  IntegralCopLawConfig with_kf(Scalar v) const noexcept { auto c = *this; c.kf = v; return c; }
  IntegralCopLawConfig with_tau_limit(Scalar v) const noexcept { auto c = *this; c.tau_limit = v; return c; }
  IntegralCopLawConfig with_integral_limit(Scalar v) const noexcept {
    auto c = *this;
    c.integral_limit = v;
    return c;
  }
};

/// One tick of input to the law.
template <typename Scalar>
struct IntegralCopLawInput {
  Scalar q = Scalar(0);      ///< [rad] measured coordinate (theta or phi)
  Scalar qdot = Scalar(0);   ///< [rad/s] its rate
  Scalar q_d = Scalar(0);    ///< [rad] reference coordinate
  Scalar error = Scalar(0);  ///< e: [m] P_d - P (CoP form) or [N] F_H - F_T (force form)
  Scalar dt = Scalar(0.001); ///< [s] time since the previous update
  bool integrate = true;     ///< false freezes the integral (foot unloaded, CoP invalid)
  /// [N m] this tick's torque limit, if tighter than the configured one (e.g. what the
  /// support foot can carry, a fraction of l_f times its load); negative or NaN: ignored.
  Scalar tau_limit = Scalar(-1);
};

/// Output of one tick.
template <typename Scalar>
struct IntegralCopLawOutput {
  Scalar tau = Scalar(0);            ///< [N m] torque, |tau| <= tau_limit, always finite
  Scalar integral_torque = Scalar(0);  ///< [N m] u_i after this tick
  Status status = Status::ok;
};

/// e for the CoP form: P_d - P (eqs. 17, 26).
template <typename Scalar>
inline Scalar cop_error(const Scalar& p_desired, const Scalar& p_measured) noexcept {
  return p_desired - p_measured;
}
/// e for the force form: F_H - F_T (eq. 4).
template <typename Scalar>
inline Scalar force_error(const Scalar& f_heel, const Scalar& f_toe) noexcept {
  return f_heel - f_toe;
}

/// The law with its integrator state. `update` is noexcept and allocation-free.
template <typename Scalar>
class IntegralCopLaw {
 public:
  using Config = IntegralCopLawConfig<Scalar>;
  using Input = IntegralCopLawInput<Scalar>;
  using Output = IntegralCopLawOutput<Scalar>;

  explicit IntegralCopLaw(const Config& config = Config()) noexcept { set_config(config); }

  /// Replace the configuration. An invalid one makes every update return zero torque with
  /// Status::invalid_config until a valid one is set.
  void set_config(const Config& config) noexcept {
    config_ = config;
    config_ok_ = config.validate().ok();
    if (config_ok_) {  // the state stays within the new limits (also on a non-finite tick)
      integral_ = clamp_abs(integral_, config_.integral_limit);
      last_tau_ = clamp_abs(last_tau_, config_.tau_limit);
    }
  }
  const Config& config() const noexcept { return config_; }
  ValidationReport validate() const noexcept { return config_.validate(); }

  /// Set the integral torque to `integral_torque` (clamped to the limit).
  void reset(const Scalar& integral_torque = Scalar(0)) noexcept {
    integral_ = config_ok_ && is_finite(integral_torque)
                    ? clamp_abs(integral_torque, config_.integral_limit)
                    : Scalar(0);
    last_tau_ = Scalar(0);
  }

  /// Bumpless initialisation: choose the integral so that the law's output at (q, qdot, q_d)
  /// equals `tau_now` (the torque applied just before switching to this law). Returns
  /// Status::integrator_clamped when the needed integral exceeds its limit, and
  /// Status::non_finite_input (state unchanged) on non-finite arguments or when the PD term
  /// overflows for huge finite ones.
  ///
  /// Unless clamped, last_torque() is then clamp(tau_now) exactly (the torque being applied).
  /// The next tick at the same state gives pd + (tau_now - pd) in floating point: tau_now up to
  /// the rounding of the two operations (at most one ulp of max(|tau_now|, |integral|); an
  /// exact result is not always representable).
  Status initialize_bumpless(const Scalar& tau_now, const Scalar& q, const Scalar& qdot,
                             const Scalar& q_d) noexcept {
    if (!config_ok_) return Status::invalid_config;
    if (!is_finite(tau_now) || !is_finite(q) || !is_finite(qdot) || !is_finite(q_d))
      return Status::non_finite_input;
    const Scalar pd = pd_term(q, qdot, q_d);
    const Scalar wanted = tau_now - pd;
    // inf - inf in the PD term (or an overflowing difference) would poison the integral.
    if (!is_finite(wanted)) return Status::non_finite_input;
    if (config_.integral_limit < wanted || wanted < Scalar(-config_.integral_limit)) {
      integral_ = clamp_abs(wanted, config_.integral_limit);
      last_tau_ = finite_or(clamp_abs(Scalar(pd + integral_), config_.tau_limit), Scalar(0));
      return Status::integrator_clamped;
    }
    integral_ = wanted;
    last_tau_ = clamp_abs(tau_now, config_.tau_limit);
    return Status::ok;
  }

  /// One tick of the law.
  Output update(const Input& in) noexcept {
    Output out;
    if (!config_ok_) {
      out.tau = Scalar(0);
      out.integral_torque = Scalar(0);
      out.status = Status::invalid_config;
      return out;
    }
    if (!is_finite(in.q) || !is_finite(in.qdot) || !is_finite(in.q_d) || !is_finite(in.error)) {
      out.tau = last_tau_;
      out.integral_torque = integral_;
      out.status = Status::non_finite_input;
      return out;
    }
    Status st = Status::ok;
    const Scalar pd = pd_term(in.q, in.qdot, in.q_d);
    const Scalar limit = !(in.tau_limit < Scalar(0)) && in.tau_limit < config_.tau_limit ? in.tau_limit : config_.tau_limit;
    const bool dt_ok = is_finite(in.dt) && in.dt > Scalar(0) && !(config_.max_dt < in.dt);
    if (!dt_ok) {
      st |= Status::invalid_dt;
    } else if (!in.integrate) {
      st |= Status::integrator_frozen;
    } else {
      const Scalar step = config_.kf * in.error * in.dt;  // Eqs. (4)/(17)/(26): K_f * integral(e) dt
      const Scalar unsat = pd + integral_;
      const bool pushes_up = step > Scalar(0) && !(unsat < limit);
      const bool pushes_down = step < Scalar(0) && !(Scalar(-limit) < unsat);
      if (pushes_up || pushes_down) {
        st |= Status::integrator_frozen;  // anti-windup: conditional integration
      } else {
        integral_ += step;
      }
    }
    if (config_.integral_limit < integral_ || integral_ < Scalar(-config_.integral_limit)) {
      integral_ = clamp_abs(integral_, config_.integral_limit);
      st |= Status::integrator_clamped;
    }
    const Scalar raw = pd + integral_;
    Scalar tau = clamp_abs(raw, limit);
    if (!is_finite(tau)) {  // overflow of a huge-but-finite input: hold, within this tick's limit
      tau = clamp_abs(last_tau_, limit);
      st |= Status::non_finite_input;
    } else if (!(tau == raw)) {
      st |= Status::torque_saturated;
    }
    last_tau_ = tau;
    out.tau = tau;
    out.integral_torque = integral_;
    out.status = st;
    return out;
  }

  /// Current integral torque u_i [N m].
  const Scalar& integral_torque() const noexcept { return integral_; }
  /// Last output torque [N m].
  const Scalar& last_torque() const noexcept { return last_tau_; }

 private:
  Scalar pd_term(const Scalar& q, const Scalar& qdot, const Scalar& q_d) const noexcept {
    return -config_.kd * qdot + config_.kp * (q_d - q);
  }

  Config config_;
  bool config_ok_ = false;
  Scalar integral_ = Scalar(0);
  Scalar last_tau_ = Scalar(0);
};

}  // namespace poise
