// SPDX-License-Identifier: MIT
#pragma once

/// @file torque_allocator.hpp
/// Joint torques of the double-support closed chain from the generalized force tau_phi,
/// eqs. (37)-(38):
///
///   tau_phi = J^T tau                                   (eq. 37, virtual work)
///   tau     = G tau_phi + (I - G J^T) p,   G = (J^T)^*  (eq. 38)
///
/// J = dtheta/dphi (4x1, eq. 33) comes from ClosedChain::jacobian(); G is a generalized
/// inverse of the 1x4 matrix J^T (so J^T G = 1). The paper prints the projector as
/// `I - J^T (J^T)^*`, which is the 1x1 number 1 - 1 = 0; the 4x4 projector onto the null
/// space of J^T is `I - (J^T)^* J^T = I - G J^T`, used here. For any p, J^T (I - G J^T) p = 0:
/// the null-space term does no work along the chain's motion and leaves tau_phi unchanged
/// (the total CoP depends on phi and its derivatives only); it redistributes the load among
/// the four contacts: each foot's own CoP and sideways force.
///
/// Policies (no virtual functions; each is a small struct with a const noexcept member):
/// - generalized inverse `G = inverse.generalized_inverse(J)`:
///   MinimumNormInverse (G = J / (J^T J)) and WeightedInverse<Scalar>
///   (G = W^-1 J / (J^T W^-1 J));
/// - null-space vector `p = null_space.null_space_vector(NullSpaceInput)`:
///   ZeroNullSpace (p = 0, the paper) and LoadAwareSplit<Scalar> (a load-aware least-squares
///   split tau* with J^T tau* = tau_phi, returned as p = tau*, so that eq. (38) gives tau*
///   for any G: G tau_phi + tau* - G J^T tau* = tau*).
///
/// Signs (docs/conventions.md): tau = [tau_RA, tau_RH, tau_LH, tau_LA], each positive in the
/// sense in which its angle increases (power = sum tau_i thetadot_i). For a massless foot,
/// moment balance about its ankle (at zero height) gives the foot's CoP relative to its ankle,
/// positive toward +x: right c_R = -tau_RA / V_R, left c_L = +tau_LA / V_L; positive inward
/// both read p_A = -tau_A / V, and a foot can carry |tau_A| <= l_f V.
/// Sideways ground force H (+x) on each foot, from the quasi-static moment balance of each
/// leg about its hip (leg weight m g at l from the ankle, foot weight m_f g at the ankle,
/// ground force (H, V) on the foot, inertia neglected):
///   right: L cos(theta_RA) H_R = +L sin(theta_RA) (V_R - m_f g) + tau_RA + tau_RH
///                                 - m g (L - l) sin(theta_RA)
///   left:  L cos(theta_LA) H_L = -L sin(theta_LA) (V_L - m_f g) - tau_LA - tau_LH
///                                 + m g (L - l) sin(theta_LA)
/// so H is affine in tau for measured loads V (SidewaysForceModel). The model assumes gravity
/// along -y of the ground frame; on a slope it is exact for massless legs and feet only.

#include <poise/control/generalized_inverse.hpp>
#include <poise/control/landing_protection.hpp>
#include <poise/control/null_space.hpp>
#include <poise/control/sideways_force_model.hpp>
#include <poise/core/scalar.hpp>
#include <poise/core/status.hpp>
#include <poise/core/validation.hpp>
#include <poise/model/closed_chain.hpp>

#include <Eigen/Core>

#include <array>

