// SPDX-License-Identifier: MIT
// Fault injection in the closed loop (poise_sim::SteppingScenario::faults, pushes, latency,
// dropout, noise): first the injection machinery itself (suite fault_injection: what the
// controller is given), then the controller's contract under each fault (suites
// faults_flat, faults_slope, disturbances): the robot must not fall, and either it keeps
// stepping (at least kStepsAfter steps completed after the fault) or its controller reached
// the safe state. Each scenario prints one row of the outcome table:
//   | scenario | outcome | steps before / after the fault | safe state at | fall at | status bits seen |
// Fault times are taken from a clean run of the same ground: the middle of the first
// double-support shift toward (or single support on) the faulted corner's foot.

#include <poise_sim/disturbances.hpp>
#include <poise_sim/stepping_runner.hpp>

#include <doctest/doctest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <functional>
#include <map>
#include <random>
#include <sstream>
#include <string>
#include <vector>

using poise_sim::FaultKind;
using poise_sim::LateralPush;
using poise_sim::run_stepping;
using poise_sim::SensorFault;
using poise_sim::SlopeSchedule;
using poise_sim::SteppingController;
using poise_sim::SteppingInput;
using poise_sim::SteppingScenario;
using poise_sim::SteppingSummary;

namespace {

constexpr int kStepsAfter = 2;        // "keeps stepping": steps completed after the fault
constexpr double kAfterFault = 15.0;  // [s] simulated after the fault (about 3 step cycles)
constexpr double kSlope = 0.1;        // [rad] the sloped ground of the fault scenarios

/// Phase intervals of a clean run: first occurrence of each phase [start, end).
struct PhaseTimes {
  std::map<poise::Phase, std::pair<double, double>> first;
  double mid(poise::Phase p) const {
    const auto it = first.find(p);
    REQUIRE_MESSAGE(it != first.end(), "the clean run never entered " << poise::phase_name(p));
    // Rounded to the millisecond so that the scenario names stay short.
    return std::round(500.0 * (it->second.first + it->second.second)) / 1000.0;
  }
};

const PhaseTimes& clean_phases(double alpha) {
  static std::map<double, PhaseTimes> cache;
  const auto it = cache.find(alpha);
  if (it != cache.end()) return it->second;
  SteppingScenario sc;
  sc.slope = SlopeSchedule::constant(alpha);
  sc.duration = 12.0;  // both shifts and both single supports
  const poise_sim::PhaseIntervals run = poise_sim::first_phase_intervals(sc);
  PhaseTimes pt;
  pt.first = run.first;
  const SteppingSummary& s = run.summary;
  REQUIRE_MESSAGE(s.error.empty(), s.error);
  REQUIRE_FALSE(s.fell);
  return cache.emplace(alpha, pt).first->second;
}

bool right_corner(int corner) { return corner <= 1; }

/// Fault time for `corner`: the middle of the first shift toward its foot (double) or of the
/// first single support on its foot (single).
double fault_time(double alpha, int corner, bool single) {
  const PhaseTimes& pt = clean_phases(alpha);
  if (right_corner(corner)) return pt.mid(single ? poise::Phase::single_right : poise::Phase::shift_to_right);
  return pt.mid(single ? poise::Phase::single_left : poise::Phase::shift_to_left);
}

std::string fmt(double v, int digits = 3) {
  std::ostringstream o;
  o.setf(std::ios::fixed);
  o.precision(digits);
  o << v;
  return o.str();
}

/// Prints the outcome row and checks the contract.
void check_contract(const std::string& name, const SteppingSummary& s) {
  REQUIRE_MESSAGE(s.error.empty(), s.error);
  const bool keeps_stepping = !s.fell && s.steps_after_first_fault.value_or(s.steps_completed) >= kStepsAfter;
  const std::string outcome = s.fell                 ? "falls"
                              : s.reached_safe_state ? "safe"
                              : keeps_stepping       ? "keeps stepping"
                                                     : "stops";
  char bits[32];
  std::snprintf(bits, sizeof bits, "0x%x", static_cast<unsigned>(s.status_seen));
  MESSAGE(
      "| " << name << " | " << outcome << " | "
           << (s.steps_before_first_fault ? std::to_string(*s.steps_before_first_fault) : "-") << " / "
           << (s.steps_after_first_fault ? std::to_string(*s.steps_after_first_fault)
                                         : std::to_string(s.steps_completed))
           << " | "
           << (s.safe_state_time_s ? fmt(*s.safe_state_time_s) + " s (" + s.safe_state_transition + ")" : "-")
           << " | " << (s.fall_time_s ? fmt(*s.fall_time_s) + " s (" + s.fall_phase + ")" : "-") << " | "
           << bits << " |");
  CHECK_FALSE(s.fell);
  CHECK_MESSAGE((keeps_stepping || s.reached_safe_state),
                name << ": neither " << kStepsAfter << " steps after the fault nor the safe state");
}

SteppingScenario base(double alpha, double fault_t) {
  SteppingScenario sc;
  sc.slope = SlopeSchedule::constant(alpha);
  sc.duration = fault_t + kAfterFault;
  return sc;
}

/// One load-cell fault on `corner` in double (single = false) or single support.
void fault_scenario(FaultKind kind, int corner, bool single, double alpha) {
  const double t = fault_time(alpha, corner, single);
  SteppingScenario sc = base(alpha, t);
  const SensorFault f = SensorFault::with_defaults(kind, corner, t);
  sc.faults.push_back(f);
  const std::string name =
      f.to_string() + (single ? " (single support" : " (double support") + ", slope " + fmt(alpha, 1) + ")";
  check_contract(name, run_stepping(sc));
}

SteppingSummary run_with(const std::vector<SensorFault>& faults, double duration, std::uint64_t seed = 0,
                         const std::function<void(SteppingScenario&)>& more = nullptr,
                         std::vector<SteppingInput>* trace = nullptr,
                         std::vector<std::array<double, 4>>* truth = nullptr) {
  SteppingScenario sc;
  sc.duration = duration;
  sc.seed = seed;
  sc.faults = faults;
  if (more) more(sc);
  if (trace != nullptr) sc.on_measurement = [trace](const SteppingInput& m) { trace->push_back(m); };
  if (truth != nullptr) {
    sc.on_tick = [truth](poise_sim::Plant&, const poise_sim::SteppingTick& t) {
      truth->push_back(t.sensors->force);
    };
  }
  return run_stepping(sc);
}

}  // namespace

