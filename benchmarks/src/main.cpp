// SPDX-License-Identifier: MIT
/// poise-bench: Google Benchmark microbenchmarks (default), plus three modes:
///
///   poise-bench [google-benchmark flags]      every benchmark (--benchmark_format=json works)
///   poise-bench --worst-case [--ticks N] [--json FILE]
///       records an N-tick closed-loop stepping trace in Box2D (default 10^6 ticks = 1000 s,
///       every phase and switch), replays it through the controller (double, then float),
///       timing every update with steady_clock, and reports median, p99, p99.9, p99.99 and
///       max per tick, and the clock's own overhead.
///   poise-bench --sim-speed [--seconds S] [--json FILE]
///       closed-loop Box2D stepping (flat and 0.2 rad, S simulated seconds each, default 60):
///       simulated seconds per wall-clock second.
///   poise-bench --count-ticks N [--trace balance|stepping] [--impl library|hand-written]
///       N controller updates through one non-inlined function, poise_bench::counted_tick
///       (scripts/callgrind_tick.sh counts its instructions under valgrind --tool=callgrind).
///       --impl hand-written runs the hand-written baseline (benchmarks/baselines) instead,
///       through poise_bench::counted_hand_written_tick, on the same trace values (balance
///       trace only: the baseline implements the balance configuration, not stepping). Both
///       print the sum of the first joint's torques as checksum: equal on the balance trace.
#include "baselines/hand_written_tick.hpp"
#include "bench_inputs.hpp"

#include <poise/poise.hpp>
#include <poise_sim/stepping_runner.hpp>

#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

namespace poise_bench {
void register_component_benchmarks();
void register_full_tick_benchmarks();

/// One update through a call the compiler may not inline (the callgrind script's anchor).
__attribute__((noinline)) void counted_tick(poise::LateralSteppingController<double>& controller,
                                            const Measurement& m,
                                            poise::SteppingCommand<double>& out) noexcept {
  controller.update(m, out);  // into caller-owned storage, as a 1 kHz loop calls it
}

/// One tick of the hand-written baseline, likewise not inlined (its own callgrind anchor; the
/// name does not match the library's pattern poise_bench::counted_tick*).
__attribute__((noinline)) void counted_hand_written_tick(HandWrittenTick& tick, const TickInput& in,
                                                         double tau[4]) noexcept {
  tick.update(in, tau);
}
}  // namespace poise_bench

namespace {

using Clock = std::chrono::steady_clock;

struct Options {
  enum class Mode { benchmarks, worst_case, sim_speed, count_ticks } mode = Mode::benchmarks;
  long long ticks = 1000000;
  double seconds = 60.0;
  std::string json;
  std::string trace = "balance";
  std::string impl = "library";
};

double percentile(std::vector<double>& v, double q) {
  if (v.empty()) return 0.0;
  const std::size_t idx = std::min(v.size() - 1, static_cast<std::size_t>(q * static_cast<double>(v.size() - 1) + 0.5));
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(idx), v.end());
  return v[idx];
}

struct Stats {
  double median = 0, p99 = 0, p999 = 0, p9999 = 0, max = 0, mean = 0;
};

Stats stats_of(std::vector<double> v) {
  Stats s;
  if (v.empty()) return s;
  double sum = 0;
  for (double x : v) sum += x;
  s.mean = sum / static_cast<double>(v.size());
  s.max = *std::max_element(v.begin(), v.end());
  s.median = percentile(v, 0.5);
  s.p99 = percentile(v, 0.99);
  s.p999 = percentile(v, 0.999);
  s.p9999 = percentile(v, 0.9999);
  return s;
}

struct Replay {
  Stats stats;
  int switches = 0;  ///< phase transitions seen
  int steps = 0;     ///< steps completed at the end
};

