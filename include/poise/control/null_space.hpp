// SPDX-License-Identifier: MIT
#pragma once

/// @file null_space.hpp
/// Null-space policies of eq. (38): the vector p in tau = G tau_phi + (I - G J^T) p. A
/// policy returns p = tau* for a split tau* with J^T tau* = tau_phi, so that eq. (38) gives
/// tau* for any G (allocator_concepts.hpp gives the contract a user policy must meet).

#include <poise/core/scalar.hpp>
#include <poise/core/status.hpp>
#include <poise/core/validation.hpp>
#include <poise/control/sideways_force_model.hpp>

#include <Eigen/Core>

#include <array>

namespace poise {

/// What a null-space policy may use. Every value is finite (checked by the allocator).
template <typename Scalar>
struct NullSpaceInput {
  Eigen::Matrix<Scalar, 4, 1> theta = Eigen::Matrix<Scalar, 4, 1>::Zero();     ///< [rad] RA, RH, LH, LA
  Eigen::Matrix<Scalar, 4, 1> jacobian = Eigen::Matrix<Scalar, 4, 1>::Zero();  ///< J [rad/rad] (eq. 33)
  Scalar tau_phi = Scalar(0);                                                  ///< [N m]
  Eigen::Matrix<Scalar, 2, 1> foot_load = Eigen::Matrix<Scalar, 2, 1>::Zero(); ///< V [N] right, left, >= 0
  Scalar half_foot_width = Scalar(0.02);                                       ///< l_f [m]
  /// H(tau) model of the allocator (never null when TorqueAllocator calls the policy; a
  /// policy called by hand with nullptr uses the default model). Not copied: the model is
  /// immutable configuration.
  const SidewaysForceModel<Scalar>* force_model = nullptr;
  /// force_model.map(theta, foot_load), filled by TorqueAllocator (so a policy need not
  /// recompute it); `force_map_valid == false` when the caller did not fill it.
  SidewaysForceMap<Scalar> force_map{};
  bool force_map_valid = false;
};

/// What a null-space policy returns.
template <typename Scalar>
struct NullSpaceResult {
  Eigen::Matrix<Scalar, 4, 1> p = Eigen::Matrix<Scalar, 4, 1>::Zero();  ///< [N m] p of eq. (38)
  std::array<bool, 2> ankle_limited{};  ///< ankle torque clamped to its load limit (right, left)
  bool ankle_limit_missed = false;      ///< a limit was exceeded but the hips could not take over
  Status status = Status::ok;
};

/// p = 0: the paper's choice (eq. 38 with the plain generalized inverse).
struct ZeroNullSpace {
  template <typename Scalar>
  static NullSpaceResult<Scalar> null_space_vector(const NullSpaceInput<Scalar>& /*in*/) noexcept {
    return NullSpaceResult<Scalar>();
  }
  static ValidationReport validate() noexcept { return ValidationReport(); }
};

/// Load-aware least-squares split (docs/theory.md, "Null space p": with the paper's p = 0 the
/// unloading foot rolls over beyond a CoP of about 0.05 m). Minimises, under the virtual-work
/// constraint J^T tau = tau_phi (eq. 37),
///
///   w_a sum_feet (tau_A / (l_f (V + eps)))^2 + w_h (tau_RH^2 + tau_LH^2) / tau_s^2
///     + w_f sum_feet (H / (mu (V + eps)))^2
///
/// with H affine in tau (SidewaysForceModel), i.e. each ankle's torque relative to what its
/// foot can carry, the hip effort and each foot's friction use. The quadratic is solved in
/// closed form by a fixed-size 5x5 KKT system [Q J; J^T 0] [tau; nu] = [-q; tau_phi]
/// (Q is block-diagonal by foot: its two 2x2 blocks are inverted in closed form and the
/// system is solved by its Schur complement, allocation-free; rows and columns equilibrated). Then, when an ankle torque
/// exceeds ankle_limit_fraction * l_f * V of its foot, it is clamped to that limit and the
/// system is re-solved with that ankle fixed, so the hips carry the rest and J^T tau =
/// tau_phi stays exact (at most two passes; an ankle is not clamped when the remaining
/// joints cannot produce tau_phi: ankle_limit_missed). Returns p = tau*.
///
/// Fallback: in the singular band of ClosedChain::jacobian (detected by J_RA - J_LA != 2) or
/// for a numerically singular KKT system it returns p = 0 with Status::singular (eq. 38 then
/// gives the bounded G tau_phi).
template <typename Scalar>
struct LoadAwareSplit {
  Scalar ankle_weight = Scalar(1);       ///< w_ankle [-] weight of the ankle-use terms, > 0
  Scalar hip_weight = Scalar(1);         ///< w_hip [-] weight of the hip-effort term, > 0
  Scalar friction_weight = Scalar(1);    ///< w_friction [-] weight of the friction-use terms, >= 0
  Scalar torque_scale = Scalar(1);       ///< tau_scale [N m] normalises the hip torques, > 0. Relative: ~ W L (make_stepping_config)
  Scalar friction_coefficient = Scalar(1);  ///< mu [-] assumed Coulomb coefficient (cost only), > 0
  /// eps [N] added to each load in both denominators (l_f (V + eps), mu (V + eps)) so that an
  /// unloaded foot gets a large but finite weight, > 0. Relative: ~ the weight (make_stepping_config).
  Scalar load_epsilon = Scalar(0.5);
  /// [-] ankle torques are limited to this fraction of l_f V (the foot's capacity), in (0, 1].
  Scalar ankle_limit_fraction = Scalar(0.8);