TEST_SUITE("fault_injection") {
  TEST_CASE("fault and push text forms: parse, defaults, round trip, errors") {
    std::string err;
    auto f = poise_sim::parse_fault("dead:RO@4.5", &err);
    REQUIRE_MESSAGE(f, err);
    CHECK(f->kind == FaultKind::dead);
    CHECK(f->corner == 0);
    CHECK(f->start == 4.5);
    CHECK_FALSE(f->duration);
    f = poise_sim::parse_fault("bias:LI@2:3");
    REQUIRE(f);
    CHECK(f->magnitude == SensorFault::default_bias);
    CHECK(*f->duration == 3.0);
    f = poise_sim::parse_fault("bias=-2.5:LO@1");
    REQUIRE(f);
    CHECK(f->magnitude == -2.5);
    CHECK(f->corner == 3);
    f = poise_sim::parse_fault("spike:RI@9");
    REQUIRE(f);
    CHECK(f->magnitude == SensorFault::default_spike);
    REQUIRE(f->duration);
    CHECK(*f->duration == SensorFault::default_spike_duration);
    f = poise_sim::parse_fault("spike=+300:RI@9:0.01");
    REQUIRE(f);
    CHECK(f->magnitude == 300.0);
    CHECK(*f->duration == 0.01);
    for (const char* text :
         {"dead:RO@4.5", "stuck:LI@2:3", "bias=+5:RI@7", "spike=-300:LO@9.2:0.01", "nan:RO@3"}) {
      CAPTURE(text);
      const auto g = poise_sim::parse_fault(text);
      REQUIRE(g);
      const auto h = poise_sim::parse_fault(g->to_string());
      REQUIRE(h);
      CHECK(g->to_string() == std::string(text));  // the texts above are canonical
      CHECK(h->to_string() == g->to_string());
    }
    for (const char* bad : {"", "dead", "dead:RO", "dead:XX@1", "dead:ro@1", "dead=1:RO@1", "stuck=2:RO@1",
                            "bias=x:RO@1", "foo:RO@1", "dead:RO@-1", "dead:RO@1:0", "dead:RO@1:-2",
                            "dead:RO@nan", "dead:RO@1:x", "dead:RO@1:2:3"}) {
      CAPTURE(bad);
      std::string e;
      CHECK_FALSE(poise_sim::parse_fault(bad, &e));
      CHECK_FALSE(e.empty());
    }
    const auto p = poise_sim::parse_push("-1.25@7.5", &err);
    REQUIRE_MESSAGE(p, err);
    CHECK(p->impulse == -1.25);
    CHECK(p->time == 7.5);
    CHECK(poise_sim::parse_push(p->to_string())->impulse == -1.25);
    for (const char* bad : {"", "1", "@1", "1@", "x@1", "1@x", "1@-1", "101@1"}) {
      CAPTURE(bad);
      CHECK_FALSE(poise_sim::parse_push(bad));
    }
  }

  TEST_CASE("dead, stuck, bias, spike and nan act on the measurement, from T for DURATION") {
    // Each fault on its own corner; the hook sees exactly what the controller is given.
    std::vector<SensorFault> faults;
    faults.push_back(*poise_sim::parse_fault("dead:RO@0.5:0.3"));
    faults.push_back(*poise_sim::parse_fault("stuck:RI@0.5:0.3"));
    faults.push_back(*poise_sim::parse_fault("bias=+5:LI@0.5:0.3"));
    faults.push_back(*poise_sim::parse_fault("spike:LO@0.5"));
    std::vector<SteppingInput> trace;
    std::vector<std::array<double, 4>> truth;
    const SteppingSummary s = run_with(faults, 1.0, 0, nullptr, &trace, &truth);
    REQUIRE_MESSAGE(s.error.empty(), s.error);
    REQUIRE(trace.size() == 1000);
    REQUIRE(truth.size() == 1000);
    // Tick k has sensor time (k + 1) ms: the faults cover ticks 499..798 (spike 499..503).
    const double stuck_value = truth[499][1];
    std::array<int, 4> wrong{};
    int stale = 0;
    for (std::size_t k = 0; k < trace.size(); ++k) {
      const bool on = k >= 499 && k < 799;
      const bool spike = k >= 499 && k < 504;
      if (trace[k].forces(0) != (on ? 0.0 : truth[k][0])) ++wrong[0];
      if (trace[k].forces(1) != (on ? stuck_value : truth[k][1])) ++wrong[1];
      if (std::fabs(trace[k].forces(2) - (truth[k][2] + (on ? 5.0 : 0.0))) > 1e-12) ++wrong[2];
      if (std::fabs(trace[k].forces(3) - (truth[k][3] + (spike ? 200.0 : 0.0))) > 1e-12) ++wrong[3];
      if (trace[k].stale) ++stale;
    }
    CHECK(wrong == std::array<int, 4>{0, 0, 0, 0});
    CHECK(stale == 0);
    CHECK(stuck_value > 1.0);  // a real reading was frozen
    REQUIRE(s.first_fault_time_s);
    CHECK(*s.first_fault_time_s == 0.5);
    REQUIRE(s.steps_before_first_fault);
    CHECK(*s.steps_before_first_fault == 0);
    CHECK(s.faults.size() == 4);
    const std::string json = poise_sim::to_json(s);
    for (const char* key :
         {"\"spec\": \"dead:RO@0.5:0.3\"", "\"spec\": \"spike=+200:LO@0.5:0.005\"", "\"reached_safe_state\"",
          "\"steps_after_first_fault\"", "\"latency_ticks\": 0"}) {
      CAPTURE(key);
      CHECK(json.find(key) != std::string::npos);
    }

    trace.clear();
    truth.clear();
    run_with({*poise_sim::parse_fault("nan:LO@0.2:0.01")}, 0.3, 0, nullptr, &trace, &truth);
    REQUIRE(trace.size() == 300);
    CHECK(std::isnan(trace[199].forces(3)));
    CHECK(std::isnan(trace[208].forces(3)));
    CHECK(trace[209].forces(3) == truth[209][3]);
    CHECK(trace[198].forces(3) == truth[198][3]);
  }

  TEST_CASE("noise is seeded: same seed same readings, faults apply after the noise") {
    std::vector<SteppingInput> a, b, c;
    std::vector<std::array<double, 4>> truth;
    const auto noisy = [](SteppingScenario& sc) { sc.force_noise = 1.0; };
    run_with({}, 0.5, 7, noisy, &a, &truth);
    run_with({}, 0.5, 7, noisy, &b);
    run_with({*poise_sim::parse_fault("dead:RI@0.1")}, 0.5, 7, noisy, &c);
    REQUIRE(a.size() == 500);
    REQUIRE(b.size() == 500);
    REQUIRE(c.size() == 500);
    double sq = 0.0;
    bool same = true;
    for (std::size_t k = 0; k < a.size(); ++k) {
      same = same && a[k].forces == b[k].forces;
      const double e = a[k].forces(0) - truth[k][0];
      sq += e * e;
    }
    CHECK(same);
    CHECK(std::sqrt(sq / 500.0) == doctest::Approx(1.0).epsilon(0.15));
    // The dead cell reads exactly 0 (no noise added afterwards), the other corners keep the
    // same noise sequence (four draws per tick whatever the faults) until the fault changes
    // the robot's motion.
    CHECK(c[99].forces(1) == 0.0);
    CHECK(c[499].forces(1) == 0.0);
    CHECK(c[98].forces == a[98].forces);
    // Seed 0 with noise or dropout is rejected, not silently ignored.
    SteppingScenario sc;
    sc.force_noise = 1.0;
    CHECK(run_stepping(sc).error.find("force_noise") != std::string::npos);
    sc = SteppingScenario();
    sc.dropout = 0.1;
    CHECK(run_stepping(sc).error.find("dropout") != std::string::npos);
  }

  TEST_CASE("latency delays the whole frame by exactly TICKS control periods") {
    std::vector<SteppingInput> now, late;
    std::vector<std::array<double, 4>> truth;
    run_with({}, 0.5, 0, nullptr, &now, &truth);
    run_with(
        {}, 0.5, 0, [](SteppingScenario& sc) { sc.latency_ticks = 3; }, &late);
    REQUIRE(now.size() == 500);
    REQUIRE(late.size() == 500);
    // Before the first controller output the plant's motion is the same, so the frame the
    // late controller gets at tick k is the on-time frame of tick k - 3.
    CHECK(late[0].forces == now[0].forces);
    CHECK(late[2].forces == now[0].forces);
    CHECK(late[3].forces == now[0].forces);
    CHECK(late[4].theta == now[1].theta);
    // In general the delivered frame is the faulted sensor frame of 3 ticks earlier: check
    // against this run's own truth.
    std::vector<std::array<double, 4>> own;
    std::vector<SteppingInput> own_trace;
    run_with(
        {}, 0.5, 0, [](SteppingScenario& sc) { sc.latency_ticks = 3; }, &own_trace, &own);
    bool delayed = true;
    for (std::size_t k = 3; k < own.size(); ++k) {
      for (int i = 0; i < 4; ++i)
        delayed = delayed && own_trace[k].forces(i) == own[k - 3][static_cast<std::size_t>(i)];
    }
    CHECK(delayed);
  }

  TEST_CASE("dropout repeats the previous frame, flagged stale, at the requested rate") {
    std::vector<SteppingInput> trace;
    const SteppingSummary s = run_with(
        {}, 5.0, 11, [](SteppingScenario& sc) { sc.dropout = 0.3; }, &trace);
    REQUIRE_MESSAGE(s.error.empty(), s.error);
    REQUIRE(trace.size() == 5000);
    long long stale = 0;
    bool repeats = true;
    for (std::size_t k = 1; k < trace.size(); ++k) {
      if (trace[k].stale) {
        ++stale;
        repeats = repeats && trace[k].forces == trace[k - 1].forces && trace[k].theta == trace[k - 1].theta;
      }
    }
    CHECK_FALSE(trace[0].stale);
    CHECK(repeats);
    CHECK(stale == s.dropped_frames);
    CHECK(static_cast<double>(stale) / 5000.0 == doctest::Approx(0.3).epsilon(0.1));
    // Deterministic for the seed.
    std::vector<SteppingInput> again;
    const SteppingSummary s2 = run_with(
        {}, 5.0, 11, [](SteppingScenario& sc) { sc.dropout = 0.3; }, &again);
    CHECK(s2.dropped_frames == s.dropped_frames);
    CHECK(s2.steps_completed == s.steps_completed);
  }

  TEST_CASE("a push moves the body toward its sign; the torque cap reaches both limits") {
    for (const double j : {0.3, -0.3}) {
      CAPTURE(j);
      double vx = 0.0;
      SteppingScenario sc;
      sc.duration = 0.6;
      sc.pushes.push_back(LateralPush{j, 0.5});
      sc.on_tick = [&](poise_sim::Plant&, const poise_sim::SteppingTick& t) {
        if (t.index == 500) vx = t.sensors->truth.com_vx;  // right after the push
      };
      const SteppingSummary s = run_stepping(sc);
      REQUIRE_MESSAGE(s.error.empty(), s.error);
      CHECK(vx * j > 0.0);
      CHECK(std::fabs(vx) > 0.5 * std::fabs(j) / s.robot.total_mass());
      REQUIRE(s.first_fault_time_s);
      CHECK(*s.first_fault_time_s == 0.5);
    }
    SteppingScenario sc;
    sc.duration = 3.0;
    sc.torque_limit = 0.5;
    double max_tau = 0.0;
    sc.on_tick = [&](poise_sim::Plant&, const poise_sim::SteppingTick& t) {
      for (const double v : t.sensors->tau) max_tau = std::max(max_tau, std::fabs(v));
    };
    const SteppingSummary s = run_stepping(sc);
    REQUIRE_MESSAGE(s.error.empty(), s.error);
    CHECK(max_tau <= 0.5 + 1e-12);
    REQUIRE(s.torque_limit);
    CHECK(*s.torque_limit == 0.5);
    sc = SteppingScenario();
    sc.torque_limit = 0.0;
    CHECK(run_stepping(sc).error.find("torque_limit") != std::string::npos);
    sc = SteppingScenario();
    sc.latency_ticks = -1;
    CHECK(run_stepping(sc).error.find("latency_ticks") != std::string::npos);
    sc = SteppingScenario();
    sc.faults.push_back(SensorFault{});
    sc.faults.back().corner = 4;
    CHECK(run_stepping(sc).error.find("faults") != std::string::npos);
    sc = SteppingScenario();
    sc.pushes.push_back(LateralPush{1e3, 1.0});
    CHECK(run_stepping(sc).error.find("pushes") != std::string::npos);
  }

  TEST_CASE("replay: load-cell faults do not reach its joint PD, latency does") {
    const auto replay = [](SteppingScenario& sc) {
      sc.controller = SteppingController::replay;
      sc.replay_cache = false;
    };
    const SteppingSummary clean = run_with({}, 8.0, 0, replay);
    const SteppingSummary dead = run_with({*poise_sim::parse_fault("dead:RO@1")}, 8.0, 0, replay);
    REQUIRE_MESSAGE(clean.error.empty(), clean.error);
    REQUIRE_MESSAGE(dead.error.empty(), dead.error);
    CHECK(dead.steps_completed == clean.steps_completed);
    CHECK(dead.mean_phi_rad == clean.mean_phi_rad);
    CHECK_FALSE(dead.replay.from_cache);
    CHECK_FALSE(dead.reached_safe_state);
    const SteppingSummary late = run_with({}, 8.0, 0, [&](SteppingScenario& sc) {
      replay(sc);
      sc.latency_ticks = 20;
    });
    REQUIRE_MESSAGE(late.error.empty(), late.error);
    CHECK(late.mean_phi_rad != clean.mean_phi_rad);
  }
}

