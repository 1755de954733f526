// SPDX-License-Identifier: MIT
// Closed-loop lateral stepping (poise_sim::run_stepping): the cop controller on slopes
// -0.2..0.2 rad, with a mass mismatch, latency, a stance error and on a slope schedule; the
// replay baseline; the runner's CSV, callback and error paths. The realtime factor is
// reported, never asserted (machines are noisy). Built for Box2D (poise_box2d_stepping_tests)
// and, with POISE_TEST_ENGINE=mujoco, for MuJoCo (poise_mujoco_stepping_tests, which CTest
// runs for the suites stepping_slopes and stepping_robustness): the same scenarios and
// checks in both engines.

#include <poise_sim/stepping_runner.hpp>

#include <doctest/doctest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <string>

using poise_sim::run_stepping;
using poise_sim::SlopeSchedule;
using poise_sim::SteppingController;
using poise_sim::SteppingScenario;
using poise_sim::SteppingSummary;

#ifndef POISE_TEST_ENGINE
#define POISE_TEST_ENGINE box2d
#endif

namespace {

constexpr poise_sim::Engine kEngine = poise_sim::Engine::POISE_TEST_ENGINE;

/// A scenario in the engine under test.
SteppingScenario engine_scenario() {
  SteppingScenario sc;
  sc.engine = kEngine;
  return sc;
}

constexpr double kDuration = 120.0;  // [s] the default scenario length (about 1-3 s CPU each)

SteppingSummary run_cop(double alpha, double mass_scale = 1.0, double duration = kDuration) {
  SteppingScenario sc = engine_scenario();
  sc.controller = SteppingController::cop;
  sc.slope = SlopeSchedule::constant(alpha);
  sc.robot.mass_scale = mass_scale;
  sc.model.mass_scale = 1.0;  // a plant mismatch: the controller is told the nominal masses
  sc.duration = duration;
  return run_stepping(sc);
}

void report(const std::string& what, const SteppingSummary& s) {
  MESSAGE(what << ": fell " << s.fell << ", steps " << s.steps_completed << " (observed "
               << s.steps_observed << "), CoP RMS " << s.cop_tracking_rms_mm << " mm, mean phi "
               << s.mean_phi_rad << " rad, max foot slip " << s.max_foot_slip_mm << " mm, "
               << s.realtime_factor << "x real time, update median "
               << s.controller_update_ns_median << " ns");
  if (s.realtime_factor < 50.0) {
    MESSAGE("note: realtime factor " << s.realtime_factor
                                     << " below 50 (timing is reported only; a Debug build or "
                                        "a loaded machine is slower)");
  }
}


/// The flat run every lean is measured against (run once per process).
const SteppingSummary& flat_cop() {
  static const SteppingSummary flat = run_cop(0.0);
  return flat;
}

/// 120 s on a constant slope: no fall, >= 20 steps, CoP RMS <= 2 mm, feet within 2 mm of their
/// start, lean = alpha within 10 %.
void check_slope(double alpha) {
  const SteppingSummary& flat = flat_cop();
  REQUIRE_MESSAGE(flat.error.empty(), flat.error);
  const SteppingSummary s = alpha == 0.0 ? flat : run_cop(alpha);
  REQUIRE_MESSAGE(s.error.empty(), s.error);
  CAPTURE(alpha);
  report("alpha " + std::to_string(alpha), s);
  CHECK_FALSE(s.fell);
  if (s.fell) MESSAGE("fell at " << *s.fall_time_s << " s in " << s.fall_phase);
  CHECK(s.steps_completed >= 20);
  CHECK(s.steps_observed == s.steps_completed);
  CHECK(s.steps_right_support + s.steps_left_support == s.steps_completed);
  CHECK(s.cop_tracking_rms_mm <= 2.0);
  // In place: each foot within 2 mm of where it started (docs/robustness.md, "Foot drift over
  // 600 s"; 3.8 mm on +-0.2 rad in 120 s before the landing friction limit).
  CHECK(s.max_foot_drift_mm <= 2.0);
  const double lean = s.mean_phi_rad - flat.mean_phi_rad;
  CAPTURE(lean);
  CHECK(std::fabs(lean - alpha) <= 0.1 * std::fabs(alpha));
  CHECK(s.sim_time_s == doctest::Approx(kDuration));
}

}  // namespace

