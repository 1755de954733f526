// SPDX-License-Identifier: MIT
// The MJCF text of the robot (poise_sim::make_mjcf): what it says of the robot, its errors,
// the file it writes; the MuJoCo settings' text form. No MuJoCo library needed.

#include <poise_sim/mjcf_model.hpp>
#include <poise_sim/plant.hpp>

#include <doctest/doctest.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <string>

using poise_sim::MujocoSettings;
using poise_sim::RobotParams;
using poise_sim::SimConfig;

namespace {

/// The value of attribute `attr` of the element whose name="..." is `name`.
std::string attribute(const std::string& xml, const std::string& name, const std::string& attr) {
  const std::size_t at = xml.find("name=\"" + name + "\"");
  if (at == std::string::npos) return {};
  const std::size_t open = xml.rfind('<', at);
  const std::size_t close = xml.find('>', at);
  const std::string element = xml.substr(open, close - open);
  const std::size_t a = element.find(" " + attr + "=\"");
  if (a == std::string::npos) return {};
  const std::size_t v = a + attr.size() + 3;
  return element.substr(v, element.find('"', v) - v);
}

std::array<double, 3> triple(const std::string& text) {
  std::istringstream in(text);
  std::array<double, 3> v{};
  in >> v[0] >> v[1] >> v[2];
  return v;
}

}  // namespace

TEST_CASE("MJCF: every element the plant names, the motors' gears, the edges at the sole's corners") {
  const RobotParams params;
  std::string error;
  const auto xml = poise_sim::make_mjcf(params, SimConfig(), &error);
  REQUIRE_MESSAGE(xml, error);
  for (const char* n : poise_sim::MjcfNames::joints) CHECK(xml->find(std::string("name=\"") + n + "\"") != std::string::npos);
  for (const char* n : poise_sim::MjcfNames::edges) CHECK(xml->find(std::string("name=\"") + n + "\"") != std::string::npos);
  for (std::size_t i = 0; i < 4; ++i) {
    CAPTURE(i);
    CHECK(attribute(*xml, poise_sim::MjcfNames::motors[i], "joint") == poise_sim::MjcfNames::joints[i]);
    CHECK(std::stod(attribute(*xml, poise_sim::MjcfNames::motors[i], "gear")) == poise_sim::mjcf_joint_sign[i]);
    CHECK(attribute(*xml, poise_sim::MjcfNames::motors[i], "ctrlrange") == "-10 10");
  }
  // Right foot: RO at -l_f, RI at +l_f in the foot's frame; left foot: LI at -l_f, LO at +l_f;
  // each sphere rests on the sole line (centre one radius above it).
  const double lf = params.half_foot_width;
  const double r = MujocoSettings().edge_radius;
  const double expected_x[4] = {-lf, lf, -lf, lf};
  for (std::size_t e = 0; e < 4; ++e) {
    const auto pos = triple(attribute(*xml, poise_sim::MjcfNames::edges[e], "pos"));
    CHECK(pos[0] == doctest::Approx(expected_x[e]));
    CHECK(pos[2] == doctest::Approx(r));
    CHECK(std::stod(attribute(*xml, poise_sim::MjcfNames::edges[e], "size")) == doctest::Approx(r));
  }
  // The joint armature (the default model) on the four hinges, not on the planar base.
  CHECK(std::stod(attribute(*xml, "ankle_r", "armature")) == doctest::Approx(params.armature));
  CHECK(std::stod(attribute(*xml, "hip_l", "armature")) == doctest::Approx(params.armature));
  CHECK(attribute(*xml, "root_x", "armature").empty());
}

TEST_CASE("MJCF: gravity is tilted by the slope, the timestep is dt / substeps") {
  SimConfig cfg;
  cfg.initial_slope = 0.2;
  cfg.mujoco.substeps = 4;
  const auto xml = poise_sim::make_mjcf(RobotParams(), cfg);
  REQUIRE(xml);
  const std::size_t at = xml->find("<option ");
  REQUIRE(at != std::string::npos);
  const std::string option = xml->substr(at, xml->find('>', at) - at);
  const auto value = [&](const std::string& key) {
    const std::size_t k = option.find(key + "=\"") + key.size() + 2;
    return option.substr(k, option.find('"', k) - k);
  };
  const auto g = triple(value("gravity"));
  CHECK(g[0] == doctest::Approx(-9.81 * std::sin(0.2)));  // ground-frame (-g sin a, -g cos a)
  CHECK(g[1] == 0.0);
  CHECK(g[2] == doctest::Approx(-9.81 * std::cos(0.2)));
  CHECK(std::stod(value("timestep")) == doctest::Approx(0.00025));
  CHECK(value("cone") == "elliptic");
  CHECK(value("noslip_iterations") == "10");
}

