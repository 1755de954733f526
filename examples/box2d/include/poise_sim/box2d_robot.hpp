// SPDX-License-Identifier: MIT
#pragma once

/// @file box2d_robot.hpp
/// Box2D 2.4 plant of the paper's robot in the frontal plane: two feet, two legs and a body
/// link joined by four revolute joints, standing on a flat static ground. The slope is gravity
/// tilted by alpha (eqs. 50-51), so the Box2D world frame *is* the ground frame of
/// docs/conventions.md: +x toward the left foot, +y along the ground normal, origin at the
/// ankle midpoint, y = 0 at the soles in the build pose.
///
/// The world is simulated in centimetres (SimConfig::scale = 100 units per metre; see
/// examples/box2d/README.md, "Box2D facts"): lengths, speeds and gravity x S, masses in kg, inertias x S^2, torques x S^2,
/// forces x S. All of that stays inside this adapter; every input and output here is SI and
/// in the controller's conventions.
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

#include <poise_sim/robot_model.hpp>

#include <array>
#include <cstdint>
#include <memory>
#include <string>

class b2World;
class b2Body;
class b2RevoluteJoint;

namespace poise_sim {

/// Simulation settings (SI unless stated).
struct SimConfig {
  double scale = 100.0;             ///< [units/m] Box2D length units per metre
  double dt = 0.001;                ///< [s] time step of one step() call
  int velocity_iterations = 50;     ///< Box2D solver velocity iterations per step
  int position_iterations = 10;     ///< Box2D solver position iterations per step
  double gravity = 9.81;            ///< [m/s^2] magnitude of gravity (0: weightless)
  double initial_slope = 0.0;       ///< [rad] alpha at t = 0 (set_slope() changes it)
  double phi0 = 0.0;                ///< [rad] sway angle of the build pose (ClosedChain::inverse)
  double initial_lift = 0.0;        ///< [m] soles this far above the ground at t = 0
  bool with_ground = true;          ///< false: no ground body at all (free-floating robot)
  double ground_half_length = 10.0; ///< [m] half length of the static ground box
  double fall_tilt_limit = 0.8;     ///< [rad] |body link tilt| beyond this counts as a fall
  double fall_com_height = 0.07;    ///< [m] CoM height (ground frame y) below this is a fall

  /// Empty when valid, otherwise one "field: reason" per line.
  std::string validate() const;
};

/// Reasons for fallen() (bit set).
enum FallReason : std::uint32_t {
  fall_none = 0,
  fall_contact = 1u << 0,   ///< a leg or the body link touches the ground
  fall_tilt = 1u << 1,      ///< |body tilt| > fall_tilt_limit
  fall_com_low = 1u << 2,   ///< CoM height < fall_com_height
};

/// Simulator-only truth, for logging and tests (a controller must not read it).
struct GroundTruth {
  double com_x = 0.0;                    ///< [m] whole-robot CoM (feet included), ground frame
  double com_y = 0.0;                    ///< [m]
  double com_vx = 0.0;                   ///< [m/s]
  double com_vy = 0.0;                   ///< [m/s]
  double body_tilt = 0.0;                ///< [rad] body link angle, counter-clockwise (left hip up > 0)
  double hip_mid_x = 0.0;                ///< [m] midpoint of the hips (body link CoM)
  double hip_mid_y = 0.0;                ///< [m]
  std::array<double, 2> ankle_x{};       ///< [m] ankle positions [right, left]
  std::array<double, 2> ankle_y{};       ///< [m]
  std::array<double, 2> foot_angle{};    ///< [rad] foot angles, counter-clockwise [right, left]
  std::array<double, 2> foot_lateral_force{};  ///< [N] ground-frame x force of the ground on each foot
  std::array<int, 2> contact_points{};   ///< manifold points in contact per foot [right, left]
  double kinetic_energy = 0.0;           ///< [J] all five bodies (armature included)
  double slope = 0.0;                    ///< [rad] alpha used in this step
  bool body_on_ground = false;           ///< the body link touches the ground
  bool right_leg_on_ground = false;      ///< the right leg touches the ground
  bool left_leg_on_ground = false;       ///< the left leg touches the ground
};

/// What the plant reports after a step (controller conventions, SI).
struct Sensors {
  double time = 0.0;                     ///< [s] simulated time at the end of the step
  std::array<double, 4> theta{};         ///< [rad] theta_RA, theta_RH, theta_LH, theta_LA
  std::array<double, 4> theta_dot{};     ///< [rad/s] same order
  std::array<double, 4> force{};         ///< [N] vertical (ground-normal) corner forces RO, RI, LI, LO
  std::array<double, 4> tau{};           ///< [N m] torques applied in this step (after clamping)
  std::uint32_t saturated = 0;           ///< bit i set: tau_i was clamped to the torque limit
  GroundTruth truth;                     ///< ground truth, logging / tests only
};

/// The Box2D robot. Not copyable or movable (Box2D keeps a pointer to its contact listener).
class Box2DRobot {
 public:
  /// The five bodies.
  enum class Part : int { right_foot = 0, right_leg = 1, body = 2, left_leg = 3, left_foot = 4 };