// The controller under faults: the robot must not fall, and it keeps stepping or reaches its
// safe state. Corners rotate over the kinds so that every corner is faulted; each fault sits
// on the foot that is loaded (or being loaded) at that moment. dead, stuck and bias last
// until the end; a spike is +200 N for 5 ms.
TEST_SUITE("faults_flat") {
  TEST_CASE("dead RO, double support, flat") { fault_scenario(FaultKind::dead, 0, false, 0.0); }
  TEST_CASE("dead RO, single support, flat") { fault_scenario(FaultKind::dead, 0, true, 0.0); }
  TEST_CASE("stuck LI, double support, flat") { fault_scenario(FaultKind::stuck, 2, false, 0.0); }
  TEST_CASE("stuck LI, single support, flat") { fault_scenario(FaultKind::stuck, 2, true, 0.0); }
  TEST_CASE("spike +200 N LO, double support, flat") { fault_scenario(FaultKind::spike, 3, false, 0.0); }
  TEST_CASE("spike +200 N LO, single support, flat") { fault_scenario(FaultKind::spike, 3, true, 0.0); }
  // A cell dying under the foot about to lift, late in the shift, while it carries less than
  // the monitor's consistency band (4.4 N of 50 N at 3.0 s): it moved the measured CoP 14 mm
  // toward the support foot, the foot lifted early and the robot fell back onto it at 3.75 s
  // (docs/robustness.md, "A dead cell under a loaded foot"). Now the cell is failed after
  // stuck_ticks / 5 ticks and its load rebuilt from the weight; the lift-off waits for that.
  TEST_CASE("dead RO under the unloading foot late in the shift, flat") {
    SteppingScenario sc = base(0.0, 3.0);
    sc.faults.push_back(SensorFault::with_defaults(FaultKind::dead, 0, 3.0));
    check_contract("dead RO @3.0 (late shift to the left, slope 0.0)", run_stepping(sc));
  }
  TEST_CASE("dead LI under the unloading foot late in the shift, flat") {
    SteppingScenario sc = base(0.0, 8.0);
    sc.faults.push_back(SensorFault::with_defaults(FaultKind::dead, 2, 8.0));
    check_contract("dead LI @8.0 (late shift to the right, slope 0.0)", run_stepping(sc));
  }
  // The +5 N bias is below the monitor's jump threshold max(2 N, 0.2 W) = 10 N at its onset,
  // so the monitor does not see it (docs/robustness.md). These two fell (a known-fall
  // should_fail) until the load-cell offset estimation became the default: it takes the
  // bias as an offset (a step the force sum follows, or the swing foot's re-zeroing).
  TEST_CASE("bias +5 N RI, double support, flat") { fault_scenario(FaultKind::bias, 1, false, 0.0); }
  TEST_CASE("bias +5 N RI, single support, flat") { fault_scenario(FaultKind::bias, 1, true, 0.0); }
}

