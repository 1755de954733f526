// poise: ZMP/CoP feedback balance control for biped robots (header-only).
// SPDX-License-Identifier: MIT
#pragma once

/// @file version.hpp
/// Library version. Kept in sync with `project(poise VERSION ...)` in CMakeLists.txt
/// (a test checks it).
#define POISE_VERSION_MAJOR 0
#define POISE_VERSION_MINOR 1
#define POISE_VERSION_PATCH 0

/// Single integer for `#if` comparisons: major * 10000 + minor * 100 + patch.
#define POISE_VERSION (POISE_VERSION_MAJOR * 10000 + POISE_VERSION_MINOR * 100 + POISE_VERSION_PATCH)
