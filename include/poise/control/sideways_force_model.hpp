// SPDX-License-Identifier: MIT
#pragma once

/// @file sideways_force_model.hpp
/// Statics of the legs in double support: the sideways ground force H on each foot as an
/// affine function of the joint torques for measured loads (used by the load-aware split and
/// the landing protection of eq. 38, docs/theory.md).
///
/// both read p_A = -tau_A / V, and a foot can carry |tau_A| <= l_f V.
/// Sideways ground force H (+x) on each foot, from the quasi-static moment balance of each
/// leg about its hip (leg weight m g at l from the ankle, foot weight m_f g at the ankle,
/// ground force (H, V) on the foot, inertia neglected):
///   right: L cos(theta_RA) H_R = +L sin(theta_RA) (V_R - m_f g) + tau_RA + tau_RH
///                                 - m g (L - l) sin(theta_RA)
///   left:  L cos(theta_LA) H_L = -L sin(theta_LA) (V_L - m_f g) - tau_LA - tau_LH
///                                 + m g (L - l) sin(theta_LA)
/// so H is affine in tau for measured loads V (SidewaysForceModel). The model assumes gravity

#include <poise/core/scalar.hpp>
#include <poise/core/status.hpp>
#include <poise/core/trig.hpp>
#include <poise/core/validation.hpp>
#include <poise/model/closed_chain.hpp>

#include <Eigen/Core>

#include <array>

namespace poise {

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
    SidewaysForceMap<Scalar> out;
    map_into(theta, foot_load, out);
    return out;
  }

  /// The same into caller-owned storage (every entry written).
  void map_into(const Eigen::Matrix<Scalar, 4, 1>& theta, const Eigen::Matrix<Scalar, 2, 1>& foot_load,
                SidewaysForceMap<Scalar>& out) const noexcept {
    out.status = Status::ok;
    const Scalar lever = leg_weight * (leg_length - leg_com);  // m g (L - l) [N m]
    Scalar den[2];
    Scalar s[2];
    const int ankle[2] = {right_ankle, left_ankle};
    Scalar cs[2];
    sin_cos(theta(ankle[0]), theta(ankle[1]), s[0], cs[0], s[1], cs[1]);  // core/trig.hpp: the pair at once
    for (int k = 0; k < 2; ++k) {
      const Scalar c = cs[k];
      Scalar cf = c;
      if (!(min_cos < c) && !(c < Scalar(-min_cos))) {
        cf = c < Scalar(0) ? Scalar(-min_cos) : min_cos;
        out.status |= Status::out_of_range;
      }
      den[k] = leg_length * cf;
    }
    // Right leg about its hip: L cos(th_RA) H_R = L sin(th_RA)(V_R - m_f g) + tau_RA + tau_RH - m g (L - l) sin(th_RA)
    const Scalar r0 = Scalar(1) / den[0];
    out.gain(0, right_ankle) = r0;
    out.gain(0, right_hip) = r0;
    out.gain(0, left_hip) = Scalar(0);
    out.gain(0, left_ankle) = Scalar(0);
    out.offset(0) = (leg_length * s[0] * (foot_load(0) - foot_weight) - lever * s[0]) / den[0];
    // Left leg about its hip: L cos(th_LA) H_L = -L sin(th_LA)(V_L - m_f g) - tau_LA - tau_LH + m g (L - l) sin(th_LA)
    const Scalar r1 = Scalar(-1) / den[1];
    out.gain(1, right_ankle) = Scalar(0);
    out.gain(1, right_hip) = Scalar(0);
    out.gain(1, left_hip) = r1;
    out.gain(1, left_ankle) = r1;
    out.offset(1) = (-leg_length * s[1] * (foot_load(1) - foot_weight) + lever * s[1]) / den[1];
  }

  /// Sideways force H [N] (+x, ground on foot) of each foot (right, left) for torques tau.
  Eigen::Matrix<Scalar, 2, 1> force(const Eigen::Matrix<Scalar, 4, 1>& theta,
                                    const Eigen::Matrix<Scalar, 4, 1>& tau,
                                    const Eigen::Matrix<Scalar, 2, 1>& foot_load) const noexcept {
    const SidewaysForceMap<Scalar> m = map(theta, foot_load);
    return m.gain * tau + m.offset;
  }
};

}  // namespace poise
