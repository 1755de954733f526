// SPDX-License-Identifier: MIT
#include <poise_sim/engines.hpp>

#include <poise_sim/box2d_robot.hpp>
#if POISE_SIM_HAVE_MUJOCO
#include <poise_sim/mujoco_robot.hpp>
#endif

namespace poise_sim {

bool engine_available(Engine engine) noexcept {
  switch (engine) {
    case Engine::box2d: return true;
    case Engine::mujoco: return POISE_SIM_HAVE_MUJOCO != 0;
  }
  return false;
}

std::unique_ptr<Plant> make_plant(Engine engine, const RobotParams& params, const SimConfig& config,
                                  std::string* error) {
  switch (engine) {
    case Engine::box2d: return Box2DRobot::create(params, config, error);
    case Engine::mujoco:
#if POISE_SIM_HAVE_MUJOCO
      return MujocoRobot::create(params, config, error);
#else
      if (error != nullptr) {
        *error = "this build has no MuJoCo (configure with POISE_BUILD_MUJOCO=ON; Debian: apt-get install "
                 "libmujoco-dev libqhull-dev)";
      }
      return nullptr;
#endif
  }
  if (error != nullptr) *error = "unknown engine";
  return nullptr;
}

}  // namespace poise_sim