TEST_SUITE("stepping_slopes") {
  TEST_CASE("cop controller steps on flat ground for 120 s") {
    check_slope(0.0);
    CHECK(std::fabs(flat_cop().mean_phi_rad) < 0.02);
  }
  TEST_CASE("cop controller steps on alpha = -0.2 rad and leans by alpha") { check_slope(-0.2); }
  TEST_CASE("cop controller steps on alpha = +0.1 rad and leans by alpha") { check_slope(0.1); }
  TEST_CASE("cop controller steps on alpha = +0.2 rad and leans by alpha") { check_slope(0.2); }
  // Regression: at t = 108.6 s a touchdown bounce met a one-tick Box2D contact dropout whose
  // CoP read as the outer sole edge; the touchdown snapshot latched it and the robot fell at
  // 109.3 s, until the controller kept the held reference between the ankles.
  TEST_CASE("cop controller steps on alpha = -0.1 rad and leans by alpha") {
    check_slope(-0.1);
  }
  // What a microcontroller runs: LateralSteppingController<float> in the same closed loop
  // (measurement rounded to float, command widened back), against the double controller's
  // figures on the same slope.
  TEST_CASE("float cop controller steps on 0 and +-0.2 rad like the double one") {
    for (const double alpha : {0.0, -0.2, 0.2}) {
      SteppingScenario sc = engine_scenario();
      sc.controller = SteppingController::cop;
      sc.scalar = poise_sim::SteppingScalar::single_precision;
      sc.slope = SlopeSchedule::constant(alpha);
      sc.duration = kDuration;
      const SteppingSummary f = run_stepping(sc);
      REQUIRE_MESSAGE(f.error.empty(), f.error);
      const SteppingSummary d = alpha == 0.0 ? flat_cop() : run_cop(alpha);
      CAPTURE(alpha);
      report("float, alpha " + std::to_string(alpha), f);
      CHECK(f.scalar == "float");
      CHECK(d.scalar == "double");
      CHECK_FALSE(f.fell);
      CHECK(f.steps_completed >= 20);
      CHECK(std::abs(f.steps_completed - d.steps_completed) <= 1);
      CHECK(f.cop_tracking_rms_mm <= 3.0);
      CHECK(std::fabs(f.mean_phi_rad - d.mean_phi_rad) <= 0.01);
    }
  }
}


