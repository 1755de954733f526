// SPDX-License-Identifier: MIT
#include <poise_sim/stability_map.hpp>

#include <algorithm>
#include <array>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <exception>
#include <filesystem>
#include <map>
#include <mutex>
#include <random>
#include <sstream>
#include <thread>
#include <utility>

namespace poise_sim {

namespace {

using Clock = std::chrono::steady_clock;

// ---- grids of the sweeps ---------------------------------------------------------------------

struct SweepGrid {
  std::vector<double> slope_magnitudes;  // slope sweep, both signs
  double slope_duration = 30.0;
  std::vector<double> push_slopes;
  bool push_times_from_clean_run = true;  // else push at 1.0 s (double) / 1.5 s (single)
  double push_upper = 3.0;                // [N s] upper bracket of the bisection
  double push_tolerance = 0.02;           // [N s]
  double push_after = 12.0;               // [s] simulated after the push
  std::vector<double> dead_slopes;
  std::vector<double> dead_times;
  double dead_duration = 25.0;
  std::vector<double> latency_slopes;
  int latency_max = 8;
  double latency_duration = 30.0;
  // Robot family: (x_f / L, L, l_f, mass scale) x slopes.
  std::vector<std::array<double, 4>> family_robots;
  std::vector<double> family_slopes;
  double family_duration = 120.0;
};

SweepGrid make_grid(SweepSet set) {
  SweepGrid g;
  if (set == SweepSet::none) return g;
  if (set == SweepSet::quick) {
    g.slope_magnitudes = {0.0, 0.05};
    g.slope_duration = 2.0;
    g.push_slopes = {0.0};
    g.push_times_from_clean_run = false;
    g.push_upper = 1.0;
    g.push_tolerance = 0.5;
    g.push_after = 1.0;
    g.dead_slopes = {0.0};
    g.dead_times = {0.5};
    g.dead_duration = 2.0;
    g.latency_slopes = {0.0};
    g.latency_max = 1;
    g.latency_duration = 2.0;
    g.family_robots = {{0.35, 0.20, 0.02, 1.0}, {0.45, 0.30, 0.02, 1.0}};  // one stands, one is refused
    g.family_slopes = {0.0};
    g.family_duration = 2.0;
    return g;
  }
  for (int i = 0; i <= 50; ++i) g.slope_magnitudes.push_back(0.01 * i);
  g.push_slopes = {0.0, 0.1, 0.2};
  g.dead_slopes = {-0.2, -0.1, 0.0, 0.1, 0.2};
  for (int i = 0; i < 10; ++i) g.dead_times.push_back(2.0 + 1.0 * i);
  g.latency_slopes = {0.0, 0.1, 0.2};
  g.family_robots = family_robots();
  g.family_slopes = {0.0, 0.15, -0.15};
  return g;
}

// ---- a small thread pool over independent jobs --------------------------------------------------

void run_jobs(std::vector<std::function<void()>>& jobs, int threads,
              const std::function<void(const std::string&)>& progress, const char* what) {
  std::atomic<std::size_t> next{0};
  std::atomic<std::size_t> done{0};
  std::mutex report_mutex;
  const std::size_t n = jobs.size();
  const auto t0 = Clock::now();
  std::size_t next_report = 1;
  const auto worker = [&]() {
    for (;;) {
      const std::size_t i = next.fetch_add(1);
      if (i >= n) return;
      try {
        jobs[i]();
      } catch (...) {
        // Every job stores its own errors; nothing may escape a thread.
      }
      const std::size_t d = done.fetch_add(1) + 1;
      if (progress) {
        std::lock_guard<std::mutex> lock(report_mutex);
        if (d * 10 >= next_report * n || d == n) {
          while (next_report * n <= d * 10) ++next_report;
          const double s = std::chrono::duration<double>(Clock::now() - t0).count();
          char buf[160];
          std::snprintf(buf, sizeof buf, "%s: %zu/%zu done (%.0f s)", what, d, n, s);
          progress(buf);
        }
      }
    }
  };
  const int k = std::max(1, std::min<int>(threads, static_cast<int>(std::max<std::size_t>(n, 1))));
  std::vector<std::thread> pool;
  pool.reserve(static_cast<std::size_t>(k - 1));
  for (int t = 1; t < k; ++t) pool.emplace_back(worker);
  worker();
  for (std::thread& th : pool) th.join();
}

// ---- helpers -----------------------------------------------------------------------------------

std::string fmt(double v, int digits) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f", digits, v);
  return buf;
}

std::string percent(long long k, long long n) {
  if (n <= 0) return "—";
  return fmt(100.0 * static_cast<double>(k) / static_cast<double>(n), 1) + " %";
}

/// 95 % Wilson score interval of k successes in n, in percent.
std::string wilson(long long k, long long n) {
  if (n <= 0) return "—";
  const double z = 1.959963984540054;
  const double nn = static_cast<double>(n);
  const double p = static_cast<double>(k) / nn;
  const double den = 1.0 + z * z / nn;
  const double centre = (p + z * z / (2.0 * nn)) / den;
  const double half = z * std::sqrt(p * (1.0 - p) / nn + z * z / (4.0 * nn * nn)) / den;
  return fmt(100.0 * std::max(0.0, centre - half), 1) + "–" + fmt(100.0 * std::min(1.0, centre + half), 1);
}

std::uint64_t nonzero(std::uint64_t s) { return s == 0 ? 1 : s; }

/// Middle of the first shift to the right and of the first right single support of a clean cop
/// run on `slope` (the push times). Falls back to the nominal flat times if a phase is missing.
std::pair<double, double> push_times(double slope) {
  SteppingScenario sc;
  sc.slope = SlopeSchedule::constant(slope);
  sc.duration = 12.0;
  const std::map<poise::Phase, std::pair<double, double>> first = first_phase_intervals(sc).first;
  const auto mid = [&](poise::Phase p, double fallback) {
    const auto it = first.find(p);
    if (it == first.end()) return fallback;
    return std::round(500.0 * (it->second.first + it->second.second)) / 1000.0;
  };
  return {mid(poise::Phase::shift_to_right, 7.1), mid(poise::Phase::single_right, 9.4)};
}

struct Tally {
  long long n = 0;
  long long fell = 0;
  long long safe = 0;
  void add(const RunOutcome& r) {
    if (!r.error.empty()) return;
    ++n;
    if (r.fell) {
      ++fell;
    } else if (r.safe) {
      ++safe;
    }
  }
};

}  // namespace

// x_f / L in [0.25, 0.45], L in [0.15, 0.30] m, l_f in [0.012, 0.035] m, masses x[0.5, 2]
// (scripts/robot_family.py --set all lists the same robots in the same order).
std::vector<std::array<double, 4>> family_robots() {
  const std::array<double, 4> ref{0.35, 0.20, 0.02, 1.0};
  const double ends[4][2] = {{0.25, 0.45}, {0.15, 0.30}, {0.012, 0.035}, {0.5, 2.0}};
  std::vector<std::array<double, 4>> out{ref};
  for (int d = 0; d < 4; ++d) {
    for (const double v : ends[d]) {
      std::array<double, 4> r = ref;
      r[static_cast<std::size_t>(d)] = v;
      out.push_back(r);
    }
  }
  for (int k = 0; k < 16; ++k)
    out.push_back({ends[0][k >> 3 & 1], ends[1][k >> 2 & 1], ends[2][k >> 1 & 1], ends[3][k & 1]});
  return out;
}