namespace poise {

/// Keeps each foot's ankle torque within what its sole can carry, |tau_A| <= fraction l_f V
/// (massless foot, docs/conventions.md: beyond l_f V the foot rolls over its edge), and gives
/// the excess to the same leg's hip, so that J^T tau (eq. 37) is unchanged:
/// tau_H += (tau_A - tau_A,limited) J_A / J_H. A foot whose hip has no authority
/// (|J_H| < 1e-3 |J_A|) is limited without the hand-over. Negative and non-finite loads count
/// as 0 (the ankle torque is then limited to 0).
/// Returns true when an ankle was limited. The composed controller applies it to the
/// blended torque right after a switch (LateralSteppingController's blend stage): the
/// allocator's own output already keeps these limits.
template <typename Scalar>
bool limit_ankles_to_soles(Eigen::Matrix<Scalar, 4, 1>& tau, const Eigen::Matrix<Scalar, 4, 1>& jacobian,
                           const Eigen::Matrix<Scalar, 2, 1>& foot_load, const Scalar& half_foot_width,
                           const Scalar& fraction) noexcept {
  bool limited = false;
  for (int k = 0; k < 2; ++k) {
    const int a = k == 0 ? right_ankle : left_ankle;
    const int h = k == 0 ? right_hip : left_hip;
    const Scalar v = is_finite(foot_load(k)) && Scalar(0) < foot_load(k) ? foot_load(k) : Scalar(0);
    const Scalar lim = fraction * half_foot_width * v;
    if (!(lim < abs_value(tau(a)))) continue;
    const Scalar kept = clamp_abs(tau(a), lim);
    const Scalar ja = jacobian(a), jh = jacobian(h);
    if (Scalar(1e-3) * abs_value(ja) < abs_value(jh)) tau(h) += (tau(a) - kept) * ja / jh;
    tau(a) = kept;
    limited = true;
  }
  return limited;
}

// =========================================================================================
// The allocator
// =========================================================================================

/// Configuration of a TorqueAllocator.
template <typename Scalar>
struct TorqueAllocatorConfig {
  /// Geometry and masses (L, l, l_B, l_f, x_f, M, m, m_f); defaults: the paper's robot with
  /// x_f = l_B = 0.07 m (ClosedChainParams).
  ClosedChainParams<Scalar> model{};
  /// [N m] per-joint torque limit (RA, RH, LH, LA), finite and > 0, applied last. Defaults
  /// sized for the paper's robot: a Box2D prototype of the stepping controller peaked at
  /// 0.9 N m (ankles) and 5.9 N m (hips) while stepping.
  Eigen::Matrix<Scalar, 4, 1> torque_limit =
      (Eigen::Matrix<Scalar, 4, 1>() << Scalar(2), Scalar(8), Scalar(8), Scalar(2)).finished();
  Scalar gravity = Scalar(9.81);  ///< g [m/s^2] for the leg and foot weights in the H model, >= 0
  bool leg_weight_in_force_model = true;  ///< false: massless-leg estimate of H
  /// [N] a foot with less load is unloaded: Status::foot_unloaded, its predicted CoP is 0; > 0.
  Scalar min_foot_load = Scalar(0.5);

  ValidationReport validate() const noexcept {
    ValidationReport r = model.validate();
    bool ok = true;
    for (int i = 0; i < 4; ++i) {
      ok = ok && is_finite(torque_limit(i)) && torque_limit(i) > Scalar(0);
    }
    r.require(ok, "allocator.torque_limit", "must be finite and > 0");
    r.require(is_finite(gravity) && !(gravity < Scalar(0)), "allocator.gravity",
              "must be finite and >= 0");
    r.require(is_finite(min_foot_load) && min_foot_load > Scalar(0), "allocator.min_foot_load",
              "must be finite and > 0");
    return r;
  }
};

/// One tick of input.
template <typename Scalar>
struct AllocatorInput {
  Eigen::Matrix<Scalar, 4, 1> theta = Eigen::Matrix<Scalar, 4, 1>::Zero();  ///< [rad] RA, RH, LH, LA
  Scalar tau_phi = Scalar(0);  ///< [N m] generalized force along phi (law 26)
  /// [N] vertical load of the right and left foot (CopEstimate::foot_force)
  Eigen::Matrix<Scalar, 2, 1> foot_load = Eigen::Matrix<Scalar, 2, 1>::Zero();
};

/// Output of one tick. Every field is finite whatever the input.
template <typename Scalar>
struct AllocatorOutput {
  Eigen::Matrix<Scalar, 4, 1> tau = Eigen::Matrix<Scalar, 4, 1>::Zero();  ///< [N m] joint torques
  Eigen::Matrix<Scalar, 4, 1> jacobian = Eigen::Matrix<Scalar, 4, 1>::Zero();  ///< J [rad/rad] (eq. 33)
  Eigen::Matrix<Scalar, 4, 1> generalized_inverse = Eigen::Matrix<Scalar, 4, 1>::Zero();  ///< G = (J^T)^* [rad/rad]
  Eigen::Matrix<Scalar, 4, 1> null_space_vector = Eigen::Matrix<Scalar, 4, 1>::Zero();  ///< p [N m]
  /// [m] predicted CoP of each foot relative to its ankle, +x toward the left foot (as
  /// CopEstimate::foot_cop_local): right -tau_RA / V_R, left +tau_LA / V_L; 0 if unloaded.
  Eigen::Matrix<Scalar, 2, 1> foot_cop_local = Eigen::Matrix<Scalar, 2, 1>::Zero();
  /// [m] the same, positive inward: -tau_A / V for either foot; 0 if unloaded.
  Eigen::Matrix<Scalar, 2, 1> foot_cop_inward = Eigen::Matrix<Scalar, 2, 1>::Zero();
  /// [N] estimated sideways ground force on each foot (+x), right, left (SidewaysForceModel).
  Eigen::Matrix<Scalar, 2, 1> sideways_force = Eigen::Matrix<Scalar, 2, 1>::Zero();
  Scalar tau_phi_achieved = Scalar(0);  ///< J^T tau [N m] after the limits
  std::array<bool, 2> ankle_limited{};  ///< the null-space policy clamped this ankle (right, left)
  bool ankle_limit_missed = false;  ///< an ankle exceeded its load limit and the hips could not take over
  Status status = Status::ok;
};

/// Eq. (38) with a generalized-inverse policy and a null-space policy. `update` is noexcept,
/// allocation-free and returns finite torques for any input:
/// - invalid configuration: zero torque, Status::invalid_config;
/// - NaN/Inf theta, tau_phi or load: zero torque, Status::non_finite_input;
/// - negative load: clipped to 0, Status::negative_force; load below min_foot_load:
///   Status::foot_unloaded (the split then gives that ankle no torque);
/// - hips outside (0, pi): Status::out_of_range (computed anyway);
/// - near-singular posture (J_1 + J_3 -> 0): Status::singular, bounded J and G;
/// - a torque beyond its joint limit is clamped: Status::torque_saturated.
template <typename Scalar, typename Inverse = MinimumNormInverse, typename NullSpace = ZeroNullSpace>
class TorqueAllocator {
 public:
  using Config = TorqueAllocatorConfig<Scalar>;
  using Input = AllocatorInput<Scalar>;
  using Output = AllocatorOutput<Scalar>;
  using Joints = Eigen::Matrix<Scalar, 4, 1>;
  using Feet = Eigen::Matrix<Scalar, 2, 1>;

