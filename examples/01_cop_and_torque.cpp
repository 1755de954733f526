// SPDX-License-Identifier: MIT
//
// Example 01: the center of pressure from four edge forces, and the integral-CoP balance
// torque of eq. (26) that drives it to its reference.
//
// Frame and signs (docs/conventions.md): origin at the midpoint of the ankles, +x toward the
// left foot; the forces are always given in the order RO, RI, LI, LO.

#include <poise/poise.hpp>

#include <cstdio>

int main() {
  // Create instances: the CoP estimator for both feet flat on the ground (the eq. 18 layout:
  // ankles at -+x_f, each sole's edges l_f from its ankle) and the balance law.
  const double x_f = 0.07;  // [m] midpoint to each ankle
  const double l_f = 0.02;  // [m] ankle to each sole edge
  poise::CopEstimator<double, poise::DoubleSupportEdges> estimator(
      poise::make_double_support_edges(x_f, l_f));
  if (!estimator.validate().ok()) {
    std::printf("invalid estimator:\n%s", estimator.validate().to_string().c_str());
    return 1;
  }

  // 1. CoP from a few force sets [N], order RO, RI, LI, LO.
  using Forces = poise::CopEstimator<double, poise::DoubleSupportEdges>::Forces;
  const double force_sets[4][4] = {
      {50.0, 50.0, 50.0, 50.0},  // evenly loaded
      {20.0, 30.0, 60.0, 90.0},  // weight on the left foot's outer edge
      {80.0, 60.0, 40.0, 20.0},  // weight toward the right foot
      {0.3, 0.2, 0.1, 0.0},      // lifted: below min_force, the CoP is not computed
  };
  std::printf("CoP estimator (x_f = %.0f mm, l_f = %.0f mm)\n", x_f * 1e3, l_f * 1e3);
  std::printf("  F_RO [N]  F_RI [N]  F_LI [N]  F_LO [N] | P_CoP [mm]  F_all [N]  loaded\n");
  for (const auto& set : force_sets) {
    Forces forces;
    forces << set[0], set[1], set[2], set[3];
    const auto estimate = estimator.update(forces);
    std::printf("  %8.1f  %8.1f  %8.1f  %8.1f | %10.2f  %9.1f  %s\n", set[0], set[1], set[2],
                set[3], estimate.cop * 1e3, estimate.total_force,
                estimate.loaded ? "yes" : "no");
  }

  // 2. Balance law in double support (q = phi, tau = tau_phi):
  //    tau_phi = -K_d phidot + K_p (phi_d - phi) + K_f * integral(P_d - P_CoP) dt
  poise::IntegralCopLaw<double>::Config config;
  config.kp = 10.0;        // [N m/rad]
  config.kd = 5.0;         // [N m s/rad]
  config.kf = 2000.0;      // [N m/(m s)]
  config.tau_limit = 10.0;  // [N m]
  config.integral_limit = 5.0;  // [N m]
  poise::IntegralCopLaw<double> law(config);
  if (!law.validate().ok()) {
    std::printf("invalid law configuration:\n%s", law.validate().to_string().c_str());
    return 1;
  }

  // The robot leans toward the left foot and the CoP sits at +39 mm; the reference is the
  // midpoint, so the integral term builds up a torque toward -phi (toward the right foot).
  Forces forces;
  forces << 20.0, 30.0, 60.0, 90.0;  // [N] RO, RI, LI, LO
  const double cop_desired = 0.0;    // [m] P_d

  poise::IntegralCopLaw<double>::Input input;
  input.q = 0.01;     // [rad] phi, measured sway angle
  input.qdot = 0.0;   // [rad/s] phidot
  input.q_d = 0.0;    // [rad] phi_d
  input.dt = 0.001;   // [s] 1 kHz loop

  std::printf("\nIntegral-CoP law (K_p = %.0f N m/rad, K_d = %.0f N m s/rad, K_f = %.0f N m/(m s))\n",
              config.kp, config.kd, config.kf);
  std::printf("  t [ms]  P_CoP [mm]  P_d - P [mm]  integral [N m]  tau_phi [N m]\n");
  for (int tick = 1; tick <= 5; ++tick) {
    const auto estimate = estimator.update(forces);
    input.error = poise::cop_error(cop_desired, estimate.cop);  // [m] P_d - P_CoP
    input.integrate = estimate.loaded;  // freeze the integral when the CoP is not valid
    const auto output = law.update(input);
    std::printf("  %6.1f  %10.2f  %12.2f  %14.4f  %13.4f%s\n", tick * input.dt * 1e3,
                estimate.cop * 1e3, input.error * 1e3, output.integral_torque, output.tau,
                poise::has(output.status, poise::Status::torque_saturated) ? "  (saturated)" : "");
  }
  return 0;
}