template <typename S>
Replay time_replay(const std::vector<poise_bench::Measurement>& trace64) {
  const auto trace = poise_bench::cast_trace<S>(trace64);
  poise::LateralSteppingController<S> controller;
  std::vector<double> ns(trace.size());
  Replay r;
  for (std::size_t k = 0; k < trace.size(); ++k) {
    const auto t0 = Clock::now();
    const auto cmd = controller.update(trace[k]);
    const auto t1 = Clock::now();
    benchmark::DoNotOptimize(cmd);
    ns[k] = static_cast<double>(std::chrono::duration_cast<std::chrono::nanoseconds>(t1 - t0).count());
    if (cmd.transition != poise::Transition::none) ++r.switches;
    r.steps = cmd.steps_completed;
  }
  r.stats = stats_of(std::move(ns));
  return r;
}

std::string stats_json(const Stats& s) {
  char buf[256];
  std::snprintf(buf, sizeof buf,
                "{\"median_ns\": %.1f, \"p99_ns\": %.1f, \"p999_ns\": %.1f, \"p9999_ns\": %.1f, "
                "\"max_ns\": %.1f, \"mean_ns\": %.2f}",
                s.median, s.p99, s.p999, s.p9999, s.max, s.mean);
  return buf;
}

void emit(const std::string& json, const std::string& path) {
  if (path.empty()) {
    std::printf("%s\n", json.c_str());
    return;
  }
  std::FILE* f = std::fopen(path.c_str(), "w");
  if (!f) {
    std::fprintf(stderr, "poise-bench: cannot write %s\n", path.c_str());
    std::exit(1);
  }
  std::fprintf(f, "%s\n", json.c_str());
  std::fclose(f);
  std::printf("%s\n", json.c_str());
}

int worst_case(const Options& o) {
  std::fprintf(stderr, "poise-bench: recording a %lld-tick stepping trace in Box2D...\n", o.ticks);
  const auto trace = poise_bench::record_stepping_trace(o.ticks);
  // The clock's own cost: back-to-back reads.
  std::vector<double> overhead(100000);
  for (double& v : overhead) {
    const auto t0 = Clock::now();
    const auto t1 = Clock::now();
    v = static_cast<double>(std::chrono::duration_cast<std::chrono::nanoseconds>(t1 - t0).count());
  }
  const Replay d = time_replay<double>(trace);
  const Replay f = time_replay<float>(trace);
  const Stats c = stats_of(overhead);
  std::string json = "{\"mode\": \"worst_case\", \"ticks\": " + std::to_string(trace.size()) +
                     ", \"phase_switches\": " + std::to_string(d.switches) +
                     ", \"steps\": " + std::to_string(d.steps) +
                     ", \"double\": " + stats_json(d.stats) + ", \"float\": " + stats_json(f.stats) +
                     ", \"float_phase_switches\": " + std::to_string(f.switches) +
                     ", \"clock_overhead\": " + stats_json(c) + "}";
  emit(json, o.json);
  return 0;
}

int sim_speed(const Options& o) {
  std::string json = "{\"mode\": \"sim_speed\", \"runs\": [";
  const double slopes[] = {0.0, 0.2};
  bool first = true;
  for (double alpha : slopes) {
    poise_sim::SteppingScenario sc;
    sc.duration = o.seconds;
    sc.slope = poise_sim::SlopeSchedule::constant(alpha);
    const auto s = poise_sim::run_stepping(sc);
    if (!s.error.empty()) {
      std::fprintf(stderr, "poise-bench: %s\n", s.error.c_str());
      return 1;
    }
    char buf[512];
    std::snprintf(buf, sizeof buf,
                  "%s{\"slope\": %.3f, \"sim_time_s\": %.3f, \"wall_time_s\": %.4f, "
                  "\"realtime_factor\": %.2f, \"fell\": %s, \"steps\": %d, "
                  "\"controller_update_ns_median\": %.1f}",
                  first ? "" : ", ", alpha, s.sim_time_s, s.wall_time_s, s.realtime_factor,
                  s.fell ? "true" : "false", s.steps_completed, s.controller_update_ns_median);
    json += buf;
    first = false;
  }
  json += "]}";
  emit(json, o.json);
  return 0;
}

