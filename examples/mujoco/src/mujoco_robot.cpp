// SPDX-License-Identifier: MIT
#include <poise_sim/mujoco_robot.hpp>

#include <mujoco/mujoco.h>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <exception>
#include <mutex>
#include <stdexcept>

namespace poise_sim {

namespace {

/// MuJoCo prints its warnings to stdout by default, where the demo writes its JSON: send
/// them to stderr instead (once per process, and only if the program has not installed a
/// handler of its own; the counters in mjData::warning are what the plant acts on).
void route_warnings_once() {
  static std::once_flag once;
  std::call_once(once, [] {
    if (mju_user_warning == nullptr) {
      mju_user_warning = [](const char* msg) { std::fprintf(stderr, "MuJoCo warning: %s\n", msg); };
    }
  });
}

struct ModelDeleter {
  void operator()(mjModel* m) const noexcept { mj_deleteModel(m); }
};
struct DataDeleter {
  void operator()(mjData* d) const noexcept { mj_deleteData(d); }
};

/// The planar angle of a body: its x axis in the MuJoCo x-z plane, counter-clockwise.
double planar_angle(const mjData* d, int body) {
  const mjtNum* R = d->xmat + 9 * body;  // row-major: column 0 is (R[0], R[3], R[6])
  return std::atan2(R[6], R[0]);
}

}  // namespace

struct MujocoRobot::Impl {
  std::string mjcf;
  std::unique_ptr<mjModel, ModelDeleter> model;
  std::unique_ptr<mjData, DataDeleter> data;
  std::array<int, 4> qpos{};   // the actuated hinges' qpos addresses (RA, RH, LH, LA)
  std::array<int, 4> dof{};    // their dof addresses
  std::array<int, 4> motor{};  // actuator ids
  std::array<int, 4> edge{};   // sole-edge sphere geom ids (RO, RI, LI, LO)
  int body = -1;
  std::array<int, 2> leg{};
  std::array<int, 2> foot{};
  int body_geom = -1;
  std::array<int, 2> leg_geom{};
  double pending_impulse = 0.0;  // [N s] for the next step's first substep
  bool diverged = false;         // MuJoCo reset the state on a bad acceleration

