// SPDX-License-Identifier: MIT
//
// Example 03: poise::LateralSteppingController driving a MuJoCo model straight from its
// mjModel / mjData, with MuJoCo's C API only (no poise_sim plant): what a user with a MuJoCo
// model of their own robot writes. examples/mujoco/README.md, "Your own model", explains
// each step.
//
//   poise-example-mujoco MODEL.xml [SECONDS]
//
// MODEL.xml: any frontal-plane biped whose names match the table below, e.g. the one that
// `poise-lateral-stepping --write-mjcf robot.xml` writes. Prints one line a second and a
// summary; exit code 0 when the robot stepped without a fall, 1 otherwise, 2 on bad input.
//
// Frames and signs (docs/conventions.md): poise's ground frame has +x toward the left foot
// and +y along the ground normal; in this model they are MuJoCo's x and z (y is out of the
// plane). Joint angles and torques: poise's theta_i = offset_i + sign_i * qpos_i and
// ctrl_i = tau_i (the motors' gears carry sign_i).

#include <poise/poise.hpp>

#include <mujoco/mujoco.h>

#include <array>
#include <cmath>
#include <cstdio>
#include <cstdlib>

namespace {

// ---- 1. What poise needs to know of the model: edit this for your robot ----------------
// The actuated hinges and their motors, in poise's order RA, RH, LH, LA.
constexpr std::array<const char*, 4> kJoint = {"ankle_r", "hip_r", "hip_l", "ankle_l"};
constexpr std::array<const char*, 4> kMotor = {"tau_RA", "tau_RH", "tau_LH", "tau_LA"};
// theta_i = offset_i + sign_i qpos_i: the hinges turn about -y (counter-clockwise in the
// ground frame); a hip reads 0 with its leg normal to the body link (theta = pi/2).
constexpr std::array<double, 4> kSign = {1.0, -1.0, 1.0, -1.0};
constexpr std::array<double, 4> kOffset = {0.0, 1.5707963267948966, 1.5707963267948966, 0.0};
// The feet (their body frames sit at the ankles, at the middle of the soles), right first.
constexpr std::array<const char*, 2> kFoot = {"foot_r", "foot_l"};

// The robot's dimensions and masses: poise builds every setting from them
// (make_stepping_config). These are the reference robot's (poise_sim::RobotParams).
poise::ClosedChainParams<double> robot_dimensions() {
  poise::ClosedChainParams<double> r;
  r.leg_length = 0.20;      // [m] L, ankle to hip
  r.leg_com = 0.10;         // [m] l, ankle to the leg's CoM
  r.half_hip_width = 0.07;  // [m] l_B
  r.half_foot_width = 0.02; // [m] l_f, ankle to each sole edge
  r.half_stance = 0.07;     // [m] x_f, ankle midpoint to each ankle
  r.body_mass = 2.5;        // [kg] M
  r.leg_mass = 1.25;        // [kg] m, each leg
  r.foot_mass = 0.08;       // [kg] m_f, each foot
  return r;
}

// ---- 2. The four sole-edge forces from MuJoCo's contacts ------------------------------
// poise reads each sole as two load cells at its edges, RO, RI (right foot), LI, LO (left
// foot), each the ground-normal force at x = ankle -+ l_f. From any set of contacts of a foot
// (edge spheres, a box's corners, a mesh) the equivalent pair has the same total normal force
// and the same moment about the ankle:
//   F_minus + F_plus = sum f_k,   l_f (F_plus - F_minus) = sum f_k x_k,
// x_k the contact's lateral position in the foot's frame (+x toward the left foot). The
// right foot's minus edge is RO, the left foot's is LI.
void edge_forces(const mjModel* m, const mjData* d, const std::array<int, 2>& foot, double l_f,
                 Eigen::Vector4d& out) {
  std::array<double, 2> sum{};
  std::array<double, 2> moment{};
  for (int c = 0; c < d->ncon; ++c) {
    const mjContact& con = d->contact[c];
    const int b1 = m->geom_bodyid[con.geom1];
    const int b2 = m->geom_bodyid[con.geom2];
    for (std::size_t k = 0; k < 2; ++k) {
      if (b1 != foot[k] && b2 != foot[k]) continue;
      mjtNum f[6];
      mj_contactForce(m, d, c, f);  // contact frame: normal first (from geom1 to geom2)
      const mjtNum* F = con.frame;
      // Ground-normal (world z) component of the force on the foot: on geom2 it is frame^T f.
      double fz = F[2] * f[0] + F[5] * f[1] + F[8] * f[2];
      if (b1 == foot[k]) fz = -fz;
      // The contact's lateral position in the foot's frame (xmat is row-major).
      const mjtNum* R = d->xmat + 9 * foot[k];
      const mjtNum* p = d->xpos + 3 * foot[k];
      const double dx = con.pos[0] - p[0], dy = con.pos[1] - p[1], dz = con.pos[2] - p[2];
      const double x_local = R[0] * dx + R[3] * dy + R[6] * dz;
      sum[k] += fz;
      moment[k] += fz * x_local;
    }
  }
  for (std::size_t k = 0; k < 2; ++k) {
    const double minus = 0.5 * (sum[k] - moment[k] / l_f);
    const double plus = 0.5 * (sum[k] + moment[k] / l_f);
    out(static_cast<int>(2 * k)) = minus;      // RO or LI
    out(static_cast<int>(2 * k + 1)) = plus;   // RI or LO
  }
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2) {
    std::fprintf(stderr, "usage: %s MODEL.xml [SECONDS]\n", argv[0]);
    return 2;
  }
  const double seconds = argc > 2 ? std::atof(argv[2]) : 30.0;
  char error[1000] = "";
  mjModel* m = mj_loadXML(argv[1], nullptr, error, sizeof error);
  if (m == nullptr) {
    std::fprintf(stderr, "cannot load %s: %s\n", argv[1], error);
    return 2;
  }
  mjData* d = mj_makeData(m);
  std::array<int, 4> qadr{}, vadr{}, act{};
  std::array<int, 2> foot{};
  bool names_ok = true;
  for (std::size_t i = 0; i < 4; ++i) {
    const int j = mj_name2id(m, mjOBJ_JOINT, kJoint[i]);
    act[i] = mj_name2id(m, mjOBJ_ACTUATOR, kMotor[i]);
    names_ok = names_ok && j >= 0 && act[i] >= 0;
    qadr[i] = j >= 0 ? m->jnt_qposadr[j] : 0;
    vadr[i] = j >= 0 ? m->jnt_dofadr[j] : 0;
  }
  for (std::size_t k = 0; k < 2; ++k) {
    foot[k] = mj_name2id(m, mjOBJ_BODY, kFoot[k]);
    names_ok = names_ok && foot[k] >= 0;
  }
  if (!names_ok) {
    std::fprintf(stderr, "%s lacks a joint, motor or foot named in the example's table\n", argv[1]);
    mj_deleteData(d);
    mj_deleteModel(m);
    return 2;
  }