TEST_SUITE("stepping_robustness") {
  TEST_CASE("cop controller keeps stepping with a 0.7x and 1.5x mass mismatch on 0.2 rad") {
    // MuJoCo: the plant 1.5x heavier than its model falls at its first touchdown (a known
    // fall, stepping_known_falls below).
    for (const double k : {0.7, 1.5}) {
      if (k > 1.0 && kEngine == poise_sim::Engine::mujoco) continue;
      CAPTURE(k);
      const SteppingSummary s = run_cop(0.2, k);
      REQUIRE_MESSAGE(s.error.empty(), s.error);
      report("mass_scale " + std::to_string(k), s);
      CHECK_FALSE(s.fell);
      CHECK(s.steps_completed >= 15);
    }
  }

  TEST_CASE("cop controller keeps stepping with a measurement latency told (4 ticks) and not told (1 tick)") {
    // Issue targets: up to 5 ticks told, 3 not told, on 0 and +-0.2 rad. Two runs the latency
    // matrix of docs/robustness.md ("Latency") once lost: 4 ticks told, flat, seed 7 (a contact
    // glitch's one-tick torque spike carried into the single support, fell at 113.0 s), and
    // 1 tick not told, -0.2 rad, seed 9 (a lift-off on a glitch's rebuilt CoP, fell at 43.6 s,
    // with the spike fix alone).
    struct Case {
      int latency, told, seed;
      double alpha;
    };
    for (const Case c : {Case{4, 4, 7, 0.0}, Case{1, 0, 9, -0.2}}) {
      SteppingScenario sc = engine_scenario();
      sc.controller = SteppingController::cop;
      sc.latency_ticks = c.latency;
      sc.model_latency_ticks = c.told;
      sc.seed = c.seed;
      sc.slope = SlopeSchedule::constant(c.alpha);
      sc.duration = kDuration;
      const SteppingSummary s = run_stepping(sc);
      REQUIRE_MESSAGE(s.error.empty(), s.error);
      CAPTURE(c.latency);
      CAPTURE(c.told);
      report("latency " + std::to_string(c.latency) + " told " + std::to_string(c.told), s);
      CHECK_FALSE(s.fell);
      CHECK(s.steps_completed >= 20);
      CHECK(s.cop_tracking_rms_mm <= 2.0);
    }
  }

  TEST_CASE("cop controller keeps stepping with the plant's stance 1 cm off the model's on +-0.2 rad") {
    // Issue target: a plant stance +-1 cm from the model's, no fall. The controller is told
    // x_f = 0.07 m; the plant's ankles are 0.06 or 0.08 m from the midpoint.
    for (const double stance : {0.06, 0.08}) {
      for (const double alpha : {-0.2, 0.2}) {
        SteppingScenario sc = engine_scenario();
        sc.controller = SteppingController::cop;
        sc.robot.half_stance = stance;
        sc.model.half_stance = 0.07;
        sc.slope = SlopeSchedule::constant(alpha);
        sc.duration = kDuration;
        const SteppingSummary s = run_stepping(sc);
        REQUIRE_MESSAGE(s.error.empty(), s.error);
        CAPTURE(stance);
        CAPTURE(alpha);
        report("plant stance " + std::to_string(stance) + ", alpha " + std::to_string(alpha), s);
        CHECK_FALSE(s.fell);
        CHECK(s.steps_completed >= 20);
        CHECK(s.cop_tracking_rms_mm <= 2.0);
        CHECK(std::fabs(s.mean_phi_rad - alpha) <= 0.1 * std::fabs(alpha));  // lean = slope within 10 %
      }
    }
  }

  TEST_CASE("a wider stance (x_f = 0.08 m, x_f / L = 0.40) steps on 0 and +-0.15 rad") {
    // The robot built from its dimensions (plant and controller alike).
    for (const double alpha : {0.0, 0.15, -0.15}) {
      SteppingScenario sc = engine_scenario();
      sc.robot.half_stance = 0.08;
      sc.slope = SlopeSchedule::constant(alpha);
      sc.duration = kDuration;
      const SteppingSummary s = run_stepping(sc);
      REQUIRE_MESSAGE(s.error.empty(), s.error);
      CAPTURE(alpha);
      report("stance 0.08, alpha " + std::to_string(alpha), s);
      CHECK_FALSE(s.fell);
      CHECK(s.steps_completed >= 20);
      CHECK(s.cop_tracking_rms_mm <= 2.0);
    }
  }

  TEST_CASE("cop controller follows the slope schedule 0 -> 0.2 -> -0.2 -> 0 rad") {
    SteppingScenario sc = engine_scenario();
    std::string error;
    const auto schedule = SlopeSchedule::parse("0:0,30:0.2,60:-0.2,120:0", &error);
    REQUIRE_MESSAGE(schedule, error);
    sc.slope = *schedule;
    sc.duration = kDuration;
    double max_alpha = 0.0;
    double min_alpha = 0.0;
    sc.on_tick = [&](poise_sim::Plant&, const poise_sim::SteppingTick& t) {
      max_alpha = std::max(max_alpha, t.slope);
      min_alpha = std::min(min_alpha, t.slope);
    };
    const SteppingSummary s = run_stepping(sc);
    REQUIRE_MESSAGE(s.error.empty(), s.error);
    report("schedule", s);
    CHECK_FALSE(s.fell);
    CHECK(s.steps_completed >= 15);
    CHECK(s.slope_is_schedule);
    CHECK(max_alpha == doctest::Approx(0.2).epsilon(1e-3));
    CHECK(min_alpha == doctest::Approx(-0.2).epsilon(1e-3));
  }
}

TEST_SUITE("stepping_robustness") {
  TEST_CASE("joint-space swing (the paper's hip extension, legs parallel) steps on 0 and +-0.2 rad") {
    for (double alpha : {0.0, 0.2, -0.2}) {
      SteppingScenario sc = engine_scenario();
      sc.slope = SlopeSchedule::constant(alpha);
      sc.duration = 60.0;
      sc.configure = [](poise::LateralSteppingConfig<double>& c) { c.single_support.swing.mode = poise::SwingMode::joint_space; };
      const SteppingSummary s = run_stepping(sc);
      REQUIRE_MESSAGE(s.error.empty(), s.error);
      report("joint-space swing, alpha " + std::to_string(alpha), s);
      CHECK_FALSE(s.fell);
      CHECK(s.steps_completed >= 10);
      CHECK(s.cop_tracking_rms_mm <= 3.0);
    }
  }
}

