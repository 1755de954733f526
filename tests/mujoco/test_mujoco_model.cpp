// SPDX-License-Identifier: MIT
// The model MuJoCo compiles from the generated MJCF: the file a user opens in MuJoCo's
// viewer loads, carries the robot's masses and the armature model, puts qpos0 at the build
// pose; the MuJoCo plant is deterministic.

#include <poise_sim/mjcf_model.hpp>
#include <poise_sim/mujoco_robot.hpp>
#include <poise_sim/scenario.hpp>

#include <mujoco/mujoco.h>

#include <doctest/doctest.h>

#include <cmath>
#include <cstdio>
#include <memory>
#include <string>

using poise_sim::RobotParams;
using poise_sim::SimConfig;

namespace {

struct ModelDeleter {
  void operator()(mjModel* m) const noexcept { mj_deleteModel(m); }
};
struct DataDeleter {
  void operator()(mjData* d) const noexcept { mj_deleteData(d); }
};
using ModelPtr = std::unique_ptr<mjModel, ModelDeleter>;

/// The model of `params` written to a file by write_mjcf and loaded back as a user would.
ModelPtr load_from_file(const RobotParams& params, const SimConfig& cfg) {
  const std::string path = "poise_mujoco_test_robot.xml";
  std::string error;
  REQUIRE_MESSAGE(poise_sim::write_mjcf(params, cfg, path, &error), error);
  char load_error[1024] = "";
  ModelPtr m(mj_loadXML(path.c_str(), nullptr, load_error, sizeof load_error));
  std::remove(path.c_str());
  REQUIRE_MESSAGE(m, load_error);
  return m;
}

}  // namespace

TEST_CASE("MuJoCo model: the written file loads; masses, joints, motors and armature as described") {
  RobotParams params;
  params.mass_scale = 1.2;
  for (const auto armature : {poise_sim::ArmatureModel::joint, poise_sim::ArmatureModel::child_body}) {
    CAPTURE(static_cast<int>(armature));
    SimConfig cfg;
    cfg.mujoco.armature = armature;
    const ModelPtr m = load_from_file(params, cfg);
    CHECK(m->nq == 7);  // planar base (3) + four hinges
    CHECK(m->nv == 7);
    CHECK(m->nu == 4);
    CHECK(mj_getTotalmass(m.get()) == doctest::Approx(params.total_mass()));
    for (std::size_t i = 0; i < 4; ++i) {
      const int j = mj_name2id(m.get(), mjOBJ_JOINT, poise_sim::MjcfNames::joints[i]);
      const int a = mj_name2id(m.get(), mjOBJ_ACTUATOR, poise_sim::MjcfNames::motors[i]);
      REQUIRE(j >= 0);
      REQUIRE(a >= 0);
      CHECK(m->actuator_gear[6 * a] == poise_sim::mjcf_joint_sign[i]);
      CHECK(m->actuator_ctrlrange[2 * a + 1] == doctest::Approx(params.torque_limit));
      const double expected = armature == poise_sim::ArmatureModel::joint ? params.armature : 0.0;
      CHECK(m->dof_armature[m->jnt_dofadr[j]] == doctest::Approx(expected));
    }
    // The foot's in-plane inertia: the box's, plus the armature in the child-body model.
    const int foot = mj_name2id(m.get(), mjOBJ_BODY, "foot_r");
    const double mf = params.effective_foot_mass();
    const double lf = params.half_foot_width;
    const double hf = params.foot_height;
    const double box = mf * (4 * lf * lf + hf * hf) / 12;
    const double extra = armature == poise_sim::ArmatureModel::child_body ? params.armature : 0.0;
    CHECK(m->body_inertia[3 * foot + 1] == doctest::Approx(box + extra));
  }
}

