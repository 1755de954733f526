// SPDX-License-Identifier: MIT
#pragma once

/// @file closed_chain.hpp
/// The frontal-plane closed chain of Fig. 3 (double support): two feet on the ground at
/// -x_f and +x_f, two legs of length L, a body link of width 2 l_B. One degree of freedom,
/// described by the sway angle phi (eqs. 20-25). Frames and signs: docs/conventions.md.
///
/// Joint order everywhere: theta = [theta_RA, theta_RH, theta_LH, theta_LA].

#include <poise/core/scalar.hpp>
#include <poise/core/status.hpp>
#include <poise/core/trig.hpp>
#include <poise/core/validation.hpp>

#include <Eigen/Core>

namespace poise {

/// Index of each joint in the 4-vectors theta, thetadot and tau.
enum Joint : int { right_ankle = 0, right_hip = 1, left_hip = 2, left_ankle = 3 };

/// Geometry and masses of the Fig. 3 model (run-time values). Defaults: the paper's
/// simulated robot (Section IV.E) with x_f = l_B = 0.07 m (the paper gives no x_f; see
/// docs/conventions.md and the Box2D example for the choice).
template <typename Scalar>
struct ClosedChainParams {
  Scalar body_mass = Scalar(2.5);        ///< M [kg] body link, CoM at the hip midpoint
  Scalar leg_mass = Scalar(1.25);        ///< m [kg] each leg
  Scalar foot_mass = Scalar(0);          ///< m_f [kg] each foot (0 in the paper), at its ankle
  Scalar leg_length = Scalar(0.20);      ///< L [m] ankle to hip
  Scalar leg_com = Scalar(0.10);         ///< l [m] ankle to the leg's CoM
  Scalar half_hip_width = Scalar(0.07);  ///< l_B [m] half the hip-to-hip distance
  Scalar half_foot_width = Scalar(0.02); ///< l_f [m] ankle to either sole edge
  Scalar half_stance = Scalar(0.07);     ///< x_f [m] ankle midpoint to each ankle

  /// Lengths must lie in [1e-6, 1e3] m and masses in [0, 1e6] kg: far beyond any robot, and
  /// within them no product of the kinematics and statics overflows or underflows, even in
  /// float (a denormal l_B makes the singular threshold 0, a huge L overflows L^2).
  ValidationReport validate() const noexcept {
    ValidationReport r;
    auto length = [](const Scalar& v) {
      return is_finite(v) && !(v < Scalar(1e-6)) && !(Scalar(1e3) < v);
    };
    auto mass = [](const Scalar& v) {
      return is_finite(v) && !(v < Scalar(0)) && !(Scalar(1e6) < v);
    };
    auto positive = [](const Scalar& v) { return is_finite(v) && v > Scalar(0); };
    r.require(mass(body_mass), "model.body_mass", "must be finite and in [0, 1e6] kg");
    r.require(mass(leg_mass), "model.leg_mass", "must be finite and in [0, 1e6] kg");
    r.require(mass(foot_mass), "model.foot_mass", "must be finite and in [0, 1e6] kg");
    r.require(positive(body_mass + Scalar(2) * leg_mass), "model.body_mass",
              "body plus legs must have a positive mass");
    r.require(length(leg_length), "model.leg_length", "must be finite and in [1e-6, 1e3] m");
    r.require(is_finite(leg_com) && !(leg_com < Scalar(0)) && !(leg_length < leg_com),
              "model.leg_com", "must be finite and in [0, leg_length]");
    r.require(length(half_hip_width), "model.half_hip_width", "must be finite and in [1e-6, 1e3] m");
    r.require(length(half_foot_width), "model.half_foot_width", "must be finite and in [1e-6, 1e3] m");
    r.require(length(half_stance), "model.half_stance", "must be finite and in [1e-6, 1e3] m");
    return r;
  }
};

/// Result of the Jacobian, eqs. (33)-(36).
template <typename Scalar>
struct ChainJacobian {
  Eigen::Matrix<Scalar, 4, 1> j = Eigen::Matrix<Scalar, 4, 1>::Zero();  ///< dtheta/dphi
  Scalar j1 = Scalar(0);  ///< J_1 = 2 l_B sin theta_LH (eq. 34) [m]
  Scalar j2 = Scalar(0);  ///< J_2 = L sin(theta_LH + theta_RH) (eq. 35) [m]
  Scalar j3 = Scalar(0);  ///< J_3 = 2 l_B sin theta_RH (eq. 36) [m]
  Status status = Status::ok;  ///< singular: |J_1 + J_3| below the threshold (bounded J)
};

/// Result of the inverse map phi -> theta.
template <typename Scalar>
struct ChainPosture {
  Eigen::Matrix<Scalar, 4, 1> theta = Eigen::Matrix<Scalar, 4, 1>::Zero();  ///< [rad]
  Status status = Status::ok;  ///< no_solution (theta left at zero) or out_of_range
};

/// Hip positions computed both ways of eq. (31).
template <typename Scalar>
struct ChainHips {
  Eigen::Matrix<Scalar, 2, 1> right = Eigen::Matrix<Scalar, 2, 1>::Zero();  ///< (x_RH, y_RH) via the right leg [m]
  Eigen::Matrix<Scalar, 2, 1> right_via_left = Eigen::Matrix<Scalar, 2, 1>::Zero();  ///< (x_RH, y_RH) via the left leg and body [m]
  Eigen::Matrix<Scalar, 2, 1> left = Eigen::Matrix<Scalar, 2, 1>::Zero();  ///< (x_LH, y_LH) via the left leg [m]
};

/// Kinematics of the closed chain: sway angle, CoG, closure, Jacobian, inverse map.
/// Every function is noexcept, allocation-free and scalar-generic.
template <typename Scalar>
class ClosedChain {
 public:
  using Params = ClosedChainParams<Scalar>;
  using Joints = Eigen::Matrix<Scalar, 4, 1>;
  using Vec2 = Eigen::Matrix<Scalar, 2, 1>;

