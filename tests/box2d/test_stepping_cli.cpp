// SPDX-License-Identifier: MIT
// Argument parsing of poise-lateral-stepping (poise_sim::parse_stepping_cli); the process
// exit codes are checked by test_stepping_cli.cmake.

#include <poise_sim/stepping_cli.hpp>

#include <doctest/doctest.h>

#include <initializer_list>
#include <string>
#include <vector>

using poise_sim::parse_stepping_cli;
using poise_sim::SteppingCliParse;

namespace {

SteppingCliParse parse(std::initializer_list<const char*> args) {
  std::vector<const char*> argv{"poise-lateral-stepping"};
  argv.insert(argv.end(), args.begin(), args.end());
  return parse_stepping_cli(static_cast<int>(argv.size()), argv.data());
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
    };
    for (const auto& args : bad) {
      std::vector<const char*> argv{"poise-lateral-stepping"};
      argv.insert(argv.end(), args.begin(), args.end());
      std::string joined;
      for (const char* a : args) joined += std::string(a) + " ";
      CAPTURE(joined);
      const SteppingCliParse p = parse_stepping_cli(static_cast<int>(argv.size()), argv.data());
      CHECK_FALSE(p.options);
      CHECK_FALSE(p.error.empty());
    }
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
  }
}
