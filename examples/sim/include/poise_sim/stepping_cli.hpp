// SPDX-License-Identifier: MIT
#pragma once

/// @file stepping_cli.hpp
/// Command-line parsing of `poise-lateral-stepping` (kept in the library so that the tests
/// can check it without starting a process).

#include <poise_sim/stepping_runner.hpp>

#include <optional>
#include <string>

namespace poise_sim {

/// One command-line argument, split as "--flag=VALUE" (inline value) or "--flag" (the value,
/// if the flag takes one, is the next argument). Shared by the example programs' parsers.
struct CliArgument {
  std::string flag;         ///< the argument without its "=VALUE" part
  std::string value;        ///< the inline value (meaningful when has_inline)
  bool has_inline = false;  ///< the argument was "--flag=VALUE"

  /// Split argv[i] (nullptr reads as "").
  static CliArgument split(const char* arg);

  /// The flag's value: the inline one, else argv[i + 1] (then ++i). False when missing,
  /// and also when argv[i + 1] looks like an option (looks_like_option): "--stance
  /// --duration 3" is a missing --stance value, not the stance "--duration". A value that
  /// starts with "--" can still be given inline ("--csv=--odd-name.csv").
  bool take_value(int argc, const char* const* argv, int& i, std::string& out) const;

  /// True for "--..." (any long option, also "--" alone) and "-h". Negative numbers such as
  /// "-0.2" are not options.
  static bool looks_like_option(const char* arg) noexcept;
};

struct SteppingCliOptions {
  SteppingScenario scenario;
  std::string summary_path;  ///< --summary FILE (empty: the JSON goes to stdout)
  std::string plot_dir;      ///< --plot DIR (empty: no figures)
  std::string name;          ///< --name NAME: figure file prefix (default: CSV stem or "stepping")
  std::string mjcf_path;     ///< --write-mjcf FILE: write the MuJoCo model and exit (no run)
  bool help = false;         ///< --help / -h
};

struct SteppingCliParse {
  std::optional<SteppingCliOptions> options;  ///< set on success
  std::string error;                          ///< set on failure: what is wrong, one line
};

/// Parse argv (argv[0] is skipped). Accepts "--flag VALUE" and "--flag=VALUE". Rejects
/// unknown flags, missing values (also a next argument that is an option), non-numeric and
/// out-of-range values (see the usage text), a flag given twice (only --fault and --push are
/// repeatable; --noise and --force-noise, -h and --help count as one flag), --slope
/// together with --slope-schedule, a schedule time below 0, decreasing times or three
/// points at one time, and a --fault or --push at or after the end of --duration. Does not
/// touch the file system (see check_stepping_outputs). Never throws.
SteppingCliParse parse_stepping_cli(int argc, const char* const* argv);

/// The figure file prefix: --name, else the CSV's stem, else "stepping".
std::string stepping_figure_name(const SteppingCliOptions& options);

/// Checks, before anything runs, that the outputs can be written: --csv and --summary
/// (an existing file must be writable and not a directory; a new one must be creatable: it
/// is created and removed again), --plot (an existing writable directory, or one that
/// create_directories could make: its nearest existing ancestor is a writable directory;
/// nothing is created) and, for --plot without --csv, DIR/NAME.csv; --csv and --summary
/// must not be the same file. Leaves nothing behind. Empty when fine, otherwise a one-line
/// message naming the flag. Never throws.
std::string check_stepping_outputs(const SteppingCliOptions& options);

/// The experiment controller's default support-ankle profile as --experiment-ankle text
/// (AMP:UP:HOLD:DOWN, from LateralSteppingConfig's defaults), and the paper's
/// (LateralSteppingConfig::paper()).
std::string default_experiment_ankle_text();
std::string paper_experiment_ankle_text();

/// The --help text.
std::string stepping_cli_usage(const std::string& program);

}  // namespace poise_sim