  /// Non-throwing factory: nullptr (and `*error` set, if given) on invalid input.
  static std::unique_ptr<Box2DRobot> create(const RobotParams& params,
                                            const SimConfig& config = SimConfig(),
                                            std::string* error = nullptr);

  /// Throws std::invalid_argument on invalid parameters or a build pose without a solution.
  explicit Box2DRobot(const RobotParams& params, const SimConfig& config = SimConfig());
  ~Box2DRobot();
  Box2DRobot(const Box2DRobot&) = delete;
  Box2DRobot& operator=(const Box2DRobot&) = delete;

  /// Apply the joint torques tau = [tau_RA, tau_RH, tau_LH, tau_LA] [N m] (each clamped to
  /// +-torque_limit; non-finite values count as 0), advance the world by dt and return the
  /// new sensor readings. The reference stays valid until the next step().
  const Sensors& step(const std::array<double, 4>& tau);

  /// The latest readings (at t = 0: the build pose, forces zero).
  const Sensors& sensors() const noexcept { return sensors_; }

  /// Slope alpha [rad] (gravity tilted: ground-frame gravity (-g sin alpha, -g cos alpha)).
  /// Takes effect from the next step; call it every tick to follow a schedule. A non-finite
  /// alpha or |alpha| >= pi/2 is ignored (returns false, the slope stays as it was).
  bool set_slope(double alpha);
  double slope() const noexcept { return slope_; }

  /// Lateral (ground-frame x) impulse [N s] on the body link's CoM, applied now (it shows in
  /// the velocities after the next step). Non-finite values are ignored.
  void apply_impulse(double impulse);

  /// True once a fall was detected (latched): anything but a foot touched the ground, the
  /// body link tilted beyond fall_tilt_limit or the CoM dropped below fall_com_height.
  bool fallen() const noexcept { return fall_reason_ != fall_none; }
  std::uint32_t fall_reason() const noexcept { return fall_reason_; }
  /// Time of the first fall [s]; negative while not fallen.
  double fall_time() const noexcept { return fall_time_; }

  double time() const noexcept { return sensors_.time; }
  /// The closed-chain posture of the build pose, ClosedChain::inverse(phi0) [rad].
  const std::array<double, 4>& initial_theta() const noexcept { return initial_theta_; }
  const RobotParams& params() const noexcept { return params_; }
  const SimConfig& config() const noexcept { return config_; }

  /// Raw Box2D access (drawing, special tests). Box2D units: see the file comment.
  b2World& world() noexcept;
  b2Body* body(Part part) noexcept;
  b2RevoluteJoint* joint(int index) noexcept;

 private:
  struct Impl;
  void read_sensors();
  void check_fall();

  RobotParams params_;
  SimConfig config_;
  std::unique_ptr<Impl> impl_;
  Sensors sensors_;
  std::array<double, 4> initial_theta_{};
  double slope_ = 0.0;
  std::uint32_t fall_reason_ = fall_none;
  double fall_time_ = -1.0;
};

}  // namespace poise_sim
