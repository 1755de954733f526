// SPDX-License-Identifier: MIT
#include <poise_sim/stepping_cli.hpp>
#include <poise_sim/engines.hpp>
#include <poise_sim/scenario.hpp>

#include <array>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <exception>
#include <filesystem>
#include <map>
#include <optional>
#include <string_view>
#include <system_error>
#include <vector>

namespace poise_sim {

namespace {

struct Range {
  double lo;
  double hi;
  bool lo_open;  // lo excluded
  const char* text;
};

namespace fs = std::filesystem;

std::string in_quotes(const std::string& s) { return "\"" + s + "\""; }

std::string errno_message(int e) { return std::generic_category().message(e); }

std::string profile_text(const poise::UpHoldDown<double>& e) {
  return format_number(e.amplitude) + ":" + format_number(e.up_time) + ":" +
         format_number(e.hold_time) + ":" + format_number(e.down_time);
}

/// One spelling per flag: the aliases count as the same flag.
std::string canonical_flag(const std::string& arg) {
  if (arg == "-h") return "--help";
  if (arg == "--force-noise") return "--noise";
  return arg;
}

/// Flags that may be given more than once (documented in --help and STEPPING.md).
bool repeatable_flag(const std::string& arg) { return arg == "--fault" || arg == "--push"; }

/// What SlopeSchedule::parse accepts but the run would silently ignore: a time below 0
/// (the run starts at t = 0), a step at t = 0 (the first slope would never apply) and three
/// or more points at one time (the middle ones would never apply). Decreasing times are
/// already refused by the parser. Empty when fine.
std::string check_schedule_times(const SlopeSchedule& sched) {
  const auto& pts = sched.points();
  for (std::size_t k = 0; k < pts.size(); ++k) {
    const std::string entry = "entry " + std::to_string(k + 1) + " \"" + format_number(pts[k].time) +
                              ":" + format_number(pts[k].slope) + "\": ";
    if (pts[k].time < 0.0) {
      return entry + "time " + format_number(pts[k].time) + " is negative (the run starts at t = 0)";
    }
    if (k >= 1 && pts[k].time < pts[k - 1].time) {
      return entry + "time decreases (times must be non-decreasing)";
    }
    if (k == 1 && pts[1].time == pts[0].time && pts[0].time == 0.0) {
      return entry + "a step at t = 0: entry 1's slope would never apply";
    }
    if (k >= 2 && pts[k].time == pts[k - 1].time && pts[k - 1].time == pts[k - 2].time) {
      return entry + "a third point at t = " + format_number(pts[k].time) +
             " (two equal times make a step; entry " + std::to_string(k) + " would never apply)";
    }
  }
  return {};
}

/// 0 when a file can be created in dir (one is created and removed again), else errno.
int probe_directory(const fs::path& dir) {
  for (int k = 0; k < 100; ++k) {
    const fs::path probe = dir / (".poise-lateral-stepping-write-test-" + std::to_string(k));
    errno = 0;
    std::FILE* f = std::fopen(probe.string().c_str(), "wx");
    if (f != nullptr) {
      std::fclose(f);
      std::remove(probe.string().c_str());
      return 0;
    }
    if (errno != EEXIST) return errno != 0 ? errno : EACCES;
  }
  return EEXIST;
}

/// Empty when `path` can be written as a file (checked as described at
/// check_stepping_outputs), else the message.
std::string check_output_file(const std::string& flag, const std::string& path) {
  std::error_code ec;
  const fs::path p(path);
  const fs::file_status st = fs::status(p, ec);
  if (fs::is_directory(st)) return flag + ": " + in_quotes(path) + " is a directory, not a file";
  if (fs::exists(st)) {
    // A device or pipe (/dev/null, /dev/stdout): not probed (opening a pipe could block).
    if (!fs::is_regular_file(st)) return {};
    // Opened for appending: not truncated, nothing written.
    errno = 0;
    std::FILE* f = std::fopen(path.c_str(), "ab");
    if (f == nullptr) {
      return flag + ": cannot write " + in_quotes(path) + ": " + errno_message(errno != 0 ? errno : EACCES);
    }
    std::fclose(f);
    return {};
  }
  errno = 0;
  std::FILE* f = std::fopen(path.c_str(), "wx");  // exclusive: never an existing file
  if (f == nullptr) {
    const int e = errno != 0 ? errno : EACCES;
    const fs::path parent = p.parent_path();
    if (!parent.empty()) {
      const fs::file_status pst = fs::status(parent, ec);
      if (!fs::exists(pst)) {
        return flag + ": cannot create " + in_quotes(path) + ": the directory " + in_quotes(parent.string()) +
               " does not exist";
      }
      if (!fs::is_directory(pst)) {
        return flag + ": cannot create " + in_quotes(path) + ": " + in_quotes(parent.string()) +
               " is not a directory";
      }
    }
    return flag + ": cannot create " + in_quotes(path) + ": " + errno_message(e);
  }
  std::fclose(f);
  std::remove(path.c_str());
  return {};
}

/// Empty when `path` is a writable directory or can be created as one (nothing is
/// created), else the message.
std::string check_output_directory(const std::string& flag, const std::string& path) {
  std::error_code ec;
  const fs::path p(path);
  const fs::file_status st = fs::status(p, ec);
  if (fs::exists(st)) {
    if (!fs::is_directory(st)) return flag + ": " + in_quotes(path) + " exists and is not a directory";
    if (const int e = probe_directory(p)) {
      return flag + ": the directory " + in_quotes(path) + " is not writable: " + errno_message(e);
    }
    return {};
  }
  // Nearest existing ancestor ("." for a relative path none of whose parents exists).
  fs::path q = p;
  for (int guard = 0; guard < 4096; ++guard) {
    const fs::path up = q.parent_path();
    if (up.empty() || up == q) {
      q = up.empty() ? fs::path(".") : up;
      break;
    }
    q = up;
    if (fs::exists(fs::status(q, ec))) break;
  }
  const fs::file_status qst = fs::status(q, ec);
  if (!fs::exists(qst)) {
    return flag + ": cannot create the directory " + in_quotes(path) + ": " + in_quotes(q.string()) +
           " does not exist";
  }
  if (!fs::is_directory(qst)) {
    return flag + ": cannot create the directory " + in_quotes(path) + ": " + in_quotes(q.string()) +
           " is not a directory";
  }
  if (const int e = probe_directory(q)) {
    return flag + ": cannot create the directory " + in_quotes(path) + ": cannot write in " +
           in_quotes(q.string()) + " (" + errno_message(e) + ")";
  }
  return {};
}

/// Absolute, normalized, symbolic links resolved as far as the path exists, no trailing
/// separator: comparable whether or not the file exists yet.
fs::path comparable_path(const std::string& s) {
  std::error_code ec;
  const fs::path abs = fs::absolute(fs::path(s), ec);
  fs::path p = ec ? fs::path(s).lexically_normal() : fs::weakly_canonical(abs, ec);
  if (ec) p = abs.lexically_normal();
  if (!p.has_filename() && p.has_parent_path()) p = p.parent_path();  // "figs/" -> "figs"
  return p;
}

/// a is b or one of b's ancestors (paths from comparable_path).
bool same_or_ancestor(const fs::path& a, const fs::path& b) {
  fs::path q = b;
  for (int guard = 0; guard < 4096; ++guard) {
    if (q == a) return true;
    const fs::path up = q.parent_path();
    if (up.empty() || up == q) return false;
    q = up;
  }
  return false;
}

/// The --model-* flags: what the controller is told (SteppingScenario::model).
struct ModelFlag {
  const char* flag;
  std::optional<double> ModelOverrides::*field;
  double hi;
  bool zero_ok;
  const char* text;
};
const ModelFlag* model_flag(const std::string& arg) {
  static const ModelFlag flags[] = {
      {"--model-stance", &ModelOverrides::half_stance, 0.3, false, "m, 0 < M <= 0.3"},
      {"--model-foot-half-width", &ModelOverrides::half_foot_width, 0.06, false, "m, 0 < M <= 0.06"},
      {"--model-leg-length", &ModelOverrides::leg_length, 1.0, false, "m, 0 < M <= 1"},
      {"--model-leg-com", &ModelOverrides::leg_com, 1.0, true, "m, 0 <= M <= L"},
      {"--model-hip-half-width", &ModelOverrides::half_hip_width, 0.3, false, "m, 0 < M <= 0.3"},
      {"--model-body-mass", &ModelOverrides::body_mass, 100.0, false, "kg, 0 < KG <= 100"},
      {"--model-leg-mass", &ModelOverrides::leg_mass, 100.0, false, "kg, 0 < KG <= 100"},
      {"--model-foot-mass", &ModelOverrides::foot_mass, 10.0, false, "kg, 0 < KG <= 10"},
      {"--model-mass-scale", &ModelOverrides::mass_scale, 10.0, false, "0 < K <= 10"},
  };
  for (const ModelFlag& f : flags) {
    if (arg == f.flag) return &f;
  }
  return nullptr;
}

}  // namespace

CliArgument CliArgument::split(const char* arg) {
  CliArgument a;
  a.flag = arg != nullptr ? arg : "";
  if (a.flag.rfind("--", 0) == 0) {
    const std::size_t eq = a.flag.find('=');
    if (eq != std::string::npos) {
      a.value = a.flag.substr(eq + 1);
      a.flag.resize(eq);
      a.has_inline = true;
    }
  }
  return a;
}

bool CliArgument::take_value(int argc, const char* const* argv, int& i, std::string& out) const {
  if (has_inline) {
    out = value;
    return true;
  }
  if (i + 1 >= argc || argv[i + 1] == nullptr || looks_like_option(argv[i + 1])) return false;
  out = argv[++i];
  return true;
}

bool CliArgument::looks_like_option(const char* arg) noexcept {
  if (arg == nullptr) return false;
  const std::string_view a = arg;
  return a.rfind("--", 0) == 0 || a == "-h";
}

std::string default_experiment_ankle_text() {
  return profile_text(poise::LateralSteppingConfig<double>{}.single_support.experiment.ankle);
}

std::string paper_experiment_ankle_text() {
  return profile_text(poise::LateralSteppingConfig<double>::paper().single_support.experiment.ankle);
}

std::string stepping_figure_name(const SteppingCliOptions& options) {
  if (!options.name.empty()) return options.name;
  std::string name;
  if (!options.scenario.csv_path.empty()) name = fs::path(options.scenario.csv_path).stem().string();
  return name.empty() ? "stepping" : name;
}

std::string check_stepping_outputs(const SteppingCliOptions& options) {
  try {
    std::vector<std::pair<std::string, std::string>> files;  // flag, path
    const std::string& csv = options.scenario.csv_path;
    if (!csv.empty()) files.emplace_back("--csv", csv);
    const std::string& plot = options.plot_dir;
    std::error_code ec;
    fs::path plot_path;          // comparable form of --plot DIR
    bool plot_creates = false;   // DIR does not exist yet: create_directories makes it
    if (!plot.empty()) {
      if (std::string err = check_output_directory("--plot", plot); !err.empty()) return err;
      plot_path = comparable_path(plot);
      plot_creates = !fs::exists(fs::status(plot, ec));
      // Without --csv the CSV goes to DIR/NAME.csv.
      if (csv.empty()) {
        files.emplace_back("--plot", (fs::path(plot) / (stepping_figure_name(options) + ".csv")).string());
      }
    }
    if (!options.summary_path.empty()) files.emplace_back("--summary", options.summary_path);
    if (!options.mjcf_path.empty()) files.emplace_back("--write-mjcf", options.mjcf_path);
    for (const auto& [flag, path] : files) {
      if (!plot.empty()) {
        const fs::path file = comparable_path(path);
        if (same_or_ancestor(file, plot_path)) {
          return flag + ": " + in_quotes(path) + " is a directory (--plot " + in_quotes(plot) +
                 " is, or is inside, it)";
        }
        // A new file in a directory that --plot is going to create (DIR or one of its
        // ancestors, e.g. --plot out/figs --summary out/figs/run.json): writable then.
        const fs::path parent = file.parent_path();
        if (plot_creates && same_or_ancestor(parent, plot_path) && !fs::exists(fs::status(parent, ec))) {
          continue;
        }
      }
      if (std::string err = check_output_file(flag, path); !err.empty()) return err;
    }
    for (std::size_t a = 0; a < files.size(); ++a) {
      for (std::size_t b = a + 1; b < files.size(); ++b) {
        if (comparable_path(files[a].second) == comparable_path(files[b].second)) {
          const bool implicit = files[a].first == "--plot" || files[b].first == "--plot";
          return files[b].first + " " + in_quotes(files[b].second) + " is the same file as " +
                 (implicit ? "the CSV that --plot writes without --csv" : files[a].first + "'s") +
                 " (" + in_quotes(files[a].second) + ")";
        }
      }
    }
    return {};
  } catch (const std::exception& e) {
    return std::string("checking the output paths failed: ") + e.what();
  }
}

std::string stepping_cli_usage(const std::string& program) {
  const std::string duration = format_number(SteppingScenario{}.duration);
  return "Usage: " + program + " [options]\n"
         "\n"
         "Closed-loop in-place lateral stepping of the paper's robot (Ito et al.) in Box2D\n"
         "(default) or MuJoCo, driven by poise::LateralSteppingController. Prints a JSON\n"
         "summary (or writes it with --summary). Exit code 0 when the run completed (also\n"
         "if the robot fell: the summary says so), 2 on invalid arguments (checked before\n"
         "anything runs: also an output that cannot be written), 1 on internal errors.\n"
         "Values: \"--flag VALUE\" or \"--flag=VALUE\"; a next argument starting with \"--\" is\n"
         "an option, not a value (negative numbers such as -0.2 are values). Every flag may\n"
         "be given once, except --fault and --push, which are repeatable.\n"
         "\n"
         "Scenario:\n"
         "  --engine NAME           the plant's physics engine: box2d (default) or mujoco" +
         std::string(engine_available(Engine::mujoco) ? "" : " (not in this build)") + "\n"
         "  --mujoco KEY=VALUE,...  MuJoCo's settings, changed from the defaults of\n"
         "                          examples/mujoco/README.md (the summary lists all):\n"
         "                          substeps=N, cone=elliptic|pyramidal, impratio=X,\n"
         "                          noslip=N, iterations=N, tolerance=X, solref=TC:DR,\n"
         "                          solimp=D0:DW:W:MID:POW, edge_radius=M,\n"
         "                          armature=joint|body\n"
         "  --slope RAD             constant slope alpha, |alpha| < 1.5 (default 0)\n"
         "  --slope-schedule TEXT   piecewise-linear alpha(t) \"T:RAD,T:RAD,...\" (times >= 0\n"
         "                          and non-decreasing; two equal times T > 0 make a step;\n"
         "                          |alpha| < 1.5); not with --slope\n"
         "  --duration S            simulated time, 0 < S <= 1e6 (default " + duration + ")\n"
         "  --controller NAME       cop (law (17) in single support, default), experiment\n"
         "                          (support ankle position-controlled, Sec. V.B), replay\n"
         "                          (flat-ground cop trajectory played back by a joint PD)\n"
         "  --scalar TYPE           the cop / experiment controller's scalar: double (default)\n"
         "                          or float (what a microcontroller runs)\n"
         "  --experiment-ankle AMP:UP:HOLD:DOWN\n"
         "                          experiment: support-ankle offset profile [rad, s, s, s]\n"
         "                          (default " + default_experiment_ankle_text() +
         "; the paper's robot: " + paper_experiment_ankle_text() + ")\n"
         "  --replay-feedforward    replay: add the recorded torques to the PD\n"
         "  --seed N                0: deterministic (default); else random initial sway\n"
         "                          (+-5 mrad), and the seed of --noise and --dropout\n"
         "Disturbances (on the measurement given to the controller, see STEPPING.md):\n"
         "  --noise N               load-cell noise std [N], 0..100, Gaussian on each corner\n"
         "                          every tick (needs --seed N > 0; default 0). Alias:\n"
         "  --force-noise N         the same\n"
         "  --fault KIND[=MAG]:TARGET@T[:DURATION]\n"
         "                          load-cell fault, repeatable; applied after the noise.\n"
         "                          KIND: dead (reads 0), stuck (keeps its value at T),\n"
         "                          bias (adds MAG, default +5 N), spike (adds MAG, default\n"
         "                          +200 N, for DURATION default 0.005 s), nan (reads NaN),\n"
         "                          drift (adds MAG N/s times the time since T: a ramping\n"
         "                          offset; MAG required).\n"
         "                          TARGET: RO, RI, LI, LO. T, DURATION [s]; no DURATION:\n"
         "                          until the end (spike: 0.005 s); T before the end of\n"
         "                          --duration. E.g. dead:RO@4.5, bias=-3:LI@2:10,\n"
         "                          spike=+300:RO@9.4:0.002\n"
         "  --ideal-sensors         turn off the estimators for a real robot's sensors that\n"
         "                          are on by default: load-cell offset estimation, the\n"
         "                          20 Hz force low-pass, the hips designed for 3 ms of\n"
         "                          untold latency (docs/robustness.md)\n"
         "  --real-robot            accepted, no effect: those estimators are the default\n"
         "  --sensing NAME          the load cells' offset estimation: rules (default,\n"
         "                          LoadCellOffsets) or model (poise::ContactSensing: a\n"
         "                          Kalman filter with the CoP's standard deviation)\n"
         "  --tare                  start-up tare: the controller is given 200 readings of\n"
         "                          the robot held in the air (noise and the faults active\n"
         "                          at 0 s on zero force) before the run\n"
         "  --latency TICKS         measurements reach the controller TICKS control periods\n"
         "                          (1 ms) late, 0..10000 (default 0)\n"
         "  --model-latency TICKS   the latency the controller is told: the settings are\n"
         "                          built for it (SteppingDesign::latency: the hips' PD),\n"
         "                          0..50 (default 0; independent of --latency, the plant's)\n"
         "  --dropout P             each frame is lost with probability P, 0 <= P < 1: the\n"
         "                          controller gets the previous frame again, stale (needs\n"
         "                          --seed N > 0; default 0)\n"
         "  --push N_S@T            lateral impulse [N s] on the body link at time T [s],\n"
         "                          + toward the left foot (+x), |N_S| <= 100, T before the\n"
         "                          end of --duration; repeatable\n"
         "  --torque-limit NM       caps every joint's torque limit, the controller's\n"
         "                          (default 2/8/8/2 N m for RA/RH/LH/LA) and the plant's\n"
         "                          actuators (default 10 N m), at NM, 0 < NM <= 1000\n"
         "Robot (plant and controller alike: the controller's settings are built from these\n"
         "dimensions by poise::make_stepping_config; before that builder, --stance and\n"
         "--mass-scale changed the plant only, now use --model-stance / --model-mass-scale\n"
         "for a plant the controller does not know):\n"
         "  --stance M              x_f, 0 < M <= 0.3, > l_f, with a build pose for the legs\n"
         "                          (default 0.07)\n"
         "  --foot-half-width M     l_f, 0 < M <= 0.06 (default 0.02)\n"
         "  --leg-length M          L, 0 < M <= 1 (default 0.2)\n"
         "  --leg-com M             l, ankle to the leg's CoM, 0 <= M <= L (default L / 2)\n"
         "  --hip-half-width M      l_B, 0 < M <= 0.3 (default 0.07)\n"
         "  --body-mass KG          M, 0 < KG <= 100 (default 2.5)\n"
         "  --leg-mass KG           m, each leg, 0 < KG <= 100 (default 1.25)\n"
         "  --foot-mass KG          m_f, each foot, 0 < KG <= 10 (default 0.08)\n"
         "  --mass-scale K          multiplies all masses, 0 < K <= 10 (default 1)\n"
         "  --actuator-limit NM     the plant's per-joint actuator limit, 0 < NM <= 1000\n"
         "                          (default 10; plant only; --torque-limit caps it)\n"
         "What the controller is told where it differs from the plant (default: the plant's):\n"
         "  --model-stance M, --model-foot-half-width M, --model-leg-length M,\n"
         "  --model-leg-com M, --model-hip-half-width M, --model-body-mass KG,\n"
         "  --model-leg-mass KG, --model-foot-mass KG, --model-mass-scale K\n"
         "                          same ranges as the robot flags\n"
         "  --gain-rule RULE        law (26) gains: model (pole placement on the double-\n"
         "                          support model, default) or scaled (the reference gains\n"
         "                          scaled by weight, leg length and pendulum time)\n"
         "Output (checked before the run: each FILE and DIR must be writable or creatable):\n"
         "  --csv FILE              one row per tick (or every K-th): t, phase (name),\n"
         "                          cop_ref, cop, phi, com_x, com_y, tau_RA..tau_LA,\n"
         "                          F_RO..F_LO, slope, then phase_id and drawing columns\n"
         "  --csv-every K           write every K-th tick, K >= 1 (default 1)\n"
         "  --summary FILE          write the JSON summary here instead of stdout\n"
         "  --plot DIR              PNG figures (and a GIF) into DIR via /usr/bin/python3 and\n"
         "                          scripts/plot_stepping.py (matplotlib); without --csv the\n"
         "                          CSV goes to DIR/NAME.csv\n"
         "  --name NAME             figure file prefix (default: the CSV's stem, or stepping)\n"
         "  --write-mjcf FILE       write the MuJoCo model (MJCF) of the robot these flags\n"
         "                          describe, in its build pose, and exit without a run\n"
         "                          (works without MuJoCo in the build)\n"
         "  -h, --help              this text\n";
}

SteppingCliParse parse_stepping_cli(int argc, const char* const* argv) {
  SteppingCliParse result;
  try {
    SteppingCliOptions o;
    bool have_slope = false;
    bool have_schedule = false;
    double slope_value = 0.0;
    std::string schedule_text;
    std::map<std::string, std::string> given;  // canonical flag -> spelling first given
    for (int i = 1; i < argc; ++i) {
      const CliArgument parsed = CliArgument::split(argv[i]);
      const std::string& arg = parsed.flag;
      const bool has_inline = parsed.has_inline;
      const auto fail = [&](const std::string& message) {
        result.options.reset();
        result.error = message;
        return result;
      };
      if (!repeatable_flag(arg)) {
        const auto [at, first] = given.emplace(canonical_flag(arg), arg);
        if (!first) {
          if (at->second != arg) {
            return fail(arg + " given twice (" + at->second + " and " + arg +
                        " are the same flag; only --fault and --push are repeatable)");
          }
          return fail(arg + " given twice (only --fault and --push are repeatable)");
        }
      }
      std::string option_as_value;  // the next argument, refused as a value: an option
      const auto take = [&](std::string& v) {
        if (!has_inline && i + 1 < argc && CliArgument::looks_like_option(argv[i + 1])) {
          option_as_value = argv[i + 1];
        }
        return parsed.take_value(argc, argv, i, v);
      };
      const auto number = [&](const Range& r, double& out) -> std::string {
        std::string v;
        if (!take(v)) return arg + ": missing value (expected " + r.text + ")";
        double x = 0.0;
        if (!parse_number(v, x)) return arg + ": \"" + v + "\" is not a finite number";
        const bool lo_ok = r.lo_open ? x > r.lo : x >= r.lo;
        if (!lo_ok || x > r.hi) return arg + ": " + v + " is out of range (expected " + r.text + ")";
        out = x;
        return {};
      };
      const auto flag_only = [&]() -> std::string {
        return has_inline ? arg + ": takes no value" : std::string();
      };

      std::string err;
      if (arg == "-h" || arg == "--help") {
        err = flag_only();
        o.help = true;
      } else if (arg == "--slope") {
        err = number({-1.5, 1.5, true, "a slope in rad with |alpha| < 1.5"}, slope_value);
        if (err.empty() && std::fabs(slope_value) >= 1.5) err = "--slope: |alpha| must be < 1.5 rad";
        have_slope = true;
      } else if (arg == "--slope-schedule") {
        if (!take(schedule_text)) {
          err = "--slope-schedule: missing value (expected \"T:RAD,T:RAD,...\")";
        } else {
          std::string perr;
          const auto sched = SlopeSchedule::parse(schedule_text, &perr);
          if (!sched) {
            err = "--slope-schedule: " + perr;
          } else if (!(sched->max_abs() < 1.5)) {
            err = "--slope-schedule: |alpha| must be < 1.5 rad";
          } else if (std::string serr = check_schedule_times(*sched); !serr.empty()) {
            err = "--slope-schedule: " + serr;
          } else {
            o.scenario.slope = *sched;
          }
        }
        have_schedule = true;
      } else if (arg == "--duration") {
        err = number({0.0, 1e6, true, "seconds, 0 < S <= 1e6"}, o.scenario.duration);
      } else if (arg == "--controller") {
        std::string v;
        if (!take(v)) {
          err = "--controller: missing value (expected cop, experiment or replay)";
        } else if (const auto c = parse_controller(v)) {
          o.scenario.controller = *c;
        } else {
          err = "--controller: unknown controller \"" + v + "\" (expected cop, experiment or replay)";
        }
      } else if (arg == "--engine") {
        std::string v;
        if (!take(v)) {
          err = "--engine: missing value (expected box2d or mujoco)";
        } else if (const auto e = parse_engine(v)) {
          if (!engine_available(*e)) {
            err = "--engine: " + v + " is not in this build (configure with POISE_BUILD_MUJOCO=ON; Debian: "
                  "apt-get install libmujoco-dev libqhull-dev)";
          } else {
            o.scenario.engine = *e;
          }
        } else {
          err = "--engine: unknown engine \"" + v + "\" (expected box2d or mujoco)";
        }
      } else if (arg == "--mujoco") {
        std::string v;
        std::string perr;
        if (!take(v)) {
          err = "--mujoco: missing value (expected KEY=VALUE[,KEY=VALUE...])";
        } else if (!parse_mujoco_settings(v, o.scenario.sim.mujoco, &perr)) {
          err = "--mujoco: " + perr;
        } else if (const std::string bad = o.scenario.sim.validate() + mujoco_timing_error(o.scenario.sim);
                   !bad.empty()) {
          err = "--mujoco: " + bad.substr(0, bad.find('\n'));
        }
      } else if (arg == "--write-mjcf") {
        if (!take(o.mjcf_path) || o.mjcf_path.empty()) err = "--write-mjcf: missing file name";
      } else if (arg == "--scalar") {
        std::string v;
        if (!take(v)) {
          err = "--scalar: missing value (expected double or float)";
        } else if (const auto s = parse_scalar(v)) {
          o.scenario.scalar = *s;
        } else {
          err = "--scalar: unknown scalar \"" + v + "\" (expected double or float)";
        }
      } else if (arg == "--experiment-ankle") {
        std::string v;
        if (!take(v)) {
          err = "--experiment-ankle: missing value (expected AMP:UP:HOLD:DOWN)";
        } else {
          std::array<double, 4> e{};
          std::string_view rest = v;
          int n = 0;
          bool ok = true;
          while (ok && n < 4) {
            const std::size_t colon = rest.find(':');
            ok = parse_number(rest.substr(0, colon), e[static_cast<std::size_t>(n)]);
            ++n;
            if (colon == std::string_view::npos) break;
            rest = rest.substr(colon + 1);
          }
          if (!ok || n != 4 || rest.find(':') != std::string_view::npos) {
            err = "--experiment-ankle: \"" + v + "\" is not AMP:UP:HOLD:DOWN (four numbers)";
          } else if (!(std::fabs(e[0]) < 1.0 && e[1] > 0.0 && e[2] >= 0.0 && e[3] > 0.0 &&
                       e[1] <= 1e3 && e[2] <= 1e3 && e[3] <= 1e3)) {
            err = "--experiment-ankle: out of range (|AMP| < 1 rad, 0 < UP, DOWN <= 1e3 s, 0 <= HOLD <= 1e3 s)";
          } else {
            o.scenario.experiment_ankle = e;
          }
        }
      } else if (arg == "--replay-feedforward") {
        err = flag_only();
        o.scenario.replay_feedforward = true;
      } else if (arg == "--seed") {
        std::string v;
        unsigned long long seed = 0;
        if (!take(v)) {
          err = "--seed: missing value (expected a non-negative integer)";
        } else if (!parse_unsigned(v, seed)) {
          err = "--seed: \"" + v + "\" is not a non-negative integer";
        } else {
          o.scenario.seed = seed;
        }
      } else if (arg == "--force-noise" || arg == "--noise") {
        err = number({0.0, 100.0, false, "newtons, 0..100"}, o.scenario.force_noise);
      } else if (arg == "--fault") {
        std::string v;
        if (!take(v)) {
          err = "--fault: missing value (expected KIND[=MAG]:TARGET@T[:DURATION])";
        } else {
          std::string perr;
          const auto f = parse_fault(v, &perr);
          if (!f) {
            err = "--fault: " + perr;
          } else {
            o.scenario.faults.push_back(*f);
          }
        }
      } else if (arg == "--push") {
        std::string v;
        if (!take(v)) {
          err = "--push: missing value (expected N_S@T)";
        } else {
          std::string perr;
          const auto p = parse_push(v, &perr);
          if (!p) {
            err = "--push: " + perr;
          } else {
            o.scenario.pushes.push_back(*p);
          }
        }
      } else if (arg == "--real-robot") {  // the default since the estimators are (no-op)
        err = flag_only();
      } else if (arg == "--ideal-sensors") {
        err = flag_only();
        o.scenario.ideal_sensors = true;
      } else if (arg == "--sensing") {
        std::string v;
        if (!take(v)) {
          err = "--sensing: missing value (expected rules or model)";
        } else if (v == "model") {
          o.scenario.sensing_model = true;
        } else if (v != "rules") {
          err = "--sensing: unknown sensing \"" + v + "\" (expected rules or model)";
        }
      } else if (arg == "--tare") {
        err = flag_only();
        o.scenario.tare = true;
      } else if (arg == "--latency") {
        std::string v;
        unsigned long long n = 0;
        if (!take(v)) {
          err = "--latency: missing value (expected an integer number of ticks, 0..10000)";
        } else if (!parse_unsigned(v, n) || n > 10000ULL) {
          err = "--latency: \"" + v + "\" is not an integer in 0..10000";
        } else {
          o.scenario.latency_ticks = static_cast<int>(n);
        }
      } else if (arg == "--model-latency") {
        std::string v;
        unsigned long long n = 0;
        if (!take(v)) {
          err = "--model-latency: missing value (expected an integer number of ticks, 0..50)";
        } else if (!parse_unsigned(v, n) || n > 50ULL) {
          err = "--model-latency: \"" + v + "\" is not an integer in 0..50";
        } else {
          o.scenario.model_latency_ticks = static_cast<int>(n);
        }
      } else if (arg == "--dropout") {
        err = number({0.0, 1.0, false, "a probability, 0 <= P < 1"}, o.scenario.dropout);
        if (err.empty() && !(o.scenario.dropout < 1.0)) err = "--dropout: P must be < 1";
      } else if (arg == "--torque-limit") {
        double v = 0.0;
        err = number({0.0, 1000.0, true, "N m, 0 < NM <= 1000"}, v);
        if (err.empty()) o.scenario.torque_limit = v;
      } else if (arg == "--mass-scale") {
        err = number({0.0, 10.0, true, "0 < K <= 10"}, o.scenario.robot.mass_scale);
      } else if (arg == "--leg-length") {
        err = number({0.0, 1.0, true, "m, 0 < M <= 1"}, o.scenario.robot.leg_length);
        if (err.empty() && given.count("--leg-com") == 0) o.scenario.robot.leg_com = o.scenario.robot.leg_length / 2.0;
      } else if (arg == "--leg-com") {
        err = number({0.0, 1.0, false, "m, 0 <= M <= L"}, o.scenario.robot.leg_com);
      } else if (arg == "--hip-half-width") {
        err = number({0.0, 0.3, true, "m, 0 < M <= 0.3"}, o.scenario.robot.half_hip_width);
      } else if (arg == "--foot-mass") {
        err = number({0.0, 10.0, true, "kg, 0 < KG <= 10"}, o.scenario.robot.foot_mass);
      } else if (arg == "--actuator-limit") {
        err = number({0.0, 1000.0, true, "N m, 0 < NM <= 1000"}, o.scenario.robot.torque_limit);
      } else if (arg.rfind("--model-", 0) == 0 && model_flag(arg) != nullptr) {
        const ModelFlag& mf = *model_flag(arg);
        double v = 0.0;
        err = number({0.0, mf.hi, !mf.zero_ok, mf.text}, v);
        if (err.empty()) o.scenario.model.*(mf.field) = v;
      } else if (arg == "--gain-rule") {
        std::string v;
        if (!take(v)) {
          err = "--gain-rule: missing value (expected model or scaled)";
        } else if (v == "model") {
          o.scenario.gain_rule = poise::DoubleSupportGainRule::pole_placement;
        } else if (v == "scaled") {
          o.scenario.gain_rule = poise::DoubleSupportGainRule::scaled;
        } else {
          err = "--gain-rule: unknown rule \"" + v + "\" (expected model or scaled)";
        }
      } else if (arg == "--body-mass") {
        err = number({0.0, 100.0, true, "kg, 0 < KG <= 100"}, o.scenario.robot.body_mass);
      } else if (arg == "--leg-mass") {
        err = number({0.0, 100.0, true, "kg, 0 < KG <= 100"}, o.scenario.robot.leg_mass);
      } else if (arg == "--foot-half-width") {
        err = number({0.0, 0.06, true, "m, 0 < M <= 0.06"}, o.scenario.robot.half_foot_width);
      } else if (arg == "--stance") {
        err = number({0.0, 0.3, true, "m, 0 < M <= 0.3"}, o.scenario.robot.half_stance);
      } else if (arg == "--csv") {
        if (!take(o.scenario.csv_path) || o.scenario.csv_path.empty()) err = "--csv: missing file name";
      } else if (arg == "--csv-every") {
        std::string v;
        unsigned long long k = 0;
        if (!take(v)) {
          err = "--csv-every: missing value (expected an integer >= 1)";
        } else if (!parse_unsigned(v, k) || k < 1 || k > 1000000000ULL) {
          err = "--csv-every: \"" + v + "\" is not an integer in 1..1e9";
        } else {
          o.scenario.csv_every = static_cast<int>(k);
        }
      } else if (arg == "--summary") {
        if (!take(o.summary_path) || o.summary_path.empty()) err = "--summary: missing file name";
      } else if (arg == "--plot") {
        if (!take(o.plot_dir) || o.plot_dir.empty()) err = "--plot: missing directory";
      } else if (arg == "--name") {
        if (!take(o.name) || o.name.empty()) {
          err = "--name: missing value";
        } else if (o.name.find_first_of("/\\") != std::string::npos) {
          err = "--name: must not contain a path separator";
        }
      } else {
        err = "unknown option \"" + arg + "\" (see --help)";
      }
      if (!err.empty()) {
        if (!option_as_value.empty()) {
          const bool text = arg == "--csv" || arg == "--summary" || arg == "--plot" || arg == "--name" ||
                            arg == "--write-mjcf";
          err += " (" + in_quotes(option_as_value) + " is an option, not a value" +
                 (text ? "; a value starting with -- can be given as " + arg + "=VALUE)" : std::string(")"));
        }
        return fail(err);
      }
    }
    if (have_slope && have_schedule) {
      result.error = "--slope and --slope-schedule are mutually exclusive";
      return result;
    }
    if (have_slope) o.scenario.slope = SlopeSchedule::constant(slope_value);
    if (have_schedule) o.scenario.slope_label = schedule_text;
    if (!(o.scenario.robot.half_stance > o.scenario.robot.half_foot_width)) {
      result.error = "--stance must be larger than --foot-half-width (the feet would overlap)";
      return result;
    }
    if (!(o.scenario.robot.leg_com <= o.scenario.robot.leg_length)) {
      result.error = "--leg-com must be at most --leg-length";
      return result;
    }
    if (!o.help) {
      // The controller must accept the settings built for the model it is told.
      const poise::ClosedChainParams<double> model = controller_model(o.scenario.robot, o.scenario.model);
      const poise::ValidationReport r = poise::make_stepping_config(model).validate();
      if (!r.ok()) {
        result.error = "the controller cannot be configured for this model: " +
                       r.to_string().substr(0, r.to_string().find('\n'));
        return result;
      }
    }
    if (o.scenario.force_noise > 0.0 && o.scenario.seed == 0) {
      result.error = "--noise / --force-noise needs --seed N with N > 0";
      return result;
    }
    if (o.scenario.dropout > 0.0 && o.scenario.seed == 0) {
      result.error = "--dropout needs --seed N with N > 0";
      return result;
    }
    if (o.scenario.scalar == SteppingScalar::single_precision &&
        o.scenario.controller == SteppingController::replay) {
      result.error = "--scalar float: the replay controller is a joint PD in double (use --controller cop or experiment)";
      return result;
    }
    if (given.count("--real-robot") != 0 && o.scenario.ideal_sensors) {
      result.error = "--real-robot and --ideal-sensors contradict each other (the real-robot estimators are the default)";
      return result;
    }
    // Faults and pushes at or after the end would silently never happen.
    const bool default_duration = given.count("--duration") == 0;
    const std::string end = "the end of the run (--duration " + format_number(o.scenario.duration) +
                            " s" + (default_duration ? ", the default)" : ")");
    for (const SensorFault& f : o.scenario.faults) {
      if (f.start >= o.scenario.duration) {
        result.error = "--fault " + f.to_string() + ": starts at " + format_number(f.start) +
                       " s, at or after " + end;
        return result;
      }
    }
    for (const LateralPush& p : o.scenario.pushes) {
      if (p.time >= o.scenario.duration) {
        result.error = "--push " + p.to_string() + ": at " + format_number(p.time) +
                       " s, at or after " + end;
        return result;
      }
    }
    const std::string invalid = o.scenario.validate();
    if (!invalid.empty() && !o.help) {
      result.error = "invalid scenario: " + invalid.substr(0, invalid.find('\n'));
      return result;
    }
    if (!o.help) {
      // The plant must have a closed-chain build pose for this geometry (e.g. a stance too
      // wide for the legs has none): an invalid value, not an internal error.
      std::string build_error;
      SimConfig sim = o.scenario.sim;
      sim.initial_slope = o.scenario.slope.at(0.0);
      if (!make_plant(o.scenario.engine, o.scenario.robot, sim, &build_error)) {
        result.error = "the robot cannot be built with these values: " +
                       build_error.substr(0, build_error.find('\n'));
        return result;
      }
    }
    result.options = std::move(o);
  } catch (const std::exception& e) {
    result.options.reset();
    result.error = std::string("argument parsing failed: ") + e.what();
  }
  return result;
}

}  // namespace poise_sim
