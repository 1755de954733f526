// SPDX-License-Identifier: MIT
#pragma once

/// @file landing_protection.hpp
/// Landing protection: a null-space vector of eq. (38) for the ticks right after a
/// touchdown, blended by TorqueAllocator with the configured null-space policy.
///
/// Each foot's CoP sits at its ankle, except that if the newly landed foot would carry less
/// than `min_load`, the old support foot's CoP moves outward (up to `cop_fraction * l_f`)
/// until it does; the ankle torques follow from those loads (massless foot,
/// docs/conventions.md: c_R = -tau_RA / V_R, c_L = tau_LA / V_L); the hips supply the rest of
/// tau_phi (J^T tau = tau_phi, eq. 37) with their remaining freedom keeping each foot's
/// sideways force proportional to its load (SidewaysForceModel). The result tau* is
/// returned as p = tau*, so eq. (38) gives tau* for any generalized inverse. In Box2D the
/// newly landed foot unloaded and the robot fell back onto it on slopes without this.

#include <poise/control/null_space.hpp>
#include <poise/control/sideways_force_model.hpp>
#include <poise/core/scalar.hpp>
#include <poise/core/validation.hpp>
#include <poise/model/closed_chain.hpp>

#include <Eigen/Core>

namespace poise {

/// After a touchdown the newly landed foot keeps at least `min_load` by moving the old
/// support foot's CoP outward (at most `cop_fraction * l_f`): full protection for
/// `active_time`, then faded out linearly over `fade_time` (the caller fades it: LandingRequest::weight).
template <typename Scalar>
struct LandingSettings {
  Scalar min_load = Scalar(4.0);      ///< [N] >= 0, at most half the weight. Relative: 7.9 % of the weight
  Scalar cop_fraction = Scalar(0.8);  ///< [-] in (0, 1]. Already relative (of l_f)
  Scalar active_time = Scalar(1.5);   ///< [s] >= 0. Robot-independent
  Scalar fade_time = Scalar(1.5);     ///< [s] >= 0. Robot-independent

  ValidationReport validate() const noexcept {
    ValidationReport r;
    r.require(is_finite(min_load) && !(min_load < Scalar(0)), "double_support.landing.min_load", "must be finite and >= 0");
    r.require(is_finite(cop_fraction) && cop_fraction > Scalar(0) && !(Scalar(1) < cop_fraction), "double_support.landing.cop_fraction",
              "must be in (0, 1]");
    r.require(is_finite(active_time) && !(active_time < Scalar(0)), "double_support.landing.active_time", "must be finite and >= 0");
    r.require(is_finite(fade_time) && !(fade_time < Scalar(0)), "double_support.landing.fade_time", "must be finite and >= 0");
    return r;
  }
};

/// What the landing protection needs beyond NullSpaceInput, for one tick.
template <typename Scalar>
struct LandingRequest {
  /// [-] in [0, 1]: 1 full protection, 0 none (the allocator then skips it).
  Scalar weight = Scalar(0);
  int new_foot = 1;                ///< the newly landed foot: 0 right, 1 left
  Scalar cop = Scalar(0);          ///< [m] measured total CoP, +x toward the left foot
  Scalar total_load = Scalar(0);   ///< [N] measured total normal force
};

/// Settings and the computation (stateless, const noexcept).
template <typename Scalar>
struct LandingProtection {
  /// min_load [N] kept on the newly landed foot; the old foot's CoP at most cop_fraction * l_f
  /// outward (active_time and fade_time are the caller's, through LandingRequest::weight).
  LandingSettings<Scalar> settings{};
  Scalar half_stance = Scalar(0.07);  ///< x_f [m]
  Scalar half_foot_width = Scalar(0.02);  ///< l_f [m]

