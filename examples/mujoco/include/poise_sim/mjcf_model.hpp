// SPDX-License-Identifier: MIT
#pragma once

/// @file mjcf_model.hpp
/// The paper's frontal-plane robot as a MuJoCo model (MJCF text), generated from the same
/// robot description as every plant (RobotParams, robot_model.hpp) and the simulation
/// settings (SimConfig, plant.hpp). Plain text: no MuJoCo library is needed to write it
/// (`poise-lateral-stepping --write-mjcf FILE`); MujocoRobot (mujoco_robot.hpp) loads it.
///
/// The model (examples/mujoco/README.md has the why of each choice):
/// - MuJoCo's x-z plane is the ground frame's x-y plane (docs/conventions.md): ground x =
///   MuJoCo x (toward the left foot), ground y = MuJoCo z (the ground normal); MuJoCo y is
///   out of the plane. Every hinge turns about -y, so a positive angle is counter-clockwise
///   in the ground frame, as in Box2D.
/// - Tree: world -> `body` (the body link, CoM at the hip midpoint; planar base: slides
///   `root_x`, `root_z`, hinge `root_tilt`) -> `leg_r`, `leg_l` (hinges `hip_r`, `hip_l` at
///   the hips) -> `foot_r`, `foot_l` (hinges `ankle_r`, `ankle_l` at the ankles, the middle
///   of each sole). The closed chain of the paper closes through the ground contacts.
/// - Masses and inertias as the Box2D plant: body bar 2 l_B x body_height, legs uniform
///   rods m L^2 / 12 about the CoM at leg_com above the ankle, feet boxes 2 l_f x
///   foot_height with the sole at the ankle (RobotParams). The armature per
///   MujocoSettings::armature (joint `armature`, or added to the child body's inertia).
/// - Contacts: only four spheres of radius MujocoSettings::edge_radius, resting on the sole
///   line at the sole's edges (`edge_RO`, `edge_RI`, `edge_LI`, `edge_LO`), touch the ground
///   for the feet; the legs' and the body link's boxes touch it too (a fall); the robot never
///   collides with itself. The floor is a plane at z = 0; the slope is tilted gravity.
/// - Actuators: one `motor` per joint, `gear` = the sign of the joint's mapping, so that
///   `ctrl` is poise's tau [N m] directly (RA, RH, LH, LA), `ctrlrange` the actuator limit.
/// - Joint angles: hinge `ref` values make qpos0 the build pose (ClosedChain::inverse(phi0))
///   while a hinge reads 0 with the leg normal to the body link and the foot normal to the
///   leg: theta_i = offset_i + sign_i qpos_i with offset (0, pi/2, pi/2, 0) and sign
///   (+1, -1, +1, -1) for (RA, RH, LH, LA) (mjcf_joint_sign, mjcf_joint_offset).

#include <poise_sim/plant.hpp>

#include <array>
#include <optional>
#include <string>

namespace poise_sim {

/// Names of the model's elements, for mj_name2id.
struct MjcfNames {
  /// The actuated hinges in poise's order RA, RH, LH, LA.
  static constexpr std::array<const char*, 4> joints{"ankle_r", "hip_r", "hip_l", "ankle_l"};
  /// The motors, same order.
  static constexpr std::array<const char*, 4> motors{"tau_RA", "tau_RH", "tau_LH", "tau_LA"};
  /// The sole-edge spheres in poise's force order RO, RI, LI, LO.
  static constexpr std::array<const char*, 4> edges{"edge_RO", "edge_RI", "edge_LI", "edge_LO"};
  /// Bodies.
  static constexpr const char* body = "body";
  static constexpr std::array<const char*, 2> legs{"leg_r", "leg_l"};
  static constexpr std::array<const char*, 2> feet{"foot_r", "foot_l"};
  /// Collision boxes of the body link and the legs (a contact of these is a fall).
  static constexpr const char* body_geom = "body_box";
  static constexpr std::array<const char*, 2> leg_geoms{"leg_r_box", "leg_l_box"};
  static constexpr const char* floor = "floor";
  /// The planar base's joints.
  static constexpr std::array<const char*, 3> root{"root_x", "root_z", "root_tilt"};
};

/// theta_i = mjcf_joint_offset[i] + mjcf_joint_sign[i] * qpos_i; the motor of joint i has
/// gear mjcf_joint_sign[i] (see the file comment).
constexpr std::array<double, 4> mjcf_joint_sign{1.0, -1.0, 1.0, -1.0};
constexpr std::array<double, 4> mjcf_joint_offset{0.0, 1.5707963267948966, 1.5707963267948966, 0.0};

/// The MJCF text of the robot `params` with the settings `config` (its build pose from
/// config.phi0 and config.initial_lift, gravity from config.initial_slope). std::nullopt,
/// with `*error` set if given, on invalid parameters or settings or a build pose without a
/// solution. Never throws.
std::optional<std::string> make_mjcf(const RobotParams& params, const SimConfig& config = SimConfig(),
                                     std::string* error = nullptr);

/// make_mjcf into `path`; false (and `*error`) when the model or the file fails.
bool write_mjcf(const RobotParams& params, const SimConfig& config, const std::string& path,
                std::string* error = nullptr);

}  // namespace poise_sim