TEST_SUITE("stepping_runner") {
  TEST_CASE("replay: the flat cop trajectory replays on flat ground and falls on 0.2 rad") {
    poise_sim::clear_replay_cache();
    SteppingScenario sc = engine_scenario();
    sc.controller = SteppingController::replay;
    sc.duration = 20.0;
    sc.slope = SlopeSchedule::constant(0.0);
    const SteppingSummary flat = run_stepping(sc);
    REQUIRE_MESSAGE(flat.error.empty(), flat.error);
    report("replay alpha 0", flat);
    CHECK(flat.replay.used);
    CHECK_FALSE(flat.replay.from_cache);
    CHECK_FALSE(flat.replay.reference_fell);
    CHECK_FALSE(flat.fell);
    CHECK(flat.steps_completed >= 2);
    CHECK(flat.steps_completed <= flat.replay.reference_steps);

    sc.slope = SlopeSchedule::constant(0.2);
    const SteppingSummary slope = run_stepping(sc);
    REQUIRE_MESSAGE(slope.error.empty(), slope.error);
    report("replay alpha 0.2", slope);
    CHECK(slope.replay.from_cache);  // the flat recording is reused within the process
    CHECK(slope.fell);               // no CoP feedback: the expected failure on a slope
    REQUIRE(slope.fall_time_s);
    MESSAGE("replay on 0.2 rad fell at " << *slope.fall_time_s << " s in " << slope.fall_phase);
    CHECK(slope.cop_tracking_rms_mm > 3.0 * flat.cop_tracking_rms_mm);
  }

  TEST_CASE("experiment controller runs (support ankle position-controlled)") {
    SteppingScenario sc = engine_scenario();
    sc.controller = SteppingController::experiment;
    sc.experiment_ankle = std::array<double, 4>{-0.05, 0.6, 0.5, 0.6};
    sc.duration = 12.0;
    sc.slope = SlopeSchedule::constant(0.2);
    const SteppingSummary s = run_stepping(sc);
    REQUIRE_MESSAGE(s.error.empty(), s.error);
    report("experiment (matched profile) alpha 0.2, 12 s", s);
    CHECK(s.controller == "experiment");
    REQUIRE(s.experiment_ankle);
    CHECK((*s.experiment_ankle)[0] == doctest::Approx(-0.05));
    CHECK_FALSE(s.fell);
    CHECK(s.steps_completed >= 1);
  }

  TEST_CASE("CSV rows, per-tick callback, summary JSON") {
    const std::string path = "poise_test_stepping_runner.csv";
    SteppingScenario sc = engine_scenario();
    sc.duration = 2.0;
    sc.csv_path = path;
    sc.csv_every = 10;
    long long ticks = 0;
    bool commands = true;
    sc.on_tick = [&](poise_sim::Plant&, const poise_sim::SteppingTick& t) {
      ++ticks;
      commands = commands && t.command != nullptr && t.sensors != nullptr;
    };
    const SteppingSummary s = run_stepping(sc);
    REQUIRE_MESSAGE(s.error.empty(), s.error);
    CHECK(ticks == 2000);
    CHECK(s.ticks == 2000);
    CHECK(commands);
    CHECK(s.controller_update_ns_median > 0.0);
    CHECK(s.controller_update_ns_median <= s.controller_update_ns_p99);
    CHECK(s.controller_update_ns_p99 <= s.controller_update_ns_max);

    std::ifstream in(path);
    REQUIRE(in);
    std::string line;
    REQUIRE(std::getline(in, line));
    CHECK(line == poise_sim::csv_header());
    CHECK(line.rfind("t,phase,cop_ref,cop,phi,com_x,com_y,tau_RA,tau_RH,tau_LH,tau_LA,F_RO,F_RI,"
                     "F_LI,F_LO,slope",
                     0) == 0);
    int rows = 0;
    bool same_width = true;
    const auto commas = [](const std::string& l) { return std::count(l.begin(), l.end(), ','); };
    const auto width = commas(line);
    while (std::getline(in, line)) {
      ++rows;
      same_width = same_width && commas(line) == width;
    }
    CHECK(rows == 200);
    CHECK(same_width);
    in.close();
    std::remove(path.c_str());

    const std::string json = poise_sim::to_json(s);
    for (const char* key : {"\"fell\": false", "\"fall_time_s\": null", "\"steps_completed\"",
                            "\"sim_time_s\"", "\"wall_time_s\"", "\"realtime_factor\"",
                            "\"cop_tracking_rms_mm\"", "\"mean_phi_rad\"", "\"max_abs_phi_rad\"",
                            "\"controller\": \"cop\"", "\"slope\": 0,", "\"controller_update_ns_median\""}) {
      CAPTURE(key);
      CHECK(json.find(key) != std::string::npos);
    }
    CHECK(json.find(std::string("\"engine\": \"") + poise_sim::engine_name(kEngine) + "\"") != std::string::npos);
  }

  TEST_CASE("invalid scenarios are reported, not run") {
    SteppingScenario sc = engine_scenario();
    sc.duration = -1.0;
    SteppingSummary s = run_stepping(sc);
    CHECK(s.error.find("duration") != std::string::npos);
    sc = SteppingScenario();
    sc.robot.body_mass = -2.0;
    s = run_stepping(sc);
    CHECK(s.error.find("body_mass") != std::string::npos);
    sc = SteppingScenario();
    sc.csv_every = 0;
    s = run_stepping(sc);
    CHECK(s.error.find("csv_every") != std::string::npos);
    sc = SteppingScenario();
    sc.duration = 0.1;
    sc.csv_path = "no_such_directory_poise/x.csv";
    s = run_stepping(sc);
    CHECK(s.error.find("CSV") != std::string::npos);
  }
}

