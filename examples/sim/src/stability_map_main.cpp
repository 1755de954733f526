// SPDX-License-Identifier: MIT
// poise-stability-map: Monte Carlo stability map of the stepping controllers in Box2D (random
// slope, mass mismatch, load-cell noise, one load-cell fault, one push; cop and replay) plus
// the slope, push, dead-cell and latency sweeps. Writes CSV files and a markdown report into
// --out; scripts/update_stability_map.sh turns them into docs/stability.md and
// docs/figures/stability_map.png. See --help.

#include <poise_sim/stability_map.hpp>
#include <poise_sim/scenario.hpp>
#include <poise_sim/stepping_cli.hpp>

#include <charconv>
#include <cstdio>
#include <exception>
#include <filesystem>
#include <string>
#include <string_view>
#include <system_error>
#include <thread>

namespace {

constexpr int kExitOk = 0;
constexpr int kExitInternal = 1;
constexpr int kExitUsage = 2;

std::string usage(const std::string& program) {
  return "Usage: " + program +
         " [options]\n"
         "\n"
         "Monte Carlo stability map of poise's stepping controller (cop) and the replay\n"
         "baseline in Box2D. Episode i draws a slope ~ U(-0.3, 0.3) rad, a plant mass scale\n"
         "~ U(0.7, 1.5), a load-cell noise level in {0, 0.5, 1} N, one load-cell fault\n"
         "(none, none, dead, stuck, bias +-5 N, spike +200 N 5 ms, offset +-3 N, drift\n"
         "+-0.05 N/s; random corner and time in [2, 12) s) and, with probability 1/2, one\n"
         "push of 0.2..1 N s at a random time in\n"
         "[2, 12) s, all from the seed mix_seed(SEED + i); both controllers run the same draw.\n"
         "The sweeps (deterministic): slope grid -0.5..0.5 rad, push bisections (slope 0, 0.1,\n"
         "0.2; double and single support; both directions), one dead cell at every corner and\n"
         "ten times on five slopes, latency 0..8 ticks, the robot family (25 robots built\n"
         "from their dimensions x 3 slopes, 120 s). Results do not depend on --threads.\n"
         "\n"
         "Options:\n"
         "  --episodes N      Monte Carlo episodes, 0..1e7 (default 200)\n"
         "  --duration S      simulated seconds per episode, 0 < S <= 1e5 (default 30)\n"
         "  --seed N          base seed, integer >= 0 (default 1)\n"
         "  --threads T       worker threads, 0 = all cores (default 0)\n"
         "  --sweeps SET      full (default), quick (tiny grids, short runs), none\n"
         "  --controllers L   cop,replay (default), cop or replay\n"
         "  --out DIR         output directory (default stability_out): episodes.csv,\n"
         "                    map_bins.csv, slope_sweep.csv, push_sweep.csv,\n"
         "                    dead_cell_sweep.csv, latency_sweep.csv, report.md\n"
         "  --list-family     print the robot family of the full sweep, one robot a line\n"
         "                    (x_f/L L l_f mass_scale), and exit\n"
         "  --quiet           no progress lines on stderr\n"
         "  -h, --help        this text\n"
         "\n"
         "Exit codes: 0 done, 2 invalid arguments, 1 internal or I/O error.\n";
}

int run(int argc, char** argv) {
  const std::string program = argc > 0 && argv[0] != nullptr
                                  ? std::filesystem::path(argv[0]).filename().string()
                                  : "poise-stability-map";
  poise_sim::StabilityMapConfig config;
  std::string out_dir = "stability_out";
  bool quiet = false;
  const auto bad = [&](const std::string& message) {
    std::fprintf(stderr, "%s: %s\nTry '%s --help'.\n", program.c_str(), message.c_str(), program.c_str());
    return kExitUsage;
  };
  for (int i = 1; i < argc; ++i) {
    const poise_sim::CliArgument parsed = poise_sim::CliArgument::split(argv[i]);
    const std::string& arg = parsed.flag;
    const bool has_inline = parsed.has_inline;
    const auto take = [&](std::string& v) { return parsed.take_value(argc, argv, i, v); };
    std::string v;
    if (arg == "-h" || arg == "--help") {
      if (has_inline) return bad(arg + ": takes no value");
      std::fputs(usage(program).c_str(), stdout);
      return kExitOk;
    } else if (arg == "--list-family") {
      if (has_inline) return bad(arg + ": takes no value");
      for (const auto& r : poise_sim::family_robots()) std::printf("%.6g %.6g %.6g %.6g\n", r[0], r[1], r[2], r[3]);
      return kExitOk;
    } else if (arg == "--quiet") {
      if (has_inline) return bad(arg + ": takes no value");
      quiet = true;
    } else if (arg == "--episodes" || arg == "--seed" || arg == "--threads") {
      unsigned long long n = 0;
      if (!take(v)) return bad(arg + ": missing value");
      if (!poise_sim::parse_unsigned(v, n)) return bad(arg + ": \"" + v + "\" is not a non-negative integer");
      if (arg == "--episodes") {
        if (n > 10000000ULL) return bad("--episodes: at most 1e7");
        config.episodes = static_cast<long long>(n);
      } else if (arg == "--seed") {
        config.seed = n;
      } else {
        if (n > 1024ULL) return bad("--threads: at most 1024");
        config.threads = static_cast<int>(n);
      }
    } else if (arg == "--duration") {
      double d = 0.0;
      if (!take(v)) return bad("--duration: missing value");
      if (!poise_sim::parse_number(v, d) || !(d > 0.0) || d > 1e5) {
        return bad("--duration: \"" + v + "\" is not a number in (0, 1e5]");
      }
      config.duration = d;
    } else if (arg == "--sweeps") {
      if (!take(v)) return bad("--sweeps: missing value (full, quick or none)");
      if (v == "full") {
        config.sweeps = poise_sim::SweepSet::full;
      } else if (v == "quick") {
        config.sweeps = poise_sim::SweepSet::quick;
      } else if (v == "none") {
        config.sweeps = poise_sim::SweepSet::none;
      } else {
        return bad("--sweeps: \"" + v + "\" is not full, quick or none");
      }
    } else if (arg == "--controllers") {
      if (!take(v)) return bad("--controllers: missing value (cop,replay, cop or replay)");
      if (v == "cop,replay" || v == "replay,cop") {
        config.run_cop = config.run_replay = true;
      } else if (v == "cop") {
        config.run_cop = true;
        config.run_replay = false;
      } else if (v == "replay") {
        config.run_cop = false;
        config.run_replay = true;
      } else {
        return bad("--controllers: \"" + v + "\" is not cop,replay, cop or replay");
      }
    } else if (arg == "--out") {
      if (!take(out_dir) || out_dir.empty()) return bad("--out: missing directory");
    } else {
      return bad("unknown option \"" + arg + "\" (see --help)");
    }
  }
  const std::string invalid = config.validate();
  if (!invalid.empty()) return bad("invalid configuration: " + invalid.substr(0, invalid.find('\n')));
  if (!quiet) {
    config.progress = [&program](const std::string& line) {
      std::fprintf(stderr, "%s: %s\n", program.c_str(), line.c_str());
    };
  }
  const poise_sim::StabilityMapResult result = poise_sim::run_stability_map(config);
  std::string error;
  if (!poise_sim::write_stability_outputs(result, config, out_dir, error)) {
    std::fprintf(stderr, "%s: %s\n", program.c_str(), error.c_str());
    return kExitInternal;
  }
  long long errors = 0;
  for (const auto& e : result.episodes) errors += e.run.error.empty() ? 0 : 1;
  std::fprintf(stderr,
               "%s: %lld episodes x %zu controller runs, %lld runs in all, %.0f s simulated in %.1f s "
               "wall (%d threads); outputs in %s\n",
               program.c_str(), config.episodes,
               static_cast<std::size_t>((config.run_cop ? 1 : 0) + (config.run_replay ? 1 : 0)), result.runs,
               result.simulated_s, result.wall_time_s, result.threads, out_dir.c_str());
  if (errors > 0) {
    std::fprintf(stderr, "%s: %lld episode runs failed (see the error column of episodes.csv)\n",
                 program.c_str(), errors);
    return kExitInternal;
  }
  return kExitOk;
}

}  // namespace

int main(int argc, char** argv) {
  try {
    return run(argc, argv);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "poise-stability-map: internal error: %s\n", e.what());
  } catch (...) {
    std::fprintf(stderr, "poise-stability-map: internal error\n");
  }
  return kExitInternal;
}