  // ---- 3. The controller, built from the dimensions; its period is MuJoCo's timestep ----
  const poise::ClosedChainParams<double> robot = robot_dimensions();
  poise::SteppingDesign<double> design;
  design.control_period = m->opt.timestep;
  const auto config = poise::make_stepping_config(robot, 9.81, design);
  poise::LateralSteppingController<double> controller(config);
  if (!controller.valid()) {
    std::fprintf(stderr, "settings refused:\n%s", controller.validation().to_string().c_str());
    return 2;
  }

  // ---- 4. The 1 kHz loop: read mjData, update, write ctrl, step -----------------------
  // The body link (the hips' parent), for this example's fall test.
  const int trunk = m->body_parentid[m->jnt_bodyid[mj_name2id(m, mjOBJ_JOINT, kJoint[1])]];

  // ---- 4. Stand first: the controller starts on a robot at rest --------------------------
  // As at a real robot's power-on, the first tick's forces must be the stance's: the model's
  // soles start exactly on the floor, where MuJoCo's soft contacts carry nothing yet. A joint
  // PD holds the initial posture for 0.3 s while the soles settle (gains [N m/rad], [N m s/rad]
  // for RA, RH, LH, LA).
  const double kp[4] = {20.0, 80.0, 80.0, 20.0};
  const double kd[4] = {0.5, 3.0, 3.0, 0.5};
  std::array<double, 4> theta0{};
  for (std::size_t i = 0; i < 4; ++i) theta0[i] = kOffset[i] + kSign[i] * d->qpos[qadr[i]];
  for (long n = 0; n < std::lround(0.3 / m->opt.timestep); ++n) {
    for (std::size_t i = 0; i < 4; ++i) {
      const double theta = kOffset[i] + kSign[i] * d->qpos[qadr[i]];
      d->ctrl[act[i]] = kp[i] * (theta0[i] - theta) - kd[i] * kSign[i] * d->qvel[vadr[i]];
    }
    mj_step(m, d);
  }
  poise::LateralSteppingController<double>::Measurement meas;
  poise::SteppingCommand<double> command;
  const long ticks = std::lround(seconds / m->opt.timestep);
  bool fell = false;
  long n_done = 0;
  for (long n = 0; n < ticks && !fell; ++n, ++n_done) {
    for (std::size_t i = 0; i < 4; ++i) {
      const int ii = static_cast<int>(i);
      meas.theta(ii) = kOffset[i] + kSign[i] * d->qpos[qadr[i]];  // [rad] what an encoder reads
      meas.theta_dot(ii) = kSign[i] * d->qvel[vadr[i]];           // [rad/s]
    }
    edge_forces(m, d, foot, robot.half_foot_width, meas.forces);  // [N] RO, RI, LI, LO
    meas.dt = m->opt.timestep;                                    // [s]
    controller.update(meas, command);  // noexcept, no allocation
    for (std::size_t i = 0; i < 4; ++i) d->ctrl[act[i]] = command.tau(static_cast<int>(i));
    mj_step(m, d);  // its contacts and forces are this step's: the next tick reads them
    // A fall, for this example: the body link's CoM below 7 cm or the controller's safe state.
    fell = d->xipos[3 * trunk + 2] < 0.07 || command.phase == poise::Phase::safe;
    if (n % 1000 == 999) {
      std::printf("t %5.1f s  %-14s  CoP %+7.2f mm (ref %+7.2f)  phi %+.3f rad  steps %d\n",
                  static_cast<double>(n + 1) * m->opt.timestep, poise::phase_name(command.phase), command.cop * 1e3,
                  command.cop_ref * 1e3, command.phi, command.steps_completed);
    }
  }
  std::printf("%s after %.1f s: %d steps\n", fell ? "FELL" : "no fall", static_cast<double>(n_done) * m->opt.timestep,
              command.steps_completed);
  const bool stepped = !fell && command.steps_completed >= 2;
  mj_deleteData(d);
  mj_deleteModel(m);
  return stepped ? 0 : 1;
}
