// SPDX-License-Identifier: MIT
#pragma once

/// @file double_support_model.hpp
/// Compatibility header: it only includes the headers that its contents moved to, so that
/// code written for it keeps compiling. New code includes what it uses:
/// - `<poise/model/double_support_dynamics.hpp>`: the double-support dynamics
///   (`DoubleSupportModel`, eqs. 39-40), its stationary states and the linearization (45)-(48);
/// - `<poise/analysis/closed_loop.hpp>`: law (26) around it (`DoubleSupportGains`,
///   `CopIntegralSign`, `stationary_integral`, `closed_loop_derivative`, `closed_loop_matrix`);
/// - `<poise/analysis/stability.hpp>`: Routh-Hurwitz, gain bounds, poles (`check_gains`);
/// - `<poise/analysis/gain_design.hpp>`: `design_lq`, `design_pole_placement`, `to_law_config`.
/// `DoubleSupportModel::stationary_integral` and `DoubleSupportModel::closed_loop_derivative`
/// are now the free functions `stationary_integral(s, gains, phi_d)` and
/// `closed_loop_derivative(model, x, cop_target, gains, phi_d, sign)`.

#include <poise/model/double_support_dynamics.hpp>
#include <poise/analysis/closed_loop.hpp>
#include <poise/analysis/stability.hpp>
#include <poise/analysis/gain_design.hpp>