TEST_SUITE("faults_slope") {
  TEST_CASE("dead LO, double support, slope 0.1") { fault_scenario(FaultKind::dead, 3, false, kSlope); }
  TEST_CASE("dead LO, single support, slope 0.1") { fault_scenario(FaultKind::dead, 3, true, kSlope); }
  TEST_CASE("stuck RO, double support, slope 0.1") { fault_scenario(FaultKind::stuck, 0, false, kSlope); }
  TEST_CASE("stuck RO, single support, slope 0.1") { fault_scenario(FaultKind::stuck, 0, true, kSlope); }
  TEST_CASE("spike +200 N RI, double support, slope 0.1") {
    fault_scenario(FaultKind::spike, 1, false, kSlope);
  }
  TEST_CASE("spike +200 N RI, single support, slope 0.1") {
    fault_scenario(FaultKind::spike, 1, true, kSlope);
  }
  // Known falls until the offset estimation became the default (see faults_flat).
  TEST_CASE("bias +5 N LI, double support, slope 0.1") { fault_scenario(FaultKind::bias, 2, false, kSlope); }
  TEST_CASE("bias +5 N LI, single support, slope 0.1") { fault_scenario(FaultKind::bias, 2, true, kSlope); }
  // A cell dying while its foot swings (middle of the first single support on the other
  // foot): it reads zero before and after the touchdown, so no test sees a step, and until
  // the sum's deficit exceeds the monitor's band nothing fails it. Both fell before the
  // suspect rule (docs/robustness.md, "A dead or stuck cell under a loaded foot"): on
  // +0.2 rad (RO) the weight estimate learned the deficit (47.99 N for 49.6 N), every later
  // reconstruction of RO was short by it, and the robot fell at 14.5 s; on -0.1 rad (LI) the
  // touchdown's load moving onto the dead cell looked like a -1.9 N offset step of RI,
  // learned, and the robot fell at 14.0 s.
  TEST_CASE("dead RO while its foot swings, slope 0.2") {
    const double t = clean_phases(0.2).mid(poise::Phase::single_left);
    SteppingScenario sc = base(0.2, t);
    sc.faults.push_back(SensorFault::with_defaults(FaultKind::dead, 0, t));
    check_contract("dead RO @" + fmt(t) + " (its foot swinging, slope 0.2)", run_stepping(sc));
  }
  // A cell stuck at a small load late in the shift, before its foot lifts: in the air it
  // reads that load, constant, which is what an offset looks like, and the re-zeroing takes
  // it (4.34 N here); under the landed foot it then reads 0 less its offset, like a dead
  // cell. Stood by accident while the re-zeroing's own tick kept the old correction (the
  // next tick's step took the offset back); fell at 19.5 s once that was fixed, until the
  // suspect rule also looked at the readings less their offsets.
  TEST_CASE("stuck LO before its foot lifts, slope -0.2") {
    const PhaseTimes& pt = clean_phases(-0.2);
    const auto it = pt.first.find(poise::Phase::shift_to_right);
    REQUIRE(it != pt.first.end());
    const double t = std::round(1000.0 * (it->second.second - 0.4)) / 1000.0;
    SteppingScenario sc = base(-0.2, t);
    sc.faults.push_back(SensorFault::with_defaults(FaultKind::stuck, 3, t));
    check_contract("stuck LO @" + fmt(t) + " (0.4 s before its foot lifts, slope -0.2)", run_stepping(sc));
  }
  TEST_CASE("dead LI while its foot swings, slope -0.1") {
    const double t = clean_phases(-0.1).mid(poise::Phase::single_right);
    SteppingScenario sc = base(-0.1, t);
    sc.faults.push_back(SensorFault::with_defaults(FaultKind::dead, 2, t));
    check_contract("dead LI @" + fmt(t) + " (its foot swinging, slope -0.1)", run_stepping(sc));
  }
}

