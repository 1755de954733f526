// SPDX-License-Identifier: MIT
#pragma once

/// @file plant.hpp
/// The plant concept of the simulation examples: the paper's frontal-plane robot
/// (robot_model.hpp) in some physics engine, driven by four joint torques and read back as
/// the controller's sensors (joint angles, joint rates, the four sole-edge forces) plus the
/// simulator's ground truth. The scenario runner (stepping_runner.hpp), the PD hold
/// (scenario.hpp) and the tests use only this interface; the engines implement it:
/// Box2DRobot (examples/box2d, box2d_robot.hpp) and MujocoRobot (examples/mujoco,
/// mujoco_robot.hpp). make_plant (engines.hpp) builds either.
///
/// Frames and signs (docs/conventions.md): the ground frame has +x toward the left foot, +y
/// along the ground normal, its origin at the ankle midpoint of the build pose and y = 0 at
/// the soles. The ground stays flat in every engine; the slope alpha is gravity tilted by
/// alpha, ground-frame gravity (-g sin alpha, -g cos alpha) (the paper's eqs. 50-51).
/// Joint angles are relative, what an encoder reads: theta_RA, theta_RH, theta_LH, theta_LA,
/// 0 at the ankles and pi/2 at the hips with the legs normal to a level body and flat feet;
/// tau_i is the torque of joint i with tau_i thetadot_i its mechanical power. Every value
/// here is SI.
///
/// The class is the shared half of every engine: it validates the robot and the settings,
/// solves the build pose (poise::ClosedChain::inverse), clamps the torques to the actuator
/// limit, keeps the time (an integer tick count, never a sum of dt), and detects a fall from
/// the ground truth. An engine implements advance() (one dt with given torques, then fill
/// the readings), apply_gravity() and apply_lateral_impulse(). Plants are not thread-safe;
/// one per run (runs on separate threads each have their own).

#include <poise_sim/robot_model.hpp>

#include <array>
#include <cstdint>
#include <exception>
#include <memory>
#include <optional>
#include <string>
#include <string_view>

namespace poise_sim {

/// The physics engines a plant can be built in.
enum class Engine : std::uint8_t {
  box2d = 0,   ///< Box2D 2.4 (examples/box2d): the mission's engine, the default
  mujoco = 1,  ///< MuJoCo 2.2 (examples/mujoco), when built (POISE_BUILD_MUJOCO)
};
/// "box2d" / "mujoco".
const char* engine_name(Engine engine) noexcept;
/// Inverse of engine_name (exact, lower case); std::nullopt otherwise.
std::optional<Engine> parse_engine(std::string_view name) noexcept;

/// Box2D's own settings (examples/box2d/README.md, "Box2D facts").
struct Box2DSettings {
  double scale = 100.0;          ///< [units/m] Box2D length units per metre
  int velocity_iterations = 50;  ///< Box2D solver velocity iterations per step
  int position_iterations = 10;  ///< Box2D solver position iterations per step
};

/// How a joint's armature (RobotParams::armature, a geared motor's reflected rotor inertia)
/// enters the MuJoCo model (examples/mujoco/README.md, "Armature").
enum class ArmatureModel : std::uint8_t {
  /// MuJoCo's joint `armature`: added to the joint's diagonal of the joint-space inertia,
  /// kinetic energy I_a qdot^2 / 2 with qdot the joint's relative rate (a rotor geared to
  /// the joint). The default.
  joint = 0,
  /// Added to the child body's inertia about its CoM (ankle -> foot, hip -> leg), kinetic
  /// energy I_a omega^2 / 2 with omega the child's absolute rate: what the Box2D plant does.
  child_body = 1,
};

/// MuJoCo's own settings (examples/mujoco/README.md, "Solver and contact settings", has why
/// each value).
struct MujocoSettings {
  int substeps = 1;                ///< mj_step calls per plant step (timestep = dt / substeps)
  bool elliptic_cone = true;       ///< friction cone: elliptic (true) or pyramidal
  double impratio = 10.0;          ///< frictional-to-normal constraint impedance ratio
  int noslip_iterations = 10;      ///< noslip solver iterations (0: off; the feet creep)
  int iterations = 100;            ///< main solver (Newton) iterations
  double tolerance = 1e-10;        ///< main solver tolerance
  std::array<double, 2> solref{0.005, 1.0};  ///< contact (timeconst [s], dampratio)
  std::array<double, 5> solimp{0.95, 0.99, 0.001, 0.5, 2.0};  ///< contact impedance
  double edge_radius = 0.001;      ///< [m] radius of the sole-edge contact spheres
  ArmatureModel armature = ArmatureModel::joint;
};

/// Apply "KEY=VALUE[,KEY=VALUE...]" to `settings` (the demo's --mujoco): substeps=N,
/// cone=elliptic|pyramidal, impratio=X, noslip=N (noslip_iterations), iterations=N,
/// tolerance=X, solref=TIMECONST:DAMPRATIO, solimp=D0:DWIDTH:WIDTH:MID:POWER,
/// edge_radius=M, armature=joint|body. False (and `*error`, naming the entry) on an unknown
/// key or a value that does not parse; the ranges are SimConfig::validate()'s. Never throws.
bool parse_mujoco_settings(std::string_view text, MujocoSettings& settings, std::string* error = nullptr);
/// The text form of `settings`, every key (parse_mujoco_settings reads it back).
std::string to_string(const MujocoSettings& settings);

/// Simulation settings (SI unless stated). The engine-specific ones are in `box2d` and
/// `mujoco`; a plant ignores the other engine's.
struct SimConfig {
  double dt = 0.001;                ///< [s] time step of one step() call
  double gravity = 9.81;            ///< [m/s^2] magnitude of gravity (0: weightless)
  double initial_slope = 0.0;       ///< [rad] alpha at t = 0 (set_slope() changes it)
  double phi0 = 0.0;                ///< [rad] sway angle of the build pose (ClosedChain::inverse)
  double initial_lift = 0.0;        ///< [m] soles this far above the ground at t = 0
  bool with_ground = true;          ///< false: no ground at all (free-floating robot)
  double ground_half_length = 10.0; ///< [m] half length of the ground
  double fall_tilt_limit = 0.8;     ///< [rad] |body link tilt| beyond this counts as a fall
  double fall_com_height = 0.07;    ///< [m] CoM height (ground frame y) below this is a fall
  Box2DSettings box2d;              ///< Box2D only
  MujocoSettings mujoco;            ///< MuJoCo only

