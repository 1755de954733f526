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

  /// The flag's value: the inline one, else argv[i + 1] (then ++i). False when missing.
  bool take_value(int argc, const char* const* argv, int& i, std::string& out) const;
};

struct SteppingCliOptions {
  SteppingScenario scenario;
  std::string summary_path;  ///< --summary FILE (empty: the JSON goes to stdout)
  std::string plot_dir;      ///< --plot DIR (empty: no figures)
  std::string name;          ///< --name NAME: figure file prefix (default: CSV stem or "stepping")
  bool help = false;         ///< --help / -h
};

struct SteppingCliParse {
  std::optional<SteppingCliOptions> options;  ///< set on success
  std::string error;                          ///< set on failure: what is wrong, one line
};

/// Parse argv (argv[0] is skipped). Accepts "--flag VALUE" and "--flag=VALUE". Rejects
/// unknown flags, missing or non-numeric values, out-of-range values (see the usage text)
/// and --slope together with --slope-schedule. Never throws.
SteppingCliParse parse_stepping_cli(int argc, const char* const* argv);

/// The --help text.
std::string stepping_cli_usage(const std::string& program);

}  // namespace poise_sim