  explicit ClosedChain(const Params& params = Params())
      : params_(params), params_ok_(params.validate().ok()) {}
  const Params& params() const noexcept { return params_; }
  ValidationReport validate() const noexcept { return params_.validate(); }
  /// False when the parameters failed validate(): jacobian() and inverse() then return zero
  /// with Status::invalid_config.
  bool valid() const noexcept { return params_ok_; }

  /// Eq. (25): phi = (theta_RA - theta_LA) / 2 [rad]. Halved first: finite for any finite
  /// angles (the difference of two huge values would overflow).
  static Scalar phi(const Joints& theta) noexcept {
    return theta(right_ankle) / Scalar(2) - theta(left_ankle) / Scalar(2);  // Eq. (25)
  }
  /// Eq. (28): phidot = (thetadot_RA - thetadot_LA) / 2 [rad/s] (halved first, as phi()).
  static Scalar phi_rate(const Joints& theta_dot) noexcept {
    return theta_dot(right_ankle) / Scalar(2) - theta_dot(left_ankle) / Scalar(2);  // Eq. (28)
  }
  /// Eq. (29) residual: -theta_RA + theta_RH + theta_LH - theta_LA - pi [rad] (0 when closed).
  static Scalar closure_residual(const Joints& theta) noexcept {
    return -theta(right_ankle) + theta(right_hip) + theta(left_hip) - theta(left_ankle) -
           pi<Scalar>();  // Eq. (29)
  }

  /// Eq. (23), generalised to foot mass m_f: rho = (2 m l + M L) / (2 (2 m + M + 2 m_f)) [m].
  Scalar rho() const noexcept {
    const Params& p = params_;
    return (Scalar(2) * p.leg_mass * p.leg_com + p.body_mass * p.leg_length) /
           (Scalar(2) * (Scalar(2) * p.leg_mass + p.body_mass + Scalar(2) * p.foot_mass));  // Eq. (23)
  }

  /// CoG (x_G, y_G) [m] from the ankle angles, eqs. (21)-(22).
  Vec2 cog(const Joints& theta) const noexcept {
    using std::cos;
    using std::sin;
    const Scalar half_sum = (theta(right_ankle) + theta(left_ankle)) / Scalar(2);
    const Scalar half_diff = (theta(right_ankle) - theta(left_ankle)) / Scalar(2);
    const Scalar r2 = Scalar(2) * rho();
    Vec2 g;
    g << r2 * cos(half_sum) * sin(half_diff),  // Eq. (21)
        r2 * cos(half_sum) * cos(half_diff);   // Eq. (22)
    return g;
  }