  explicit TorqueAllocator(const Config& config = Config(), const Inverse& inverse = Inverse(),
                           const NullSpace& null_space = NullSpace())
      : config_(config), chain_(config.model), inverse_(inverse), null_space_(null_space) {
    refresh();
  }

  /// Replace the configuration. An invalid one (or invalid policies) makes every update
  /// return zero torque with Status::invalid_config until a valid one is set.
  void set_config(const Config& config) noexcept {
    config_ = config;
    chain_ = ClosedChain<Scalar>(config.model);
    refresh();
  }
  void set_inverse(const Inverse& inverse) noexcept {
    inverse_ = inverse;
    refresh();
  }
  void set_null_space(const NullSpace& null_space) noexcept {
    null_space_ = null_space;
    refresh();
  }
  const Config& config() const noexcept { return config_; }
  const Inverse& inverse() const noexcept { return inverse_; }
  const NullSpace& null_space() const noexcept { return null_space_; }
  const ClosedChain<Scalar>& chain() const noexcept { return chain_; }
  /// The sideways-force model built from the configuration.
  const SidewaysForceModel<Scalar>& force_model() const noexcept { return force_model_; }

  /// Configuration and both policies.
  ValidationReport validate() const noexcept {
    ValidationReport r = config_.validate();
    r.merge(inverse_.validate());
    r.merge(null_space_.validate());
    return r;
  }

  /// Caller-owned storage of one solve (no zeroing, no copies: the controller keeps one).
  struct Workspace {
    NullSpaceInput<Scalar> ns{};  ///< theta, J, tau_phi, loads and the force map of this tick
    Joints g = Joints::Zero();    ///< G = (J^T)^* (eq. 38)
    NullSpaceResult<Scalar> nsr{};  ///< the policy's p and flags
    bool loaded[2] = {false, false};
  };