TEST_CASE("MJCF: the child-body armature model moves the armature into the links' inertia") {
  const RobotParams params;
  SimConfig joint;
  SimConfig body;
  body.mujoco.armature = poise_sim::ArmatureModel::child_body;
  const auto a = poise_sim::make_mjcf(params, joint);
  const auto b = poise_sim::make_mjcf(params, body);
  REQUIRE(a);
  REQUIRE(b);
  CHECK(attribute(*b, "ankle_r", "armature").empty());
  // The in-plane inertia (diaginertia's y) of each foot and leg grows by the armature.
  for (const char* link : {"foot_r", "foot_l", "leg_r", "leg_l"}) {
    CAPTURE(link);
    const auto inertia_of = [&](const std::string& xml) {
      const std::size_t at = xml.find(std::string("name=\"") + link + "\"");
      const std::size_t in = xml.find("<inertial ", at);
      const std::size_t d = xml.find("diaginertia=\"", in) + 13;
      return triple(xml.substr(d, xml.find('"', d) - d));
    };
    CHECK(inertia_of(*b)[1] - inertia_of(*a)[1] == doctest::Approx(params.armature));
  }
}

TEST_CASE("MJCF: invalid robots and settings are reported, not written") {
  RobotParams bad;
  bad.leg_mass = -1.0;
  std::string error;
  CHECK_FALSE(poise_sim::make_mjcf(bad, SimConfig(), &error));
  CHECK(error.find("leg_mass") != std::string::npos);
  SimConfig cfg;
  cfg.mujoco.solref = {0.0005, 1.0};  // below two timesteps
  error.clear();
  CHECK_FALSE(poise_sim::make_mjcf(RobotParams(), cfg, &error));
  CHECK(error.find("mujoco.solref") != std::string::npos);
  // The bound ties MuJoCo's contact to its timestep only: a 10 ms step is still a valid
  // setting (for Box2D), MuJoCo's default 5 ms contact then is not.
  SimConfig coarse;
  coarse.dt = 0.01;
  CHECK(coarse.validate().empty());
  CHECK(poise_sim::mujoco_timing_error(coarse).find("mujoco.solref") != std::string::npos);
  coarse.mujoco.substeps = 4;  // 2.5 ms MuJoCo steps: 5 ms is two of them
  CHECK(poise_sim::mujoco_timing_error(coarse).empty());
  RobotParams wide;
  wide.half_stance = 0.2;
  cfg = SimConfig();
  cfg.phi0 = 0.5;  // no closed-chain posture there
  error.clear();
  CHECK_FALSE(poise_sim::make_mjcf(wide, cfg, &error));
  CHECK(error.find("phi0") != std::string::npos);
  error.clear();
  CHECK_FALSE(poise_sim::write_mjcf(RobotParams(), SimConfig(), "no_such_directory_poise/robot.xml", &error));
  CHECK(error.find("no_such_directory_poise") != std::string::npos);
}

TEST_CASE("MJCF: write_mjcf writes make_mjcf's text") {
  const std::string path = "poise_mjcf_test_robot.xml";
  std::string error;
  REQUIRE_MESSAGE(poise_sim::write_mjcf(RobotParams(), SimConfig(), path, &error), error);
  std::ifstream in(path);
  std::stringstream text;
  text << in.rdbuf();
  in.close();
  std::remove(path.c_str());
  CHECK(text.str() == *poise_sim::make_mjcf(RobotParams(), SimConfig()));
}

TEST_CASE("MuJoCo settings: text form round trip and errors") {
  MujocoSettings s;
  std::string error;
  REQUIRE(poise_sim::parse_mujoco_settings("substeps=2,cone=pyramidal,solref=0.02:1,armature=body,noslip=0", s, &error));
  CHECK(s.substeps == 2);
  CHECK_FALSE(s.elliptic_cone);
  CHECK(s.solref[0] == 0.02);
  CHECK(s.noslip_iterations == 0);
  CHECK(s.armature == poise_sim::ArmatureModel::child_body);
  CHECK(s.impratio == MujocoSettings().impratio);  // untouched keys keep their values
  MujocoSettings back;
  REQUIRE(poise_sim::parse_mujoco_settings(poise_sim::to_string(s), back, &error));
  CHECK(poise_sim::to_string(back) == poise_sim::to_string(s));
  CHECK(back.solimp == s.solimp);
  for (const char* bad : {"substeps", "substeps=1.5", "cone=round", "solref=0.02", "solimp=1:2:3", "speed=3",
                          "impratio=nan", "noslip=-1"}) {
    CAPTURE(bad);
    MujocoSettings t;
    error.clear();
    CHECK_FALSE(poise_sim::parse_mujoco_settings(bad, t, &error));
    CHECK_FALSE(error.empty());
    CHECK(poise_sim::to_string(t) == poise_sim::to_string(MujocoSettings()));  // unchanged on error
  }
}