  /// Generalized gravity force G = dV/dphi [N m] of eq. (39) on level ground, V = m_total g
  /// y_G, exactly: with y_G = 2 rho cos(s) cos(phi) (eq. 22; s = (theta_RA + theta_LA) / 2,
  /// phi = (theta_RA - theta_LA) / 2) and ds/dphi = (J_RA + J_LA) / 2 from the Jacobian
  /// (eq. 33; dphi/dphi = (J_RA - J_LA) / 2 = 1),
  ///   G = m_total g 2 rho (-sin(s) cos(phi) (J_RA + J_LA) / 2 - cos(s) sin(phi)).
  /// At a singular posture J is the bounded stand-in of jacobian(); invalid parameters or
  /// non-finite angles give 0.
  Scalar gravity_force(const Joints& theta, const Scalar& g) const noexcept {
    using std::cos;
    using std::sin;
    const ChainJacobian<Scalar> jac = jacobian(theta);
    if (has(jac.status, Status::invalid_config) || has(jac.status, Status::non_finite_input))
      return Scalar(0);
    const Params& p = params_;
    const Scalar weight = g * (Scalar(2) * p.leg_mass + p.body_mass + Scalar(2) * p.foot_mass);
    const Scalar s = (theta(right_ankle) + theta(left_ankle)) / Scalar(2);
    const Scalar ph = phi(theta);
    const Scalar ds = (jac.j(right_ankle) + jac.j(left_ankle)) / Scalar(2);
    return weight * Scalar(2) * rho() *
           (Scalar(-sin(s) * cos(ph) * ds) - Scalar(cos(s) * sin(ph)));  // Eq. (39): G = dV/dphi
  }

  /// How far to one side the robot can bring its CoG in double support, quasi-statically on
  /// level ground: the largest x_G [m] (eq. 21) over the closed-chain postures of inverse()
  /// with 0 <= phi <= phi_max [rad] that are reachable from the upright posture (the interval
  /// of phi from 0 on which inverse() returns Status::ok; beyond its end the loop cannot close,
  /// |x_f sin(phi)| > l_B, or a hip leaves (0, pi)). x_G is sampled at 256 points of
  /// [0, phi_max] and at the interval's end, found by bisection (50 halvings). For the
  /// symmetric chain the reach toward -x is the same. 0 for invalid parameters, a non-finite
  /// or negative phi_max, or no posture at phi = 0. Off the hot path (validation).
  ///
  /// On a slope (`slope` [rad], the ground of eqs. 21-22 tilted by it, |slope| < pi/2) the
  /// CoG must come over the support ankle along gravity, and the uphill side is the harder
  /// one: the result is then the largest x_G cos|slope| - y_G sin|slope| [m] over the same
  /// postures, the CoG's horizontal distance from the ankle midpoint toward the uphill
  /// foot, to compare with that ankle's x_f cos|slope| (docs/robustness.md, "the chain's
  /// reach"). 0 for a non-finite slope or |slope| >= pi/2. The controller does not know the
  /// slope, so validate() uses slope 0.
  Scalar cog_reach(const Scalar& phi_max = pi<Scalar>() / Scalar(2), const Scalar& slope = Scalar(0)) const noexcept {
    using std::abs;
    using std::cos;
    using std::sin;
    if (!params_ok_ || !is_finite(phi_max) || phi_max < Scalar(0)) return Scalar(0);
    if (!is_finite(slope) || !(abs(slope) < pi<Scalar>() / Scalar(2))) return Scalar(0);
    const Scalar ca = cos(abs(slope)), sa = sin(abs(slope));
    const auto x_at = [this, &ca, &sa](const Scalar& ph) {
      const Vec2 g = cog(inverse(ph).theta);  // Eqs. (21)-(22)
      return Scalar(g(0) * ca - g(1) * sa);
    };
    if (inverse(Scalar(0)).status != Status::ok) return Scalar(0);
    constexpr int samples = 256;
    Scalar best = x_at(Scalar(0));
    Scalar ok_phi = Scalar(0);
    for (int k = 1; k <= samples; ++k) {
      const Scalar ph = phi_max * Scalar(k) / Scalar(samples);
      if (inverse(ph).status != Status::ok) {
        Scalar bad = ph;  // the interval ends in (ok_phi, bad]
        for (int it = 0; it < 50; ++it) {
          const Scalar mid = (ok_phi + bad) / Scalar(2);
          if (inverse(mid).status == Status::ok) ok_phi = mid; else bad = mid;
        }
        const Scalar x = x_at(ok_phi);
        if (best < x) best = x;
        break;
      }
      ok_phi = ph;
      const Scalar x = x_at(ph);
      if (best < x) best = x;
    }
    return best;
  }

