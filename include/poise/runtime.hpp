// SPDX-License-Identifier: MIT
#pragma once

/// @file runtime.hpp
/// The runtime header: what a 1 kHz control loop needs, and nothing more. Every component of
/// the tick (contact geometries, CoP estimator, sensor monitor, integral-CoP law, closed-chain
/// model, single-support kinematics, references, phase machine, static map, torque allocator)
/// and the composed `LateralSteppingController`. It leaves out the double-support dynamics
/// (`poise/model/double_support_dynamics.hpp`, a plant model for analysis and simulation that
/// the tick does not use) and the offline analysis and gain design (`poise/analysis/`:
/// Theorem 1, law 26's stability, `design_lq`, `design_pole_placement`) and with them Eigen's
/// eigenvalue solvers, which cost compile time and memory that a controller's translation
/// unit does not need (figures in docs/benchmarks.md, "Compile cost"). `<poise/poise.hpp>`
/// includes this header, the double-support dynamics and the analysis headers.

#include <poise/version.hpp>
#include <poise/core/config.hpp>
#include <poise/core/scalar.hpp>
#include <poise/core/status.hpp>
#include <poise/core/validation.hpp>
#include <poise/contact/concepts.hpp>
#include <poise/contact/edge_pair.hpp>
#include <poise/contact/load_cells.hpp>
#include <poise/contact/double_support.hpp>
#include <poise/estimation/cop_estimator.hpp>
#include <poise/estimation/sensor_monitor.hpp>
#include <poise/control/integral_cop_law.hpp>
#include <poise/model/closed_chain.hpp>
#include <poise/model/single_support.hpp>
#include <poise/control/references.hpp>
#include <poise/control/phase_machine.hpp>
#include <poise/control/guard_concepts.hpp>
#include <poise/control/static_map.hpp>
#include <poise/control/sideways_force_model.hpp>
#include <poise/control/generalized_inverse.hpp>
#include <poise/control/null_space.hpp>
#include <poise/control/landing_protection.hpp>
#include <poise/control/torque_allocator.hpp>
#include <poise/control/allocator_concepts.hpp>
#include <poise/control/stepping_policies.hpp>
#include <poise/control/stepping_settings.hpp>
#include <poise/control/stepping_model.hpp>
#include <poise/control/stepping_phases.hpp>
#include <poise/control/lateral_stepping_controller.hpp>
