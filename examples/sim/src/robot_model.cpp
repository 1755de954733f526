// SPDX-License-Identifier: MIT
#include <poise_sim/robot_model.hpp>

#include <cmath>

namespace poise_sim {

namespace {
bool positive(double v) { return std::isfinite(v) && v > 0.0; }
bool non_negative(double v) { return std::isfinite(v) && v >= 0.0; }
void require(std::string& out, bool ok, const char* field, const char* reason) {
  if (ok) return;
  out += field;
  out += ": ";
  out += reason;
  out += '\n';
}
}  // namespace

std::string RobotParams::validate() const {
  std::string r;
  require(r, positive(body_mass), "body_mass", "must be finite and > 0");
  require(r, positive(leg_mass), "leg_mass", "must be finite and > 0");
  require(r, positive(foot_mass), "foot_mass", "must be finite and > 0 (Box2D needs a dynamic foot)");
  require(r, positive(mass_scale), "mass_scale", "must be finite and > 0");
  require(r, positive(leg_length), "leg_length", "must be finite and > 0");
  require(r, non_negative(leg_com) && leg_com <= leg_length, "leg_com",
          "must be finite and in [0, leg_length]");
  require(r, positive(half_hip_width), "half_hip_width", "must be finite and > 0");
  require(r, positive(body_height), "body_height", "must be finite and > 0");
  require(r, positive(half_foot_width), "half_foot_width", "must be finite and > 0");
  require(r, positive(foot_height), "foot_height", "must be finite and > 0");
  require(r, positive(half_stance), "half_stance", "must be finite and > 0");
  require(r, non_negative(armature), "armature", "must be finite and >= 0");
  require(r, non_negative(friction), "friction", "must be finite and >= 0");
  require(r, positive(torque_limit), "torque_limit", "must be finite and > 0");
  return r;
}

poise::ClosedChainParams<double> RobotParams::to_closed_chain_params(bool apply_mass_scale) const {
  const double s = apply_mass_scale ? mass_scale : 1.0;
  poise::ClosedChainParams<double> p;
  p.body_mass = s * body_mass;
  p.leg_mass = s * leg_mass;
  p.foot_mass = s * foot_mass;
  p.leg_length = leg_length;
  p.leg_com = leg_com;
  p.half_hip_width = half_hip_width;
  p.half_foot_width = half_foot_width;
  p.half_stance = half_stance;
  return p;
}

}  // namespace poise_sim