  /// Empty when valid, otherwise one "field: reason" per line (both engines' settings, each
  /// on its own; mujoco_timing_error() ties MuJoCo's to dt).
  std::string validate() const;
};

/// Empty when MuJoCo's contact time constant is at least two MuJoCo timesteps (dt /
/// substeps), else the reason (MuJoCo would raise it silently). Only MuJoCo runs need it.
std::string mujoco_timing_error(const SimConfig& config);

/// Reasons for Plant::fallen() (bit set).
enum FallReason : std::uint32_t {
  fall_none = 0,
  fall_contact = 1u << 0,   ///< a leg or the body link touches the ground
  fall_tilt = 1u << 1,      ///< |body tilt| > fall_tilt_limit
  fall_com_low = 1u << 2,   ///< CoM height < fall_com_height
  /// The engine's integration failed (MuJoCo: a bad acceleration, after which it resets
  /// its state): the run is over, as after a fall.
  fall_engine = 1u << 3,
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
  /// Contact points of each foot with the ground [right, left]: Box2D's manifold points,
  /// MuJoCo's contacts of the sole-edge spheres.
  std::array<int, 2> contact_points{};
  double kinetic_energy = 0.0;           ///< [J] all five bodies (armature included)
  double slope = 0.0;                    ///< [rad] alpha used in this step
  bool body_on_ground = false;           ///< the body link touches the ground
  bool right_leg_on_ground = false;      ///< the right leg touches the ground
  bool left_leg_on_ground = false;       ///< the left leg touches the ground
  bool engine_error = false;             ///< the engine's integration failed (fall_engine)
};

/// What the plant reports after a step (controller conventions, SI).
struct Sensors {
  double time = 0.0;                     ///< [s] simulated time at the end of the step
  std::array<double, 4> theta{};         ///< [rad] theta_RA, theta_RH, theta_LH, theta_LA
  std::array<double, 4> theta_dot{};     ///< [rad/s] same order
  std::array<double, 4> force{};         ///< [N] ground-normal sole-edge forces RO, RI, LI, LO
  std::array<double, 4> tau{};           ///< [N m] torques applied in this step (after clamping)
  std::uint32_t saturated = 0;           ///< bit i set: tau_i was clamped to the torque limit
  GroundTruth truth;                     ///< ground truth, logging / tests only
};

/// The build pose of a plant: the closed chain at sway angle phi0 with flat feet, ankles at
/// x = -+x_f, y = 0 (ground frame, before SimConfig::initial_lift).
struct BuildPose {
  std::array<double, 4> theta{};  ///< [rad] the joint angles, ClosedChain::inverse(phi0)
  double leg_angle_right = 0.0;   ///< [rad] counter-clockwise tilt of the ankle->hip line from +y
  double leg_angle_left = 0.0;    ///< [rad]
  double body_angle = 0.0;        ///< [rad] body link tilt, counter-clockwise
  double hip_mid_x = 0.0;         ///< [m] hip midpoint (the body link's CoM)
  double hip_mid_y = 0.0;         ///< [m]
};

/// The build pose of `params` at sway angle `phi0`; std::nullopt (and `*error`) when the
/// chain has none there (a stance too wide for the legs, say). Never throws.
std::optional<BuildPose> solve_build_pose(const RobotParams& params, double phi0, std::string* error = nullptr);

/// The robot in one engine (see the file comment). Not copyable or movable.
class Plant {
 public:
  virtual ~Plant();
  Plant(const Plant&) = delete;
  Plant& operator=(const Plant&) = delete;

