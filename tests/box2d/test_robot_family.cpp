// SPDX-License-Identifier: MIT
// The robot family of docs/robustness.md ("Any robot from its dimensions"): robots other
// than the reference one, each described by its dimensions (plant and controller alike; the
// controller's settings come from poise::make_stepping_config), 120 s on a slope: no fall,
// at least 20 steps, CoP RMS at most 3 mm. The whole matrix: scripts/robot_family.py.
#include <doctest/doctest.h>
#include <poise_sim/stepping_runner.hpp>

#include <string>

using poise_sim::SlopeSchedule;
using poise_sim::SteppingScenario;
using poise_sim::SteppingSummary;

namespace {

struct FamilyRobot {
  double half_stance;      // x_f [m]
  double leg_length;       // L [m] (l = L / 2, l_B = 0.07 m)
  double half_foot_width;  // l_f [m]
  double mass_scale;       // all masses
};

SteppingSummary run_family(const FamilyRobot& r, double alpha) {
  SteppingScenario sc;
  sc.robot.half_stance = r.half_stance;
  sc.robot.leg_length = r.leg_length;
  sc.robot.leg_com = r.leg_length / 2.0;
  sc.robot.half_foot_width = r.half_foot_width;
  sc.robot.mass_scale = r.mass_scale;
  sc.slope = SlopeSchedule::constant(alpha);
  sc.duration = 120.0;
  return poise_sim::run_stepping(sc);
}

void check_family(const FamilyRobot& r, double alpha, double threshold) {
  const SteppingSummary s = run_family(r, alpha);
  REQUIRE_MESSAGE(s.error.empty(), s.error);
  MESSAGE("x_f " << r.half_stance << ", L " << r.leg_length << ", l_f " << r.half_foot_width << ", mass x"
                 << r.mass_scale << ", alpha " << alpha << ": fell " << s.fell << ", steps " << s.steps_completed
                 << ", CoP RMS " << s.cop_tracking_rms_mm << " mm, max foot drift " << s.max_foot_drift_mm << " mm");
  // The builder's threshold, x_f - 0.2 l_f, by hand.
  CHECK(s.shift_threshold == doctest::Approx(threshold).epsilon(1e-9));
  CHECK_FALSE(s.fell);
  CHECK(s.steps_completed >= 20);
  CHECK(s.cop_tracking_rms_mm <= 3.0);
}

}  // namespace

TEST_SUITE("robot_family") {
  TEST_CASE("family wide_stance: x_f = 0.09 m (x_f/L = 0.45) steps on flat ground") {
    // The robot: with the absolute 0.066 m threshold it fell after its first step.
    check_family({0.09, 0.20, 0.02, 1.0}, 0.0, 0.086);
  }
  TEST_CASE("family wide_feet: l_f = 0.035 m steps on +0.15 rad") {
    check_family({0.07, 0.20, 0.035, 1.0}, 0.15, 0.063);
  }
  TEST_CASE("family heavy: masses x2 step on -0.15 rad") {
    check_family({0.07, 0.20, 0.02, 2.0}, -0.15, 0.066);
  }
  TEST_CASE("family short_wide: L = 0.15, x_f/L = 0.45, l_f = 0.035, masses x2 step on flat ground") {
    // Its swing foot bounced off at the first touchdown, and with the landing friction
    // limit's air reference held (bounce_release_time = +inf) it hung above the ground until
    // the single support timed out: 0 steps, the safe state (docs/robustness.md, "A bounce
    // freezes the swing hip"). Threshold x_f - 0.2 l_f = 0.0675 - 0.007.
    check_family({0.0675, 0.15, 0.035, 2.0}, 0.0, 0.0605);
  }
  TEST_CASE("family short_narrow: L = 0.15, x_f/L = 0.45, l_f = 0.012, masses x0.5 step on -0.15 rad") {
    // With the split's friction weight 3 its unloading foot reached |H| = mu V at the end of
    // the first shift, slid 18.6 mm inward and the robot fell at lift-off (3.9 s, 0 steps;
    // docs/robustness.md, "The unloading foot slid in the shift"). Threshold x_f - 0.2 l_f =
    // 0.0675 - 0.0024.
    check_family({0.0675, 0.15, 0.012, 0.5}, -0.15, 0.0651);
  }
  TEST_CASE("family long_narrow: L = 0.30, x_f/L = 0.25, l_f = 0.012, masses x2 step on +0.15 rad") {
    // A contact glitch 20 ms before a lift-off made a one-tick step on the support foot's LO
    // that the force sum followed; the lift's own rise of the sum (the swing leg's upward
    // acceleration, +4.3 N) confirmed it, a false +3.3 N offset, and the robot fell at the
    // next lift-off (108.6 s, 22 steps; docs/robustness.md, "Contact transients at the switches", 1).
    // Threshold x_f - 0.2 l_f = 0.075 - 0.0024.
    check_family({0.075, 0.30, 0.012, 2.0}, 0.15, 0.0726);
  }
  TEST_CASE("family small: L = 0.15, x_f/L = 0.25, l_f = 0.012, masses x0.5 step on +0.15 rad") {
    check_family({0.0375, 0.15, 0.012, 0.5}, 0.15, 0.0351);
  }
}
