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

#include <poise/core/scalar.hpp>
#include <poise/core/status.hpp>
#include <poise/core/validation.hpp>
#include <poise/model/closed_chain.hpp>

#include <Eigen/Core>
#include <Eigen/LU>

#include <array>

namespace poise {

// =========================================================================================
// Sideways force model
// =========================================================================================

/// Affine map of the sideways foot forces, H = gain * tau + offset (rows: right, left).
template <typename Scalar>
struct SidewaysForceMap {
  Eigen::Matrix<Scalar, 2, 4> gain = Eigen::Matrix<Scalar, 2, 4>::Zero();  ///< dH/dtau [1/m]
  Eigen::Matrix<Scalar, 2, 1> offset = Eigen::Matrix<Scalar, 2, 1>::Zero();  ///< H at tau = 0 [N]
  Status status = Status::ok;  ///< out_of_range: a leg within acos(min_cos) of horizontal
};

/// Quasi-static sideways ground force on each foot from the leg moment balance about the hip
/// (see the file comment). All members are run-time parameters.
template <typename Scalar>
struct SidewaysForceModel {
  Scalar leg_length = Scalar(0.20);   ///< L [m] ankle to hip, > 0
  Scalar leg_com = Scalar(0.10);      ///< l [m] ankle to the leg's CoM, in [0, L]
  Scalar leg_weight = Scalar(1.25 * 9.81);  ///< m g [N] weight of one leg (0: massless legs)
  Scalar foot_weight = Scalar(0);     ///< m_f g [N] weight of one foot, at its ankle
  /// |cos theta_A| is floored at this value (legs near horizontal; Status::out_of_range) so
  /// that H stays bounded [-], in (0, 1].
  Scalar min_cos = Scalar(0.01);

  /// The model of a ClosedChain; `include_leg_weight = false` gives the massless-leg estimate.
  static SidewaysForceModel from_chain(const ClosedChainParams<Scalar>& chain,
                                       const Scalar& gravity,
                                       bool include_leg_weight = true) noexcept {
    SidewaysForceModel m;
    m.leg_length = chain.leg_length;
    m.leg_com = chain.leg_com;
    m.leg_weight = include_leg_weight ? Scalar(chain.leg_mass * gravity) : Scalar(0);
    m.foot_weight = chain.foot_mass * gravity;
    return m;
  }

  ValidationReport validate() const noexcept {
    ValidationReport r;
    r.require(is_finite(leg_length) && leg_length > Scalar(0), "force_model.leg_length",
              "must be finite and > 0");
    r.require(is_finite(leg_com) && !(leg_com < Scalar(0)) && !(leg_length < leg_com),
              "force_model.leg_com", "must be finite and in [0, leg_length]");
    r.require(is_finite(leg_weight) && !(leg_weight < Scalar(0)), "force_model.leg_weight",
              "must be finite and >= 0");
    r.require(is_finite(foot_weight) && !(foot_weight < Scalar(0)), "force_model.foot_weight",
              "must be finite and >= 0");
    r.require(is_finite(min_cos) && min_cos > Scalar(0) && !(Scalar(1) < min_cos),
              "force_model.min_cos", "must be finite and in (0, 1]");
    return r;
  }

  /// H = gain * tau + offset for joint angles theta [rad] and foot loads V [N] (right, left).
  SidewaysForceMap<Scalar> map(const Eigen::Matrix<Scalar, 4, 1>& theta,
                               const Eigen::Matrix<Scalar, 2, 1>& foot_load) const noexcept {
    using std::cos;
    using std::sin;
    SidewaysForceMap<Scalar> out;
    const Scalar lever = leg_weight * (leg_length - leg_com);  // m g (L - l) [N m]
    Scalar den[2];
    Scalar s[2];
    const int ankle[2] = {right_ankle, left_ankle};
    for (int k = 0; k < 2; ++k) {
      const Scalar c = cos(theta(ankle[k]));
      s[k] = sin(theta(ankle[k]));
      Scalar cf = c;
      if (!(min_cos < c) && !(c < Scalar(-min_cos))) {
        cf = c < Scalar(0) ? Scalar(-min_cos) : min_cos;
        out.status |= Status::out_of_range;
      }
      den[k] = leg_length * cf;
    }
    // Right leg about its hip: L cos(th_RA) H_R = L sin(th_RA)(V_R - m_f g) + tau_RA + tau_RH - m g (L - l) sin(th_RA)
    out.gain(0, right_ankle) = Scalar(1) / den[0];
    out.gain(0, right_hip) = Scalar(1) / den[0];
    out.offset(0) = (leg_length * s[0] * (foot_load(0) - foot_weight) - lever * s[0]) / den[0];
    // Left leg about its hip: L cos(th_LA) H_L = -L sin(th_LA)(V_L - m_f g) - tau_LA - tau_LH + m g (L - l) sin(th_LA)
    out.gain(1, left_hip) = Scalar(-1) / den[1];
    out.gain(1, left_ankle) = Scalar(-1) / den[1];
    out.offset(1) = (-leg_length * s[1] * (foot_load(1) - foot_weight) + lever * s[1]) / den[1];
    return out;
  }