std::string StabilityMapConfig::validate() const {
  std::string r;
  const auto require = [&r](bool ok, const char* field, const char* reason) {
    if (ok) return;
    r += field;
    r += ": ";
    r += reason;
    r += '\n';
  };
  require(episodes >= 0 && episodes <= 10000000, "episodes", "must be in 0..1e7");
  require(std::isfinite(duration) && duration > 0.0 && duration <= 1e5, "duration", "must be in (0, 1e5] s");
  require(threads >= 0 && threads <= 1024, "threads", "must be in 0..1024");
  require(run_cop || run_replay, "controllers", "at least one of cop and replay");
  require(std::isfinite(max_abs_slope) && max_abs_slope >= 0.0 && max_abs_slope < 1.5, "max_abs_slope",
          "must be in [0, 1.5) rad");
  require(std::isfinite(mass_scale_min) && std::isfinite(mass_scale_max) && mass_scale_min > 0.0 &&
              mass_scale_min <= mass_scale_max && mass_scale_max <= 10.0,
          "mass_scale", "0 < min <= max <= 10");
  require(!noise_levels.empty(), "noise_levels", "must not be empty");
  for (const double v : noise_levels)
    require(std::isfinite(v) && v >= 0.0 && v <= 100.0, "noise_levels", "each in [0, 100] N");
  require(!fault_classes.empty(), "fault_classes", "must not be empty");
  for (const std::string& c : fault_classes) {
    require(c == "none" || c == "offset" || c == "drift" || parse_fault_kind(c).has_value(), "fault_classes",
            "each none, dead, stuck, bias, spike, nan, offset or drift");
  }
  require(std::isfinite(fault_window_start) && std::isfinite(fault_window_end) && fault_window_start >= 0.0 &&
              fault_window_start <= fault_window_end,
          "fault_window", "0 <= start <= end");
  require(std::isfinite(push_probability) && push_probability >= 0.0 && push_probability <= 1.0,
          "push_probability", "must be in [0, 1]");
  require(std::isfinite(push_min) && std::isfinite(push_max) && push_min >= 0.0 && push_min <= push_max &&
              push_max <= 100.0,
          "push", "0 <= min <= max <= 100 N s");
  return r;
}

EpisodeSpec sample_episode(const StabilityMapConfig& c, long long index) {
  EpisodeSpec e;
  e.index = index;
  e.seed = nonzero(mix_seed(c.seed + static_cast<std::uint64_t>(index)));
  std::mt19937_64 rng(mix_seed(e.seed ^ 0x657069736F6465ULL));  // "episode"
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  const auto uniform = [&](double lo, double hi) { return lo + (hi - lo) * unit(rng); };
  const auto pick = [&](std::size_t n) {
    return std::min(n - 1, static_cast<std::size_t>(unit(rng) * static_cast<double>(n)));
  };
  // Always the same number of draws, in the same order, whatever is used.
  e.slope = uniform(-c.max_abs_slope, c.max_abs_slope);
  e.mass_scale = uniform(c.mass_scale_min, c.mass_scale_max);
  e.noise = c.noise_levels[pick(c.noise_levels.size())];
  e.fault_class = c.fault_classes[pick(c.fault_classes.size())];
  const int corner = static_cast<int>(pick(4));
  const double fault_time = std::round(1000.0 * uniform(c.fault_window_start, c.fault_window_end)) / 1000.0;
  const double bias_sign = unit(rng) < 0.5 ? -1.0 : 1.0;
  const bool pushed = unit(rng) < c.push_probability;
  const double push_mag = std::round(1000.0 * uniform(c.push_min, c.push_max)) / 1000.0;
  const double push_sign = unit(rng) < 0.5 ? -1.0 : 1.0;
  const double push_time = std::round(1000.0 * uniform(c.fault_window_start, c.fault_window_end)) / 1000.0;
  if (e.fault_class == "offset") {
    SensorFault f = SensorFault::with_defaults(FaultKind::bias, corner, fault_time);
    f.magnitude = bias_sign * StabilityMapConfig::offset_magnitude;
    e.fault = f;
  } else if (e.fault_class == "drift") {
    SensorFault f = SensorFault::with_defaults(FaultKind::drift, corner, fault_time);
    f.magnitude = bias_sign * StabilityMapConfig::drift_rate;
    e.fault = f;
  } else if (e.fault_class != "none") {
    SensorFault f = SensorFault::with_defaults(*parse_fault_kind(e.fault_class), corner, fault_time);
    if (f.kind == FaultKind::bias) f.magnitude *= bias_sign;  // +-default_bias
    e.fault = f;
  }
  if (pushed) e.push = LateralPush{push_sign * push_mag, push_time};
  return e;
}

SteppingScenario episode_scenario(const EpisodeSpec& e, SteppingController controller, double duration) {
  SteppingScenario sc;
  sc.controller = controller;
  sc.slope = SlopeSchedule::constant(e.slope);
  sc.robot.mass_scale = e.mass_scale;
  sc.model.mass_scale = 1.0;  // a plant mismatch: the controller is told the nominal masses
  sc.duration = duration;
  sc.seed = e.seed;
  sc.force_noise = e.noise;
  if (e.fault) sc.faults.push_back(*e.fault);
  if (e.push) sc.pushes.push_back(*e.push);
  sc.replay_cache = false;  // every episode has its own robot: no reuse, no growth
  sc.post_fall_time = 0.0;
  return sc;
}

RunOutcome to_outcome(const SteppingSummary& s) {
  RunOutcome r;
  r.error = s.error;
  r.fell = s.fell;
  r.fall_time_s = s.fall_time_s;
  r.safe = s.reached_safe_state && !s.fell;
  r.safe_time_s = s.safe_state_time_s;
  r.steps = s.steps_completed;
  r.steps_after_fault = s.steps_after_first_fault;
  r.cop_rms_mm = s.cop_tracking_rms_mm;
  r.max_foot_slip_mm = s.max_foot_slip_mm;
  r.sim_time_s = s.sim_time_s;
  r.outcome = s.error.empty() ? outcome_name(s) : "error";
  return r;
}

