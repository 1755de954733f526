// SPDX-License-Identifier: MIT
#pragma once

/// @file poise.hpp
/// Umbrella header: every public component of poise.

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
#include <poise/control/integral_cop_law.hpp>
#include <poise/model/closed_chain.hpp>
#include <poise/model/single_support.hpp>
#include <poise/control/references.hpp>
#include <poise/control/phase_machine.hpp>
#include <poise/control/static_map.hpp>
#include <poise/control/torque_allocator.hpp>
#include <poise/control/lateral_stepping_controller.hpp>
#include <poise/analysis/theorem1.hpp>
#include <poise/analysis/double_support_model.hpp>
