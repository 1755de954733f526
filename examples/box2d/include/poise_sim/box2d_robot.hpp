// SPDX-License-Identifier: MIT
#pragma once

/// @file box2d_robot.hpp
/// Box2D 2.4 plant of the paper's robot in the frontal plane (a poise_sim::Plant,
/// plant.hpp): two feet, two legs and a body link joined by four revolute joints, standing
/// on a flat static ground. The slope is gravity tilted by alpha (eqs. 50-51), so the Box2D
/// world frame *is* the ground frame of docs/conventions.md: +x toward the left foot, +y
/// along the ground normal, origin at the ankle midpoint, y = 0 at the soles in the build
/// pose.
///
/// The world is simulated in centimetres (SimConfig::box2d.scale = 100 units per metre; see
/// examples/box2d/README.md, "Box2D facts"): lengths, speeds and gravity x S, masses in kg,
/// inertias x S^2, torques x S^2, forces x S. All of that stays inside this adapter; every
/// input and output here is SI and in the controller's conventions.
///
/// Joint angle / torque mapping (Box2D joint angle q = angle_B - angle_A, with reference
/// angle 0, and a Box2D torque pair +T on body B, -T on body A):
///   joint   body A  body B   theta_i          torque pair
///   RA      footR   legR     -q               T = -tau_RA
///   RH      legR    body     pi/2 + q         T = +tau_RH
///   LH      legL    body     pi/2 - q         T = -tau_LH
///   LA      footL   legL     +q               T = +tau_LA
/// i.e. theta_i = offset_i + sign_i q_i and T_i = sign_i tau_i, so that tau_i thetadot_i is
/// the mechanical power of joint i (docs/conventions.md). Joint angles are relative (what an
/// encoder reads): the ankle angles are measured from the foot, which equals the tilt from
/// the ground normal while the foot is flat.

#include <poise_sim/plant.hpp>

#include <array>
#include <memory>
#include <string>

class b2World;
class b2Body;
class b2RevoluteJoint;

namespace poise_sim {

/// The Box2D robot. Not copyable or movable (Box2D keeps a pointer to its contact listener).
class Box2DRobot final : public Plant {
 public:
  /// The five bodies.
  enum class Part : int { right_foot = 0, right_leg = 1, body = 2, left_leg = 3, left_foot = 4 };

  /// Non-throwing factory: nullptr (and `*error` set, if given) on invalid input.
  static std::unique_ptr<Box2DRobot> create(const RobotParams& params,
                                            const SimConfig& config = SimConfig(),
                                            std::string* error = nullptr);

  /// Throws std::invalid_argument on invalid parameters or a build pose without a solution.
  explicit Box2DRobot(const RobotParams& params, const SimConfig& config = SimConfig());
  ~Box2DRobot() override;

  Engine engine() const noexcept override { return Engine::box2d; }

  /// Raw Box2D access (drawing, special tests). Box2D units: see the file comment.
  b2World& world() noexcept;
  b2Body* body(Part part) noexcept;
  b2RevoluteJoint* joint(int index) noexcept;

 private:
  struct Impl;
  void advance(const std::array<double, 4>& tau) override;
  void apply_gravity(double alpha) override;
  void apply_lateral_impulse(double impulse) override;
  void read_sensors();

  std::unique_ptr<Impl> impl_;
};

}  // namespace poise_sim