// One-cell offsets of +-3 N that made the robot fall in the 1440-run matrix of
// docs/robustness.md ("One cell offset of +-3 N"), each for a different reason in the offset
// estimation (estimation/load_cell_offsets.hpp), all noise-free with the start-up tare:
// - -3 N on LI at 21.1 s, 0.6 s into a shift, with LI carrying 3.3 N: its reading went to
//   0.3 N, a step onto zero, refused as a dead cell; the offset was never learned, the
//   next lift-off came early and the robot fell at 28.9 s (59 of 1440 runs, every seed and
//   slope). Such a step is now followed until the cell reads a load again.
// - +3 N on LO at 7.3 s (seed 4): the confirmation 0.1 s later met a contact transient (the
//   sum's 8-tick mean 5 N above W) and refused it; fell at 8.9 s. The sum is now judged over
//   the second half of the confirm time, three ticks in four.
// - +3 N on LO at 47.2 s (seed 3): a transient in which LO fell 3.2 N while the others jumped
//   (the sum as for LO stepping back) was taken for the step returning; fell at 48.2 s. A
//   step back must now be the cell's alone.
// And two without the tare, the last two falls of that matrix (docs/robustness.md, "Contact
// transients at the switches", 5 and 6):
// - +3 N on RI at 47.2 s (+0.15 rad, seed 1): a contact glitch's candidate on LO, 0.25 s into
//   a swing, confirmed on the single support's swinging force sum; fell at 58.6 s. Such a
//   step is now judged again in the next double support.
// - -3 N on LO at 21.1 s (flat, seed 9): a contact spike's candidate on RO 73 ms later took
//   LO's change of the sum; fell at 28.8 s. The sum's record now tells the rivals apart.
// And one of the random-onset matrix (docs/robustness.md, "Contact transients at the
// switches", 7):
// - +3 N on LO at 10.977 s (flat, seed 5): 2 ms later the window test took the sum's change
//   for RI's rolling load; RI's was confirmed, and the robot fell at 14.2 s. No rival is now
//   taken within step_window ticks of a candidate about as large.
TEST_SUITE("faults_slope") {
  SteppingSummary offset_run(const char* fault, double slope, std::uint64_t seed, bool tare = true) {
    SteppingScenario sc;
    sc.slope = SlopeSchedule::constant(slope);
    sc.faults.push_back(*poise_sim::parse_fault(fault));
    sc.duration = sc.faults.back().start + kAfterFault;
    sc.seed = seed;
    sc.tare = tare;
    return run_stepping(sc);
  }
  void check_offset_learned(const SteppingSummary& s, int cell, double offset) {
    REQUIRE_MESSAGE(s.error.empty(), s.error);
    CHECK_FALSE(s.fell);
    CHECK(s.steps_after_first_fault.value_or(0) >= kStepsAfter);
    CHECK(s.estimated_offsets_n[static_cast<std::size_t>(cell)] == doctest::Approx(offset).epsilon(0.05));
  }
  TEST_CASE("offset -3 N on LI 0.6 s into a shift, the reading onto zero (flat, seed 1)") {
    check_offset_learned(offset_run("bias=-3:LI@21.1", 0.0, 1), 2, -3.0);
  }
  TEST_CASE("offset +3 N on LO, a contact transient at its confirmation (flat, seed 4)") {
    check_offset_learned(offset_run("bias=+3:LO@7.3", 0.0, 4), 3, 3.0);
  }
  TEST_CASE("offset +3 N on LO, then a transient that looks like its step back (flat, seed 3)") {
    check_offset_learned(offset_run("bias=+3:LO@47.2", 0.0, 3), 3, 3.0);
  }
  TEST_CASE("offset +3 N on RI, then a glitch's candidate on LO in single support (+0.15 rad, seed 1)") {
    check_offset_learned(offset_run("bias=+3:RI@47.2", 0.15, 1, false), 1, 3.0);
  }
  TEST_CASE("offset -3 N on LO, then a spike's candidate on RO as large (flat, seed 9)") {
    check_offset_learned(offset_run("bias=-3:LO@21.1", 0.0, 9, false), 3, -3.0);
  }
  TEST_CASE("offset +3 N on LO while RI's load rolls up as much (flat, seed 5)") {
    check_offset_learned(offset_run("bias=+3:LO@10.977", 0.0, 5, false), 3, 3.0);
  }
  // The random-onset matrices' traced falls of rules 8-13 (docs/robustness.md, "Contact
  // transients at the switches"), no tare: each fell on the code before its rule.
  TEST_CASE("offset -3 N on LI in a touchdown hold, LI then a suspect by its own step (flat, seed 8)") {
    check_offset_learned(offset_run("bias=-3:LI@30.124", 0.0, 8, false), 2, -3.0);  // rule 8
  }
  TEST_CASE("offset -3 N on RO 70 ms before the swing foot's re-zeroing (+0.15 rad, seed 6)") {
    check_offset_learned(offset_run("bias=-3:RO@38.247", 0.15, 6, false), 0, -3.0);  // rule 9
  }
  TEST_CASE("offset -3 N on RO under the single support's swinging sum (flat, seed 1)") {
    check_offset_learned(offset_run("bias=-3:RO@38.24", 0.0, 1, false), 0, -3.0);  // rule 10
  }
  TEST_CASE("offset -3 N on RI 40 ms before its foot's lift-off (-0.15 rad, seed 3)") {
    check_offset_learned(offset_run("bias=-3:RI@3.192", -0.15, 3, false), 1, -3.0);  // rule 11
  }
  TEST_CASE("offset -3 N on LI in the lift, its load rolling fast (-0.15 rad, seed 9)") {
    check_offset_learned(offset_run("bias=-3:LI@23.279", -0.15, 9, false), 2, -3.0);  // rule 12
  }
  TEST_CASE("offset -3 N on LI in the lift, then a transient's partial return (+0.15 rad, seed 2)") {
    check_offset_learned(offset_run("bias=-3:LI@33.179", 0.15, 2, false), 2, -3.0);  // rule 12
  }
  TEST_CASE("offset +3 N on the swing foot's RO 87 ms before its touchdown (flat, seed 2)") {
    check_offset_learned(offset_run("bias=+3:RO@44.727", 0.0, 2, false), 0, 3.0);  // rule 8
  }
  TEST_CASE("offset +3 N on the swing foot's LI, then a rival in the touchdown (flat, seed 9)") {
    check_offset_learned(offset_run("bias=+3:LI@49.579", 0.0, 9, false), 2, 3.0);  // rule 13
  }
  // The falls left by rules 8-13 on the four random-onset draws (docs/robustness.md, "Contact
  // transients at the switches", 15-19), no tare: each fell on the code before its rule.
  TEST_CASE("offset -3 N on the swing foot's LI on its re-zeroing window's last tick (-0.15 rad, seed 7)") {
    check_offset_learned(offset_run("bias=-3:LI@48.049", -0.15, 7, false), 2, -3.0);  // rule 15
  }
  TEST_CASE("offset -3 N on RI in the tick the swing foot's re-zeroing ends (+0.15 rad, seed 5)") {
    check_offset_learned(offset_run("bias=-3:RI@57.931", 0.15, 5, false), 1, -3.0);  // rule 16
  }
  TEST_CASE("offset +3 N on the swing foot's RO 57 ms before its touchdown, the foot bouncing (-0.15 rad, seed 10)") {
    check_offset_learned(offset_run("bias=+3:RO@54.451", -0.15, 10, false), 0, 3.0);  // rule 17
  }
  TEST_CASE("offset +3 N on LO 3 ms into its foot's touchdown, LI reading zero beside it (-0.15 rad, seed 7)") {
    check_offset_learned(offset_run("bias=+3:LO@59.465", -0.15, 7, false), 3, 3.0);  // rule 17
  }
  TEST_CASE("offset +3 N on the swing foot's LI, a held transient's candidate as large (+0.15 rad, seed 9)") {
    check_offset_learned(offset_run("bias=+3:LI@10.322", 0.15, 9, false), 2, 3.0);  // rule 18
  }
  TEST_CASE("offset +3 N on the swing foot's LI 112 ms before its touchdown (+0.15 rad, seed 2)") {
    check_offset_learned(offset_run("bias=+3:LI@39.728", 0.15, 2, false), 2, 3.0);  // rule 19
  }
  // The falls left by rules 15-19 on the random-onset draw kept aside then (--draw 17), on
  // draw 7, at the fixed onsets and on draw 13 with rules 20-24 (the same section, 20-25), no
  // tare: each fell on the code before its rule.
  TEST_CASE("offset +3 N on the swing foot's RO 23 ms before its touchdown (-0.15 rad, seed 1)") {
    check_offset_learned(offset_run("bias=+3:RO@54.489", -0.15, 1, false), 0, 3.0);  // rule 20
  }
  TEST_CASE("offset -3 N on RI held through a single support beside a lift's transients (+0.15 rad, seed 4)") {
    check_offset_learned(offset_run("bias=-3:RI@8.858", 0.15, 4, false), 1, -3.0);  // rule 21
  }
  TEST_CASE("offset -3 N on LO 52 ms before its lift-off, the wait used up (-0.15 rad, seed 1)") {
    check_offset_learned(offset_run("bias=-3:LO@17.865", -0.15, 1, false), 3, -3.0);  // rule 22
  }
  TEST_CASE("offset -3 N on LO 30 ms before its lift-off, onto zero, the wait used up (-0.15 rad, seed 10)") {
    check_offset_learned(offset_run("bias=-3:LO@17.98", -0.15, 10, false), 3, -3.0);  // rule 22
  }
  TEST_CASE("offset -3 N on LO 78 ms after a contact transient's dip of LO (-0.15 rad, seed 6)") {
    check_offset_learned(offset_run("bias=-3:LO@21.1", -0.15, 6, false), 3, -3.0);  // rule 24
  }
  TEST_CASE("offset -3 N on RI learned 1.8 s after its step, the weight estimate drawn down (+0.15 rad, seed 3)") {
    check_offset_learned(offset_run("bias=-3:RI@38.109", 0.15, 3, false), 1, -3.0);  // rule 25
  }
  // +2 N on all four cells at 20 s, 1.7 s into a single support, no tare: no one-cell step, so
  // nothing was learned; with the measured CoP scaled by W / (W + 8 N) every run of the matrix
  // fell within 1.2 s (60 of 60). A step of several cells in one tick, one direction, that the
  // sum follows is now an offset of each.
  TEST_CASE("offset +2 N on every cell at once, late in a swing (flat, seed 1)") {
    SteppingScenario sc;
    for (const char* f : {"bias=+2:RO@20", "bias=+2:RI@20", "bias=+2:LI@20", "bias=+2:LO@20"})
      sc.faults.push_back(*poise_sim::parse_fault(f));
    sc.duration = 20.0 + kAfterFault;
    sc.seed = 1;
    const SteppingSummary s = run_stepping(sc);
    for (int cell = 0; cell < 4; ++cell) check_offset_learned(s, cell, 2.0);
  }
}

