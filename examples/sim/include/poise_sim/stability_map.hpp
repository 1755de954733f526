// SPDX-License-Identifier: MIT
#pragma once

/// @file stability_map.hpp
/// Monte Carlo stability map of the stepping controllers (the program poise-stability-map,
/// scripts/update_stability_map.sh, docs/stability.md): seeded episodes over a random slope,
/// mass mismatch, load-cell noise, one load-cell fault and one push, each run with the `cop`
/// and the `replay` controller; and deterministic sweeps: the largest slope, the largest push
/// and the largest measurement latency survived, a dead load cell at every corner and
/// time of a step cycle, and the robot family (25 robots built from their dimensions). Every run is one SteppingScenario (one Box2D world) on a thread of a
/// pool; the results depend only on the configuration (seeds), never on the thread count.

#include <poise_sim/disturbances.hpp>
#include <poise_sim/stepping_runner.hpp>

#include <array>
#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <vector>

namespace poise_sim {

/// Which sweeps to run besides the episodes.
enum class SweepSet : std::uint8_t {
  none = 0,   ///< episodes only
  quick = 1,  ///< tiny grids and short runs (smoke test)
  full = 2,   ///< the grids of docs/stability.md
};

struct StabilityMapConfig {
  long long episodes = 200;  ///< Monte Carlo episodes (each run by every controller)
  double duration = 30.0;    ///< [s] per episode
  std::uint64_t seed = 1;    ///< base seed; episode i uses mix_seed(seed + i)
  int threads = 0;           ///< worker threads; 0: std::thread::hardware_concurrency()
  bool run_cop = true;
  bool run_replay = true;
  SweepSet sweeps = SweepSet::full;
  // Episode distributions.
  double max_abs_slope = 0.3;   ///< [rad] slope ~ U(-max, +max)
  double mass_scale_min = 0.7;  ///< mass_scale ~ U(min, max) (plant only)
  double mass_scale_max = 1.5;
  std::vector<double> noise_levels{0.0, 0.5, 1.0};  ///< [N] load-cell noise std, uniform choice
  /// Fault classes, uniform choice: "none", "dead", "stuck", "bias", "spike", "nan", and the
  /// load-cell errors of a real robot: "offset" (a constant +-offset_magnitude, the target
  /// matrix's +-3 N) and "drift" (a ramping offset of +-drift_rate), random sign (corner
  /// uniform; start ~ U(fault_window); all until the end except spike: bias +-5 N, spike
  /// +200 N for 5 ms).
  std::vector<std::string> fault_classes{"none", "none", "dead", "stuck", "bias", "spike", "offset", "drift"};
  static constexpr double offset_magnitude = 3.0;  ///< [N] of the "offset" class
  static constexpr double drift_rate = 0.05;       ///< [N/s] of the "drift" class
  double fault_window_start = 2.0;  ///< [s]
  double fault_window_end = 12.0;   ///< [s]
  double push_probability = 0.5;    ///< one push with this probability
  double push_min = 0.2;            ///< [N s] |impulse| ~ U(min, max), random sign
  double push_max = 1.0;
  /// Progress lines (optional; called from worker threads under a lock).
  std::function<void(const std::string&)> progress;

