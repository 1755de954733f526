// SPDX-License-Identifier: MIT
#pragma once

/// @file config.hpp
/// Compile-time configuration shared by every poise header.
///
/// poise's input guards rely on IEEE-754 NaN and infinity semantics (std::isfinite). With
/// `-ffast-math` (`-ffinite-math-only`) the compiler may assume that no NaN or Inf exists and
/// delete those guards, so a dead sensor would silently produce NaN torques. The headers
/// therefore refuse to compile under it. Define POISE_ALLOW_FAST_MATH to override at your
/// own risk (the guards are then not guaranteed).

#if (defined(__FAST_MATH__) || defined(__FINITE_MATH_ONLY__) && __FINITE_MATH_ONLY__) && \
    !defined(POISE_ALLOW_FAST_MATH)
#error "poise: -ffast-math / -ffinite-math-only removes the NaN/Inf input guards; build without it (or define POISE_ALLOW_FAST_MATH)."
#endif

#if __cplusplus < 201703L && !(defined(_MSVC_LANG) && _MSVC_LANG >= 201703L)
#error "poise requires C++17 or newer."
#endif
