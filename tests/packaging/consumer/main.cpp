// SPDX-License-Identifier: MIT
// Packaging consumer: includes the umbrella header, checks the version macros and one CoP.
#include <poise/poise.hpp>

#include <cmath>
#include <cstdio>

#if !defined(POISE_VERSION_MAJOR) || !defined(POISE_VERSION_MINOR) || \
    !defined(POISE_VERSION_PATCH) || !defined(POISE_VERSION)
#error "poise/poise.hpp must define POISE_VERSION_MAJOR, _MINOR, _PATCH and POISE_VERSION"
#endif
#if defined(EXPECTED_VERSION_MAJOR)
static_assert(POISE_VERSION_MAJOR == EXPECTED_VERSION_MAJOR, "header and package major differ");
static_assert(POISE_VERSION_MINOR == EXPECTED_VERSION_MINOR, "header and package minor differ");
static_assert(POISE_VERSION_PATCH == EXPECTED_VERSION_PATCH, "header and package patch differ");
#endif
static_assert(POISE_VERSION ==
                  POISE_VERSION_MAJOR * 10000 + POISE_VERSION_MINOR * 100 + POISE_VERSION_PATCH,
              "POISE_VERSION encoding");

int main() {
  // Eq. (18) layout, x_f = 0.07 m, l_f = 0.02 m: RO -0.09, RI -0.05, LI +0.05, LO +0.09 m.
  poise::CopEstimator<double, poise::DoubleSupportEdges> estimator(
      poise::make_double_support_edges(0.07, 0.02));
  poise::CopEstimator<double, poise::DoubleSupportEdges>::Forces forces;
  forces << 20.0, 30.0, 60.0, 90.0;  // [N] RO, RI, LI, LO
  const auto estimate = estimator.update(forces);
  // (-0.09*20 - 0.05*30 + 0.05*60 + 0.09*90) / 200 = 7.8 / 200 = 0.039 m
  const double expected_cop = 0.039;
  const bool ok = estimate.loaded && std::abs(estimate.cop - expected_cop) < 1e-12 &&
                  std::abs(estimate.total_force - 200.0) < 1e-12 &&
                  poise::is_ok(estimate.status);
  std::printf("poise %d.%d.%d: P_CoP = %.6f m (expected %.6f m), F_all = %.3f N: %s\n",
              POISE_VERSION_MAJOR, POISE_VERSION_MINOR, POISE_VERSION_PATCH, estimate.cop,
              expected_cop, estimate.total_force, ok ? "ok" : "WRONG");
  return ok ? 0 : 1;
}
