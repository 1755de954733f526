// SPDX-License-Identifier: MIT
#pragma once

/// @file robot_model.hpp
/// Physical parameters of the paper's robot in the frontal plane (Ito et al., Section IV.E),
/// as simulated by the Box2D plant (box2d_robot.hpp). Everything here is SI; the Box2D
/// scaling lives in the adapter only. Frames and signs: docs/conventions.md.

#include <poise/model/closed_chain.hpp>

#include <string>

namespace poise_sim {

/// Geometry, masses and actuator limits of the simulated robot (SI units throughout).
///
/// Mass model: the body link is a uniform bar 2 l_B wide with its CoM at the hip midpoint;
/// each leg a uniform rod of length L with its CoM `leg_com` above the ankle (for a uniform
/// rod leg_com = L / 2; the inertia used is always the uniform rod's, m L^2 / 12 about the
/// CoM); each foot a uniform box 2 l_f x foot_height whose sole is at the ankle's height (the
/// ankle sits at the middle of the sole, docs/conventions.md). `mass_scale` multiplies all
/// three masses (and so the inertias); the armature does not scale.
struct RobotParams {
  double body_mass = 2.5;          ///< M [kg] body link (before mass_scale)
  double leg_mass = 1.25;          ///< m [kg] each leg (before mass_scale)
  double foot_mass = 0.08;         ///< m_f [kg] each foot (before mass_scale)
  double mass_scale = 1.0;         ///< [-] multiplies body, leg and foot masses (plant mismatch)
  double leg_length = 0.20;        ///< L [m] ankle to hip
  double leg_com = 0.10;           ///< l [m] ankle to the leg's CoM
  double half_hip_width = 0.07;    ///< l_B [m] half the hip-to-hip distance
  double body_height = 0.02;       ///< [m] thickness of the body link (inertia, collision)
  double half_foot_width = 0.02;   ///< l_f [m] ankle to either sole edge
  double foot_height = 0.01;       ///< [m] foot thickness (sole at the ankle's height)
  double half_stance = 0.07;       ///< x_f [m] ankle midpoint to each ankle (= l_B: parallel legs)
  double armature = 5e-4;          ///< [kg m^2] reflected rotor inertia per joint, added to the
                                   ///< child body (ankle -> foot, hip -> leg)
  double friction = 1.0;           ///< [-] Coulomb friction coefficient foot/ground
  double torque_limit = 10.0;      ///< [N m] |tau| limit per joint (applied torques are clamped)

  /// Effective masses [kg] (mass_scale applied).
  double effective_body_mass() const noexcept { return mass_scale * body_mass; }
  double effective_leg_mass() const noexcept { return mass_scale * leg_mass; }
  double effective_foot_mass() const noexcept { return mass_scale * foot_mass; }
  /// M + 2 m + 2 m_f [kg] (mass_scale applied): the weight the feet carry is this times g.
  double total_mass() const noexcept {
    return effective_body_mass() + 2.0 * effective_leg_mass() + 2.0 * effective_foot_mass();
  }

  /// Empty when every field is valid, otherwise one "field: reason" per line.
  std::string validate() const;

  /// The poise model of the same robot. With `apply_mass_scale` false the nominal masses are
  /// used (what a controller that does not know the mismatch would assume). The foot mass is
  /// passed as ClosedChainParams::foot_mass (poise places it at the ankle; here its CoM is
  /// foot_height / 2 above the ankle).
  poise::ClosedChainParams<double> to_closed_chain_params(bool apply_mass_scale = true) const;
};

}  // namespace poise_sim
