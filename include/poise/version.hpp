// poise: ZMP/CoP feedback balance control for biped robots (header-only).
// SPDX-License-Identifier: MIT
#pragma once

/// @file version.hpp
/// Library version. Kept in sync with `project(poise VERSION ...)` in CMakeLists.txt
/// (a test checks it).

/// @mainpage poise API reference
///
/// poise is a header-only C++17 library for ZMP/CoP feedback balance control of biped
/// robots. It implements S. Ito, S. Amano, M. Sasaki and P. Kulvanit, "A ZMP Feedback Control
/// for Biped Balance and its Application to In-Place Lateral Stepping Motion": the measured
/// center of pressure is fed back through an integral term added to a PD law, so no body
/// trajectory and no dynamic parameters are needed.
///
/// Everything is in namespace poise. The headers, by directory:
/// - `poise/core/`: configuration checks, scalar helpers, the Status bit set, validation
///   reports;
/// - `poise/contact/`: contact geometries (edge pairs, load cells, the double-support layout);
/// - `poise/estimation/`: the CoP estimator and the per-sensor monitor;
/// - `poise/control/`: the integral-CoP law, references, phase machine, static map, torque
///   allocator and the composed LateralSteppingController;
/// - `poise/model/`: the closed-chain and single-support kinematics and the double-support
///   dynamics (eqs. 39-40, its stationary states and linearization);
/// - `poise/analysis/`: Theorem 1 and, over the double-support dynamics, the closed loop of
///   law (26), its stability and the LQ and pole-placement gain design (offline).
///
/// `<poise/poise.hpp>` includes all of them. Frames, signs and units are fixed in
/// docs/conventions.md of the repository; docs/theory.md maps each equation of the paper to
/// the code, and docs/gain_design.md explains how to choose the gains.
#define POISE_VERSION_MAJOR 0
#define POISE_VERSION_MINOR 2
#define POISE_VERSION_PATCH 0

/// Single integer for `#if` comparisons: major * 10000 + minor * 100 + patch.
#define POISE_VERSION (POISE_VERSION_MAJOR * 10000 + POISE_VERSION_MINOR * 100 + POISE_VERSION_PATCH)