TEST_CASE("MuJoCo model: qpos0 is the build pose, the edges at -+(x_f +- l_f) on the ground") {
  const RobotParams params;
  for (const double phi0 : {0.0, 0.2}) {
    CAPTURE(phi0);
    SimConfig cfg;
    cfg.phi0 = phi0;
    const ModelPtr m = load_from_file(params, cfg);
    std::unique_ptr<mjData, DataDeleter> d(mj_makeData(m.get()));
    mj_forward(m.get(), d.get());
    const double xf = params.half_stance;
    const double lf = params.half_foot_width;
    const double r = cfg.mujoco.edge_radius;
    const double x[4] = {-xf - lf, -xf + lf, xf - lf, xf + lf};
    for (std::size_t e = 0; e < 4; ++e) {
      const int g = mj_name2id(m.get(), mjOBJ_GEOM, poise_sim::MjcfNames::edges[e]);
      CHECK(d->geom_xpos[3 * g] == doctest::Approx(x[e]).epsilon(1e-9));
      CHECK(d->geom_xpos[3 * g + 2] == doctest::Approx(r).epsilon(1e-9));
    }
    // The joint angles of the plant's mapping are the build pose's.
    auto robot = poise_sim::MujocoRobot::create(params, cfg);
    REQUIRE(robot);
    const auto pose = poise_sim::solve_build_pose(params, phi0);
    REQUIRE(pose);
    for (std::size_t i = 0; i < 4; ++i) {
      const int j = mj_name2id(m.get(), mjOBJ_JOINT, poise_sim::MjcfNames::joints[i]);
      const double theta = poise_sim::mjcf_joint_offset[i] + poise_sim::mjcf_joint_sign[i] * d->qpos[m->jnt_qposadr[j]];
      CHECK(theta == doctest::Approx(pose->theta[i]).epsilon(1e-12));
      CHECK(robot->sensors().theta[i] == doctest::Approx(pose->theta[i]).epsilon(1e-12));
    }
    CHECK(robot->mjcf() == *poise_sim::make_mjcf(params, cfg));
  }
}

TEST_CASE("MuJoCo plant: the same inputs give the same readings (deterministic)") {
  SimConfig cfg;
  cfg.initial_slope = 0.1;
  cfg.phi0 = 0.01;
  auto a = poise_sim::MujocoRobot::create(RobotParams(), cfg);
  auto b = poise_sim::MujocoRobot::create(RobotParams(), cfg);
  REQUIRE(a);
  REQUIRE(b);
  for (int n = 0; n < 2000; ++n) {
    const double t = 0.001 * n;
    const std::array<double, 4> tau = {0.1 * std::sin(3 * t), 1.0 + 0.5 * std::cos(2 * t), -1.0, -0.05};
    if (n == 700) {
      a->apply_impulse(0.2);
      b->apply_impulse(0.2);
    }
    const poise_sim::Sensors& sa = a->step(tau);
    const poise_sim::Sensors& sb = b->step(tau);
    if (sa.force != sb.force || sa.theta != sb.theta || sa.theta_dot != sb.theta_dot) {
      FAIL("readings differ at step " << n);
    }
  }
}

TEST_CASE("MuJoCo plant: a push moves the momentum by its impulse (weightless, free)") {
  SimConfig cfg;
  cfg.with_ground = false;
  cfg.gravity = 0.0;
  const RobotParams params;
  auto robot = poise_sim::MujocoRobot::create(params, cfg);
  REQUIRE(robot);
  robot->apply_impulse(0.05);  // [N s]
  const poise_sim::Sensors& s = robot->step({0, 0, 0, 0});
  CHECK(params.total_mass() * s.truth.com_vx == doctest::Approx(0.05).epsilon(1e-9));
  // No vertical momentum, to the order of the pose's change within the step (the velocities
  // are read at the new pose).
  CHECK(std::fabs(s.truth.com_vy) < 1e-3 * s.truth.com_vx);
}

TEST_CASE("MuJoCo plant: why the noslip pass: creep of a PD-held robot over 60 s on 0.2 rad") {
  // The plant's settings hold the feet; MuJoCo's soft friction without the noslip pass lets
  // them creep under the downhill load (examples/mujoco/README.md, "Solver and contact
  // settings"), the more so with MuJoCo's defaults (pyramidal cone, impratio 1, softer
  // contacts).
  struct Case {
    const char* settings;
    double min_mm;
    double max_mm;
  };
  const Case cases[] = {{"", 0.0, 0.5},
                        {"noslip=0", 0.5, 1e3},
                        {"cone=pyramidal,impratio=1,noslip=0,solref=0.02:1,solimp=0.9:0.95:0.001:0.5:2", 10.0, 1e3}};
  for (const Case& c : cases) {
    CAPTURE(c.settings);
    poise_sim::PdHoldOptions options;
    options.engine = poise_sim::Engine::mujoco;
    if (*c.settings != '\0') REQUIRE(poise_sim::parse_mujoco_settings(c.settings, options.sim.mujoco));
    const poise_sim::PdHoldSummary r =
        poise_sim::run_pd_hold(RobotParams(), poise_sim::SlopeSchedule::constant(0.2), 60.0, options);
    REQUIRE_MESSAGE(r.error.empty(), r.error);
    const double creep_mm = 1e3 * r.max_foot_slip;
    MESSAGE("settings '" << std::string(c.settings) << "': creep " << creep_mm << " mm in 60 s, fell " << r.fell);
    CHECK(creep_mm >= c.min_mm);
    CHECK(creep_mm <= c.max_mm);
  }
}