  /// tau* into p; false (p untouched) when the total load is below 2 min_load, the hips
  /// cannot realise the split (near-singular 2x2 system) or the result is not finite.
  bool null_space_vector(const NullSpaceInput<Scalar>& in, const SidewaysForceModel<Scalar>& model,
                         const LandingRequest<Scalar>& rq, Eigen::Matrix<Scalar, 4, 1>& p) const noexcept {
    using Vec4 = Eigen::Matrix<Scalar, 4, 1>;
    const Vec4& j = in.jacobian;
    const int n = rq.new_foot;  // new foot
    const int o = 1 - n;        // old support foot
    const Scalar total = rq.total_load;
    const Scalar min_load = settings.min_load;
    if (!(total > min_load * Scalar(2))) return false;
    const Scalar x_f = half_stance;
    const Scalar xo = o == 0 ? Scalar(-x_f) : x_f;  // ankle coordinates
    const Scalar xn = n == 0 ? Scalar(-x_f) : x_f;
    // Loads with both foot CoPs at their ankles: V_n = total (P - x_o) / (x_n - x_o).
    const Scalar pc = rq.cop;
    Scalar vn = total * (pc - xo) / (xn - xo);
    Scalar c_o = Scalar(0);  // old foot's CoP offset from its ankle, +x
    if (vn < min_load) {
      vn = min_load;
      const Scalar vo = total - vn;
      // Moment balance: vo (xo + c_o) + vn xn = total P.
      c_o = (total * pc - vn * xn) / vo - xo;
      const Scalar cmax = settings.cop_fraction * half_foot_width;
      c_o = clamp_abs(c_o, cmax);
    }
    const Scalar vo = total - vn;
    // Ankle torques from the foot CoPs: c_R = -tau_RA / V_R, c_L = tau_LA / V_L.
    Vec4 t = Vec4::Zero();
    if (o == 0) t(right_ankle) = -c_o * vo; else t(left_ankle) = c_o * vo;
    // Hips: J_RH tau_RH + J_LH tau_LH = tau_phi - J_A . tau_A (eq. 37), and H_R / V_R = H_L / V_L.
    Eigen::Matrix<Scalar, 2, 1> load;
    load(o) = vo;
    load(n) = vn;
    const SidewaysForceMap<Scalar> fm = model.map(in.theta, load);
    const Scalar rhs1 = in.tau_phi - j(right_ankle) * t(right_ankle) - j(left_ankle) * t(left_ankle);
    // H_k = g_k . tau + off_k; condition V_L H_R - V_R H_L = 0.
    const Scalar vr = load(0), vl = load(1);
    Eigen::Matrix<Scalar, 2, 2> a;
    Eigen::Matrix<Scalar, 2, 1> b;
    a(0, 0) = j(right_hip);
    a(0, 1) = j(left_hip);
    a(1, 0) = vl * fm.gain(0, right_hip) - vr * fm.gain(1, right_hip);
    a(1, 1) = vl * fm.gain(0, left_hip) - vr * fm.gain(1, left_hip);
    b(0) = rhs1;
    b(1) = -(vl * (fm.gain(0, right_ankle) * t(right_ankle) + fm.gain(0, left_ankle) * t(left_ankle) + fm.offset(0)) -
             vr * (fm.gain(1, right_ankle) * t(right_ankle) + fm.gain(1, left_ankle) * t(left_ankle) + fm.offset(1)));
    const Scalar det = a(0, 0) * a(1, 1) - a(0, 1) * a(1, 0);
    const Scalar scale = a.cwiseAbs().sum();
    if (!(scale > Scalar(0))) return false;
    const Scalar rel = (det < Scalar(0) ? Scalar(-det) : det) / (scale * scale);
    if (!(rel > Scalar(1e-9))) return false;
    t(right_hip) = (b(0) * a(1, 1) - a(0, 1) * b(1)) / det;
    t(left_hip) = (a(0, 0) * b(1) - a(1, 0) * b(0)) / det;
    if (!all_finite(t)) return false;
    p = t;
    return true;
  }

