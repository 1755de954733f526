# SPDX-License-Identifier: MIT
# poise_target_warnings(target [extra flags...]): the warning flags of every target that poise
# builds itself (tests, examples, benchmarks; never the poise::poise interface target, so a
# consumer's flags are its own). -Werror only with POISE_WARNINGS_AS_ERRORS: ON in the
# developers' presets (dev, asan, fuzz, ci-release) and in CI, OFF by default and in the
# release preset, so a warning that a newer compiler adds never breaks a user's build.
function(poise_target_warnings target)
  if(NOT CMAKE_CXX_COMPILER_ID MATCHES "GNU|Clang")
    return()
  endif()
  target_compile_options(${target} PRIVATE -Wall -Wextra -Wpedantic
    # GCC's -Wmaybe-uninitialized fires inside Eigen's fixed-size expressions at -O2.
    $<$<CXX_COMPILER_ID:GNU>:-Wno-maybe-uninitialized>
    ${ARGN})
  if(POISE_WARNINGS_AS_ERRORS)
    target_compile_options(${target} PRIVATE -Werror)
  endif()
endfunction()