StabilityMapResult run_stability_map(const StabilityMapConfig& config) {
  StabilityMapResult out;
  const auto t0 = Clock::now();
  int threads = config.threads > 0 ? config.threads : static_cast<int>(std::thread::hardware_concurrency());
  if (threads <= 0) threads = 1;
  out.threads = threads;
  const SweepGrid grid = make_grid(config.sweeps);
  out.slope_sweep_duration = grid.slope_duration;
  out.push_sweep_after = grid.push_after;
  out.dead_cell_duration = grid.dead_duration;
  out.latency_duration = grid.latency_duration;
  out.family_duration = grid.family_duration;

  std::vector<SteppingController> controllers;
  if (config.run_cop) controllers.push_back(SteppingController::cop);
  if (config.run_replay) controllers.push_back(SteppingController::replay);

  // Result slots first (fixed order), then the jobs fill them.
  for (long long i = 0; i < config.episodes; ++i) {
    const EpisodeSpec spec = sample_episode(config, i);
    for (const SteppingController c : controllers)
      out.episodes.push_back(EpisodeResult{spec, c, RunOutcome{}});
  }
  for (const SteppingController c : controllers) {
    for (const double a : grid.slope_magnitudes) {
      out.slope_sweep.push_back(SlopePoint{c, a, RunOutcome{}});
      if (a != 0.0) out.slope_sweep.push_back(SlopePoint{c, -a, RunOutcome{}});
    }
  }
  std::map<double, std::pair<double, double>> times;  // slope -> (double, single) push times
  std::pair<double, double> flat_times{1.0, 1.5};
  for (const double a : grid.push_slopes) times[a] = flat_times;
  if (grid.push_times_from_clean_run && !grid.push_slopes.empty()) {
    for (const double a : grid.push_slopes) times[a] = push_times(a);
    flat_times = times.count(0.0) != 0 ? times[0.0] : push_times(0.0);
  }
  for (const SteppingController c : controllers) {
    for (const double a : grid.push_slopes) {
      for (const char* phase : {"double", "single"}) {
        for (const double sign : {1.0, -1.0}) {
          PushBisection b;
          b.controller = c;
          b.slope = a;
          b.phase = phase;
          // Replay plays the flat recording back: its phases are the flat run's.
          const auto& tt = c == SteppingController::replay ? flat_times : times[a];
          b.time = b.phase == "double" ? tt.first : tt.second;
          b.sign = sign;
          out.push_sweep.push_back(b);
        }
      }
    }
  }
  if (config.run_cop) {
    for (const double a : grid.dead_slopes) {
      for (int corner = 0; corner < 4; ++corner) {
        for (const double t : grid.dead_times)
          out.dead_cell_sweep.push_back(DeadCellPoint{a, corner, t, RunOutcome{}});
      }
    }
  }
  for (const SteppingController c : controllers) {
    for (const double a : grid.latency_slopes) {
      for (int k = 0; k <= grid.latency_max; ++k)
        out.latency_sweep.push_back(LatencyPoint{c, a, k, RunOutcome{}});
    }
  }

  if (config.run_cop) {
    for (const auto& fr : grid.family_robots) {
      for (const double a : grid.family_slopes) {
        FamilyPoint f;
        f.stance_ratio = fr[0];
        f.leg_length = fr[1];
        f.half_foot_width = fr[2];
        f.mass_scale = fr[3];
        f.slope = a;
        out.family_sweep.push_back(f);
      }
    }
  }

  std::mutex sim_mutex;
  double simulated = 0.0;
  long long runs = 0;
  const auto account = [&](const SteppingSummary& s) {
    std::lock_guard<std::mutex> lock(sim_mutex);
    simulated += s.sim_time_s;
    ++runs;
  };
  // The sweeps' scenario: nominal robot, constant slope, no extra time after a fall.
  const auto nominal = [](SteppingController controller, double slope, double duration) {
    SteppingScenario sc;
    sc.controller = controller;
    sc.slope = SlopeSchedule::constant(slope);
    sc.duration = duration;
    sc.post_fall_time = 0.0;
    return sc;
  };
  const auto run_into = [&account](RunOutcome& run, const SteppingScenario& sc) {
    const SteppingSummary s = run_stepping(sc);
    account(s);
    run = to_outcome(s);
  };
  std::vector<std::function<void()>> jobs;
  // Longest jobs first: the bisections, then the grids, then the episodes.
  for (PushBisection& b : out.push_sweep) {
    jobs.emplace_back([&b, &grid, &account, &nominal]() {
      const auto survives = [&](double magnitude, bool& ok) {
        SteppingScenario sc = nominal(b.controller, b.slope, b.time + grid.push_after);
        if (magnitude > 0.0) sc.pushes.push_back(LateralPush{b.sign * magnitude, b.time});
        const SteppingSummary s = run_stepping(sc);
        account(s);
        ++b.runs;
        if (!s.error.empty()) {
          b.error = s.error;
          ok = false;
          return false;
        }
        ok = true;
        return !s.fell;
      };
      bool ok = true;
      if (!survives(0.0, ok)) {
        if (ok) b.error = "falls without a push";
        b.survived = -1.0;
        return;
      }
      double lo = 0.0;
      double hi = grid.push_upper;
      if (survives(hi, ok)) {
        b.bracket_survived = true;
        b.survived = hi;
        b.fell_at = hi;
        return;
      }
      if (!ok) return;
      while (hi - lo > grid.push_tolerance) {
        const double mid = std::round(1000.0 * 0.5 * (lo + hi)) / 1000.0;
        if (survives(mid, ok)) {
          lo = mid;
        } else {
          if (!ok) return;
          hi = mid;
        }
      }
      b.survived = lo;
      b.fell_at = hi;
    });
  }
  for (SlopePoint& p : out.slope_sweep) {
    jobs.emplace_back([&p, &grid, &nominal, &run_into]() {
      run_into(p.run, nominal(p.controller, p.slope, grid.slope_duration));
    });
  }
  for (DeadCellPoint& p : out.dead_cell_sweep) {
    jobs.emplace_back([&p, &grid, &nominal, &run_into]() {
      SteppingScenario sc = nominal(SteppingController::cop, p.slope, grid.dead_duration);
      sc.faults.push_back(SensorFault::with_defaults(FaultKind::dead, p.corner, p.time));
      run_into(p.run, sc);
    });
  }
  for (LatencyPoint& p : out.latency_sweep) {
    jobs.emplace_back([&p, &grid, &nominal, &run_into]() {
      SteppingScenario sc = nominal(p.controller, p.slope, grid.latency_duration);
      sc.latency_ticks = p.ticks;
      run_into(p.run, sc);
    });
  }
  for (FamilyPoint& f : out.family_sweep) {
    jobs.emplace_back([&f, &grid, &nominal, &account]() {
      SteppingScenario sc = nominal(SteppingController::cop, f.slope, grid.family_duration);
      sc.robot.leg_length = f.leg_length;
      sc.robot.leg_com = f.leg_length / 2.0;
      sc.robot.half_stance = f.stance_ratio * f.leg_length;
      sc.robot.half_foot_width = f.half_foot_width;
      sc.robot.mass_scale = f.mass_scale;
      // The controller is told the plant (no model overrides); the runner refuses settings
      // validate() rejects, before any tick.
      const SteppingSummary s = run_stepping(sc);
      if (s.config_refused) {  // nothing ran: not counted as a run
        const std::string prefix = "controller configuration: ";
        const std::string why = s.error.rfind(prefix, 0) == 0 ? s.error.substr(prefix.size()) : s.error;
        f.refused = why.substr(0, why.find('\n'));
        return;
      }
      account(s);
      f.run = to_outcome(s);
    });
  }
  for (EpisodeResult& e : out.episodes) {
    jobs.emplace_back([&e, &config, &run_into]() {
      run_into(e.run, episode_scenario(e.spec, e.controller, config.duration));
    });
  }
  run_jobs(jobs, threads, config.progress, "stability map");
  out.simulated_s = simulated;
  out.runs = runs;
  out.wall_time_s = std::chrono::duration<double>(Clock::now() - t0).count();
  return out;
}