  /// Sideways force H [N] (+x, ground on foot) of each foot (right, left) for torques tau.
  Eigen::Matrix<Scalar, 2, 1> force(const Eigen::Matrix<Scalar, 4, 1>& theta,
                                    const Eigen::Matrix<Scalar, 4, 1>& tau,
                                    const Eigen::Matrix<Scalar, 2, 1>& foot_load) const noexcept {
    const SidewaysForceMap<Scalar> m = map(theta, foot_load);
    return m.gain * tau + m.offset;
  }
};

// =========================================================================================
// Generalized-inverse policies: G = (J^T)^*, J^T G = 1
// =========================================================================================

/// Minimum-norm generalized inverse of J^T: G = J / (J^T J) (the Moore-Penrose inverse of a
/// 1x4 row). Outside the singular band of ClosedChain::jacobian, J_RA - J_LA = 2 (eq. 33), so
/// J^T J >= J_RA^2 + J_LA^2 >= 2; the denominator is floored at 2, which is therefore active
/// only where ClosedChain reports Status::singular (there J -> 0 is possible and G stays
/// bounded by |J| / 2 <= 1/sqrt(2), at the cost of J^T G < 1).
struct MinimumNormInverse {
  template <typename Scalar>
  static Eigen::Matrix<Scalar, 4, 1> generalized_inverse(
      const Eigen::Matrix<Scalar, 4, 1>& j) noexcept {
    const Scalar jtj = j.squaredNorm();
    const Scalar den = jtj < Scalar(2) ? Scalar(2) : jtj;
    return j / den;  // Eq. (38): (J^T)^* = J / (J^T J)
  }
  static ValidationReport validate() noexcept { return ValidationReport(); }
};

/// Weighted minimum-norm inverse: G = W^-1 J / (J^T W^-1 J), the torque vector of least
/// sum_i w_i tau_i^2 with J^T tau = tau_phi. A larger weight puts less torque on that joint.
/// Since J_RA - J_LA = 2, J^T W^-1 J >= 4 / (w_RA + w_LA) (Cauchy-Schwarz) outside the
/// singular band; the denominator is floored there (see MinimumNormInverse).
template <typename Scalar>
struct WeightedInverse {
  /// w_i [-] relative weight of each joint (RA, RH, LH, LA), finite and > 0; only ratios matter.
  Eigen::Matrix<Scalar, 4, 1> weights = Eigen::Matrix<Scalar, 4, 1>::Ones();

  WeightedInverse() = default;
  explicit WeightedInverse(const Eigen::Matrix<Scalar, 4, 1>& w) : weights(w) {}

  ValidationReport validate() const noexcept {
    ValidationReport r;
    bool ok = true;
    for (int i = 0; i < 4; ++i) ok = ok && is_finite(weights(i)) && weights(i) > Scalar(0);
    r.require(ok, "inverse.weights", "must be finite and > 0");
    return r;
  }

