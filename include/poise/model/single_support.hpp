// SPDX-License-Identifier: MIT
#pragma once

/// @file single_support.hpp
/// Kinematics of the open chain in single support, in the *support frame*: origin at the
/// support ankle, u along the ground toward the swing foot (inward), y along the ground
/// normal. Thanks to the mirror-symmetric conventions (docs/conventions.md) the same
/// formulas serve both sides once the joints are renamed:
///
///   support on the right: (a_s, h_s, h_w, a_w) = (theta_RA, theta_RH, theta_LH, theta_LA), u = +x
///   support on the left:  (a_s, h_s, h_w, a_w) = (theta_LA, theta_LH, theta_RH, theta_RA), u = -x
///
/// Derived from eq. (31): support hip S = L (sin a_s, cos a_s); body direction angle
/// beta = h_s - a_s with swing hip W = S + 2 l_B (sin beta, -cos beta); swing-leg tilt
/// psi = h_w - pi - a_s + h_s (it equals the swing ankle angle when the swing sole is flat,
/// which is eq. (29)); swing ankle A = W + L (sin psi, -cos psi); swing sole tilt
/// psi - a_w (0 = parallel to the ground).

#include <poise/core/scalar.hpp>
#include <poise/core/status.hpp>
#include <poise/model/closed_chain.hpp>

#include <Eigen/Core>

namespace poise {

/// Joint angles (or torques) renamed for one support side.
template <typename Scalar>
struct SupportJoints {
  Scalar support_ankle = Scalar(0);  ///< a_s [rad]
  Scalar support_hip = Scalar(0);    ///< h_s [rad]
  Scalar swing_hip = Scalar(0);      ///< h_w [rad]
  Scalar swing_ankle = Scalar(0);    ///< a_w [rad]
};

/// theta -> support-frame names (left_support: support on the left foot).
template <typename Scalar>
inline SupportJoints<Scalar> to_support(const Eigen::Matrix<Scalar, 4, 1>& v, bool left_support) noexcept {
  SupportJoints<Scalar> s;
  if (left_support) {
    s.support_ankle = v(left_ankle);
    s.support_hip = v(left_hip);
    s.swing_hip = v(right_hip);
    s.swing_ankle = v(right_ankle);
  } else {
    s.support_ankle = v(right_ankle);
    s.support_hip = v(right_hip);
    s.swing_hip = v(left_hip);
    s.swing_ankle = v(left_ankle);
  }
  return s;
}

/// Support-frame names -> joint order [RA, RH, LH, LA].
template <typename Scalar>
inline Eigen::Matrix<Scalar, 4, 1> from_support(const SupportJoints<Scalar>& s, bool left_support) noexcept {
  Eigen::Matrix<Scalar, 4, 1> v;
  if (left_support) {
    v << s.swing_ankle, s.swing_hip, s.support_hip, s.support_ankle;
  } else {
    v << s.support_ankle, s.support_hip, s.swing_hip, s.swing_ankle;
  }
  return v;
}

/// Forward kinematics of the open chain in the support frame.
template <typename Scalar>
struct SingleSupportPose {
  Eigen::Matrix<Scalar, 2, 1> support_hip;   ///< S [m]
  Eigen::Matrix<Scalar, 2, 1> swing_hip;     ///< W [m]
  Eigen::Matrix<Scalar, 2, 1> swing_ankle;   ///< A [m]
  Scalar swing_leg_tilt = Scalar(0);         ///< psi [rad], inward (toward the support) positive
  Scalar swing_sole_tilt = Scalar(0);        ///< psi - a_w [rad], 0 = parallel to the ground
  Eigen::Matrix<Scalar, 2, 1> com;           ///< CoM of the whole robot [m]
};

/// Open-chain kinematics, IK of the swing ankle, and static gravity torques of the hips.
template <typename Scalar>
class SingleSupportKinematics {
 public:
  using Params = ClosedChainParams<Scalar>;
  using Vec2 = Eigen::Matrix<Scalar, 2, 1>;

  explicit SingleSupportKinematics(const Params& p = Params()) : p_(p) {}
  const Params& params() const noexcept { return p_; }