// ---- outputs ------------------------------------------------------------------------------------

namespace {

constexpr int kSlopeBins = 6;
constexpr int kMassBins = 4;

int bin_of(double v, double lo, double hi, int n) {
  if (!(hi > lo)) return 0;
  const int b = static_cast<int>(std::floor((v - lo) / (hi - lo) * n));
  return std::max(0, std::min(n - 1, b));
}

std::string optional_number(const std::optional<double>& v) { return v ? format_number(*v) : ""; }

bool write_file(const std::filesystem::path& path, const std::string& text, std::string& error) {
  std::FILE* f = std::fopen(path.string().c_str(), "w");
  if (f == nullptr) {
    error = "cannot open \"" + path.string() + "\" for writing";
    return false;
  }
  const bool ok = std::fputs(text.c_str(), f) >= 0;
  if (std::fclose(f) != 0 || !ok) {
    error = "writing \"" + path.string() + "\" failed";
    return false;
  }
  return true;
}

struct SlopeLimit {
  double contiguous = -1.0;  // every grid point from 0 up to it survived (negative: none)
  double first_fall = -1.0;  // the first that fell (negative: none)
  double largest = -1.0;     // the largest that survived, isolated falls below it or not
  int isolated_falls = 0;    // falls below `largest`
};

/// The slope limits on one side (sign > 0: alpha > 0) of the grid.
SlopeLimit slope_limit(const StabilityMapResult& r, SteppingController c, double sign) {
  std::vector<std::pair<double, bool>> pts;
  for (const SlopePoint& p : r.slope_sweep) {
    if (p.controller != c || !p.run.error.empty()) continue;
    if (p.slope == 0.0 || (p.slope > 0.0) == (sign > 0.0)) pts.emplace_back(std::fabs(p.slope), !p.run.fell);
  }
  std::sort(pts.begin(), pts.end());
  SlopeLimit l;
  for (const auto& [a, ok] : pts) {
    if (!ok) {
      l.first_fall = a;
      break;
    }
    l.contiguous = a;
  }
  for (const auto& [a, ok] : pts) {
    if (ok) l.largest = a;
  }
  for (const auto& [a, ok] : pts) {
    if (!ok && a < l.largest) ++l.isolated_falls;
  }
  return l;
}

std::string episodes_csv(const StabilityMapResult& r) {
  std::string s =
      "episode,seed,controller,slope,mass_scale,noise_n,fault_class,fault,push_ns,push_time_s,outcome,fell,"
      "fall_time_s,reached_safe_state,safe_time_s,steps,steps_after_fault,cop_rms_mm,max_foot_slip_mm,"
      "sim_time_s,error\n";
  for (const EpisodeResult& e : r.episodes) {
    const EpisodeSpec& p = e.spec;
    const RunOutcome& o = e.run;
    s += std::to_string(p.index) + "," + std::to_string(p.seed) + "," + controller_name(e.controller) + "," +
         fmt(p.slope, 6) + "," + fmt(p.mass_scale, 6) + "," + format_number(p.noise) + "," + p.fault_class + "," +
         (p.fault ? p.fault->to_string() : "") + "," + (p.push ? format_number(p.push->impulse) : "") + "," +
         (p.push ? format_number(p.push->time) : "") + "," + o.outcome + "," + (o.fell ? "1" : "0") + "," +
         optional_number(o.fall_time_s) + "," + (o.safe ? "1" : "0") + "," + optional_number(o.safe_time_s) +
         "," + std::to_string(o.steps) + "," +
         (o.steps_after_fault ? std::to_string(*o.steps_after_fault) : "") + "," + fmt(o.cop_rms_mm, 3) +
         "," + fmt(o.max_foot_slip_mm, 3) + "," + fmt(o.sim_time_s, 3) + "," +
         (o.error.empty() ? "" : "\"" + o.error.substr(0, o.error.find('\n')) + "\"") + "\n";
  }
  return s;
}

std::string map_bins_csv(const StabilityMapResult& r, const StabilityMapConfig& c) {
  std::map<std::string, std::vector<Tally>> bins;
  for (const EpisodeResult& e : r.episodes) {
    auto& v = bins[controller_name(e.controller)];
    if (v.empty()) v.resize(kSlopeBins * kMassBins);
    const int i = bin_of(e.spec.slope, -c.max_abs_slope, c.max_abs_slope, kSlopeBins);
    const int j = bin_of(e.spec.mass_scale, c.mass_scale_min, c.mass_scale_max, kMassBins);
    v[static_cast<std::size_t>(i * kMassBins + j)].add(e.run);
  }
  std::string s = "controller,slope_lo,slope_hi,mass_lo,mass_hi,episodes,fell,safe,fall_rate\n";
  const double ds = 2.0 * c.max_abs_slope / kSlopeBins;
  const double dm = (c.mass_scale_max - c.mass_scale_min) / kMassBins;
  for (const auto& [name, v] : bins) {
    for (int i = 0; i < kSlopeBins; ++i) {
      for (int j = 0; j < kMassBins; ++j) {
        const Tally& t = v[static_cast<std::size_t>(i * kMassBins + j)];
        s += name + "," + fmt(-c.max_abs_slope + ds * i, 4) + "," + fmt(-c.max_abs_slope + ds * (i + 1), 4) +
             "," + fmt(c.mass_scale_min + dm * j, 4) + "," + fmt(c.mass_scale_min + dm * (j + 1), 4) + "," +
             std::to_string(t.n) + "," + std::to_string(t.fell) + "," + std::to_string(t.safe) + "," +
             (t.n > 0 ? fmt(static_cast<double>(t.fell) / static_cast<double>(t.n), 4) : "") + "\n";
      }
    }
  }
  return s;
}

std::string slope_sweep_csv(const StabilityMapResult& r) {
  std::string s = "controller,slope,outcome,fell,fall_time_s,reached_safe_state,steps,cop_rms_mm\n";
  std::vector<const SlopePoint*> v;
  for (const SlopePoint& p : r.slope_sweep) v.push_back(&p);
  std::stable_sort(v.begin(), v.end(), [](const SlopePoint* a, const SlopePoint* b) {
    if (a->controller != b->controller) return a->controller < b->controller;
    return a->slope < b->slope;
  });
  for (const SlopePoint* p : v) {
    s += std::string(controller_name(p->controller)) + "," + fmt(p->slope, 3) + "," + p->run.outcome + "," +
         (p->run.fell ? "1" : "0") + "," + optional_number(p->run.fall_time_s) + "," +
         (p->run.safe ? "1" : "0") + "," + std::to_string(p->run.steps) + "," + fmt(p->run.cop_rms_mm, 3) +
         "\n";
  }
  return s;
}

std::string push_sweep_csv(const StabilityMapResult& r) {
  std::string s =
      "controller,slope,phase,push_time_s,direction,survived_ns,fell_at_ns,upper_bracket_survived,runs,"
      "note\n";
  for (const PushBisection& b : r.push_sweep) {
    s += std::string(controller_name(b.controller)) + "," + fmt(b.slope, 3) + "," + b.phase + "," + format_number(b.time) +
         "," + (b.sign > 0 ? "+x" : "-x") + "," + (b.survived >= 0.0 ? format_number(b.survived) : "") + "," +
         (b.survived >= 0.0 && !b.bracket_survived ? format_number(b.fell_at) : "") + "," +
         (b.bracket_survived ? "1" : "0") + "," + std::to_string(b.runs) + "," + b.error + "\n";
  }
  return s;
}

std::string dead_cell_csv(const StabilityMapResult& r) {
  std::string s =
      "slope,corner,fault_time_s,outcome,fell,fall_time_s,reached_safe_state,safe_time_s,steps_after_fault\n";
  for (const DeadCellPoint& p : r.dead_cell_sweep) {
    s += fmt(p.slope, 3) + "," + corner_name(p.corner) + "," + format_number(p.time) + "," + p.run.outcome + "," +
         (p.run.fell ? "1" : "0") + "," + optional_number(p.run.fall_time_s) + "," +
         (p.run.safe ? "1" : "0") + "," + optional_number(p.run.safe_time_s) + "," +
         (p.run.steps_after_fault ? std::to_string(*p.run.steps_after_fault) : "") + "\n";
  }
  return s;
}

std::string latency_csv(const StabilityMapResult& r) {
  std::string s = "controller,slope,latency_ticks,outcome,fell,fall_time_s,reached_safe_state,steps\n";
  for (const LatencyPoint& p : r.latency_sweep) {
    s += std::string(controller_name(p.controller)) + "," + fmt(p.slope, 3) + "," + std::to_string(p.ticks) + "," +
         p.run.outcome + "," + (p.run.fell ? "1" : "0") + "," + optional_number(p.run.fall_time_s) + "," +
         (p.run.safe ? "1" : "0") + "," + std::to_string(p.run.steps) + "\n";
  }
  return s;
}

std::string family_csv(const StabilityMapResult& r) {
  std::string s =
      "stance_ratio,half_stance,leg_length,half_foot_width,mass_scale,slope,refused,outcome,fell,fall_time_s,steps,"
      "cop_rms_mm,max_foot_slip_mm\n";
  for (const FamilyPoint& f : r.family_sweep) {
    s += fmt(f.stance_ratio, 3) + "," + fmt(f.stance_ratio * f.leg_length, 5) + "," + fmt(f.leg_length, 3) + "," +
         fmt(f.half_foot_width, 4) + "," + fmt(f.mass_scale, 2) + "," + fmt(f.slope, 3) + "," +
         (f.refused.empty() ? "0" : "1") + "," + (f.refused.empty() ? f.run.outcome : std::string("refused")) + "," +
         (f.run.fell ? "1" : "0") + "," + optional_number(f.run.fall_time_s) + "," + std::to_string(f.run.steps) +
         "," + (f.refused.empty() ? fmt(f.run.cop_rms_mm, 3) : std::string()) + "," +
         (f.refused.empty() ? fmt(f.run.max_foot_slip_mm, 2) : std::string()) + "\n";
  }
  return s;
}

}  // namespace

