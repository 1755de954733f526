// SPDX-License-Identifier: MIT
#pragma once

/// @file poise.hpp
/// Umbrella header: every public component of poise. The runtime part
/// (`<poise/runtime.hpp>`, what a 1 kHz loop needs) plus the offline analysis and gain design
/// (Theorem 1, the double-support dynamics, LQ and pole-placement gains). A controller's
/// translation unit that needs no analysis can include `<poise/runtime.hpp>` alone.

#include <poise/runtime.hpp>
#include <poise/analysis/theorem1.hpp>
#include <poise/analysis/double_support_model.hpp>