  /// Eq. (20): phi = atan(x_G / y_G) from the CoG (equals eq. 25 for this mass model).
  Scalar phi_from_cog(const Joints& theta) const noexcept {
    using std::atan2;
    const Vec2 g = cog(theta);
    return atan2(g(0), g(1));  // Eq. (20)
  }

  /// Hip positions, eq. (31): the right hip from the right leg, again from the left leg and
  /// the body link, and the left hip from the left leg.
  ChainHips<Scalar> hips(const Joints& theta) const noexcept {
    using std::cos;
    using std::sin;
    const Params& p = params_;
    ChainHips<Scalar> h;
    h.right << -p.half_stance + p.leg_length * sin(theta(right_ankle)),
        p.leg_length * cos(theta(right_ankle));  // Eq. (31), first form
    h.left << p.half_stance - p.leg_length * sin(theta(left_ankle)),
        p.leg_length * cos(theta(left_ankle));
    const Scalar body = theta(left_hip) - theta(left_ankle);
    h.right_via_left << h.left(0) - Scalar(2) * p.half_hip_width * sin(body),
        h.left(1) - Scalar(2) * p.half_hip_width * cos(body);  // Eq. (31), second form
    return h;
  }

  /// Position residual of the loop: right hip via the right leg minus via the left leg [m].
  Vec2 position_residual(const Joints& theta) const noexcept {
    const ChainHips<Scalar> h = hips(theta);
    return h.right - h.right_via_left;
  }

  /// Status::out_of_range unless 0 < theta_RH < pi and 0 < theta_LH < pi (the range where
  /// theta is a function of phi, Section III.C); non_finite_input for NaN/Inf angles.
  static Status range_status(const Joints& theta) noexcept {
    if (!all_finite(theta)) return Status::non_finite_input;
    const Scalar p = pi<Scalar>();
    const bool ok = theta(right_hip) > Scalar(0) && theta(right_hip) < p &&
                    theta(left_hip) > Scalar(0) && theta(left_hip) < p;
    return ok ? Status::ok : Status::out_of_range;
  }

  /// Jacobian dtheta/dphi of eqs. (33)-(36). When |J_1 + J_3| < singular_threshold (default
  /// 1e-4 * 2 l_B, i.e. both hips within about 1e-4 rad of 0 or pi with opposite signs) the
  /// denominator is replaced by +-threshold and Status::singular is set: J stays bounded by
  /// 2 (|J_1| + |J_2| + |J_3|) / threshold. Non-finite angles give J = 0 and non_finite_input;
  /// invalid parameters J = 0 and invalid_config.
  ChainJacobian<Scalar> jacobian(const Joints& theta) const noexcept {
    ChainJacobian<Scalar> out;
    out.status = jacobian_into(theta, out.j, out.j1, out.j2, out.j3);
    return out;
  }

