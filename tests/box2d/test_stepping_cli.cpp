// SPDX-License-Identifier: MIT
// Argument parsing of poise-lateral-stepping (poise_sim::parse_stepping_cli); the process
// exit codes are checked by test_stepping_cli.cmake.

#include <poise_sim/stepping_cli.hpp>

#include <doctest/doctest.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <initializer_list>
#include <iterator>
#include <random>
#include <string>
#include <utility>
#include <vector>

using poise_sim::parse_stepping_cli;
using poise_sim::SteppingCliParse;

namespace {

SteppingCliParse parse(std::initializer_list<const char*> args) {
  std::vector<const char*> argv{"poise-lateral-stepping"};
  argv.insert(argv.end(), args.begin(), args.end());
  return parse_stepping_cli(static_cast<int>(argv.size()), argv.data());
}

std::string joined(const std::vector<const char*>& args) {
  std::string j;
  for (const char* a : args) j += std::string(a) + " ";
  return j;
}

SteppingCliParse parse_vector(const std::vector<const char*>& args) {
  std::vector<const char*> argv{"poise-lateral-stepping"};
  argv.insert(argv.end(), args.begin(), args.end());
  return parse_stepping_cli(static_cast<int>(argv.size()), argv.data());
}

namespace fs = std::filesystem;

/// A fresh, empty directory under the system's temporary directory, removed at the end.
struct TempDir {
  fs::path path;
  TempDir() {
    std::random_device rd;
    for (int k = 0; k < 100 && path.empty(); ++k) {
      const fs::path p = fs::temp_directory_path() /
                         ("poise-stepping-cli-test-" + std::to_string(rd()) + "-" + std::to_string(k));
      if (fs::create_directory(p)) path = p;
    }
    REQUIRE_FALSE(path.empty());
  }
  ~TempDir() {
    std::error_code ec;
    fs::remove_all(path, ec);
  }
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
  std::string operator/(const std::string& name) const { return (path / name).string(); }
  /// Every entry below the directory (recursive), as relative paths.
  std::vector<std::string> entries() const {
    std::vector<std::string> out;
    for (const auto& e : fs::recursive_directory_iterator(path)) {
      out.push_back(fs::relative(e.path(), path).generic_string());
    }
    return out;
  }
};

std::string read_all(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

}  // namespace

TEST_SUITE("stepping_runner") {
  TEST_CASE("CLI: defaults and every flag") {
    SteppingCliParse p = parse({});
    REQUIRE(p.options);
    CHECK(p.options->scenario.duration == 120.0);
    CHECK(p.options->scenario.controller == poise_sim::SteppingController::cop);
    CHECK(p.options->scenario.slope.at(10.0) == 0.0);
    CHECK_FALSE(p.options->help);

    p = parse({"--slope", "0.2", "--duration=30", "--controller", "replay", "--mass-scale",
               "1.5", "--body-mass", "3", "--leg-mass", "1", "--foot-half-width", "0.015",
               "--stance", "0.08", "--seed", "7", "--force-noise", "0.5", "--csv", "a.csv",
               "--csv-every", "10", "--summary", "s.json", "--plot", "figs", "--name", "run1",
               "--replay-feedforward", "--experiment-ankle=-0.05:0.6:0.5:0.6"});
    REQUIRE_MESSAGE(p.options, p.error);
    const auto& o = *p.options;
    CHECK(o.scenario.slope.at(50.0) == doctest::Approx(0.2));
    CHECK(o.scenario.duration == 30.0);
    CHECK(o.scenario.controller == poise_sim::SteppingController::replay);
    CHECK(o.scenario.robot.mass_scale == 1.5);
    CHECK(o.scenario.robot.body_mass == 3.0);
    CHECK(o.scenario.robot.leg_mass == 1.0);
    CHECK(o.scenario.robot.half_foot_width == 0.015);
    CHECK(o.scenario.robot.half_stance == 0.08);
    CHECK(o.scenario.seed == 7);
    CHECK(o.scenario.force_noise == 0.5);
    CHECK(o.scenario.csv_path == "a.csv");
    CHECK(o.scenario.csv_every == 10);
    CHECK(o.summary_path == "s.json");
    CHECK(o.plot_dir == "figs");
    CHECK(o.name == "run1");
    CHECK(o.scenario.replay_feedforward);
    REQUIRE(o.scenario.experiment_ankle);
    CHECK((*o.scenario.experiment_ankle)[3] == 0.6);

    p = parse({"--seed", "3", "--noise", "0.8", "--fault", "dead:RO@4.5", "--fault=bias=-2:LI@2:3",
               "--fault", "spike:LO@9", "--latency", "4", "--dropout", "0.1", "--push", "0.8@7.1",
               "--push=-1.2@9.4", "--torque-limit", "6"});
    REQUIRE_MESSAGE(p.options, p.error);
    {
      const auto& sc = p.options->scenario;
      CHECK(sc.force_noise == 0.8);
      REQUIRE(sc.faults.size() == 3);
      CHECK(sc.faults[0].kind == poise_sim::FaultKind::dead);
      CHECK(sc.faults[0].corner == 0);
      CHECK(sc.faults[0].start == 4.5);
      CHECK_FALSE(sc.faults[0].duration);
      CHECK(sc.faults[1].kind == poise_sim::FaultKind::bias);
      CHECK(sc.faults[1].magnitude == -2.0);
      CHECK(*sc.faults[1].duration == 3.0);
      CHECK(sc.faults[2].magnitude == poise_sim::SensorFault::default_spike);
      CHECK(*sc.faults[2].duration == poise_sim::SensorFault::default_spike_duration);
      CHECK(sc.latency_ticks == 4);
      CHECK(sc.dropout == 0.1);
      REQUIRE(sc.pushes.size() == 2);
      CHECK(sc.pushes[0].impulse == 0.8);
      CHECK(sc.pushes[0].time == 7.1);
      CHECK(sc.pushes[1].impulse == -1.2);
      REQUIRE(sc.torque_limit);
      CHECK(*sc.torque_limit == 6.0);
    }

    p = parse({"--slope-schedule", "0:0,30:0.2,60:-0.2,120:0"});
    REQUIRE(p.options);
    CHECK(p.options->scenario.slope.at(30.0) == doctest::Approx(0.2));
    CHECK(p.options->scenario.slope_label == "0:0,30:0.2,60:-0.2,120:0");

    p = parse({"--help"});
    REQUIRE(p.options);
    CHECK(p.options->help);
    CHECK(poise_sim::stepping_cli_usage("x").find("--slope-schedule") != std::string::npos);
  }

  TEST_CASE("CLI: robot flags describe plant and controller; --model-* the controller only") {
    SteppingCliParse p = parse({"--stance", "0.09", "--leg-length", "0.25", "--hip-half-width", "0.08",
                                "--foot-mass", "0.1", "--mass-scale", "2", "--actuator-limit", "20"});
    REQUIRE_MESSAGE(p.options, p.error);
    const auto& r = p.options->scenario.robot;
    CHECK(r.half_stance == 0.09);
    CHECK(r.leg_length == 0.25);
    CHECK(r.leg_com == 0.125);  // L / 2 unless --leg-com is given
    CHECK(r.half_hip_width == 0.08);
    CHECK(r.foot_mass == 0.1);
    CHECK(r.torque_limit == 20.0);
    CHECK_FALSE(p.options->scenario.model.any());
    // The controller is told the plant: x_f = 0.09, masses x2 (2.5 kg -> 5 kg).
    const auto told = poise_sim::controller_model(r, p.options->scenario.model);
    CHECK(told.half_stance == 0.09);
    CHECK(told.body_mass == doctest::Approx(5.0));
    CHECK(told.foot_mass == doctest::Approx(0.2));

    p = parse({"--stance", "0.075", "--model-stance", "0.07", "--mass-scale", "1.5", "--model-mass-scale", "1",
               "--leg-com", "0.09", "--model-foot-half-width", "0.018", "--gain-rule", "scaled"});
    REQUIRE_MESSAGE(p.options, p.error);
    const auto& sc = p.options->scenario;
    CHECK(sc.robot.leg_com == 0.09);
    CHECK(sc.gain_rule == poise::DoubleSupportGainRule::scaled);
    const auto m = poise_sim::controller_model(sc.robot, sc.model);
    CHECK(m.half_stance == 0.07);
    CHECK(m.body_mass == 2.5);
    CHECK(m.half_foot_width == 0.018);
    CHECK(sc.robot.half_stance == 0.075);

    CHECK_FALSE(parse({"--leg-length", "0.1", "--leg-com", "0.15"}).options);
    CHECK_FALSE(parse({"--gain-rule", "lq"}).options);
    CHECK_FALSE(parse({"--model-stance", "0"}).options);
  }

  TEST_CASE("CLI: invalid arguments are rejected with a message") {
    const std::vector<std::vector<const char*>> bad = {
        {"--bogus"},
        {"--slope"},
        {"--slope", "abc"},
        {"--slope", "1.5"},
        {"--slope", "-2"},
        {"--slope", "nan"},
        {"--slope", "0.1", "--slope-schedule", "0:0,1:0.1"},
        {"--slope-schedule", "0:0,1:2"},
        {"--slope-schedule", "5:0,1:0.1"},
        {"--slope-schedule", "garbage"},
        {"--duration", "-5"},
        {"--duration", "0"},
        {"--duration", "1e9"},
        {"--controller", "pid"},
        {"--mass-scale", "0"},
        {"--body-mass", "-1"},
        {"--leg-mass", "x"},
        {"--foot-half-width", "0.5"},
        {"--stance", "-0.07"},
        {"--stance", "0.01"},  // smaller than the sole: the feet would overlap
        {"--stance", "0.3"},   // too wide for the legs: no closed-chain build pose
        {"--seed", "-1"},
        {"--seed", "1.5"},
        {"--csv-every", "0"},
        {"--csv"},
        {"--force-noise", "1"},  // needs --seed
        {"--noise", "1"},        // needs --seed
        {"--seed", "1", "--noise", "101"},
        {"--dropout", "0.1"},    // needs --seed
        {"--seed", "1", "--dropout", "1"},
        {"--seed", "1", "--dropout", "-0.1"},
        {"--fault"},
        {"--fault", "dead"},
        {"--fault", "dead:XX@1"},
        {"--fault", "dead=2:RO@1"},
        {"--fault", "bias=x:RO@1"},
        {"--fault", "melt:RO@1"},
        {"--fault", "dead:RO@-1"},
        {"--fault", "dead:RO@1:0"},
        {"--push", "1"},
        {"--push", "x@1"},
        {"--push", "1@-2"},
        {"--push", "500@1"},
        {"--latency", "-1"},
        {"--latency", "2.5"},
        {"--latency", "20000"},
        {"--torque-limit", "0"},
        {"--torque-limit", "-1"},
        {"--torque-limit", "2000"},
        {"--experiment-ankle", "0.1:1"},
        {"--name", "a/b"},
        {"--help=yes"},
        // every flag given twice (only --fault and --push are repeatable)
        {"--duration", "3", "--duration", "4"},
        {"--seed", "1", "--noise", "1", "--noise", "2"},
        {"--seed", "1", "--noise", "1", "--force-noise", "2"},  // aliases: one flag
        {"--slope", "0.1", "--slope", "0.2"},
        {"--slope-schedule", "0:0", "--slope-schedule", "0:0"},
        {"--controller", "cop", "--controller=replay"},
        {"--seed", "1", "--seed", "1"},
        {"--csv", "a.csv", "--csv", "b.csv"},
        {"--summary", "a.json", "--summary", "b.json"},
        {"--plot", "a", "--plot", "b"},
        {"--name", "a", "--name", "b"},
        {"--replay-feedforward", "--replay-feedforward"},
        {"--help", "-h"},
        {"--stance", "0.07", "--stance", "0.08"},
        {"--latency", "1", "--latency", "1"},
        {"--torque-limit", "5", "--torque-limit", "6"},
        {"--experiment-ankle", "-0.2:3:2:3", "--experiment-ankle=-0.2:3:2:3"},
        // a value that is the next option
        {"--stance", "--duration", "3"},
        {"--slope", "--duration", "3"},
        {"--csv", "--summary", "s.json"},
        {"--summary", "--csv", "a.csv"},
        {"--plot", "--name", "x"},
        {"--name", "-h"},
        {"--controller", "--slope", "0.1"},
        {"--fault", "--push", "1@2"},
        {"--slope-schedule", "--duration", "5"},
        {"--duration", "--"},
        // slope schedule times that the run would ignore
        {"--slope-schedule", "-1:0,5:0.1"},
        {"--slope-schedule", "0:0,-0.5:0.1"},
        {"--slope-schedule", "0:0,5:0.1,4:0"},
        {"--slope-schedule", "0:0,0:0.1"},               // step at t = 0
        {"--slope-schedule", "0:0,2:0,2:0.1,2:0.2"},     // three points at t = 2
        // faults and pushes at or after the end of the run
        {"--fault", "dead:RO@120"},                      // default duration 120 s
        {"--fault", "dead:RO@500"},
        {"--duration", "5", "--fault", "dead:RO@5"},
        {"--fault", "dead:RO@1", "--fault", "stuck:LI@9", "--duration", "8"},
        {"--push", "0.6@120"},
        {"--duration", "10", "--push", "0.6@10.5"},
    };
    for (const auto& args : bad) {
      CAPTURE(joined(args));
      const SteppingCliParse p = parse_vector(args);
      CHECK_FALSE(p.options);
      CHECK_FALSE(p.error.empty());
    }
  }

  TEST_CASE("CLI: the refusals name the flag") {
    const std::vector<std::pair<std::vector<const char*>, const char*>> cases = {
        {{"--duration", "3", "--duration", "4"}, "--duration given twice"},
        {{"--seed", "1", "--noise", "1", "--force-noise", "2"}, "--force-noise given twice"},
        {{"-h", "--help"}, "--help given twice"},
        {{"--fault", "dead:RO@1", "--fault", "dead:RO@1", "--duration", "2", "--duration", "3"},
         "--duration given twice"},
        {{"--stance", "--duration", "3"}, "--stance: missing value"},
        {{"--stance", "--duration", "3"}, "\"--duration\" is an option"},
        {{"--csv", "--summary", "s.json"}, "--csv: missing file name"},
        {{"--slope-schedule", "-1:0,5:0.1"}, "--slope-schedule: entry 1"},
        {{"--slope-schedule", "0:0,5:0.1,4:0"}, "--slope-schedule:"},
        {{"--slope-schedule", "0:0,2:0,2:0.1,2:0.2"}, "--slope-schedule: entry 4"},
        {{"--fault", "dead:RO@120"}, "--fault dead:RO@120"},
        {{"--fault", "dead:RO@120"}, "the default"},
        {{"--duration", "5", "--fault", "bias:LI@7"}, "--fault bias"},
        {{"--push", "0.6@130"}, "--push +0.6@130"},
    };
    for (const auto& [args, expect] : cases) {
      CAPTURE(joined(args));
      const SteppingCliParse p = parse_vector(args);
      CHECK_FALSE(p.options);
      CHECK_MESSAGE(p.error.find(expect) != std::string::npos, p.error);
    }
  }

  TEST_CASE("CLI: valid command lines are still accepted") {
    const std::vector<std::vector<const char*>> good = {
        {"--slope", "-0.2"},
        {"--slope=-0.2"},
        {"--experiment-ankle=-0.2:3:2:3"},
        {"--experiment-ankle", "-0.2:3:2:3", "--controller", "experiment"},
        {"--slope-schedule", "0:0,30:0.2,60:-0.2,120:0"},
        {"--slope-schedule", "0:0,2:0,2:0.3"},  // a step at t = 2
        {"--slope-schedule", "0:-0.1"},
        {"--fault", "dead:RO@5"},
        {"--push", "0.6@9.4"},
        {"--push", "-0.6@9.4"},
        {"--fault", "dead:RO@5", "--fault", "stuck:LI@7", "--push", "0.6@9.4", "--push=-1@11"},
        {"--fault", "dead:RO@119.999"},
        {"--duration", "10", "--push", "0.6@9.4", "--fault", "nan:LO@9.999"},
        {"--push", "0.6@9.4", "--duration", "10"},  // the end is checked after all arguments
        {"--csv=--odd.csv"},                          // inline: any value
        {"--seed", "2", "--noise", "0.5"},
        {"--seed", "2", "--force-noise", "0.5"},
    };
    for (const auto& args : good) {
      CAPTURE(joined(args));
      const SteppingCliParse p = parse_vector(args);
      CHECK_MESSAGE(p.options, p.error);
    }
    const SteppingCliParse p = parse({"--slope", "-0.2"});
    REQUIRE(p.options);
    CHECK(p.options->scenario.slope.at(5.0) == -0.2);
    const SteppingCliParse q = parse({"--fault", "dead:RO@5", "--fault", "stuck:LI@7", "--push", "0.6@9.4",
                                      "--push=-1@11"});
    REQUIRE(q.options);
    CHECK(q.options->scenario.faults.size() == 2);
    CHECK(q.options->scenario.pushes.size() == 2);
    const SteppingCliParse r = parse({"--csv=--odd.csv"});
    REQUIRE(r.options);
    CHECK(r.options->scenario.csv_path == "--odd.csv");
  }

  TEST_CASE("CLI: --help and the experiment profile's default come from the code") {
    const poise::LateralSteppingConfig<double> cfg;
    const std::string text = poise_sim::default_experiment_ankle_text();
    const std::string arg = "--experiment-ankle=" + text;
    const SteppingCliParse p = parse({arg.c_str()});
    REQUIRE_MESSAGE(p.options, p.error);
    REQUIRE(p.options->scenario.experiment_ankle);
    const auto& e = *p.options->scenario.experiment_ankle;
    CHECK(e[0] == cfg.single_support.experiment.ankle.amplitude);
    CHECK(e[1] == cfg.single_support.experiment.ankle.up_time);
    CHECK(e[2] == cfg.single_support.experiment.ankle.hold_time);
    CHECK(e[3] == cfg.single_support.experiment.ankle.down_time);
    const auto paper = poise::LateralSteppingConfig<double>::paper().single_support.experiment.ankle;
    CHECK(poise_sim::paper_experiment_ankle_text() == "-0.2:3:2:3");
    CHECK(paper.amplitude == -0.2);
    const std::string usage = poise_sim::stepping_cli_usage("x");
    CHECK(usage.find("(default " + text + ";") != std::string::npos);
    CHECK(usage.find("default the controller's -0.2:3:2:3") == std::string::npos);
    CHECK(usage.find("except --fault and --push, which are repeatable") != std::string::npos);
  }

  TEST_CASE("CLI: output paths are checked before the run, leaving nothing behind") {
    using poise_sim::check_stepping_outputs;
    using poise_sim::SteppingCliOptions;
    TempDir dir;
    {
      std::ofstream f(dir / "afile");
      f << "keep";
    }
    fs::create_directory(dir.path / "sub");
    const auto before = dir.entries();

    const auto outputs = [](const std::string& csv, const std::string& summary, const std::string& plot) {
      SteppingCliOptions o;
      o.scenario.csv_path = csv;
      o.summary_path = summary;
      o.plot_dir = plot;
      return o;
    };
    struct Bad {
      SteppingCliOptions options;
      const char* expect;
    };
    const std::vector<Bad> bad = {
        {outputs("", dir / "missing/s.json", ""), "--summary: cannot create"},
        {outputs(dir / "missing/c.csv", "", ""), "--csv: cannot create"},
        {outputs("", dir / "sub", ""), "--summary:"},                     // a directory
        {outputs(dir / "sub", "", ""), "--csv:"},
        {outputs("", dir / "afile/s.json", ""), "--summary:"},           // parent is a file
        {outputs("", "", dir / "afile"), "--plot:"},                      // not a directory
        {outputs("", "", dir / "afile/figs"), "--plot:"},
        {outputs("", "", dir / "afile/x/y"), "--plot:"},
        {outputs(dir / "c.csv", dir / "c.csv", ""), "same file"},
        {outputs(dir / "sub/../c.csv", dir / "c.csv", ""), "same file"},
        {outputs("", dir / "figs/stepping.csv", dir / "figs"), "--summary"},  // --plot's CSV
        {outputs("", dir / "figs", dir / "figs/inner"), "--summary"},     // --plot makes it a directory
        {outputs("", dir / "other/s.json", dir / "figs"), "--summary: cannot create"},
    };
    for (const Bad& b : bad) {
      CAPTURE(b.options.scenario.csv_path);
      CAPTURE(b.options.summary_path);
      CAPTURE(b.options.plot_dir);
      const std::string err = check_stepping_outputs(b.options);
      CHECK_MESSAGE(err.find(b.expect) != std::string::npos, err);
    }
    const std::vector<SteppingCliOptions> good = {
        outputs("", "", ""),
        outputs(dir / "c.csv", dir / "s.json", ""),                        // new files
        outputs(dir / "afile", "", ""),                                    // existing file
        outputs("", "", dir / "sub"),                                      // existing directory
        outputs("", "", dir / "figs/a/b"),                                 // created by the run
        outputs("", dir / "figs/run.json", dir / "figs"),                  // inside --plot's DIR
        outputs("", dir / "figs/run.json", dir / "figs/inner"),            // DIR's parent too
        outputs(dir / "sub/c.csv", dir / "sub/c.json", dir / "sub/figs"),
    };
    for (const SteppingCliOptions& o : good) {
      CAPTURE(o.scenario.csv_path);
      CAPTURE(o.summary_path);
      CAPTURE(o.plot_dir);
      CHECK(check_stepping_outputs(o).empty());
    }
#if defined(__unix__) || defined(__APPLE__)
    CHECK(check_stepping_outputs(outputs("/dev/null", "", "")).empty());  // a device: not probed
#endif
    // Nothing created, nothing removed, the existing file untouched.
    CHECK(dir.entries() == before);
    CHECK(read_all(dir / "afile") == "keep");
  }

  TEST_CASE("CLI: one argument split as --flag=VALUE or --flag VALUE") {
    using poise_sim::CliArgument;
    const CliArgument a = CliArgument::split("--seed=7=8");
    CHECK(a.flag == "--seed");
    CHECK(a.value == "7=8");  // only the first '=' splits
    CHECK(a.has_inline);
    const CliArgument b = CliArgument::split("-h=x");  // single dash: never split
    CHECK(b.flag == "-h=x");
    CHECK_FALSE(b.has_inline);
    const CliArgument c = CliArgument::split(nullptr);
    CHECK(c.flag.empty());
    CHECK_FALSE(c.has_inline);
    const CliArgument e = CliArgument::split("--name=");
    CHECK(e.has_inline);
    CHECK(e.value.empty());

    const char* argv[] = {"prog", "--seed", "12", "--quiet"};
    int i = 1;
    std::string v;
    CHECK(CliArgument::split(argv[1]).take_value(4, argv, i, v));
    CHECK(v == "12");
    CHECK(i == 2);  // consumed the next argument
    i = 3;
    CHECK_FALSE(CliArgument::split(argv[3]).take_value(4, argv, i, v));  // nothing follows
    CHECK(i == 3);
    i = 1;
    CHECK(a.take_value(4, argv, i, v));  // inline value: argv untouched
    CHECK(v == "7=8");
    CHECK(i == 1);

    // A next argument that is an option is a missing value; a negative number is a value.
    const char* argv2[] = {"prog", "--stance", "--duration", "3", "--slope", "-0.2", "--name", "-h"};
    i = 1;
    v = "unchanged";
    CHECK_FALSE(CliArgument::split(argv2[1]).take_value(8, argv2, i, v));
    CHECK(i == 1);
    CHECK(v == "unchanged");
    i = 4;
    CHECK(CliArgument::split(argv2[4]).take_value(8, argv2, i, v));
    CHECK(v == "-0.2");
    CHECK(i == 5);
    i = 6;
    CHECK_FALSE(CliArgument::split(argv2[6]).take_value(8, argv2, i, v));
    CHECK(CliArgument::looks_like_option("--x"));
    CHECK(CliArgument::looks_like_option("--"));
    CHECK(CliArgument::looks_like_option("-h"));
    CHECK_FALSE(CliArgument::looks_like_option("-0.2"));
    CHECK_FALSE(CliArgument::looks_like_option("-"));
    CHECK_FALSE(CliArgument::looks_like_option("file.csv"));
    CHECK_FALSE(CliArgument::looks_like_option(nullptr));
  }
}