  SingleSupportPose<Scalar> pose(const SupportJoints<Scalar>& q) const noexcept {
    using std::cos;
    using std::sin;
    SingleSupportPose<Scalar> out;
    const Scalar L = p_.leg_length;
    out.support_hip << L * sin(q.support_ankle), L * cos(q.support_ankle);
    const Scalar beta = q.support_hip - q.support_ankle;
    out.swing_hip = out.support_hip;
    out.swing_hip(0) += Scalar(2) * p_.half_hip_width * sin(beta);
    out.swing_hip(1) -= Scalar(2) * p_.half_hip_width * cos(beta);
    const Scalar psi = q.swing_hip - pi<Scalar>() - q.support_ankle + q.support_hip;  // Eq. (29) generalised
    out.swing_leg_tilt = psi;
    out.swing_sole_tilt = psi - q.swing_ankle;
    out.swing_ankle = out.swing_hip;
    out.swing_ankle(0) += L * sin(psi);  // Eq. (31), mirrored
    out.swing_ankle(1) -= L * cos(psi);
    // CoM: support leg at l from its ankle, body at the hip midpoint, swing leg at l from
    // its ankle, the feet at their ankles.
    const Scalar m = p_.leg_mass, M = p_.body_mass, mf = p_.foot_mass;
    const Scalar l = p_.leg_com;
    Vec2 leg_s;
    leg_s << l * sin(q.support_ankle), l * cos(q.support_ankle);
    Vec2 leg_w = out.swing_ankle;
    leg_w(0) -= l * sin(psi);
    leg_w(1) += l * cos(psi);
    const Vec2 body = Scalar(0.5) * (out.support_hip + out.swing_hip);
    const Scalar total = Scalar(2) * (m + mf) + M;
    out.com = (m * (leg_s + leg_w) + M * body + mf * out.swing_ankle) / total;
    return out;
  }

  /// Static hip torques that hold the body and the swing leg against gravity along the
  /// ground normal (the controller does not know the slope) [N m], for the support-frame
  /// joints: tau_{h_s} = g sum_{body, swing leg, swing foot} m_i (u_i - u_S),
  /// tau_{h_w} = g sum_{swing leg, swing foot} m_i (u_i - u_W).
  void gravity_torques(const SupportJoints<Scalar>& q, const Scalar& g, Scalar& tau_support_hip,
                       Scalar& tau_swing_hip) const noexcept {
    using std::cos;
    using std::sin;
    const SingleSupportPose<Scalar> ps = pose(q);
    const Scalar psi = ps.swing_leg_tilt;
    const Scalar u_leg_w = ps.swing_ankle(0) - p_.leg_com * sin(psi);
    const Scalar u_body = Scalar(0.5) * (ps.support_hip(0) + ps.swing_hip(0));
    const Scalar m = p_.leg_mass, M = p_.body_mass, mf = p_.foot_mass;
    tau_swing_hip = g * (m * (u_leg_w - ps.swing_hip(0)) + mf * (ps.swing_ankle(0) - ps.swing_hip(0)));
    tau_support_hip = g * (M * (u_body - ps.support_hip(0)) + m * (u_leg_w - ps.support_hip(0)) +
                           mf * (ps.swing_ankle(0) - ps.support_hip(0)));
  }

  /// Hip angles that put the swing ankle at `target` (support frame, m) for the measured
  /// support-ankle angle a_s: a two-link inverse kinematics (body 2 l_B, swing leg L) on the
  /// branch continuous with the upright posture (h_w = pi - gamma, gamma in (0, pi)). When
  /// the target is out of reach it is moved to the nearest reachable distance and
  /// Status::no_solution is reported (the returned angles are still finite).
  Status swing_ik(const Scalar& support_ankle, const Vec2& target, Scalar& support_hip,
                  Scalar& swing_hip) const noexcept {
    using std::acos;
    using std::atan2;
    using std::cos;
    using std::sin;
    using std::sqrt;
    if (!is_finite(support_ankle) || !all_finite(target)) return Status::non_finite_input;
    const Scalar L = p_.leg_length;
    const Scalar b = Scalar(2) * p_.half_hip_width;
    Vec2 d = target;
    d(0) -= L * sin(support_ankle);
    d(1) -= L * cos(support_ankle);
    const Scalar d2 = d.squaredNorm();
    Scalar c = (d2 - b * b - L * L) / (Scalar(2) * b * L);
    Status st = Status::ok;
    const Scalar c_max = Scalar(0.999);
    if (c > c_max) { c = c_max; st = Status::no_solution; }
    if (c < Scalar(-c_max) || !is_finite(c)) { c = Scalar(-c_max); st = Status::no_solution; }  // NaN: inf - inf for huge lengths
    const Scalar gamma = acos(c);
    // D = R(beta) v with v = (-L sin gamma, -b - L cos gamma) and R a rotation by beta.
    const Scalar vx = -L * sin(gamma), vy = -b - L * cos(gamma);
    // R(beta) maps (0, -1) to (sin beta, -cos beta): a counter-clockwise rotation by beta.
    const Scalar beta = atan2(d(1), d(0)) - atan2(vy, vx);
    support_hip = beta + support_ankle;
    swing_hip = pi<Scalar>() - gamma;
    return st;
  }

 private:
  Params p_;
};

}  // namespace poise