  ValidationReport validate() const noexcept {
    ValidationReport r;
    auto positive = [](const Scalar& v) { return is_finite(v) && v > Scalar(0); };
    auto non_negative = [](const Scalar& v) { return is_finite(v) && !(v < Scalar(0)); };
    r.require(positive(ankle_weight), "split.ankle_weight", "must be finite and > 0");
    r.require(positive(hip_weight), "split.hip_weight", "must be finite and > 0");
    r.require(non_negative(friction_weight), "split.friction_weight", "must be finite and >= 0");
    r.require(positive(torque_scale), "split.torque_scale", "must be finite and > 0");
    r.require(positive(friction_coefficient), "split.friction_coefficient",
              "must be finite and > 0");
    r.require(positive(load_epsilon), "split.load_epsilon", "must be finite and > 0");
    r.require(positive(ankle_limit_fraction) && !(Scalar(1) < ankle_limit_fraction),
              "split.ankle_limit_fraction", "must be finite and in (0, 1]");
    return r;
  }

  NullSpaceResult<Scalar> null_space_vector(const NullSpaceInput<Scalar>& in) const noexcept {
    using std::abs;
    using Vec4 = Eigen::Matrix<Scalar, 4, 1>;
    NullSpaceResult<Scalar> out;

    // Equilibrate the constraint row: Jn = J / max|J_i|, tau_phi_n = tau_phi / max|J_i|.
    Scalar j_scale = Scalar(0);
    for (int i = 0; i < 4; ++i) {
      const Scalar a = abs(in.jacobian(i));
      if (j_scale < a) j_scale = a;
    }
    // Outside ClosedChain's singular band J_RA - J_LA = 2 exactly (eq. 33); inside it J is a
    // bounded stand-in and a split would need unbounded torques: fall back to p = 0.
    const Scalar band = abs(in.jacobian(right_ankle) - in.jacobian(left_ankle) - Scalar(2));
    if (!(Scalar(1e-12) < j_scale) || !(band < Scalar(1e-3))) {
      out.status = Status::singular;
      return out;
    }
    const Vec4 jn = in.jacobian / j_scale;
    const Scalar tau_phi_n = in.tau_phi / j_scale;

    // Cost tau^T Q tau + 2 q^T tau.
    SidewaysForceMap<Scalar> own{};  // only when the caller did not fill the map
    if (!in.force_map_valid)
      own = (in.force_model ? *in.force_model : SidewaysForceModel<Scalar>()).map(in.theta, in.foot_load);
    const SidewaysForceMap<Scalar>& h = in.force_map_valid ? in.force_map : own;
    out.status |= h.status;
    // H_k depends on foot k's own ankle and hip torques only (SidewaysForceModel: each leg's
    // moment balance about its hip), so each friction term adds a 2x2 block: Q is
    // block-diagonal by foot, kept as its two blocks {ankle, hip} (wf g_i g_j).
    Blocks qm;
    Vec4 qv = Vec4::Zero();
    const int ankle[2] = {right_ankle, left_ankle};
    const Scalar hip_term = hip_weight / (torque_scale * torque_scale);
    const int hip[2] = {right_hip, left_hip};
    for (int k = 0; k < 2; ++k) {
      const int a = ankle[k], b = hip[k];
      const Scalar load = in.foot_load(k) + load_epsilon;
      const Scalar cap = in.half_foot_width * load;        // l_f (V + eps) [N m]
      const Scalar fric = friction_coefficient * load;      // mu (V + eps) [N]
      const Scalar wf = friction_weight / (fric * fric);
      const Scalar ga = h.gain(k, a), gb = h.gain(k, b);
      qm.aa[k] = ankle_weight / (cap * cap) + (wf * ga) * ga;
      qm.ab[k] = (wf * ga) * gb;
      qm.bb[k] = hip_term + (wf * gb) * gb;
      const Scalar wo = wf * h.offset(k);
      qv(a) = wo * ga;
      qv(b) = wo * gb;
    }
    Scalar q_scale = Scalar(0);
    for (int k = 0; k < 2; ++k) {
      if (q_scale < qm.aa[k]) q_scale = qm.aa[k];
      if (q_scale < qm.bb[k]) q_scale = qm.bb[k];
    }
    const Scalar inv_scale = Scalar(1) / q_scale;  // a positive factor: same minimiser
    for (int k = 0; k < 2; ++k) {
      qm.aa[k] *= inv_scale;
      qm.ab[k] *= inv_scale;
      qm.bb[k] *= inv_scale;
    }
    qv *= inv_scale;

    // The KKT system [Q J; J^T 0] [tau; nu] = [-q; tau_phi] is passed as its blocks.
    const Vec4 rhs_tau = -qv;

    Vec4 limit;
    limit.setZero();
    for (int k = 0; k < 2; ++k) {
      const Scalar v = in.foot_load(k) < Scalar(0) ? Scalar(0) : in.foot_load(k);
      limit(ankle[k]) = ankle_limit_fraction * in.half_foot_width * v;  // |tau_A| <= f l_f V
    }

    bool fixed[4] = {false, false, false, false};
    Vec4 fixed_value = Vec4::Zero();
    Vec4 tau;
    if (!solve(qm, rhs_tau, jn, tau_phi_n, fixed, fixed_value, tau)) {
      out.status |= Status::singular;
      return out;
    }
    for (int pass = 0; pass < 2; ++pass) {
      bool want[4] = {fixed[0], fixed[1], fixed[2], fixed[3]};
      Vec4 want_value = fixed_value;
      bool any = false;
      for (int k = 0; k < 2; ++k) {
        const int i = ankle[k];
        if (!want[i] && limit(i) < abs(tau(i))) {
          want[i] = true;
          want_value(i) = tau(i) < Scalar(0) ? Scalar(-limit(i)) : limit(i);
          any = true;
        }
      }
      if (!any) break;
      // The free joints must still be able to produce tau_phi.
      Scalar free_j = Scalar(0);
      for (int i = 0; i < 4; ++i) {
        if (!want[i] && free_j < abs(jn(i))) free_j = abs(jn(i));
      }
      if (!(Scalar(1e-3) < free_j)) {
        // Keep only the ankle whose violation is larger, if that one alone is feasible.
        out.ankle_limit_missed = true;
        int keep = -1;
        Scalar worst = Scalar(0);
        for (int k = 0; k < 2; ++k) {
          const int i = ankle[k];
          if (want[i] && !fixed[i]) {
            const Scalar excess = abs(tau(i)) - limit(i);
            if (keep < 0 || worst < excess) {
              keep = i;
              worst = excess;
            }
          }
        }
        for (int k = 0; k < 2; ++k) {
          const int i = ankle[k];
          if (!fixed[i] && i != keep) want[i] = false;
        }
        free_j = Scalar(0);
        for (int i = 0; i < 4; ++i) {
          if (!want[i] && free_j < abs(jn(i))) free_j = abs(jn(i));
        }
        if (!(Scalar(1e-3) < free_j)) break;  // nothing feasible to clamp
      }
      Vec4 next;
      if (!solve(qm, rhs_tau, jn, tau_phi_n, want, want_value, next)) {
        out.ankle_limit_missed = true;
        break;
      }
      for (int i = 0; i < 4; ++i) fixed[i] = want[i];
      fixed_value = want_value;
      tau = next;
    }
    out.ankle_limited[0] = fixed[right_ankle];
    out.ankle_limited[1] = fixed[left_ankle];
    out.p = tau;  // p = tau*: eq. (38) then returns tau* for any generalized inverse
    return out;
  }

