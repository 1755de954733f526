// SPDX-License-Identifier: MIT
// poise-lateral-stepping: the stepping demo. In-place lateral stepping of the paper's robot
// on a slope, simulated in Box2D (default) or MuJoCo (--engine), driven by
// poise::LateralSteppingController (or the trajectory-replay baseline); JSON summary, CSV
// log and figures (scripts/plot_stepping.py). See --help.

#include <poise_sim/mjcf_model.hpp>
#include <poise_sim/stepping_cli.hpp>
#include <poise_sim/stepping_runner.hpp>

#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <exception>
#include <filesystem>
#include <string>
#include <vector>

#if defined(__unix__) || defined(__APPLE__)
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>
extern char** environ;
#define POISE_HAVE_SPAWN 1
#endif

#ifndef POISE_SOURCE_DIR
#define POISE_SOURCE_DIR ""
#endif

namespace {

namespace fs = std::filesystem;

constexpr int kExitOk = 0;
constexpr int kExitInternal = 1;
constexpr int kExitUsage = 2;
/// plot_stepping.py's exit code when matplotlib cannot be imported.
constexpr int kPlotNoMatplotlib = 3;

std::string plot_script() {
  if (const char* env = std::getenv("POISE_PLOT_SCRIPT"); env != nullptr && *env != '\0') return env;
  const std::string root = POISE_SOURCE_DIR;
  if (root.empty()) return {};
  return (fs::path(root) / "scripts" / "plot_stepping.py").string();
}

std::string python_interpreter() {
  if (const char* env = std::getenv("POISE_PYTHON"); env != nullptr && *env != '\0') return env;
  std::error_code ec;
  if (fs::exists("/usr/bin/python3", ec)) return "/usr/bin/python3";  // Debian's, with matplotlib
  return "python3";
}

/// Runs the plot script; returns the process exit code, or -1 if it could not be started.
int run_process(const std::vector<std::string>& args) {
#ifdef POISE_HAVE_SPAWN
  std::vector<char*> argv;
  argv.reserve(args.size() + 1);
  for (const std::string& a : args) argv.push_back(const_cast<char*>(a.c_str()));
  argv.push_back(nullptr);
  pid_t pid = 0;
  if (posix_spawnp(&pid, argv[0], nullptr, nullptr, argv.data(), environ) != 0) return -1;
  int status = 0;
  while (waitpid(pid, &status, 0) < 0) {
    if (errno != EINTR) return -1;
  }
  if (WIFEXITED(status)) {
    const int code = WEXITSTATUS(status);
    return code == 127 ? -1 : code;  // 127: the interpreter itself was not found
  }
  return 128;
#else
  std::string cmd;
  for (const std::string& a : args) cmd += "\"" + a + "\" ";
  const int rc = std::system(cmd.c_str());
  return rc;
#endif
}

/// Figures into dir from csv. Returns the exit code for main (0 also when skipped).
int make_figures(const std::string& csv, const std::string& dir, const std::string& name,
                 const poise_sim::SteppingSummary& summary) {
  const std::string script = plot_script();
  std::error_code ec;
  if (script.empty() || !fs::exists(script, ec)) {
    std::fprintf(stderr,
                 "poise-lateral-stepping: figures skipped: the plot script was not found (%s); "
                 "set POISE_PLOT_SCRIPT to scripts/plot_stepping.py\n",
                 script.empty() ? "no source directory compiled in" : script.c_str());
    return kExitOk;
  }
  const std::string python = python_interpreter();
  std::string title = std::string(summary.controller) + ", slope " + summary.slope +
                      (summary.engine == "mujoco" ? " (MuJoCo)" : " (Box2D)");
  const std::vector<std::string> args = {python, script, "--csv", csv, "--out", dir,
                                         "--name", name, "--title", title};
  const int rc = run_process(args);
  if (rc == -1) {
    std::fprintf(stderr,
                 "poise-lateral-stepping: figures skipped: %s could not be started (python3 "
                 "missing?); the simulation results are complete\n",
                 python.c_str());
    return kExitOk;
  }
  if (rc == kPlotNoMatplotlib) {
    std::fprintf(stderr,
                 "poise-lateral-stepping: figures skipped: matplotlib is not available for %s "
                 "(Debian: apt-get install python3-matplotlib); the simulation results are "
                 "complete\n",
                 python.c_str());
    return kExitOk;
  }
  if (rc != 0) {
    std::fprintf(stderr, "poise-lateral-stepping: the plot script failed (exit code %d)\n", rc);
    return kExitInternal;
  }
  return kExitOk;
}

int run(int argc, char** argv) {
  const std::string program = argc > 0 && argv[0] != nullptr ? fs::path(argv[0]).filename().string()
                                                              : "poise-lateral-stepping";
  const poise_sim::SteppingCliParse parsed = poise_sim::parse_stepping_cli(argc, argv);
  if (!parsed.options) {
    std::fprintf(stderr, "%s: %s\n", program.c_str(), parsed.error.c_str());
    std::fprintf(stderr, "Try '%s --help'.\n", program.c_str());
    return kExitUsage;
  }
  poise_sim::SteppingCliOptions opt = *parsed.options;
  if (opt.help) {
    std::fputs(poise_sim::stepping_cli_usage(program).c_str(), stdout);
    return kExitOk;
  }

  // Every output is checked before the simulation starts (nothing is left behind): an
  // unwritable --summary, --csv or --plot is an invalid argument, not a lost 120 s run.
  if (const std::string bad_output = poise_sim::check_stepping_outputs(opt); !bad_output.empty()) {
    std::fprintf(stderr, "%s: %s\n", program.c_str(), bad_output.c_str());
    std::fprintf(stderr, "Try '%s --help'.\n", program.c_str());
    return kExitUsage;
  }
  if (!opt.mjcf_path.empty()) {  // the model of the robot the flags describe; no run
    poise_sim::SimConfig sim = opt.scenario.sim;
    sim.initial_slope = opt.scenario.slope.at(0.0);
    std::string error;
    if (!poise_sim::write_mjcf(opt.scenario.robot, sim, opt.mjcf_path, &error)) {
      std::fprintf(stderr, "%s: --write-mjcf: %s\n", program.c_str(), error.c_str());
      return kExitInternal;
    }
    std::fprintf(stderr, "%s: wrote the MuJoCo model to %s\n", program.c_str(), opt.mjcf_path.c_str());
    return kExitOk;
  }
  const std::string name = poise_sim::stepping_figure_name(opt);
  if (!opt.plot_dir.empty()) {
    std::error_code ec;
    fs::create_directories(opt.plot_dir, ec);
    if (ec) {
      std::fprintf(stderr, "%s: cannot create the plot directory \"%s\": %s\n", program.c_str(),
                   opt.plot_dir.c_str(), ec.message().c_str());
      return kExitInternal;
    }
    if (opt.scenario.csv_path.empty()) {
      opt.scenario.csv_path = (fs::path(opt.plot_dir) / (name + ".csv")).string();
    }
  }

  const poise_sim::SteppingSummary summary = poise_sim::run_stepping(opt.scenario);
  if (!summary.error.empty()) {
    std::fprintf(stderr, "%s: %s\n", program.c_str(), summary.error.c_str());
    return kExitInternal;
  }
  const std::string json = poise_sim::to_json(summary);
  if (opt.summary_path.empty()) {
    std::fputs(json.c_str(), stdout);
    std::fflush(stdout);
  } else {
    std::FILE* f = std::fopen(opt.summary_path.c_str(), "w");
    if (f == nullptr) {
      std::fprintf(stderr, "%s: cannot open \"%s\" for writing: %s\n", program.c_str(),
                   opt.summary_path.c_str(), std::strerror(errno));
      return kExitInternal;
    }
    const bool ok = std::fputs(json.c_str(), f) >= 0;
    if (std::fclose(f) != 0 || !ok) {
      std::fprintf(stderr, "%s: writing \"%s\" failed\n", program.c_str(), opt.summary_path.c_str());
      return kExitInternal;
    }
  }
  std::fprintf(stderr,
               "%s: %s, slope %s, %.0f s: %s, %d steps, CoP RMS %.2f mm, mean phi %.4f rad, "
               "%.0fx real time, update %.0f ns (median)\n",
               program.c_str(), summary.controller.c_str(), summary.slope.c_str(),
               summary.duration_s,
               summary.fell ? ("FELL at " + std::to_string(*summary.fall_time_s) + " s").c_str()
                            : "no fall",
               summary.steps_completed, summary.cop_tracking_rms_mm, summary.mean_phi_rad,
               summary.realtime_factor, summary.controller_update_ns_median);
  if (summary.reached_safe_state) {
    std::fprintf(stderr, "%s: the controller reached its safe state at %.3f s (%s)\n",
                 program.c_str(), *summary.safe_state_time_s, summary.safe_state_transition.c_str());
  }
  if (summary.first_fault_time_s && summary.steps_before_first_fault) {
    std::fprintf(stderr, "%s: first fault/push at %.3f s: %d steps before, %d after\n",
                 program.c_str(), *summary.first_fault_time_s, *summary.steps_before_first_fault,
                 summary.steps_after_first_fault.value_or(0));
  }

  if (!opt.plot_dir.empty()) return make_figures(opt.scenario.csv_path, opt.plot_dir, name, summary);
  return kExitOk;
}

}  // namespace

int main(int argc, char** argv) {
  try {
    return run(argc, argv);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "poise-lateral-stepping: internal error: %s\n", e.what());
  } catch (...) {
    std::fprintf(stderr, "poise-lateral-stepping: internal error\n");
  }
  return kExitInternal;
}
