// SPDX-License-Identifier: MIT
#pragma once

/// @file engines.hpp
/// Builds a plant (plant.hpp) in the engine a scenario names. Box2D is always built; MuJoCo
/// when this build has it (CMake option POISE_BUILD_MUJOCO, on when MuJoCo 2.2 is found and
/// usable).

#include <poise_sim/plant.hpp>

#include <memory>
#include <string>

namespace poise_sim {

/// True when this build can simulate in `engine`.
bool engine_available(Engine engine) noexcept;

/// The robot in `engine`. Never throws: nullptr (and `*error` set, if given) on invalid
/// parameters, a build pose without a solution, an engine this build does not have or an
/// engine's own error.
std::unique_ptr<Plant> make_plant(Engine engine, const RobotParams& params, const SimConfig& config = SimConfig(),
                                  std::string* error = nullptr);

}  // namespace poise_sim