// Scenarios that stand in one engine and fall in the other, traced (docs/robustness.md, "Two
// engines"): should_fail cases, so CTest passes while they fall and fails once one stands.
TEST_SUITE("stepping_known_falls") {
  // Box2D: stepping_robustness above (it stands).
  TEST_CASE("MuJoCo: a plant 1.5x heavier than its model on 0.2 rad falls at a touchdown that bounces" *
            doctest::should_fail() * doctest::skip(kEngine != poise_sim::Engine::mujoco)) {
    const SteppingSummary s = run_cop(0.2, 1.5);
    REQUIRE_MESSAGE(s.error.empty(), s.error);
    report("mass_scale 1.5", s);
    CHECK_FALSE(s.fell);
  }
  // The family's long, narrow-footed robot, masses x2 (x_f / L = 0.25, L = 0.30 m, l_f =
  // 0.012 m): its landed foot is pushed to its friction limit in the touchdown hold in both
  // engines, and slides away in MuJoCo's.
  TEST_CASE("MuJoCo: the long narrow-footed robot x2 on -0.15 rad falls in its first touchdown hold" *
            doctest::should_fail() * doctest::skip(kEngine != poise_sim::Engine::mujoco)) {
    SteppingScenario sc = engine_scenario();
    sc.robot.half_stance = 0.075;
    sc.robot.leg_length = 0.30;
    sc.robot.leg_com = 0.15;
    sc.robot.half_foot_width = 0.012;
    sc.robot.mass_scale = 2.0;
    sc.slope = SlopeSchedule::constant(-0.15);
    sc.duration = 20.0;
    const SteppingSummary s = run_stepping(sc);
    REQUIRE_MESSAGE(s.error.empty(), s.error);
    report("long narrow x2, -0.15 rad", s);
    CHECK_FALSE(s.fell);
  }
  // A case for the contact sensing (docs/robustness.md, "Two engines"): +3 N on RO 0.8 s
  // before a lift-off, not learned before it.
  TEST_CASE("MuJoCo: +3 N on RO at 34.808 s on +0.15 rad (seed 2) falls before the offset is learned" *
            doctest::should_fail() * doctest::skip(kEngine != poise_sim::Engine::mujoco)) {
    SteppingScenario sc = engine_scenario();
    sc.slope = SlopeSchedule::constant(0.15);
    sc.seed = 2;
    sc.faults.push_back(*poise_sim::parse_fault("bias=+3:RO@34.808"));
    sc.duration = 40.0;
    const SteppingSummary s = run_stepping(sc);
    REQUIRE_MESSAGE(s.error.empty(), s.error);
    report("+3 N RO@34.808, +0.15 rad, seed 2", s);
    CHECK_FALSE(s.fell);
  }
}