// Counts the touchdowns (single support -> touchdown hold) and those without a real contact:
// the swing foot's true contact points on that tick or within the guard's debounce before it.
struct TouchdownWatch {
  int touchdowns = 0;
  int without_contact = 0;
  poise::Phase prev = poise::Phase::balance;
  std::array<int, 2> since_contact{1000, 1000};  // ticks since each foot last touched [right, left]
  void on_tick(const poise_sim::SteppingTick& t) {
    for (std::size_t f = 0; f < 2; ++f)
      since_contact[f] = t.sensors->truth.contact_points[f] > 0 ? 0 : since_contact[f] + 1;
    if (t.phase == poise::Phase::touchdown_hold && poise::is_single_support(prev)) {
      ++touchdowns;
      const std::size_t swing = prev == poise::Phase::single_right ? 1 : 0;
      if (since_contact[swing] > 10) {
        ++without_contact;
        MESSAGE("touchdown at " << fmt(t.time) << " s without contact, swing foot "
                                << fmt(1e3 * t.sensors->truth.ankle_y[swing], 1) << " mm");
      }
    }
    prev = t.phase;
  }
};

TEST_SUITE("disturbances") {
  TEST_CASE("push +0.5 N s in double support, flat") {
    const double t = fault_time(0.0, 0, false);
    SteppingScenario sc = base(0.0, t);
    sc.pushes.push_back(LateralPush{0.5, t});
    check_contract("push +0.5 N s @" + fmt(t) + " (double support, slope 0.0)", run_stepping(sc));
  }
  TEST_CASE("push -0.5 N s in single support, slope 0.1") {
    const double t = fault_time(kSlope, 0, true);
    SteppingScenario sc = base(kSlope, t);
    sc.pushes.push_back(LateralPush{-0.5, t});
    check_contract("push -0.5 N s @" + fmt(t) + " (single support, slope 0.1)", run_stepping(sc));
  }
  TEST_CASE("push -0.4 N s in single support, slope 0.1") {
    // With a margin below this phase's and direction's limit (docs/stability.md, push sweep).
    const double t = fault_time(kSlope, 0, true);
    SteppingScenario sc = base(kSlope, t);
    sc.pushes.push_back(LateralPush{-0.4, t});
    check_contract("push -0.4 N s @" + fmt(t) + " (single support, slope 0.1)", run_stepping(sc));
  }
  TEST_CASE("latency 2 ticks, slope 0.1") {
    SteppingScenario sc = base(kSlope, 5.0);
    sc.latency_ticks = 2;
    check_contract("latency 2 ticks (slope 0.1)", run_stepping(sc));
  }
  TEST_CASE("dropout 20 %, slope 0.1") {
    SteppingScenario sc = base(kSlope, 5.0);
    sc.seed = 5;
    sc.dropout = 0.2;
    const SteppingSummary s = run_stepping(sc);
    CHECK(s.dropped_frames > 0);
    check_contract("dropout 0.2, seed 5 (slope 0.1)", s);
  }
  TEST_CASE("load-cell noise 1 N, slope 0.1") {
    SteppingScenario sc = base(kSlope, 5.0);
    sc.seed = 5;
    sc.force_noise = 1.0;
    check_contract("noise 1 N, seed 5 (slope 0.1)", run_stepping(sc));
  }
  // 2 N of noise on each cell, after the 20 Hz low-pass 0.69 N on the swing foot's load,
  // against the touchdown threshold of 1.5 N for 10 ticks: before the guard's noise term,
  // this run entered the touchdown hold twice with the swing foot 12.1 and 15.5 mm above
  // the ground (at 24.0 and 33.0 s; the foot was then dropped). Every touchdown must now be
  // a real contact: the swing foot's true contact points on that tick or within the
  // guard's debounce before it.
  TEST_CASE("load-cell noise 2 N: every touchdown is a real contact (slope 0.2, seed 2)") {
    SteppingScenario sc;
    sc.slope = SlopeSchedule::constant(0.2);
    sc.duration = 40.0;
    sc.seed = 2;
    sc.force_noise = 2.0;
    TouchdownWatch watch;
    sc.on_tick = [&](poise_sim::Plant&, const poise_sim::SteppingTick& t) { watch.on_tick(t); };
    const SteppingSummary s = run_stepping(sc);
    REQUIRE_MESSAGE(s.error.empty(), s.error);
    CHECK(watch.touchdowns >= 6);
    CHECK(watch.without_contact == 0);
    CHECK_FALSE(s.fell);
  }
  // +3 N on RO at 5 s with 1 N of noise, flat, seed 1: the right foot is in the air then, and
  // under noise the in-air step test's threshold (6 noise deviations, 8.5 N) hides the step.
  // The guard saw 3 N on the swing foot and ended single support 20 ms later with the foot
  // 4 mm above the ground; the shift then went onto it and the robot fell at 5.6 s. The guard
  // now sees no more than the support foot's drop in flight too. Checked on the plant: every
  // touchdown is a real contact, and the offset is learned (between swings, 0.56 s later).
  TEST_CASE("offset +3 N on a swing cell in mid-air under 1 N of noise: no false touchdown (flat, seed 1)") {
    SteppingScenario sc;
    sc.faults.push_back(*poise_sim::parse_fault("bias=+3:RO@5"));
    sc.duration = 5.0 + kAfterFault;
    sc.seed = 1;
    sc.force_noise = 1.0;
    TouchdownWatch watch;
    sc.on_tick = [&](poise_sim::Plant&, const poise_sim::SteppingTick& t) { watch.on_tick(t); };
    const SteppingSummary s = run_stepping(sc);
    REQUIRE_MESSAGE(s.error.empty(), s.error);
    CHECK(watch.touchdowns >= 3);
    CHECK(watch.without_contact == 0);
    CHECK_FALSE(s.fell);
    CHECK(s.estimated_offsets_n[0] == doctest::Approx(3.0).epsilon(0.1));
  }
  // 2 N of noise on 0.15 rad, seed 1: in the seventh touchdown hold the torque blend after the
  // switch added the single-support ankle torque to the landing protection's, the old
  // support ankle reached 1.0 N m on 45 N (its sole carries 0.9), the foot rolled onto its
  // outer edge (inner corner 0 N), slapped back and the robot fell at 34.1 s. Its earlier
  // holds kept 2.5-4.4 N on that corner. The blend now keeps each ankle within 0.8 l_f V
  // (limit_ankles_to_soles). Checked on the plant: the old support foot's inner corner keeps
  // at least 4 % of the weight in every hold, and the robot stands.
  TEST_CASE("load-cell noise 2 N: the old support foot stays flat in every touchdown hold (slope 0.15, seed 1)") {
    SteppingScenario sc;
    sc.slope = SlopeSchedule::constant(0.15);
    sc.duration = 40.0;
    sc.seed = 1;
    sc.force_noise = 2.0;
    int holds = 0;
    double min_inner = 1e9;
    poise::Phase prev = poise::Phase::balance;
    std::size_t support = 0;  // [right, left] forces index of the old support foot's inner corner
    sc.on_tick = [&](poise_sim::Plant&, const poise_sim::SteppingTick& t) {
      if (poise::is_single_support(t.phase)) support = t.phase == poise::Phase::single_left ? 2 : 1;  // LI or RI
      if (t.phase == poise::Phase::touchdown_hold) {
        if (prev != poise::Phase::touchdown_hold) ++holds;
        min_inner = std::min(min_inner, t.sensors->force[support]);
      }
      prev = t.phase;
    };
    const SteppingSummary s = run_stepping(sc);
    REQUIRE_MESSAGE(s.error.empty(), s.error);
    CHECK(holds >= 7);
    const double weight = 9.81 * poise_sim::RobotParams().total_mass();
    MESSAGE("least inner-corner load of the old support foot in a hold: " << fmt(min_inner, 2) << " N");
    CHECK(min_inner >= 0.04 * weight);
    CHECK_FALSE(s.fell);
  }
}