  /// The same into caller-owned storage: J (and J_1, J_2, J_3 when wanted); returns the
  /// status of ChainJacobian (J untouched on invalid_config or non_finite_input).
  Status jacobian_into(const Joints& theta, Joints& j) const noexcept {
    Scalar j1, j2, j3;
    return jacobian_into(theta, j, j1, j2, j3);
  }
  Status jacobian_into(const Joints& theta, Joints& j, Scalar& j1, Scalar& j2, Scalar& j3) const noexcept {
    if (!params_ok_) return Status::invalid_config;
    if (!all_finite(theta)) return Status::non_finite_input;
    const Params& p = params_;
    Status st = Status::ok;
    Scalar s_lh, c_lh, s_rh, c_rh;
    sin_cos(theta(left_hip), theta(right_hip), s_lh, c_lh, s_rh, c_rh);  // core/trig.hpp: the pair at once
    j1 = Scalar(2) * p.half_hip_width * s_lh;                // Eq. (34)
    j2 = p.leg_length * (s_lh * c_rh + c_lh * s_rh);         // Eq. (35): sin(theta_LH + theta_RH)
    j3 = Scalar(2) * p.half_hip_width * s_rh;                // Eq. (36)
    Scalar den = j1 + j3;
    const Scalar threshold = singular_threshold();
    if (!(threshold < den) && !(den < Scalar(-threshold))) {
      den = den < Scalar(0) ? Scalar(-threshold) : threshold;
      st = Status::singular;
    }
    const Scalar k = Scalar(2) / den;
    j << k * j1, k * (j1 - j2), k * (j2 - j3), -k * j3;  // Eq. (33)
    return st;
  }

  /// |J_1 + J_3| below which the posture counts as singular [m].
  Scalar singular_threshold() const noexcept {
    return Scalar(2e-4) * params_.half_hip_width;
  }

  /// Inverse map: the closed-chain posture with sway angle phi (solves eqs. 25, 29, 31).
  /// With sigma = (theta_RA + theta_LA) / 2, the loop closes when
  ///   L^2 sin^2(sigma) - 2 x_f L cos(phi) sin(sigma) + x_f^2 - l_B^2 = 0,
  /// whose root continuous with the upright posture is
  ///   sin(sigma) = (x_f cos(phi) - sqrt(l_B^2 - x_f^2 sin^2(phi))) / L.
  /// Status::no_solution when no real root exists (|x_f sin(phi)| > l_B or |sin sigma| > 1),
  /// Status::out_of_range when the posture leaves 0 < theta_RH, theta_LH < pi;
  /// invalid_config | no_solution for invalid parameters.
  ChainPosture<Scalar> inverse(const Scalar& phi_value) const noexcept {
    using std::asin;
    using std::atan2;
    using std::cos;
    using std::sin;
    using std::sqrt;
    ChainPosture<Scalar> out;
    if (!params_ok_) {
      out.status = Status::invalid_config | Status::no_solution;
      return out;
    }
    if (!is_finite(phi_value)) {
      out.status = Status::non_finite_input | Status::no_solution;
      return out;
    }
    const Params& p = params_;
    const Scalar xs = p.half_stance * sin(phi_value);
    const Scalar disc = p.half_hip_width * p.half_hip_width - xs * xs;
    if (disc < Scalar(0)) {
      out.status = Status::no_solution;
      return out;
    }
    const Scalar s = (p.half_stance * cos(phi_value) - sqrt(disc)) / p.leg_length;
    if (s < Scalar(-1) || Scalar(1) < s) {
      out.status = Status::no_solution;
      return out;
    }
    const Scalar sigma = asin(s);
    Joints theta;
    theta(right_ankle) = sigma + phi_value;  // Eq. (25) with theta_RA + theta_LA = 2 sigma
    theta(left_ankle) = sigma - phi_value;
    const Scalar lx = p.half_stance - p.leg_length * sin(theta(left_ankle));
    const Scalar ly = p.leg_length * cos(theta(left_ankle));
    const Scalar rx = -p.half_stance + p.leg_length * sin(theta(right_ankle));
    const Scalar ry = p.leg_length * cos(theta(right_ankle));
    // Eq. (31): right hip - left hip = -2 l_B (sin(theta_LH - theta_LA), cos(theta_LH - theta_LA)).
    theta(left_hip) = theta(left_ankle) + atan2(lx - rx, ly - ry);
    theta(right_hip) = pi<Scalar>() + theta(right_ankle) + theta(left_ankle) - theta(left_hip);  // Eq. (29)
    out.theta = theta;
    out.status = range_status(theta);
    return out;
  }

 private:
  Params params_;
  bool params_ok_ = false;
};

}  // namespace poise