  Eigen::Matrix<Scalar, 4, 1> generalized_inverse(const Eigen::Matrix<Scalar, 4, 1>& j) const noexcept {
    const Eigen::Matrix<Scalar, 4, 1> wj = j.cwiseQuotient(weights);  // W^-1 J
    const Scalar jwj = j.dot(wj);
    const Scalar floor_value = Scalar(4) / (weights(right_ankle) + weights(left_ankle));
    const Scalar den = jwj < floor_value ? floor_value : jwj;
    return wj / den;  // Eq. (38): (J^T)^* = W^-1 J / (J^T W^-1 J)
  }
};

// =========================================================================================
// Null-space policies: the vector p of eq. (38)
// =========================================================================================

/// What a null-space policy may use. Every value is finite (checked by the allocator).
template <typename Scalar>
struct NullSpaceInput {
  Eigen::Matrix<Scalar, 4, 1> theta = Eigen::Matrix<Scalar, 4, 1>::Zero();     ///< [rad] RA, RH, LH, LA
  Eigen::Matrix<Scalar, 4, 1> jacobian = Eigen::Matrix<Scalar, 4, 1>::Zero();  ///< J [rad/rad] (eq. 33)
  Scalar tau_phi = Scalar(0);                                                  ///< [N m]
  Eigen::Matrix<Scalar, 2, 1> foot_load = Eigen::Matrix<Scalar, 2, 1>::Zero(); ///< V [N] right, left, >= 0
  Scalar half_foot_width = Scalar(0.02);                                       ///< l_f [m]
  SidewaysForceModel<Scalar> force_model{};                                    ///< H(tau) model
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
/// (Schur complement with a 4x4 LDL^T factorisation of Q, allocation-free; rows and
/// columns equilibrated). Then, when an ankle torque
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
  Scalar torque_scale = Scalar(1);       ///< tau_scale [N m] normalises the hip torques, > 0
  Scalar friction_coefficient = Scalar(1);  ///< mu [-] assumed Coulomb coefficient (cost only), > 0
  /// eps [N] added to each load in both denominators (l_f (V + eps), mu (V + eps)) so that an
  /// unloaded foot gets a large but finite weight, > 0.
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
    const SidewaysForceMap<Scalar> h = in.force_map_valid ? in.force_map : in.force_model.map(in.theta, in.foot_load);
    out.status |= h.status;
    Eigen::Matrix<Scalar, 4, 4> qm = Eigen::Matrix<Scalar, 4, 4>::Zero();
    Vec4 qv = Vec4::Zero();
    const int ankle[2] = {right_ankle, left_ankle};
    const Scalar hip_term = hip_weight / (torque_scale * torque_scale);
    qm(right_hip, right_hip) = hip_term;
    qm(left_hip, left_hip) = hip_term;
    for (int k = 0; k < 2; ++k) {
      const Scalar load = in.foot_load(k) + load_epsilon;
      const Scalar cap = in.half_foot_width * load;        // l_f (V + eps) [N m]
      const Scalar fric = friction_coefficient * load;      // mu (V + eps) [N]
      qm(ankle[k], ankle[k]) += ankle_weight / (cap * cap);
      const Scalar wf = friction_weight / (fric * fric);
      const Vec4 g = h.gain.row(k).transpose();
      qm.noalias() += wf * (g * g.transpose());
      qv += (wf * h.offset(k)) * g;
    }
    Scalar q_scale = Scalar(0);
    for (int i = 0; i < 4; ++i) {
      if (q_scale < qm(i, i)) q_scale = qm(i, i);
    }
    qm /= q_scale;  // a positive factor: same minimiser
    qv /= q_scale;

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
  /// Solve the KKT system [Q J; J^T 0] [tau; nu] = [-q; tau_phi] with the marked joints fixed
  /// to the given values. Q is symmetric positive definite (positive ankle and hip weights plus
  /// the friction terms' rank-two part), so with the fixed rows and columns replaced by the
  /// identity it stays so and the system is solved through its Schur complement:
  ///   a = Q~^-1 b~,  c = Q~^-1 J~,  nu = (J~ . a - tau_phi~) / (J~ . c),  tau = a - nu c
  /// with one 4x4 LDL^T factorisation (instead of a 5x5 LU with pivoting; same solution).
  /// False when the free joints cannot produce tau_phi or the result is not finite.
  static bool solve(const Eigen::Matrix<Scalar, 4, 4>& q_in, const Eigen::Matrix<Scalar, 4, 1>& b_in,
                    const Eigen::Matrix<Scalar, 4, 1>& j_in, const Scalar& t_in,
                    const bool (&fixed)[4], const Eigen::Matrix<Scalar, 4, 1>& value,
                    Eigen::Matrix<Scalar, 4, 1>& tau) noexcept {
    using std::abs;
    Eigen::Matrix<Scalar, 4, 4> q = q_in;
    Eigen::Matrix<Scalar, 4, 1> b = b_in;
    Eigen::Matrix<Scalar, 4, 1> j = j_in;
    Scalar t = t_in;
    for (int i = 0; i < 4; ++i) {
      if (!fixed[i]) continue;
      b -= q.col(i) * value(i);
      t -= j(i) * value(i);
      q.row(i).setZero();
      q.col(i).setZero();
      q(i, i) = Scalar(1);
      b(i) = Scalar(0);
      j(i) = Scalar(0);
    }
    // LDL^T of the 4x4 SPD matrix, written out (two right-hand sides: b and J).
    Scalar l[4][4] = {};
    Scalar d[4];
    for (int c0 = 0; c0 < 4; ++c0) {
      Scalar dj = q(c0, c0);
      for (int k = 0; k < c0; ++k) dj -= l[c0][k] * l[c0][k] * d[k];
      if (!(Scalar(0) < dj)) return false;  // not positive definite (NaN included)
      d[c0] = dj;
      for (int r = c0 + 1; r < 4; ++r) {
        Scalar v = q(r, c0);
        for (int k = 0; k < c0; ++k) v -= l[r][k] * l[c0][k] * d[k];
        l[r][c0] = v / dj;
      }
    }
    Eigen::Matrix<Scalar, 4, 1> a = b;
    Eigen::Matrix<Scalar, 4, 1> c = j;
    for (int r = 1; r < 4; ++r)
      for (int k = 0; k < r; ++k) {
        a(r) -= l[r][k] * a(k);
        c(r) -= l[r][k] * c(k);
      }
    for (int r = 0; r < 4; ++r) {
      a(r) /= d[r];
      c(r) /= d[r];
    }
    for (int r = 2; r >= 0; --r)
      for (int k = r + 1; k < 4; ++k) {
        a(r) -= l[k][r] * a(k);
        c(r) -= l[k][r] * c(k);
      }
    const Scalar den = j.dot(c);  // J~^T Q~^-1 J~ > 0 unless no free joint moves phi
    if (!(Scalar(1e-12) < abs(den))) return false;
    const Scalar nu = (j.dot(a) - t) / den;
    Eigen::Matrix<Scalar, 4, 1> x = a - nu * c;
    for (int i = 0; i < 4; ++i)
      if (fixed[i]) x(i) = value(i);
    if (!all_finite(x)) return false;
    tau = x;
    return true;
  }
};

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