  /// Which engine simulates this plant.
  virtual Engine engine() const noexcept = 0;

  /// Apply the joint torques tau = [tau_RA, tau_RH, tau_LH, tau_LA] [N m] (each clamped to
  /// +-torque_limit; non-finite values count as 0), advance the world by dt and return the
  /// new readings. The reference stays valid until the next step().
  const Sensors& step(const std::array<double, 4>& tau);

  /// The latest readings (at t = 0: the build pose).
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
  /// body link tilted beyond fall_tilt_limit, the CoM dropped below fall_com_height or the
  /// engine failed (FallReason).
  bool fallen() const noexcept { return fall_reason_ != fall_none; }
  std::uint32_t fall_reason() const noexcept { return fall_reason_; }
  /// Time of the first fall [s]; negative while not fallen.
  double fall_time() const noexcept { return fall_time_; }

  double time() const noexcept { return sensors_.time; }
  /// The closed-chain posture of the build pose, ClosedChain::inverse(phi0) [rad].
  const std::array<double, 4>& initial_theta() const noexcept { return build_pose_.theta; }
  const RobotParams& params() const noexcept { return params_; }
  const SimConfig& config() const noexcept { return config_; }

 protected:
  /// Validates `params` and `config` and solves the build pose; throws std::invalid_argument
  /// (naming `engine_label`) when either is invalid or there is no build pose.
  Plant(const RobotParams& params, const SimConfig& config, const char* engine_label);

  /// The build pose (solve_build_pose(params, config.phi0)).
  const BuildPose& build_pose() const noexcept { return build_pose_; }

  /// One step of dt with these torques (already clamped and finite), then fill sensors_:
  /// theta, theta_dot, force and truth (time, tau and saturated are the base's).
  virtual void advance(const std::array<double, 4>& tau) = 0;
  /// Ground-frame gravity (-g sin alpha, -g cos alpha) from the next step on.
  virtual void apply_gravity(double alpha) = 0;
  /// A ground-frame x impulse [N s] on the body link's CoM (finite).
  virtual void apply_lateral_impulse(double impulse) = 0;

  /// The readings; an engine fills them in its constructor (the build pose, forces zero)
  /// and in advance().
  Sensors sensors_;

 private:
  RobotParams params_;
  SimConfig config_;
  BuildPose build_pose_;
  long long steps_ = 0;
  double slope_ = 0.0;
  std::uint32_t fall_reason_ = fall_none;
  double fall_time_ = -1.0;

  void check_fall();  // the fall bits from sensors_.truth, after every step
};

/// The engines' non-throwing factories: a `P(params, config)`, or nullptr and `*error` (if
/// given) with the exception's message.
template <typename P>
std::unique_ptr<P> make_or_report(const RobotParams& params, const SimConfig& config, std::string* error) {
  try {
    return std::make_unique<P>(params, config);
  } catch (const std::exception& e) {
    if (error != nullptr) *error = e.what();
  } catch (...) {
    if (error != nullptr) *error = "unknown error while building the robot";
  }
  return nullptr;
}

}  // namespace poise_sim