std::string stability_report(const StabilityMapResult& r, const StabilityMapConfig& c) {
  const SweepGrid grid = make_grid(c.sweeps);  // the grids the sweeps ran on
  std::ostringstream o;
  std::vector<SteppingController> ctls;
  if (c.run_cop) ctls.push_back(SteppingController::cop);
  if (c.run_replay) ctls.push_back(SteppingController::replay);

  // Headline figures.
  o << "## Headline figures\n\n";
  if (!r.slope_sweep.empty()) {
    for (const SteppingController ct : ctls) {
      const auto up = slope_limit(r, ct, 1.0);
      const auto down = slope_limit(r, ct, -1.0);
      const auto side = [](const SlopeLimit& l) {
        std::string s = l.contiguous >= 0.0 ? "every slope up to " + fmt(l.contiguous, 2) + " rad"
                                            : "none (falls on flat ground)";
        if (l.first_fall >= 0.0) {
          s += " (first fall at " + fmt(l.first_fall, 2) + ")";
        } else {
          s += " (no fall up to the end of the grid)";
        }
        if (l.largest > l.contiguous) {
          s += ", largest survived " + fmt(l.largest, 2) + " rad with " + std::to_string(l.isolated_falls) +
               " falls below it";
        }
        return s;
      };
      o << "- Largest slope survived, `" << controller_name(ct) << "`, " << format_number(r.slope_sweep_duration)
        << " s, nominal robot, grid step "
        << format_number(grid.slope_magnitudes.size() > 1 ? grid.slope_magnitudes[1] - grid.slope_magnitudes[0] : 0.0)
        << " rad: uphill to the left (+alpha) " << side(up) << "; (-alpha) "
        << side(down) << ".\n";
    }
  }
  if (!r.push_sweep.empty()) {
    for (const SteppingController ct : ctls) {
      for (const double slope : grid.push_slopes) {
        double worst = 1e9;
        double best = -1.0;
        int n = 0;
        for (const PushBisection& b : r.push_sweep) {
          if (b.controller != ct || std::fabs(b.slope - slope) > 1e-9 || b.survived < 0.0) continue;
          worst = std::min(worst, b.survived);
          best = std::max(best, b.survived);
          ++n;
        }
        if (n == 0) continue;
        o << "- Largest push survived, `" << controller_name(ct) << "`, slope " << fmt(slope, 1)
          << " rad: " << fmt(worst, 3) << " N s in the worst phase/direction, " << fmt(best, 3)
          << " N s in the best (" << n << " bisections, see the push table).\n";
      }
    }
  }
  if (!r.dead_cell_sweep.empty()) {
    Tally t;
    std::vector<double> slopes;
    std::vector<double> times;
    for (const DeadCellPoint& p : r.dead_cell_sweep) {
      t.add(p.run);
      if (std::find(slopes.begin(), slopes.end(), p.slope) == slopes.end()) slopes.push_back(p.slope);
      if (std::find(times.begin(), times.end(), p.time) == times.end()) times.push_back(p.time);
    }
    o << "- One dead load cell (`cop`; every corner, " << times.size() << " fault times, " << slopes.size()
      << " slopes; " << t.n << " runs): fall rate " << percent(t.fell, t.n) << " (95 % CI "
      << wilson(t.fell, t.n) << "), safe state " << percent(t.safe, t.n) << ", kept stepping "
      << percent(t.n - t.fell - t.safe, t.n) << ".\n";
  }
  if (!r.episodes.empty()) {
    for (const SteppingController ct : ctls) {
      Tally all;
      Tally dead;
      Tally dead_quiet;  // without a push
      Tally clean;
      Tally quiet;
      for (const EpisodeResult& e : r.episodes) {
        if (e.controller != ct) continue;
        all.add(e.run);
        if (e.spec.fault_class == "dead") dead.add(e.run);
        if (e.spec.fault_class == "dead" && !e.spec.push) dead_quiet.add(e.run);
        if (e.spec.fault_class == "none" && !e.spec.push) clean.add(e.run);
        if (e.spec.fault_class == "none" && !e.spec.push && e.spec.noise == 0.0) quiet.add(e.run);
      }
      o << "- Monte Carlo, `" << controller_name(ct) << "`: fall rate " << percent(all.fell, all.n) << " of "
        << all.n << " episodes (95 % CI " << wilson(all.fell, all.n) << "); with one dead cell "
        << percent(dead.fell, dead.n) << " of " << dead.n << " (safe state " << percent(dead.safe, dead.n)
        << "; without a push " << percent(dead_quiet.fell, dead_quiet.n) << " of " << dead_quiet.n
        << "); without fault or push " << percent(clean.fell, clean.n) << " of " << clean.n
        << ", of which without noise either " << percent(quiet.fell, quiet.n) << " of " << quiet.n << ".\n";
    }
  }
  if (!r.latency_sweep.empty()) {
    for (const SteppingController ct : ctls) {
      std::map<double, std::vector<std::pair<int, bool>>> by_slope;
      for (const LatencyPoint& p : r.latency_sweep) {
        if (p.controller == ct && p.run.error.empty()) by_slope[p.slope].emplace_back(p.ticks, !p.run.fell);
      }
      std::string line;
      for (auto& [slope, v] : by_slope) {
        std::sort(v.begin(), v.end());
        int ok = -1;
        for (const auto& [k, survived] : v) {
          if (!survived) break;
          ok = k;
        }
        if (!line.empty()) line += ", ";
        line += "slope " + fmt(slope, 1) + ": " +
                (ok >= 0 ? std::to_string(ok) + " ticks" : "falls without latency");
      }
      o << "- Largest measurement latency without a fall (the safe state counts as survived), `"
        << controller_name(ct) << "` (" << format_number(r.latency_duration) << " s, nominal robot): " << line << ".\n";
    }
  }
  o << "\n";

  // Settings.
  o << "## Settings\n\n";
  o << "- Episodes: " << c.episodes << " (each run by "
    << (c.run_cop && c.run_replay ? "`cop` and `replay`"
        : c.run_cop               ? "`cop`"
                                  : "`replay`")
    << " on the same draw: same seed, slope, mass, noise, fault and push), " << format_number(c.duration)
    << " s each at 1 kHz, base seed " << c.seed << "; episode i uses seed mix_seed(base + i).\n";
  o << "- Draws: slope ~ U(" << fmt(-c.max_abs_slope, 2) << ", " << fmt(c.max_abs_slope, 2)
    << ") rad; mass_scale ~ U(" << fmt(c.mass_scale_min, 2) << ", " << fmt(c.mass_scale_max, 2)
    << ") (plant only); noise std uniform in {";
  for (std::size_t i = 0; i < c.noise_levels.size(); ++i) o << (i ? ", " : "") << format_number(c.noise_levels[i]);
  o << "} N; fault class uniform in {";
  for (std::size_t i = 0; i < c.fault_classes.size(); ++i) o << (i ? ", " : "") << c.fault_classes[i];
  o << "} on a uniform corner from t ~ U(" << format_number(c.fault_window_start) << ", " << format_number(c.fault_window_end)
    << ") s (dead, stuck, bias +-" << format_number(SensorFault::default_bias) << " N, offset +-"
    << format_number(StabilityMapConfig::offset_magnitude) << " N, drift +-" << format_number(StabilityMapConfig::drift_rate)
    << " N/s until the end; spike +"
    << format_number(SensorFault::default_spike) << " N for " << format_number(1e3 * SensorFault::default_spike_duration)
    << " ms); one push with probability "
    << format_number(c.push_probability) << ", |impulse| ~ U(" << format_number(c.push_min) << ", " << format_number(c.push_max)
    << ") N s, random sign, at t ~ U(" << format_number(c.fault_window_start) << ", " << format_number(c.fault_window_end)
    << ") s.\n";
  o << "- Outcome of a run: **fell** (the plant's fall detector), **safe** (no fall, the controller reached "
       "its safe "
       "state), **stepping** (neither). `replay` never has a safe state and does not use the load cells (its "
       "faults "
       "are logged only).\n";
  o << "- " << r.runs << " runs, " << fmt(r.simulated_s, 0)
    << " s simulated (replay's flat recordings not counted), " << r.threads << " worker threads.\n\n";

  // Fall rate per condition.
  if (!r.episodes.empty()) {
    o << "## Fall rate per condition (Monte Carlo)\n\n";
    o << "| condition |";
    for (const SteppingController ct : ctls) o << " `" << controller_name(ct) << "` n | fell | 95 % CI [%] | safe |";
    o << "\n|---|";
    for (std::size_t i = 0; i < ctls.size(); ++i) o << "---:|---:|---:|---:|";
    o << "\n";
    struct Condition {
      std::string name;
      std::function<bool(const EpisodeSpec&)> keep;
    };
    std::vector<Condition> conds;
    conds.push_back({"all episodes", [](const EpisodeSpec&) { return true; }});
    conds.push_back(
        {"no fault, no push", [](const EpisodeSpec& e) { return e.fault_class == "none" && !e.push; }});
    for (const double n : c.noise_levels) {
      const std::string name = "no fault, no push, noise " + format_number(n) + " N";
      bool seen = false;
      for (const Condition& x : conds) seen = seen || x.name == name;
      if (!seen) {
        conds.push_back(
            {name, [n](const EpisodeSpec& e) { return e.fault_class == "none" && !e.push && e.noise == n; }});
      }
    }
    std::vector<std::string> classes;
    for (const std::string& k : c.fault_classes) {
      if (std::find(classes.begin(), classes.end(), k) == classes.end()) classes.push_back(k);
    }
    for (const std::string& k : classes) {
      conds.push_back({"fault: " + (k == "none" ? std::string("none") : "one " + k + " cell"),
                       [k](const EpisodeSpec& e) { return e.fault_class == k; }});
    }
    // The pushes (up to 1 N s, beyond the worst phase's limit) dominate every class above; the
    // same classes without a push show what the fault itself costs.
    for (const std::string& k : classes) {
      if (k == "none") continue;
      conds.push_back({"fault: one " + k + " cell, no push",
                       [k](const EpisodeSpec& e) { return e.fault_class == k && !e.push; }});
    }
    // The dead / stuck target of docs/robustness.md: one such cell, slopes to +-0.2 rad.
    const bool dead_or_stuck = std::find(classes.begin(), classes.end(), "dead") != classes.end() ||
                               std::find(classes.begin(), classes.end(), "stuck") != classes.end();
    if (dead_or_stuck)
      conds.push_back({"fault: one dead or stuck cell, no push, |slope| <= 0.2 rad", [](const EpisodeSpec& e) {
                         return (e.fault_class == "dead" || e.fault_class == "stuck") && !e.push &&
                                std::fabs(e.slope) <= 0.2;
                       }});
    conds.push_back({"no push", [](const EpisodeSpec& e) { return !e.push; }});
    const double mid_push = 0.5 * (c.push_min + c.push_max);
    conds.push_back({"push |J| < " + format_number(mid_push) + " N s", [mid_push](const EpisodeSpec& e) {
                       return e.push && std::fabs(e.push->impulse) < mid_push;
                     }});
    conds.push_back({"push |J| >= " + format_number(mid_push) + " N s", [mid_push](const EpisodeSpec& e) {
                       return e.push && std::fabs(e.push->impulse) >= mid_push;
                     }});
    for (const double n : c.noise_levels) {
      bool seen = false;
      for (const Condition& x : conds) seen = seen || x.name == "noise " + format_number(n) + " N";
      if (!seen)
        conds.push_back({"noise " + format_number(n) + " N", [n](const EpisodeSpec& e) { return e.noise == n; }});
    }
    const double third = c.max_abs_slope / 3.0;
    for (int i = 0; i < 3; ++i) {
      const double lo = third * i;
      const double hi = third * (i + 1);
      conds.push_back({"|slope| in [" + fmt(lo, 2) + ", " + fmt(hi, 2) + (i == 2 ? "]" : ")") + " rad",
                       [lo, hi, i](const EpisodeSpec& e) {
                         const double a = std::fabs(e.slope);
                         return a >= lo && (a < hi || i == 2);
                       }});
    }
    const double mm = 0.5 * (c.mass_scale_min + c.mass_scale_max);
    conds.push_back({"mass_scale < " + fmt(mm, 2), [mm](const EpisodeSpec& e) { return e.mass_scale < mm; }});
    conds.push_back(
        {"mass_scale >= " + fmt(mm, 2), [mm](const EpisodeSpec& e) { return e.mass_scale >= mm; }});
    for (const Condition& cond : conds) {
      o << "| " << cond.name << " |";
      for (const SteppingController ct : ctls) {
        Tally t;
        for (const EpisodeResult& e : r.episodes) {
          if (e.controller == ct && cond.keep(e.spec)) t.add(e.run);
        }
        o << " " << t.n << " | " << percent(t.fell, t.n) << " | " << wilson(t.fell, t.n) << " | "
          << percent(t.safe, t.n) << " |";
      }
      o << "\n";
    }
    o << "\n";

    o << "## Stability map (fall rate per slope x mass-scale bin, all episodes)\n\n";
    const double ds = 2.0 * c.max_abs_slope / kSlopeBins;
    const double dm = (c.mass_scale_max - c.mass_scale_min) / kMassBins;
    for (const SteppingController ct : ctls) {
      std::vector<Tally> v(kSlopeBins * kMassBins);
      for (const EpisodeResult& e : r.episodes) {
        if (e.controller != ct) continue;
        v[static_cast<std::size_t>(bin_of(e.spec.slope, -c.max_abs_slope, c.max_abs_slope, kSlopeBins) *
                                       kMassBins +
                                   bin_of(e.spec.mass_scale, c.mass_scale_min, c.mass_scale_max, kMassBins))]
            .add(e.run);
      }
      o << "`" << controller_name(ct) << "`: fall rate (episodes)\n\n| slope [rad] \\ mass_scale |";
      for (int j = 0; j < kMassBins; ++j)
        o << " " << fmt(c.mass_scale_min + dm * j, 1) << "–" << fmt(c.mass_scale_min + dm * (j + 1), 1)
          << " |";
      o << "\n|---|";
      for (int j = 0; j < kMassBins; ++j) o << "---:|";
      o << "\n";
      for (int i = 0; i < kSlopeBins; ++i) {
        o << "| " << fmt(-c.max_abs_slope + ds * i, 2) << " to " << fmt(-c.max_abs_slope + ds * (i + 1), 2)
          << " |";
        for (int j = 0; j < kMassBins; ++j) {
          const Tally& t = v[static_cast<std::size_t>(i * kMassBins + j)];
          o << " "
            << (t.n > 0 ? fmt(100.0 * static_cast<double>(t.fell) / static_cast<double>(t.n), 0) + " %" : "—")
            << " (" << t.n << ") |";
        }
        o << "\n";
      }
      o << "\n";
    }
  }

  if (!r.slope_sweep.empty()) {
    o << "## Slope sweep (nominal robot, no faults, " << format_number(r.slope_sweep_duration) << " s per run)\n\n";
    o << "Falls (`fell at` in seconds) on the grid; every slope not listed survived.\n\n";
    o << "| controller | slopes that fell (rad: fall time s) |\n|---|---|\n";
    for (const SteppingController ct : ctls) {
      std::vector<const SlopePoint*> v;
      for (const SlopePoint& p : r.slope_sweep) {
        if (p.controller == ct && p.run.fell) v.push_back(&p);
      }
      std::sort(v.begin(), v.end(),
                [](const SlopePoint* a, const SlopePoint* b) { return a->slope < b->slope; });
      std::string s;
      for (const SlopePoint* p : v) {
        if (!s.empty()) s += ", ";
        s += fmt(p->slope, 2) + ": " + (p->run.fall_time_s ? fmt(*p->run.fall_time_s, 1) : "?");
      }
      o << "| `" << controller_name(ct) << "` | " << (s.empty() ? "none" : s) << " |\n";
    }
    o << "\n";
  }

  if (!r.push_sweep.empty()) {
    o << "## Push sweep (nominal robot, bisection of |impulse| on the body link, "
      << format_number(r.push_sweep_after) << " s simulated after the push)\n\n";
    o << "`double`: push in the middle of the first shift to the right (double support); `single`: in the "
         "middle of "
         "the first right single support (replay: the flat recording's phases). +x is toward the left foot. "
         "Bisection to "
      << format_number(grid.push_tolerance) << " N s between 0 and " << format_number(grid.push_upper)
      << " N s, assuming a monotone outcome.\n\n";
    o << "| controller | slope [rad] | phase | t [s] | direction | survived [N s] | fell at [N s] | runs |\n";
    o << "|---|---:|---|---:|---|---:|---:|---:|\n";
    for (const PushBisection& b : r.push_sweep) {
      o << "| `" << controller_name(b.controller) << "` | " << fmt(b.slope, 1) << " | " << b.phase << " | "
        << fmt(b.time, 3) << " | " << (b.sign > 0 ? "+x" : "-x") << " | "
        << (b.survived >= 0.0 ? fmt(b.survived, 3) + (b.bracket_survived ? " (upper bracket)" : "") : "—")
        << " | "
        << (b.survived >= 0.0 && !b.bracket_survived ? fmt(b.fell_at, 3) : (b.error.empty() ? "—" : b.error))
        << " | " << b.runs << " |\n";
    }
    o << "\n";
  }

  if (!r.dead_cell_sweep.empty()) {
    o << "## One dead load cell (`cop`, dead from the fault time to the end, " << format_number(r.dead_cell_duration)
      << " s per run)\n\n";
    o << "| slope [rad] | corner | runs | fell | safe | kept stepping |\n|---:|---|---:|---:|---:|---:|\n";
    std::map<std::pair<double, int>, Tally> t;
    std::map<int, Tally> by_corner;
    std::map<double, Tally> by_slope;
    for (const DeadCellPoint& p : r.dead_cell_sweep) {
      t[{p.slope, p.corner}].add(p.run);
      by_corner[p.corner].add(p.run);
      by_slope[p.slope].add(p.run);
    }
    for (const auto& [key, v] : t) {
      o << "| " << fmt(key.first, 1) << " | " << corner_name(key.second) << " | " << v.n << " | "
        << percent(v.fell, v.n) << " | " << percent(v.safe, v.n) << " | "
        << percent(v.n - v.fell - v.safe, v.n) << " |\n";
    }
    for (const auto& [corner, v] : by_corner) {
      o << "| all | " << corner_name(corner) << " | " << v.n << " | " << percent(v.fell, v.n) << " | "
        << percent(v.safe, v.n) << " | " << percent(v.n - v.fell - v.safe, v.n) << " |\n";
    }
    for (const auto& [slope, v] : by_slope) {
      o << "| " << fmt(slope, 1) << " | all | " << v.n << " | " << percent(v.fell, v.n) << " | "
        << percent(v.safe, v.n) << " | " << percent(v.n - v.fell - v.safe, v.n) << " |\n";
    }
    o << "\nFault times: ";
    std::vector<double> times;
    for (const DeadCellPoint& p : r.dead_cell_sweep) {
      if (std::find(times.begin(), times.end(), p.time) == times.end()) times.push_back(p.time);
    }
    for (std::size_t i = 0; i < times.size(); ++i) o << (i ? ", " : "") << format_number(times[i]);
    o << " s. `replay` does not read the load cells: "
         "its "
         "dead-cell outcome is its clean outcome.\n\n";
  }

  if (!r.latency_sweep.empty()) {
    o << "## Latency sweep (nominal robot, " << format_number(r.latency_duration) << " s per run)\n\n";
    o << "| controller | slope [rad] |";
    int kmax = 0;
    for (const LatencyPoint& p : r.latency_sweep) kmax = std::max(kmax, p.ticks);
    for (int k = 0; k <= kmax; ++k) o << " " << k << " |";
    o << "\n|---|---:|";
    for (int k = 0; k <= kmax; ++k) o << "---|";
    o << "\n";
    std::map<std::pair<int, double>, std::vector<const LatencyPoint*>> rows;
    for (const LatencyPoint& p : r.latency_sweep)
      rows[{static_cast<int>(p.controller), p.slope}].push_back(&p);
    for (auto& [key, v] : rows) {
      std::sort(v.begin(), v.end(),
                [](const LatencyPoint* a, const LatencyPoint* b) { return a->ticks < b->ticks; });
      o << "| `" << controller_name(static_cast<SteppingController>(key.first)) << "` | " << fmt(key.second, 1)
        << " |";
      for (const LatencyPoint* p : v) {
        o << " "
          << (p->run.fell ? "fell " + (p->run.fall_time_s ? fmt(*p->run.fall_time_s, 1) : std::string("?"))
                          : p->run.outcome)
          << " |";
      }
      o << "\n";
    }
    o << "\n(latency in control periods of 1 ms; `fell T`: fell at T s.)\n\n";
  }

  if (!r.family_sweep.empty()) {
    // Per robot: its runs in slope order; the target: no fall and at least family_min_steps
    // steps on every slope.
    std::vector<std::array<double, 4>> robots;
    std::map<std::array<double, 4>, std::vector<const FamilyPoint*>> by_robot;
    for (const FamilyPoint& f : r.family_sweep) {
      const std::array<double, 4> key{f.stance_ratio, f.leg_length, f.half_foot_width, f.mass_scale};
      if (by_robot.count(key) == 0) robots.push_back(key);
      by_robot[key].push_back(&f);
    }
    Tally runs;
    int refused = 0;
    int meets = 0;
    int robots_falling = 0;
    std::string rows;
    for (const auto& key : robots) {
      const auto& v = by_robot[key];
      std::string why;
      for (const FamilyPoint* f : v)
        if (!f->refused.empty()) why = f->refused;
      rows += "| " + fmt(key[0], 2) + " | " + fmt(key[0] * key[1], 4) + " | " + fmt(key[1], 2) + " | " + fmt(key[2], 3) +
              " | x" + format_number(key[3]) + " | ";
      if (!why.empty()) {
        ++refused;
        rows += "refused: " + why + " | - |\n";
        continue;
      }
      bool ok = true;
      bool fell = false;
      std::string cells;
      for (const FamilyPoint* f : v) {
        runs.add(f->run);
        if (!f->run.error.empty()) {
          ok = false;
          cells += (cells.empty() ? "" : " / ") + std::string("error");
          continue;
        }
        fell = fell || f->run.fell;
        ok = ok && !f->run.fell && f->run.steps >= r.family_min_steps;
        cells += (cells.empty() ? "" : " / ") + std::to_string(f->run.steps) +
                 (f->run.fell ? "F" + (f->run.fall_time_s ? fmt(*f->run.fall_time_s, 0) : std::string("?"))
                              : (f->run.safe ? std::string("S") : std::string()));
      }
      if (ok) ++meets;
      if (fell) ++robots_falling;
      rows += cells + " | " + (ok ? "yes" : "no") + " |\n";
    }
    o << "## Robot family (`cop`, each robot described by its dimensions to plant and controller, "
      << format_number(r.family_duration) << " s per run)\n\n";
    o << "x_f/L, L, l_f and the masses of docs/robustness.md (\"Any robot from its dimensions\"), l = L / 2, "
         "l_B = 0.07 m, settings from `make_stepping_config`; slopes";
    std::vector<double> slopes;
    for (const FamilyPoint* f : by_robot[robots.front()]) slopes.push_back(f->slope);
    for (std::size_t i = 0; i < slopes.size(); ++i) o << (i ? ", " : " ") << fmt(slopes[i], 2);
    o << " rad. " << robots.size() << " robots: " << refused << " refused by `validate()` (not run); of the "
      << runs.n << " runs of the others " << runs.fell << " fell (" << percent(runs.fell, runs.n) << ", 95 % CI "
      << wilson(runs.fell, runs.n) << "), on " << robots_falling << (robots_falling == 1 ? " robot; " : " robots; ") << meets << " of "
      << robots.size() - static_cast<std::size_t>(refused) << " meet the target (no fall and at least "
      << r.family_min_steps << " steps on every slope).\n\n";
    o << "| x_f/L | x_f [m] | L [m] | l_f [m] | mass | steps per slope (F T: fell at T s, S: safe state) | "
         "target met |\n|---:|---:|---:|---:|---|---|---|\n";
    o << rows << "\n";
  }
  return o.str();
}

bool write_stability_outputs(const StabilityMapResult& r, const StabilityMapConfig& c, const std::string& dir,
                             std::string& error) {
  try {
    namespace fs = std::filesystem;
    std::error_code ec;
    fs::create_directories(dir, ec);
    if (ec) {
      error = "cannot create \"" + dir + "\": " + ec.message();
      return false;
    }
    const fs::path d(dir);
    return write_file(d / "episodes.csv", episodes_csv(r), error) &&
           write_file(d / "map_bins.csv", map_bins_csv(r, c), error) &&
           write_file(d / "slope_sweep.csv", slope_sweep_csv(r), error) &&
           write_file(d / "push_sweep.csv", push_sweep_csv(r), error) &&
           write_file(d / "dead_cell_sweep.csv", dead_cell_csv(r), error) &&
           write_file(d / "latency_sweep.csv", latency_csv(r), error) &&
           write_file(d / "family_sweep.csv", family_csv(r), error) &&
           write_file(d / "report.md", stability_report(r, c), error);
  } catch (const std::exception& e) {
    error = std::string("writing the outputs failed: ") + e.what();
    return false;
  }
}

}  // namespace poise_sim
