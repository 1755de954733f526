// SPDX-License-Identifier: MIT
#pragma once

/// @file mujoco_robot.hpp
/// MuJoCo 2.2 plant of the paper's robot in the frontal plane (a poise_sim::Plant,
/// plant.hpp), from the MJCF that make_mjcf (mjcf_model.hpp) generates for the robot
/// description: the same robot, masses and limits as the Box2D plant (box2d_robot.hpp), in
/// an engine with another contact model (soft, convex-optimisation contacts instead of
/// Box2D's sequential impulses). Everything it exposes is SI, in the ground frame of
/// docs/conventions.md.
///
/// Readings (examples/mujoco/README.md, "Readings"):
/// - theta, theta_dot: the four hinges' qpos and qvel, mapped by mjcf_joint_offset and
///   mjcf_joint_sign;
/// - the four sole-edge forces RO, RI, LI, LO: the ground-normal (MuJoCo z) component of the
///   force the floor exerts on each edge sphere, from mj_contactForce for every contact of
///   that sphere, averaged over the substeps of the step (with one substep: the forces of
///   the step just taken, as Box2D's PostSolve impulses / dt);
/// - the truth from the bodies' poses and velocities and the kinetic energy, all after the
///   step (mj_step leaves the derived quantities at the step's start: the plant updates
///   the kinematics, the inertia and the velocities once more).
/// Torques go to the motors' ctrl (the motor gears carry the signs). The slope sets
/// mjModel::opt.gravity; a push is a force impulse / timestep on the body link's CoM for the
/// first substep of the next step (xfrc_applied).

#include <poise_sim/mjcf_model.hpp>
#include <poise_sim/plant.hpp>

#include <array>
#include <memory>
#include <string>

struct mjModel_;
struct mjData_;

namespace poise_sim {

/// The MuJoCo robot. Not copyable or movable.
class MujocoRobot final : public Plant {
 public:
  /// Non-throwing factory: nullptr (and `*error` set, if given) on invalid input or a model
  /// MuJoCo refuses.
  static std::unique_ptr<MujocoRobot> create(const RobotParams& params, const SimConfig& config = SimConfig(),
                                             std::string* error = nullptr);

  /// Throws std::invalid_argument on invalid parameters, a build pose without a solution or
  /// a model MuJoCo refuses.
  explicit MujocoRobot(const RobotParams& params, const SimConfig& config = SimConfig());
  ~MujocoRobot() override;

  Engine engine() const noexcept override { return Engine::mujoco; }

  /// The MJCF this plant was built from.
  const std::string& mjcf() const noexcept;
  /// Raw MuJoCo access (special tests, a viewer).
  const mjModel_* model() const noexcept;
  const mjData_* data() const noexcept;

 private:
  struct Impl;
  void advance(const std::array<double, 4>& tau) override;
  void apply_gravity(double alpha) override;
  void apply_lateral_impulse(double impulse) override;
  void read_sensors(const std::array<double, 4>& force_sum, const std::array<double, 2>& lateral_sum, int substeps);

  std::unique_ptr<Impl> impl_;
};

}  // namespace poise_sim
