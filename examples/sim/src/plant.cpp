// SPDX-License-Identifier: MIT
#include <poise_sim/plant.hpp>

#include <poise/model/closed_chain.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <stdexcept>

namespace poise_sim {

namespace {

constexpr double kPi = 3.14159265358979323846;

bool finite_positive(double v) { return std::isfinite(v) && v > 0.0; }

}  // namespace

const char* engine_name(Engine engine) noexcept {
  switch (engine) {
    case Engine::box2d: return "box2d";
    case Engine::mujoco: return "mujoco";
  }
  return "unknown";
}

std::optional<Engine> parse_engine(std::string_view name) noexcept {
  if (name == "box2d") return Engine::box2d;
  if (name == "mujoco") return Engine::mujoco;
  return std::nullopt;
}

namespace {

/// The text of a number: the shortest "%.Ng" that reads back as the same double.
std::string number_text(double v) {
  char buf[40];
  for (int digits = 6; digits <= 17; ++digits) {
    std::snprintf(buf, sizeof buf, "%.*g", digits, v);
    if (std::strtod(buf, nullptr) == v) break;
  }
  return buf;
}

/// Parse exactly `n` ':'-separated finite numbers.
bool parse_numbers(std::string_view text, double* out, std::size_t n) {
  for (std::size_t i = 0; i < n; ++i) {
    const std::size_t colon = text.find(':');
    const std::string_view item = text.substr(0, colon);
    if ((colon == std::string_view::npos) != (i + 1 == n)) return false;
    const std::string s(item);
    char* end = nullptr;
    const double v = std::strtod(s.c_str(), &end);
    if (s.empty() || end != s.c_str() + s.size() || !std::isfinite(v)) return false;
    out[i] = v;
    if (colon != std::string_view::npos) text = text.substr(colon + 1);
  }
  return true;
}

bool parse_count(std::string_view text, int& out) {
  double v = 0.0;
  if (!parse_numbers(text, &v, 1) || v != std::floor(v) || v < 0.0 || v > 1e6) return false;
  out = static_cast<int>(v);
  return true;
}

}  // namespace

bool parse_mujoco_settings(std::string_view text, MujocoSettings& settings, std::string* error) {
  try {
    MujocoSettings s = settings;
    std::string_view rest = text;
    while (true) {
      const std::size_t comma = rest.find(',');
      const std::string_view entry = rest.substr(0, comma);
      const std::size_t eq = entry.find('=');
      const auto fail = [&](const std::string& why) {
        if (error != nullptr) *error = "\"" + std::string(entry) + "\": " + why;
        return false;
      };
      if (eq == std::string_view::npos) return fail("expected KEY=VALUE");
      const std::string_view key = entry.substr(0, eq);
      const std::string_view value = entry.substr(eq + 1);
      bool ok = true;
      if (key == "substeps") {
        ok = parse_count(value, s.substeps);
      } else if (key == "cone") {
        ok = value == "elliptic" || value == "pyramidal";
        s.elliptic_cone = value == "elliptic";
      } else if (key == "impratio") {
        ok = parse_numbers(value, &s.impratio, 1);
      } else if (key == "noslip") {
        ok = parse_count(value, s.noslip_iterations);
      } else if (key == "iterations") {
        ok = parse_count(value, s.iterations);
      } else if (key == "tolerance") {
        ok = parse_numbers(value, &s.tolerance, 1);
      } else if (key == "solref") {
        ok = parse_numbers(value, s.solref.data(), 2);
      } else if (key == "solimp") {
        ok = parse_numbers(value, s.solimp.data(), 5);
      } else if (key == "edge_radius") {
        ok = parse_numbers(value, &s.edge_radius, 1);
      } else if (key == "armature") {
        ok = value == "joint" || value == "body";
        s.armature = value == "body" ? ArmatureModel::child_body : ArmatureModel::joint;
      } else {
        return fail("unknown key (substeps, cone, impratio, noslip, iterations, tolerance, solref, solimp, "
                    "edge_radius, armature)");
      }
      if (!ok) return fail("bad value");
      if (comma == std::string_view::npos) break;
      rest = rest.substr(comma + 1);
    }
    settings = s;
    return true;
  } catch (const std::exception& e) {  // allocation failure only
    if (error != nullptr) *error = e.what();
    return false;
  }
}

std::string to_string(const MujocoSettings& m) {
  return "substeps=" + std::to_string(m.substeps) + ",cone=" + (m.elliptic_cone ? "elliptic" : "pyramidal") +
         ",impratio=" + number_text(m.impratio) + ",noslip=" + std::to_string(m.noslip_iterations) +
         ",iterations=" + std::to_string(m.iterations) + ",tolerance=" + number_text(m.tolerance) +
         ",solref=" + number_text(m.solref[0]) + ":" + number_text(m.solref[1]) + ",solimp=" +
         number_text(m.solimp[0]) + ":" + number_text(m.solimp[1]) + ":" + number_text(m.solimp[2]) + ":" +
         number_text(m.solimp[3]) + ":" + number_text(m.solimp[4]) + ",edge_radius=" +
         number_text(m.edge_radius) + ",armature=" + (m.armature == ArmatureModel::joint ? "joint" : "body");
}

std::string SimConfig::validate() const {
  std::string r;
  auto require = [&r](bool ok, const char* field, const char* reason) {
    if (ok) return;
    r += field;
    r += ": ";
    r += reason;
    r += '\n';
  };
  require(finite_positive(dt), "dt", "must be finite and > 0");
  require(std::isfinite(gravity) && gravity >= 0.0, "gravity", "must be finite and >= 0");
  require(std::isfinite(initial_slope) && std::fabs(initial_slope) < kPi / 2, "initial_slope",
          "must be finite and in (-pi/2, pi/2)");
  require(std::isfinite(phi0), "phi0", "must be finite");
  require(std::isfinite(initial_lift) && initial_lift >= 0.0, "initial_lift",
          "must be finite and >= 0");
  require(finite_positive(ground_half_length), "ground_half_length", "must be finite and > 0");
  require(finite_positive(fall_tilt_limit), "fall_tilt_limit", "must be finite and > 0");
  require(std::isfinite(fall_com_height), "fall_com_height", "must be finite");
  require(finite_positive(box2d.scale), "box2d.scale", "must be finite and > 0");
  require(box2d.velocity_iterations > 0, "box2d.velocity_iterations", "must be > 0");
  require(box2d.position_iterations >= 0, "box2d.position_iterations", "must be >= 0");
  const MujocoSettings& mj = mujoco;
  require(mj.substeps >= 1 && mj.substeps <= 100, "mujoco.substeps", "must be in 1..100");
  require(finite_positive(mj.impratio), "mujoco.impratio", "must be finite and > 0");
  require(mj.noslip_iterations >= 0 && mj.noslip_iterations <= 1000, "mujoco.noslip_iterations",
          "must be in 0..1000");
  require(mj.iterations >= 1 && mj.iterations <= 10000, "mujoco.iterations", "must be in 1..10000");
  require(finite_positive(mj.tolerance), "mujoco.tolerance", "must be finite and > 0");
  // Its bound against the timestep (MuJoCo's, dt / substeps) is mujoco_timing_error()'s.
  require(finite_positive(mj.solref[0]), "mujoco.solref", "time constant must be finite and > 0");
  require(finite_positive(mj.solref[1]), "mujoco.solref", "damping ratio must be finite and > 0");
  require(std::isfinite(mj.solimp[0]) && std::isfinite(mj.solimp[1]) && mj.solimp[0] > 0.0 &&
              mj.solimp[0] <= mj.solimp[1] && mj.solimp[1] < 1.0,
          "mujoco.solimp", "needs 0 < d0 <= d_width < 1");
  require(finite_positive(mj.solimp[2]), "mujoco.solimp", "width must be finite and > 0");
  require(std::isfinite(mj.solimp[3]) && mj.solimp[3] > 0.0 && mj.solimp[3] < 1.0, "mujoco.solimp",
          "midpoint must be in (0, 1)");
  require(std::isfinite(mj.solimp[4]) && mj.solimp[4] >= 1.0, "mujoco.solimp", "power must be >= 1");
  require(finite_positive(mj.edge_radius) && mj.edge_radius <= 0.01, "mujoco.edge_radius",
          "must be finite and in (0, 0.01] m");
  return r;
}

std::string mujoco_timing_error(const SimConfig& config) {
  const MujocoSettings& mj = config.mujoco;
  const double timestep = config.dt / std::max(1, mj.substeps);
  // MuJoCo raises a contact time constant below two timesteps to that silently (its
  // "refsafe"): refuse it instead of simulating another contact than the one asked for.
  if (!(mj.solref[0] >= 2.0 * timestep - 1e-15)) {
    return "mujoco.solref: the time constant " + number_text(mj.solref[0]) + " s is below two MuJoCo timesteps (" +
           number_text(2.0 * timestep) + " s = 2 dt / substeps)";
  }
  return {};
}

Plant::~Plant() = default;

std::optional<BuildPose> solve_build_pose(const RobotParams& params, double phi0, std::string* error) {
  try {
    const poise::ClosedChain<double> chain(params.to_closed_chain_params());
    const poise::ChainPosture<double> posture = chain.inverse(phi0);
    if (!poise::is_ok(posture.status) || !std::isfinite(phi0)) {
      if (error != nullptr) *error = "no closed-chain build pose for phi0 = " + std::to_string(phi0);
      return std::nullopt;
    }
    // The ankle angles are leg tilts with the feet flat: leg R at -theta_RA, leg L at
    // +theta_LA, the body link at pi/2 - theta_LH + theta_LA (docs/conventions.md).
    const poise::ChainHips<double> hips = chain.hips(posture.theta);
    BuildPose b;
    for (int i = 0; i < 4; ++i) b.theta[static_cast<std::size_t>(i)] = posture.theta(i);
    b.leg_angle_right = -posture.theta(poise::right_ankle);
    b.leg_angle_left = posture.theta(poise::left_ankle);
    b.body_angle = kPi / 2 - posture.theta(poise::left_hip) + posture.theta(poise::left_ankle);
    b.hip_mid_x = 0.5 * (hips.right(0) + hips.left(0));
    b.hip_mid_y = 0.5 * (hips.right(1) + hips.left(1));
    return b;
  } catch (const std::exception& e) {  // allocation failure only
    if (error != nullptr) *error = e.what();
    return std::nullopt;
  }
}

Plant::Plant(const RobotParams& params, const SimConfig& config, const char* engine_label)
    : params_(params), config_(config) {
  const std::string perr = params.validate();
  const std::string cerr = config.validate();
  if (!perr.empty() || !cerr.empty()) {
    throw std::invalid_argument(std::string("invalid ") + engine_label + " robot parameters:\n" + perr + cerr);
  }
  std::string pose_error;
  const std::optional<BuildPose> pose = solve_build_pose(params, config.phi0, &pose_error);
  if (!pose) throw std::invalid_argument(pose_error);
  build_pose_ = *pose;
  sensors_.theta = build_pose_.theta;
  slope_ = config.initial_slope;
}

bool Plant::set_slope(double alpha) {
  if (!std::isfinite(alpha) || !(std::fabs(alpha) < kPi / 2)) return false;
  slope_ = alpha;
  apply_gravity(alpha);
  return true;
}

void Plant::apply_impulse(double impulse) {
  if (!std::isfinite(impulse)) return;
  apply_lateral_impulse(impulse);
}

const Sensors& Plant::step(const std::array<double, 4>& tau) {
  const double limit = params_.torque_limit;
  std::array<double, 4> applied{};
  std::uint32_t saturated = 0;
  for (std::size_t i = 0; i < 4; ++i) {
    double t = std::isfinite(tau[i]) ? tau[i] : 0.0;
    if (t > limit || t < -limit) {
      t = std::clamp(t, -limit, limit);
      saturated |= 1u << i;
    }
    applied[i] = t;
  }
  advance(applied);
  ++steps_;
  sensors_.time = static_cast<double>(steps_) * config_.dt;
  sensors_.tau = applied;
  sensors_.saturated = saturated;
  check_fall();
  return sensors_;
}

void Plant::check_fall() {
  const GroundTruth& g = sensors_.truth;
  std::uint32_t r = fall_none;
  if (g.body_on_ground || g.right_leg_on_ground || g.left_leg_on_ground) r |= fall_contact;
  if (std::fabs(g.body_tilt) > config_.fall_tilt_limit) r |= fall_tilt;
  if (g.com_y < config_.fall_com_height) r |= fall_com_low;
  if (g.engine_error) r |= fall_engine;
  if (r != fall_none && fall_reason_ == fall_none) fall_time_ = sensors_.time;
  fall_reason_ |= r;
}

}  // namespace poise_sim