int count_ticks(const Options& o) {
  const bool stepping = o.trace == "stepping";
  const auto trace = stepping ? poise_bench::record_stepping_trace(std::min<long long>(o.ticks, 60000))
                              : poise_bench::balance_trace();
  double sink = 0;
  if (o.impl == "hand-written") {
    // The same measurements as plain arrays (what FullTick_HandWritten feeds it), converted
    // before the counted loop; the parameters come from the same balance configuration.
    const std::vector<poise_bench::TickInput> inputs = poise_bench::to_tick_inputs(trace);
    const poise_bench::HandWrittenParams params = poise_bench::make_hand_written_params(poise_bench::balance_config());
    if (!params.valid) {
      std::fprintf(stderr, "poise-bench: the hand-written baseline rejects the balance configuration\n");
      return 1;
    }
    poise_bench::HandWrittenTick tick(params);
    double tau[4] = {0.0, 0.0, 0.0, 0.0};
    for (long long k = 0; k < o.ticks; ++k) {
      const std::size_t i = static_cast<std::size_t>(k) % inputs.size();
      if (i == 0) tick.reset();
      poise_bench::counted_hand_written_tick(tick, inputs[i], tau);
      sink += tau[0];
    }
  } else {
    poise::LateralSteppingController<double> controller(stepping ? poise::LateralSteppingConfig<double>()
                                                                 : poise_bench::balance_config());
    poise::SteppingCommand<double> cmd;
    for (long long k = 0; k < o.ticks; ++k) {
      const std::size_t i = static_cast<std::size_t>(k) % trace.size();
      if (i == 0) controller.reset();
      poise_bench::counted_tick(controller, trace[i], cmd);
      sink += cmd.tau(0);
    }
  }
  std::printf("{\"mode\": \"count_ticks\", \"trace\": \"%s\", \"impl\": \"%s\", \"ticks\": %lld, "
              "\"checksum\": %.17g}\n",
              o.trace.c_str(), o.impl.c_str(), o.ticks, sink);
  return 0;
}

bool parse(int& argc, char** argv, Options& o) {
  std::vector<char*> rest{argv[0]};
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto value = [&](const char* name) -> const char* {
      if (i + 1 >= argc) {
        std::fprintf(stderr, "poise-bench: %s needs a value\n", name);
        std::exit(2);
      }
      return argv[++i];
    };
    if (a == "--worst-case") {
      o.mode = Options::Mode::worst_case;
    } else if (a == "--sim-speed") {
      o.mode = Options::Mode::sim_speed;
    } else if (a == "--count-ticks") {
      o.mode = Options::Mode::count_ticks;
      o.ticks = std::atoll(value("--count-ticks"));
    } else if (a == "--ticks") {
      o.ticks = std::atoll(value("--ticks"));
    } else if (a == "--seconds") {
      o.seconds = std::atof(value("--seconds"));
    } else if (a == "--json") {
      o.json = value("--json");
    } else if (a == "--trace") {
      o.trace = value("--trace");
    } else if (a == "--impl") {
      o.impl = value("--impl");
    } else {
      rest.push_back(argv[i]);
    }
  }
  if (o.ticks <= 0 || !(o.seconds > 0) || (o.trace != "balance" && o.trace != "stepping") ||
      (o.impl != "library" && o.impl != "hand-written")) {
    std::fprintf(stderr,
                 "poise-bench: --ticks and --seconds must be > 0, --trace balance|stepping, "
                 "--impl library|hand-written\n");
    return false;
  }
  if (o.impl == "hand-written" && o.trace != "balance") {
    std::fprintf(stderr,
                 "poise-bench: --impl hand-written needs --trace balance (the baseline implements the "
                 "balance configuration only, no stepping phases)\n");
    return false;
  }
  argc = static_cast<int>(rest.size());
  for (int i = 0; i < argc; ++i) argv[i] = rest[static_cast<std::size_t>(i)];
  return true;
}

}  // namespace

int main(int argc, char** argv) {
  Options o;
  if (!parse(argc, argv, o)) return 2;
  switch (o.mode) {
    case Options::Mode::worst_case: return worst_case(o);
    case Options::Mode::sim_speed: return sim_speed(o);
    case Options::Mode::count_ticks: return count_ticks(o);
    case Options::Mode::benchmarks: break;
  }
  poise_bench::register_full_tick_benchmarks();
  poise_bench::register_component_benchmarks();
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 2;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