  /// Eq. (38) with the null-space policy, blended with the landing protection when `landing`
  /// is given with a weight > 0 (p = w p_landing + (1 - w) p_policy): the composed
  /// controller's path, for input its caller has validated (finite theta, tau_phi and
  /// loads). No torque limit is applied (the caller clamps once) and no diagnostics are
  /// computed. Returns the status; `tau` is always finite: a non-finite input or result gives
  /// zero torque and Status::non_finite_input (update() checks the input first).
  Status solve(const Input& in, const LandingRequest<Scalar>* landing, Workspace& w, Joints& tau) const noexcept {
    if (!config_ok_) {
      tau.setZero();
      return Status::invalid_config;
    }
    Status st = ClosedChain<Scalar>::range_status(in.theta);

    // Loads: clipped to >= 0; a foot under min_foot_load is unloaded.
    NullSpaceInput<Scalar>& ns = w.ns;
    for (int k = 0; k < 2; ++k) {
      Scalar v = in.foot_load(k);
      if (v < Scalar(0)) {
        v = Scalar(0);
        st |= Status::negative_force;
      }
      ns.foot_load(k) = v;
      w.loaded[k] = !(v < config_.min_foot_load);
      if (!w.loaded[k]) st |= Status::foot_unloaded;
    }

    const Status js = chain_.jacobian_into(in.theta, ns.jacobian);  // Eqs. (33)-(36)
    // A non-finite posture leaves J untouched: zero it (no stale J; the split then returns
    // p = 0 and the torque is zero, flagged non_finite_input).
    if (has(js, Status::invalid_config) || has(js, Status::non_finite_input)) ns.jacobian.setZero();
    st |= js;
    ns.theta = in.theta;
    ns.tau_phi = in.tau_phi;
    ns.half_foot_width = config_.model.half_foot_width;
    ns.force_model = &force_model_;
    force_model_.map_into(in.theta, ns.foot_load, ns.force_map);
    ns.force_map_valid = true;
    const Joints& j = ns.jacobian;
    w.g = inverse_.generalized_inverse(j);
    w.nsr = null_space_.null_space_vector(ns);
    st |= w.nsr.status;
    const Joints& p = w.nsr.p;
    // Eq. (38): tau = (J^T)^* tau_phi + (I - (J^T)^* J^T) p  (the 4x4 projector; the paper
    // prints I - J^T (J^T)^*, a 1x1 zero).
    tau = w.g * in.tau_phi + (p - w.g * j.dot(p));
    if (landing != nullptr && landing->weight > Scalar(0)) {
      // The landing vector p_l meets J^T p_l = tau_phi, so eq. (38) maps it to itself and
      // eq. (38) of the blend w p_l + (1 - w) p equals the blend of the torques, computed so.
      Joints pl;
      if (landing_.null_space_vector(ns, force_model_, *landing, pl)) {
        const Scalar wl = landing->weight;
        tau = wl * pl + (Scalar(1) - wl) * tau;
      }
    }
    if (!all_finite(tau)) {  // overflow of a huge-but-finite input
      tau.setZero();
      st |= Status::non_finite_input;
    }
    return st;
  }

  /// Joint torques for tau_phi at posture theta with the measured foot loads, clamped to the
  /// joint limits, with every diagnostic of Output (the stand-alone component's path).
  Output update(const Input& in) const noexcept {
    Output out;
    if (!config_ok_) {
      out.status = Status::invalid_config;
      return out;
    }
    if (!all_finite(in.theta) || !is_finite(in.tau_phi) || !all_finite(in.foot_load)) {
      out.status = Status::non_finite_input;
      return out;
    }
    Workspace w;
    Joints tau;
    Status st = solve(in, nullptr, w, tau);
    if (has(st, Status::non_finite_input)) {  // overflow of a huge-but-finite input
      out.status = st;
      out.jacobian = w.ns.jacobian;  // J is still meaningful
      return out;
    }
    const Joints& j = w.ns.jacobian;
    for (int i = 0; i < 4; ++i) {
      const Scalar lim = config_.torque_limit(i);
      if (lim < tau(i) || tau(i) < Scalar(-lim)) {
        tau(i) = clamp_abs(tau(i), lim);
        st |= Status::torque_saturated;
      }
    }
    out.tau = tau;
    out.jacobian = j;
    out.generalized_inverse = w.g;
    out.null_space_vector = w.nsr.p;
    out.tau_phi_achieved = j.dot(tau);  // Eq. (37)
    out.ankle_limited = w.nsr.ankle_limited;
    out.ankle_limit_missed = w.nsr.ankle_limit_missed;
    // Massless-foot moment balance about the ankle: c_R = -tau_RA / V_R, c_L = +tau_LA / V_L.
    const Feet& load = w.ns.foot_load;
    if (w.loaded[0]) out.foot_cop_local(0) = -tau(right_ankle) / load(0);
    if (w.loaded[1]) out.foot_cop_local(1) = tau(left_ankle) / load(1);
    out.foot_cop_inward << out.foot_cop_local(0), -out.foot_cop_local(1);
    const SidewaysForceMap<Scalar>& hm = w.ns.force_map;
    st |= hm.status;
    out.sideways_force = hm.gain * tau + hm.offset;
    if (!all_finite(out.sideways_force) || !all_finite(out.foot_cop_local)) {  // overflow guard
      out.sideways_force.setZero();
      out.foot_cop_local.setZero();
      out.foot_cop_inward.setZero();
      st |= Status::non_finite_input;
    }
    out.status = st;
    return out;
  }

  /// The landing protection blended in by solve() (set by the composed controller).
  void set_landing_protection(const LandingProtection<Scalar>& landing) noexcept { landing_ = landing; }
  const LandingProtection<Scalar>& landing_protection() const noexcept { return landing_; }

 private:
  void refresh() noexcept {
    force_model_ = SidewaysForceModel<Scalar>::from_chain(config_.model, config_.gravity,
                                                          config_.leg_weight_in_force_model);
    config_ok_ = validate().ok();
  }

  Config config_;
  ClosedChain<Scalar> chain_;
  Inverse inverse_;
  NullSpace null_space_;
  SidewaysForceModel<Scalar> force_model_{};
  LandingProtection<Scalar> landing_{};
  bool config_ok_ = false;
};

}  // namespace poise