  ValidationReport validate() const noexcept {
    ValidationReport r = settings.validate();
    r.require(is_finite(half_stance) && half_stance > Scalar(0), "landing.half_stance", "must be finite and > 0");
    r.require(is_finite(half_foot_width) && half_foot_width > Scalar(0), "landing.half_foot_width",
              "must be finite and > 0");
    return r;
  }
};

/// The swing foot between its first contact and double support (single support): the hip
/// torque of that leg such that the foot's sideways force stays within the friction cone,
/// |H| <= ratio * V (ratio = a fraction of the assumed Coulomb coefficient mu).
///
/// In the air H = 0 whatever the model says (on a slope, or with a mass mismatch, the leg
/// weight term of SidewaysForceModel is off), so H is estimated as its change since the
/// last unloaded tick, whose torques `tau_air` held the leg with H = 0:
///   H ~ g_A (tau_A - tau_A,air) + g_H (tau_H - tau_H,air) + offset(V) - offset(0)
/// (the leg-weight term cancels; offset(V) - offset(0) = +-tan(theta_A) V: a leg tilted by
/// theta_A that takes load V pushes its foot sideways by V tan(theta_A) unless its torques
/// change). When |H| exceeds ratio * V the leg's hip torque is moved (its gain g_H = +-1 /
/// (L cos theta_A)) to put H on the cone's edge; the ankle torque is left as it is. Returns
/// the hip torque; `limited` tells whether it was moved.
template <typename Scalar>
Scalar friction_limited_hip_torque(const SidewaysForceModel<Scalar>& model, const Eigen::Matrix<Scalar, 4, 1>& theta,
                                   int foot, const Eigen::Matrix<Scalar, 4, 1>& tau,
                                   const Eigen::Matrix<Scalar, 4, 1>& tau_air, const Scalar& load,
                                   const Scalar& ratio, bool* limited = nullptr) noexcept {
  const int k = foot == 0 ? 0 : 1;
  const int a = k == 0 ? right_ankle : left_ankle;
  const int h = k == 0 ? right_hip : left_hip;
  if (limited != nullptr) *limited = false;
  const Scalar v = load > Scalar(0) ? load : Scalar(0);
  Eigen::Matrix<Scalar, 2, 1> loaded = Eigen::Matrix<Scalar, 2, 1>::Zero();
  loaded(k) = v;
  const SidewaysForceMap<Scalar> on = model.map(theta, loaded);
  const SidewaysForceMap<Scalar> off = model.map(theta, Eigen::Matrix<Scalar, 2, 1>::Zero());
  const Scalar gh = on.gain(k, h);
  const Scalar hs = on.gain(k, a) * (tau(a) - tau_air(a)) + gh * (tau(h) - tau_air(h)) + (on.offset(k) - off.offset(k));
  const Scalar bound = (ratio > Scalar(0) ? ratio : Scalar(0)) * v;
  Scalar target = hs;
  if (bound < hs) target = bound;
  else if (hs < Scalar(-bound)) target = Scalar(-bound);
  if (target == hs || !(gh != Scalar(0)) || !is_finite(hs)) return tau(h);
  const Scalar out = tau(h) + (target - hs) / gh;
  if (!is_finite(out)) return tau(h);
  if (limited != nullptr) *limited = true;
  return out;
}

/// A bounce: the swing foot unloaded again after its touchdown. The air reference of
/// friction_limited_hip_torque then follows the swing control's torques `tau` through a
/// first-order lag of time constant `release_time` T [s]:
///   tau_air <- tau_air + dt / (T + dt) (tau - tau_air)
/// With the reference held (T = +inf), an unloaded foot's cone is a point and its hip stays at
/// the air torque: a foot that bounced off for good hung above the ground until the single
/// support timed out (docs/robustness.md, "A bounce freezes the swing hip"). A bounce of k
/// ticks moves the reference by 1 - (T / (T + dt))^k of the difference (k dt / T for short
/// ones), so a landing that comes straight back keeps its reference. Returns false, tau_air
/// untouched, when tau is not finite, dt is not > 0 or T is not > 0 (NaN included).
template <typename Scalar>
bool release_air_reference(Eigen::Matrix<Scalar, 4, 1>& tau_air, const Eigen::Matrix<Scalar, 4, 1>& tau,
                           const Scalar& dt, const Scalar& release_time) noexcept {
  if (!(dt > Scalar(0)) || !is_finite(dt) || !(release_time > Scalar(0)) || !all_finite(tau)) return false;
  const Scalar a = dt / (release_time + dt);  // 0 for T = +inf
  tau_air += a * (tau - tau_air);
  return true;
}

}  // namespace poise