 private:
  /// Q of the cost, block-diagonal by foot: foot k's block over its (ankle, hip) torques is
  /// [[aa, ab], [ab, bb]] (k = 0: RA, RH; k = 1: LA, LH).
  struct Blocks {
    Scalar aa[2];
    Scalar ab[2];
    Scalar bb[2];
  };

  /// Solve the KKT system [Q J; J^T 0] [tau; nu] = [-q; tau_phi] with the marked joints fixed
  /// to the given values. Q is block-diagonal by foot and each 2x2 block is symmetric positive
  /// definite (positive ankle and hip weights plus the friction term's rank-one part), so Q's
  /// inverse is written out per block and the system is solved through its Schur complement:
  ///   a = Q~^-1 b~,  c = Q~^-1 J~,  nu = (J~ . a - tau_phi~) / (J~ . c),  tau = a - nu c
  /// where ~ removes the fixed joints (their terms moved to the right-hand side). The same
  /// solution as a 5x5 LU with pivoting, in closed form. False when a block is not positive
  /// definite, the free joints cannot produce tau_phi or the result is not finite.
  static bool solve(const Blocks& q, const Eigen::Matrix<Scalar, 4, 1>& b,
                    const Eigen::Matrix<Scalar, 4, 1>& j, const Scalar& t_in,
                    const bool (&fixed)[4], const Eigen::Matrix<Scalar, 4, 1>& value,
                    Eigen::Matrix<Scalar, 4, 1>& tau) noexcept {
    using std::abs;
    Eigen::Matrix<Scalar, 4, 1> a = Eigen::Matrix<Scalar, 4, 1>::Zero();
    Eigen::Matrix<Scalar, 4, 1> c = Eigen::Matrix<Scalar, 4, 1>::Zero();
    Scalar t = t_in;
    Scalar ja = Scalar(0);   // J~ . a
    Scalar den = Scalar(0);  // J~ . c = J~^T Q~^-1 J~ > 0 unless no free joint moves phi
    const int ankle[2] = {right_ankle, left_ankle};
    const int hip[2] = {right_hip, left_hip};
    for (int k = 0; k < 2; ++k) {
      const int ia = ankle[k], ib = hip[k];
      const bool fa = fixed[ia], fb = fixed[ib];
      if (fa) t -= j(ia) * value(ia);
      if (fb) t -= j(ib) * value(ib);
      if (!fa && !fb) {
        const Scalar det = q.aa[k] * q.bb[k] - q.ab[k] * q.ab[k];
        if (!(Scalar(0) < q.aa[k]) || !(Scalar(0) < det)) return false;  // NaN included
        const Scalar r = Scalar(1) / det;
        a(ia) = (q.bb[k] * b(ia) - q.ab[k] * b(ib)) * r;
        a(ib) = (q.aa[k] * b(ib) - q.ab[k] * b(ia)) * r;
        c(ia) = (q.bb[k] * j(ia) - q.ab[k] * j(ib)) * r;
        c(ib) = (q.aa[k] * j(ib) - q.ab[k] * j(ia)) * r;
        ja += j(ia) * a(ia) + j(ib) * a(ib);
        den += j(ia) * c(ia) + j(ib) * c(ib);
      } else if (fa != fb) {  // one joint of the foot fixed: a 1x1 block for the other
        const int free = fa ? ib : ia, held = fa ? ia : ib;
        const Scalar d = fa ? q.bb[k] : q.aa[k];
        if (!(Scalar(0) < d)) return false;
        const Scalar r = Scalar(1) / d;
        a(free) = (b(free) - q.ab[k] * value(held)) * r;
        c(free) = j(free) * r;
        ja += j(free) * a(free);
        den += j(free) * c(free);
      }
    }
    if (!(Scalar(1e-12) < abs(den))) return false;
    const Scalar nu = (ja - t) / den;
    Eigen::Matrix<Scalar, 4, 1> x = a - nu * c;
    for (int i = 0; i < 4; ++i)
      if (fixed[i]) x(i) = value(i);
    if (!all_finite(x)) return false;
    tau = x;
    return true;
  }
};

}  // namespace poise