  /// Joint torques for tau_phi at posture theta with the measured foot loads.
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
    Status st = ClosedChain<Scalar>::range_status(in.theta);

    // Loads: clipped to >= 0; a foot under min_foot_load is unloaded.
    Feet load;
    bool loaded[2];
    for (int k = 0; k < 2; ++k) {
      load(k) = in.foot_load(k);
      if (load(k) < Scalar(0)) {
        load(k) = Scalar(0);
        st |= Status::negative_force;
      }
      loaded[k] = !(load(k) < config_.min_foot_load);
      if (!loaded[k]) st |= Status::foot_unloaded;
    }

    const ChainJacobian<Scalar> jac = chain_.jacobian(in.theta);  // Eqs. (33)-(36)
    st |= jac.status;
    const Joints& j = jac.j;
    const Joints g = inverse_.generalized_inverse(j);

    NullSpaceInput<Scalar> ns;
    ns.theta = in.theta;
    ns.jacobian = j;
    ns.tau_phi = in.tau_phi;
    ns.foot_load = load;
    ns.half_foot_width = config_.model.half_foot_width;
    ns.force_model = force_model_;
    ns.force_map = force_model_.map(in.theta, load);
    ns.force_map_valid = true;
    const NullSpaceResult<Scalar> nsr = null_space_.null_space_vector(ns);
    st |= nsr.status;
    const Joints& p = nsr.p;

    // Eq. (38): tau = (J^T)^* tau_phi + (I - (J^T)^* J^T) p  (the 4x4 projector; the paper
    // prints I - J^T (J^T)^*, a 1x1 zero).
    Joints tau = g * in.tau_phi + (p - g * j.dot(p));

    for (int i = 0; i < 4; ++i) {
      const Scalar lim = config_.torque_limit(i);
      if (lim < tau(i) || tau(i) < Scalar(-lim)) {
        tau(i) = clamp_abs(tau(i), lim);
        st |= Status::torque_saturated;
      }
    }
    if (!all_finite(tau)) {  // overflow of a huge-but-finite input
      out.status = st | Status::non_finite_input;
      out.jacobian = j;
      return out;
    }

    out.tau = tau;
    out.jacobian = j;
    out.generalized_inverse = g;
    out.null_space_vector = p;
    out.tau_phi_achieved = j.dot(tau);  // Eq. (37)
    out.ankle_limited = nsr.ankle_limited;
    out.ankle_limit_missed = nsr.ankle_limit_missed;
    // Massless-foot moment balance about the ankle: c_R = -tau_RA / V_R, c_L = +tau_LA / V_L.
    if (loaded[0]) out.foot_cop_local(0) = -tau(right_ankle) / load(0);
    if (loaded[1]) out.foot_cop_local(1) = tau(left_ankle) / load(1);
    out.foot_cop_inward << out.foot_cop_local(0), -out.foot_cop_local(1);
    const SidewaysForceMap<Scalar>& hm = ns.force_map;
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
  bool config_ok_ = false;
};

}  // namespace poise