  /// Empty when valid, otherwise one "field: reason" per line.
  std::string validate() const;
};

/// The random draw of one episode.
struct EpisodeSpec {
  long long index = 0;
  std::uint64_t seed = 0;  ///< the scenario seed (non-zero)
  double slope = 0.0;      ///< [rad]
  double mass_scale = 1.0;
  double noise = 0.0;  ///< [N]
  std::string fault_class = "none";
  std::optional<SensorFault> fault;
  std::optional<LateralPush> push;
};

/// One run's outcome (what the tables use).
struct RunOutcome {
  std::string error;  ///< non-empty: the run failed (counted nowhere)
  bool fell = false;
  std::optional<double> fall_time_s;
  bool safe = false;  ///< reached the safe state (before any fall)
  std::optional<double> safe_time_s;
  int steps = 0;
  std::optional<int> steps_after_fault;
  double cop_rms_mm = 0.0;
  double max_foot_slip_mm = 0.0;
  double sim_time_s = 0.0;
  /// "fell", "safe" or "stepping" (see outcome_name).
  std::string outcome;
};

RunOutcome to_outcome(const SteppingSummary& summary);

struct EpisodeResult {
  EpisodeSpec spec;
  SteppingController controller = SteppingController::cop;
  RunOutcome run;
};

/// Slope sweep: one constant slope, nominal robot, no faults.
struct SlopePoint {
  SteppingController controller = SteppingController::cop;
  double slope = 0.0;
  RunOutcome run;
};

/// Push sweep: bisection of |impulse| on one slope, phase and sign.
struct PushBisection {
  SteppingController controller = SteppingController::cop;
  double slope = 0.0;
  std::string phase;              ///< "double" (middle of the first shift to the right) or "single"
  double time = 0.0;              ///< [s] push time
  double sign = 1.0;              ///< +1: toward +x (left foot)
  double survived = 0.0;          ///< [N s] largest |impulse| survived (no fall)
  double fell_at = 0.0;           ///< [N s] smallest |impulse| seen to fall (upper bracket)
  bool bracket_survived = false;  ///< even the upper bracket survived (survived = upper bound)
  int runs = 0;
  std::string error;
};

/// Dead-cell sweep: one corner dead from `time` on, cop controller.
struct DeadCellPoint {
  double slope = 0.0;
  int corner = 0;
  double time = 0.0;
  RunOutcome run;
};

/// Latency sweep.
struct LatencyPoint {
  SteppingController controller = SteppingController::cop;
  double slope = 0.0;
  int ticks = 0;
  RunOutcome run;
};

/// Robot-family sweep: one robot of the family of docs/robustness.md ("Any robot from its
/// dimensions"), described by its dimensions to plant and controller alike (the controller's
/// settings from poise::make_stepping_config), cop controller, one constant slope, no fault.
struct FamilyPoint {
  double stance_ratio = 0.35;      ///< x_f / L [-]
  double leg_length = 0.20;        ///< L [m] (l = L / 2, l_B = 0.07 m)
  double half_foot_width = 0.02;   ///< l_f [m]
  double mass_scale = 1.0;         ///< every mass x this [-]
  double slope = 0.0;              ///< [rad]
  /// Non-empty: validate() refuses the settings built for this robot (the first issue); not run.
  std::string refused;
  RunOutcome run;
};

struct StabilityMapResult {
  std::vector<EpisodeResult> episodes;  ///< episode-major, cop before replay
  std::vector<SlopePoint> slope_sweep;
  std::vector<PushBisection> push_sweep;
  std::vector<DeadCellPoint> dead_cell_sweep;
  std::vector<LatencyPoint> latency_sweep;
  std::vector<FamilyPoint> family_sweep;
  double slope_sweep_duration = 0.0;  ///< [s] simulated per run
  double push_sweep_after = 0.0;      ///< [s] simulated after the push
  double dead_cell_duration = 0.0;
  double latency_duration = 0.0;
  double family_duration = 0.0;
  int family_min_steps = 20;  ///< a robot meets the family target with no fall and at least this many steps on each slope
  double wall_time_s = 0.0;
  double simulated_s = 0.0;  ///< total simulated time of all runs (replay's flat recordings not counted)
  int threads = 0;
  long long runs = 0;
};

/// The robot family of the full sweep, as (x_f / L, L [m], l_f [m], mass scale): the reference
/// robot, one dimension at a time at its ends, then the 16 corners (docs/robustness.md, "Any
/// robot from its dimensions"). scripts/robot_family.py lists the same robots; the CTest
/// box2d_family_lists_agree compares the two lists.
std::vector<std::array<double, 4>> family_robots();

/// Episode i of the configuration (pure function of config and i).
EpisodeSpec sample_episode(const StabilityMapConfig& config, long long index);
/// The scenario of an episode for one controller.
SteppingScenario episode_scenario(const EpisodeSpec& spec, SteppingController controller, double duration);

/// Runs everything. Never throws (errors end up in the runs' `error`).
StabilityMapResult run_stability_map(const StabilityMapConfig& config);

/// Writes into `dir` (created): episodes.csv, map_bins.csv, slope_sweep.csv,
/// push_sweep.csv, dead_cell_sweep.csv, latency_sweep.csv, family_sweep.csv, report.md. False and `error` on
/// I/O failure.
bool write_stability_outputs(const StabilityMapResult& result, const StabilityMapConfig& config,
                             const std::string& dir, std::string& error);

/// The markdown report (fall-rate tables, sweeps, headline figures).
std::string stability_report(const StabilityMapResult& result, const StabilityMapConfig& config);

}  // namespace poise_sim
