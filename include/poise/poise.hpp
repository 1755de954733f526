// SPDX-License-Identifier: MIT
#pragma once

/// @file poise.hpp
/// Umbrella header: every public component of poise. The runtime part
/// (`<poise/runtime.hpp>`, what a 1 kHz loop needs) plus the double-support dynamics
/// (`model/double_support_dynamics.hpp`) and the offline analysis and gain design (Theorem 1;
/// law 26's closed loop, its stability, LQ and pole-placement gains; `make_stepping_config`,
/// the settings for a robot from its dimensions). A controller's
/// translation unit that needs no analysis can include `<poise/runtime.hpp>` alone.

#include <poise/runtime.hpp>
#include <poise/model/double_support_dynamics.hpp>
#include <poise/analysis/theorem1.hpp>
#include <poise/analysis/closed_loop.hpp>
#include <poise/analysis/stability.hpp>
#include <poise/analysis/gain_design.hpp>
#include <poise/analysis/stepping_config_builder.hpp>
#include <poise/analysis/double_support_model.hpp>  // compatibility header (includes the above)