  int id(mjtObj type, const char* name) const {
    const int i = mj_name2id(model.get(), type, name);
    if (i < 0) throw std::invalid_argument(std::string("MuJoCo model has no element named ") + name);
    return i;
  }
};

std::unique_ptr<MujocoRobot> MujocoRobot::create(const RobotParams& params, const SimConfig& config,
                                                 std::string* error) {
  return make_or_report<MujocoRobot>(params, config, error);
}

MujocoRobot::MujocoRobot(const RobotParams& params, const SimConfig& config)
    : Plant(params, config, "MuJoCo"), impl_(std::make_unique<Impl>()) {
  route_warnings_once();
  Impl& im = *impl_;
  std::string error;
  std::optional<std::string> text = make_mjcf(params, config, &error);
  if (!text) throw std::invalid_argument(error);
  im.mjcf = std::move(*text);

  // Load from memory through a virtual file system (MuJoCo 2.2's API for it).
  auto vfs = std::make_unique<mjVFS>();
  mj_defaultVFS(vfs.get());
  const char* name = "poise_lateral_robot.xml";
  if (mj_makeEmptyFileVFS(vfs.get(), name, static_cast<int>(im.mjcf.size())) != 0) {
    throw std::runtime_error("MuJoCo: cannot make the in-memory model file");
  }
  const int file = mj_findFileVFS(vfs.get(), name);
  std::memcpy(vfs->filedata[file], im.mjcf.data(), im.mjcf.size());
  char load_error[1024] = "";
  im.model.reset(mj_loadXML(name, vfs.get(), load_error, sizeof load_error));
  mj_deleteVFS(vfs.get());
  if (!im.model) throw std::invalid_argument(std::string("MuJoCo refused the model: ") + load_error);
  im.data.reset(mj_makeData(im.model.get()));
  if (!im.data) throw std::runtime_error("MuJoCo: mj_makeData failed");

  for (std::size_t i = 0; i < 4; ++i) {
    const int j = im.id(mjOBJ_JOINT, MjcfNames::joints[i]);
    im.qpos[i] = im.model->jnt_qposadr[j];
    im.dof[i] = im.model->jnt_dofadr[j];
    im.motor[i] = im.id(mjOBJ_ACTUATOR, MjcfNames::motors[i]);
    im.edge[i] = im.id(mjOBJ_GEOM, MjcfNames::edges[i]);
  }
  im.body = im.id(mjOBJ_BODY, MjcfNames::body);
  im.body_geom = im.id(mjOBJ_GEOM, MjcfNames::body_geom);
  for (std::size_t k = 0; k < 2; ++k) {
    im.leg[k] = im.id(mjOBJ_BODY, MjcfNames::legs[k]);
    im.foot[k] = im.id(mjOBJ_BODY, MjcfNames::feet[k]);
    im.leg_geom[k] = im.id(mjOBJ_GEOM, MjcfNames::leg_geoms[k]);
  }
  // qpos0 is the build pose (the hinges' ref), its soles exactly on the floor. MuJoCo's soft
  // contacts carry load only once compressed, so a robot started there drops into them on
  // its first steps (a contact transient the Box2D plant does not have: its ground sits at
  // the rest gap, so its build pose is the resting pose). Settle the soles first: every
  // coordinate but the body's height held at the build pose, 0.3 s, then all at rest.
  mjModel* m = im.model.get();
  mjData* d = im.data.get();
  mj_forward(m, d);
  if (config.with_ground && !(config.initial_lift > 0.0) && config.gravity > 0.0) {
    const int root_z = m->jnt_qposadr[im.id(mjOBJ_JOINT, MjcfNames::root[1])];
    const int root_z_dof = m->jnt_dofadr[im.id(mjOBJ_JOINT, MjcfNames::root[1])];
    const auto settle_steps = static_cast<int>(std::lround(0.3 / m->opt.timestep));
    for (int k = 0; k < settle_steps; ++k) {
      mj_step(m, d);
      for (int i = 0; i < m->nq; ++i)
        if (i != root_z) d->qpos[i] = m->qpos0[i];
      for (int i = 0; i < m->nv; ++i)
        if (i != root_z_dof) d->qvel[i] = 0.0;
    }
    for (int i = 0; i < m->nv; ++i) d->qvel[i] = 0.0;
    d->time = 0.0;
    mj_forward(m, d);
  }
  read_sensors({0.0, 0.0, 0.0, 0.0}, {0.0, 0.0}, 0);
}

MujocoRobot::~MujocoRobot() = default;

const std::string& MujocoRobot::mjcf() const noexcept { return impl_->mjcf; }
const mjModel_* MujocoRobot::model() const noexcept { return impl_->model.get(); }
const mjData_* MujocoRobot::data() const noexcept { return impl_->data.get(); }

void MujocoRobot::apply_gravity(double alpha) {
  const double g = config().gravity;
  mjModel* m = impl_->model.get();
  m->opt.gravity[0] = -g * std::sin(alpha);
  m->opt.gravity[1] = 0.0;
  m->opt.gravity[2] = -g * std::cos(alpha);
}

void MujocoRobot::apply_lateral_impulse(double impulse) { impl_->pending_impulse += impulse; }

void MujocoRobot::advance(const std::array<double, 4>& tau) {
  Impl& im = *impl_;
  mjModel* m = im.model.get();
  mjData* d = im.data.get();
  for (std::size_t i = 0; i < 4; ++i) d->ctrl[im.motor[i]] = tau[i];
  const int substeps = config().mujoco.substeps;
  std::array<double, 4> force_sum{};
  std::array<double, 2> lateral_sum{};
  mjtNum* push = d->xfrc_applied + 6 * im.body;
  for (int k = 0; k < substeps; ++k) {
    push[0] = k == 0 ? im.pending_impulse / m->opt.timestep : 0.0;
    mj_step(m, d);
    if (d->warning[mjWARN_BADQACC].number > 0) im.diverged = true;
    // The contacts and forces of the substep just taken (mj_step computes them at its
    // start, then integrates).
    for (int c = 0; c < d->ncon; ++c) {
      const mjContact& con = d->contact[c];
      for (std::size_t e = 0; e < 4; ++e) {
        if (con.geom1 != im.edge[e] && con.geom2 != im.edge[e]) continue;
        mjtNum f[6];
        mj_contactForce(m, d, c, f);
        // World force on geom2 = frame^T f (rows of frame: normal, tangent 1, tangent 2).
        const mjtNum* F = con.frame;
        double wx = F[0] * f[0] + F[3] * f[1] + F[6] * f[2];
        double wz = F[2] * f[0] + F[5] * f[1] + F[8] * f[2];
        if (con.geom1 == im.edge[e]) {  // the force on the edge sphere is the opposite
          wx = -wx;
          wz = -wz;
        }
        force_sum[e] += wz;
        lateral_sum[e / 2] += wx;
      }
    }
  }
  push[0] = 0.0;
  im.pending_impulse = 0.0;
  // mj_step integrates qpos and qvel but leaves the quantities derived from them (body
  // poses, velocities, the inertia and so the energy) at the step's start: bring those to
  // the new state for the truth. The contacts and their forces stay the step's own.
  mj_kinematics(m, d);
  mj_comPos(m, d);
  mj_crb(m, d);
  mj_comVel(m, d);
  mj_energyVel(m, d);
  read_sensors(force_sum, lateral_sum, substeps);
}

void MujocoRobot::read_sensors(const std::array<double, 4>& force_sum, const std::array<double, 2>& lateral_sum,
                               int substeps) {
  Impl& im = *impl_;
  const mjModel* m = im.model.get();
  const mjData* d = im.data.get();
  Sensors& s = sensors_;
  for (std::size_t i = 0; i < 4; ++i) {
    s.theta[i] = mjcf_joint_offset[i] + mjcf_joint_sign[i] * d->qpos[im.qpos[i]];
    s.theta_dot[i] = mjcf_joint_sign[i] * d->qvel[im.dof[i]];
  }
  const double inv = substeps > 0 ? 1.0 / substeps : 0.0;
  for (std::size_t c = 0; c < 4; ++c) s.force[c] = force_sum[c] * inv;

  GroundTruth& g = s.truth;
  g.slope = slope();
  double mt = 0.0, cx = 0.0, cz = 0.0, vx = 0.0, vz = 0.0;
  for (int b = 1; b < m->nbody; ++b) {  // body 0 is the world
    const double mb = m->body_mass[b];
    mjtNum vel[6];
    mj_objectVelocity(m, d, mjOBJ_BODY, b, vel, 0);  // at the CoM, world axes: (rot, lin)
    mt += mb;
    cx += mb * d->xipos[3 * b + 0];
    cz += mb * d->xipos[3 * b + 2];
    vx += mb * vel[3];
    vz += mb * vel[5];
  }
  g.com_x = cx / mt;
  g.com_y = cz / mt;
  g.com_vx = vx / mt;
  g.com_vy = vz / mt;
  g.kinetic_energy = d->energy[1];
  g.body_tilt = planar_angle(d, im.body);
  g.hip_mid_x = d->xpos[3 * im.body + 0];
  g.hip_mid_y = d->xpos[3 * im.body + 2];
  g.contact_points = {0, 0};
  g.body_on_ground = g.right_leg_on_ground = g.left_leg_on_ground = false;
  for (int c = 0; c < d->ncon; ++c) {
    const mjContact& con = d->contact[c];
    for (std::size_t e = 0; e < 4; ++e) {
      if (con.geom1 == im.edge[e] || con.geom2 == im.edge[e]) ++g.contact_points[e / 2];
    }
    const auto touches = [&](int geom) { return con.geom1 == geom || con.geom2 == geom; };
    if (touches(im.body_geom)) g.body_on_ground = true;
    if (touches(im.leg_geom[0])) g.right_leg_on_ground = true;
    if (touches(im.leg_geom[1])) g.left_leg_on_ground = true;
  }
  for (std::size_t k = 0; k < 2; ++k) {
    g.ankle_x[k] = d->xpos[3 * im.foot[k] + 0];
    g.ankle_y[k] = d->xpos[3 * im.foot[k] + 2];
    g.foot_angle[k] = planar_angle(d, im.foot[k]);
    g.foot_lateral_force[k] = lateral_sum[k] * inv;
  }
  g.engine_error = im.diverged;
}

}  // namespace poise_sim
