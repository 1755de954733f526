// SPDX-License-Identifier: MIT
// The benchmark baselines (benchmarks/baselines) against the library: the hand-written and the
// naive full tick must give the torques of poise::LateralSteppingController<double>::update,
// tick by tick from reset, on the recorded Box2D balance trace and on a seeded synthetic
// sequence that drives the law into saturation and anti-windup, hits the joint limits, feeds
// rejected readings and invalid frames, and latches the safe state three ways.
//
// Tolerances. The hand-written tick repeats the library's floating-point operations in the
// library's order for everything that carries state (time, ramp, integral, blend, counters,
// the sensor monitor's weight filter), so its state stays bit-identical; only a few sums in
// the stateless split (dot products) may be ordered differently, a few ulp of torques below
// 12 N m, i.e. ~1e-15 N m. The naive tick sums the CoP in another order and solves the split
// with SVDs, so it differs by rounding in the state too (~1e-14 N m here). The bounds, 1e-9 N m
// (hand-written) and 1e-7 N m (naive), are orders of magnitude above that and far below the
// smallest effect of a logic difference (one integration step K_f e dt is ~1e-5 N m for a
// 0.1 mm CoP error; a torque limit, a monitor verdict or an anti-windup decision is >= 1e-3 N m).

#include "baselines/hand_written_tick.hpp"
#include "baselines/naive_tick.hpp"
#include "src/bench_inputs.hpp"

#include <poise/control/lateral_stepping_controller.hpp>

#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <random>
#include <string>
#include <vector>

namespace {

using Controller = poise::LateralSteppingController<double>;
using poise::Status;
using poise_bench::TickInput;

constexpr double hand_written_tolerance = 1e-9;  // [N m]
constexpr double naive_tolerance = 1e-7;         // [N m]

Controller::Measurement to_measurement(const TickInput& in) {
  Controller::Measurement m;
  for (int i = 0; i < 4; ++i) {
    m.theta(i) = in.theta[i];
    m.theta_dot(i) = in.theta_dot[i];
    m.forces(i) = in.forces[i];
  }
  m.dt = in.dt;
  m.valid_mask = 0xFFFFFFFFu;
  m.stale = false;
  return m;
}

/// What one replay saw (library side) and how far the baselines were from it.
struct Replay {
  double max_hand_written = 0;  // [N m]
  double max_naive = 0;         // [N m]
  long long first_bad_hand_written = -1;
  long long first_bad_naive = -1;
  double max_abs_tau = 0;       // [N m]
  double integral_min = 0, integral_max = 0;  // [N m] the law's integral torque
  long long ticks = 0;
  long long saturated = 0;          // Status::torque_saturated (controller: joint limits)
  long long law_saturated = 0;      // law output at its limit
  long long law_frozen = 0;         // law integral not advanced (anti-windup or unloaded)
  long long law_clamped = 0;        // law integral at its limit
  long long invalid = 0;            // non_finite_input or invalid_dt
  long long safe = 0;               // safe_state
  long long excluded = 0;           // a reading rejected by the estimator
  long long unloaded = 0;           // CoP not computed
  long long reconstructed = 0;      // sensor monitor: one point rebuilt from the weight
  long long held = 0;               // sensor monitor: last good readings held
  long long lost = 0;               // sensor monitor: sensors lost
};

/// Replays `ticks` from a reset through all three implementations.
void replay(Controller& lib, poise_bench::HandWrittenTick& hw, poise_bench::NaiveTick& nv,
            const std::vector<TickInput>& ticks, Replay& r) {
  lib.reset();
  hw.reset();
  nv.reset();
  bool first = r.ticks == 0;
  for (const TickInput& in : ticks) {
    const poise::SteppingCommand<double> cmd = lib.update(to_measurement(in));
    double a[4], b[4];
    hw.update(in, a);
    nv.update(in, b);
    double dh = 0, dn = 0;
    for (int i = 0; i < 4; ++i) {
      dh = std::max(dh, std::abs(a[i] - cmd.tau(i)));
      dn = std::max(dn, std::abs(b[i] - cmd.tau(i)));
      r.max_abs_tau = std::max(r.max_abs_tau, std::abs(cmd.tau(i)));
      // A NaN torque would compare false above (std::max keeps the old value): count a
      // non-finite torque from either side, the library's included, as a mismatch.
      if (!std::isfinite(cmd.tau(i))) dh = dn = std::numeric_limits<double>::infinity();
      if (!std::isfinite(a[i])) dh = std::numeric_limits<double>::infinity();
      if (!std::isfinite(b[i])) dn = std::numeric_limits<double>::infinity();
    }
    if (dh > hand_written_tolerance && r.first_bad_hand_written < 0) r.first_bad_hand_written = r.ticks;
    if (dn > naive_tolerance && r.first_bad_naive < 0) r.first_bad_naive = r.ticks;
    r.max_hand_written = std::max(r.max_hand_written, dh);
    r.max_naive = std::max(r.max_naive, dn);
    const double integral = lib.double_support_law().integral_torque();
    if (first) {
      r.integral_min = r.integral_max = integral;
      first = false;
    }
    r.integral_min = std::min(r.integral_min, integral);
    r.integral_max = std::max(r.integral_max, integral);
    r.saturated += has(cmd.status, Status::torque_saturated) || has(cmd.allocator_status, Status::torque_saturated) ? 1 : 0;
    r.law_saturated += has(cmd.law_status, Status::torque_saturated) ? 1 : 0;
    r.law_frozen += has(cmd.law_status, Status::integrator_frozen) ? 1 : 0;
    r.law_clamped += has(cmd.law_status, Status::integrator_clamped) ? 1 : 0;
    r.invalid += has(cmd.status, Status::non_finite_input) || has(cmd.status, Status::invalid_dt) ? 1 : 0;
    r.safe += has(cmd.status, Status::safe_state) ? 1 : 0;
    r.excluded += has(cmd.cop_status, Status::point_excluded) ? 1 : 0;
    r.unloaded += has(cmd.cop_status, Status::unloaded) ? 1 : 0;
    r.reconstructed += has(cmd.sensor_status, Status::reconstructed) ? 1 : 0;
    r.held += has(cmd.sensor_status, Status::cop_held) ? 1 : 0;
    r.lost += has(cmd.sensor_status, Status::sensor_lost) ? 1 : 0;
    ++r.ticks;
  }
}

void report(const std::string& name, const Replay& r) {
  MESSAGE(name << ": " << r.ticks << " ticks, max |tau_hand_written - tau_lib| = " << r.max_hand_written
                << " N m, max |tau_naive - tau_lib| = " << r.max_naive << " N m, max |tau| = " << r.max_abs_tau
                << " N m, integral in [" << r.integral_min << ", " << r.integral_max << "] N m, joint limits "
                << r.saturated << ", law saturated " << r.law_saturated << ", frozen " << r.law_frozen
                << ", clamped " << r.law_clamped << ", invalid " << r.invalid << ", safe " << r.safe
                << ", excluded " << r.excluded << ", unloaded " << r.unloaded << ", sensors: reconstructed "
                << r.reconstructed << ", held " << r.held << ", lost " << r.lost);
  CHECK_MESSAGE(r.max_hand_written <= hand_written_tolerance,
                "hand-written first beyond tolerance at tick " << r.first_bad_hand_written);
  CHECK_MESSAGE(r.max_naive <= naive_tolerance, "naive first beyond tolerance at tick " << r.first_bad_naive);
}

// ---- the synthetic sequence ------------------------------------------------------------------

/// Builds ticks around closed-chain postures with a chosen load and CoP.
class Synth {
 public:
  explicit Synth(std::uint64_t seed) : rng_(seed), chain_(poise_bench::balance_config().robot.chain) {}

  double uniform(double lo, double hi) { return std::uniform_real_distribution<double>(lo, hi)(rng_); }
  bool chance(double p) { return uniform(0.0, 1.0) < p; }

  /// A valid tick: posture with sway angle phi (closed chain), its rate, total load [N] and a
  /// CoP position u in [-1, 1] (-1: all on the right foot, +1: all on the left), noisy.
  TickInput tick(double phi, double phi_dot, double total, double u, double dt = 0.001) {
    TickInput t{};
    const poise::ChainPosture<double> pose = chain_.inverse(phi);
    const poise::ChainJacobian<double> jac = chain_.jacobian(pose.theta);
    for (int i = 0; i < 4; ++i) {
      t.theta[i] = pose.theta(i) + uniform(-1e-3, 1e-3);
      t.theta_dot[i] = jac.j(i) * phi_dot + uniform(-0.02, 0.02);
    }
    const double left = 0.5 * (1.0 + u), right = 1.0 - left;
    // Each foot's own CoP wanders slowly (a random walk), the readings carry 0.3 N of noise.
    inner_r_ = std::min(0.8, std::max(0.2, inner_r_ + uniform(-0.003, 0.003)));
    inner_l_ = std::min(0.8, std::max(0.2, inner_l_ + uniform(-0.003, 0.003)));
    t.forces[0] = total * right * (1.0 - inner_r_) + uniform(-0.3, 0.3);
    t.forces[1] = total * right * inner_r_ + uniform(-0.3, 0.3);
    t.forces[2] = total * left * inner_l_ + uniform(-0.3, 0.3);
    t.forces[3] = total * left * (1.0 - inner_l_) + uniform(-0.3, 0.3);
    t.dt = dt;
    return t;
  }

 private:
  std::mt19937_64 rng_;
  poise::ClosedChain<double> chain_;
  double inner_r_ = 0.5;  // share of the right foot's load on its inner edge
  double inner_l_ = 0.5;
};

struct Segment {
  std::string name;
  std::vector<TickInput> ticks;
};

std::vector<Segment> synthetic_sequence(std::uint64_t seed) {
  Synth s(seed);
  std::vector<Segment> out;
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  const double pi = 3.14159265358979323846;

  {  // The CoP held far from the reference: the integral winds up to its limit, the law and the
     // joints saturate, anti-windup freezes the integral; then the other way; dt jitters.
    Segment g{"saturation", {}};
    for (int k = 0; k < 7000; ++k) {
      const double t = k * 0.001;
      const double phi = 0.15 * std::sin(2.0 * pi * t / 4.0);
      const double phi_dot = 0.15 * 2.0 * pi / 4.0 * std::cos(2.0 * pi * t / 4.0);
      double u = 0.2 * std::sin(2.0 * pi * t / 0.9);
      if (t > 1.5 && t < 3.5) u = 0.9;
      if (t > 3.5 && t < 5.5) u = -0.9;
      const double dt = s.chance(0.05) ? s.uniform(0.0002, 0.05) : 0.001;
      g.ticks.push_back(s.tick(phi, phi_dot, 49.0 + 2.0 * std::sin(2.0 * pi * t / 5.0), u, dt));
    }
    out.push_back(g);
  }
  {  // Rejected readings, unloaded runs, invalid frames (all shorter than the safety guard's
     // 50 ticks) and an overflowing phi rate.
    Segment g{"faults", {}};
    int unloaded_left = 0;  // ticks left in the current unloaded run
    for (int k = 0; k < 8000; ++k) {
      const double t = k * 0.001;
      const double phi = 0.1 * std::sin(2.0 * pi * t / 3.0) + 0.05 * std::sin(2.0 * pi * t / 0.7);
      TickInput in = s.tick(phi, 0.2 * std::cos(2.0 * pi * t / 3.0), 49.0 + 3.0 * std::sin(2.0 * pi * t / 4.0),
                            0.6 * std::sin(2.0 * pi * t / 2.0));
      const int p = static_cast<int>(s.uniform(0.0, 4.0)) % 4;
      if (s.chance(0.03)) in.forces[p] = -s.uniform(0.0, 0.5);  // clipped to zero
      if (s.chance(0.01)) in.forces[p] = -s.uniform(0.6, 5.0);  // negative: the monitor passes down to -5 N on as 0
      if (s.chance(0.01)) in.forces[p] = nan;
      if (s.chance(0.005)) in.forces[p] = inf;
      if (s.chance(0.01)) in.forces[p] = 2e4;  // above max_force
      if (k % 400 == 200) unloaded_left = static_cast<int>(s.uniform(5.0, 40.0));  // runs < 50 ticks apart
      if (unloaded_left > 0) {
        --unloaded_left;
        for (double& f : in.forces) f = s.uniform(0.0, 0.4);
      }
      if (s.chance(0.01)) {
        switch (static_cast<int>(s.uniform(0.0, 8.0))) {
          case 0: in.theta[p] = nan; break;
          case 1: in.theta_dot[p] = inf; break;
          case 2: in.theta[p] = 7.0; break;
          case 3: in.dt = 0.0; break;
          case 4: in.dt = -0.001; break;
          case 5: in.dt = 0.06; break;
          case 6: in.dt = nan; break;
          default: in.dt = inf; break;
        }
      }
      if (s.chance(0.003)) {  // valid for the controller, but phi rate = (a - b) / 2 overflows
        in.theta_dot[0] = 1e308;
        in.theta_dot[3] = -1e308;
      }
      g.ticks.push_back(in);
    }
    out.push_back(g);
  }
  {  // Lifted slowly (the sensor monitor relearns the weight) until airborne for 50 ticks:
     // safe state (posture captured), blend from the last torques.
    Segment g{"airborne_safe", {}};
    for (int k = 0; k < 4000; ++k) {
      const double t = k * 0.001;
      const double phi = 0.08 * std::sin(2.0 * pi * t / 1.5);
      const double lift = std::min(1.0, std::max(0.0, (t - 1.0) / 1.5));
      const double total = 49.0 - 48.5 * lift;
      g.ticks.push_back(s.tick(phi, 0.3 * std::cos(2.0 * pi * t / 1.5), total, 0.3 * std::sin(2.0 * pi * t)));
    }
    out.push_back(g);
  }
  {  // Every reading drops at once: the monitor holds the last good values, then loses the
     // sensors (invalid input for the safety guard): safe.
    Segment g{"sensors_lost", {}};
    for (int k = 0; k < 2000; ++k) {
      const double t = k * 0.001;
      const double total = k >= 600 && k < 1000 ? 0.3 : 49.0;
      g.ticks.push_back(s.tick(0.05 * std::sin(2.0 * pi * t), 0.1 * std::cos(2.0 * pi * t), total, 0.1));
    }
    out.push_back(g);
  }
  {  // Fallen on the very first tick after reset: safe on the tick the balance starts (both
     // entry actions run), then moving.
    Segment g{"fall_first_tick", {}};
    TickInput fall = s.tick(0.0, 0.0, 49.0, 0.0);
    fall.theta[0] = 1.3;
    fall.theta[3] = -1.3;
    g.ticks.push_back(fall);
    for (int k = 1; k < 800; ++k)
      g.ticks.push_back(s.tick(0.3 * std::sin(k * 0.004), 1.2 * std::cos(k * 0.004), 49.0, s.uniform(-0.5, 0.5)));
    out.push_back(g);
  }
  {  // Persistent invalid input: safe; its entry action (posture) and the blend wait for the
     // next valid tick.
    Segment g{"invalid_safe", {}};
    for (int k = 0; k < 1500; ++k) {
      TickInput in = s.tick(0.1 * std::sin(k * 0.003), 0.3 * std::cos(k * 0.003), 49.0, s.uniform(-0.3, 0.3));
      if (k >= 200 && k < 260) in.theta[1] = nan;
      g.ticks.push_back(in);
    }
    out.push_back(g);
  }
  {  // A fall later on: safe with the posture at that tick and a blend.
    Segment g{"fall_later", {}};
    for (int k = 0; k < 1500; ++k) {
      TickInput in = s.tick(0.1 * std::sin(k * 0.003), 0.3 * std::cos(k * 0.003), 49.0, s.uniform(-0.3, 0.3));
      if (k == 500) {
        in.theta[0] = 1.25;
        in.theta[3] = -1.25;
      }
      g.ticks.push_back(in);
    }
    out.push_back(g);
  }
  return out;
}

}  // namespace

TEST_CASE("baselines: the configuration is a valid balance one and the feedforward table is the library's") {
  const poise::LateralSteppingConfig<double> config = poise_bench::balance_config();
  const Controller lib(config);
  REQUIRE(lib.valid());
  const poise_bench::HandWrittenParams params = poise_bench::make_hand_written_params(config);
  CHECK(params.valid);
  CHECK(params.feedforward);
  CHECK(params.table_check_error == 0.0);
  // A stepping configuration is outside the baselines: they refuse it (zero torque).
  poise::LateralSteppingConfig<double> stepping = config;
  stepping.phases.steps = -1;
  CHECK_FALSE(poise_bench::make_hand_written_params(stepping).valid);
}

TEST_CASE("baselines: same torques as the library on the recorded balance trace and a synthetic sequence") {
  const poise::LateralSteppingConfig<double> config = poise_bench::balance_config();
  Controller lib(config);
  REQUIRE(lib.valid());
  const poise_bench::HandWrittenParams params = poise_bench::make_hand_written_params(config);
  REQUIRE(params.valid);
  poise_bench::HandWrittenTick hw(params);
  poise_bench::NaiveTick nv(params);

  SUBCASE("recorded Box2D balance trace") {
    const std::vector<poise_bench::Measurement>& trace = poise_bench::balance_trace();
    REQUIRE(trace.size() >= 10000);
    // TickInput carries no mask or stale flag: the trace must not need them.
    bool plain = true;
    for (const poise_bench::Measurement& m : trace)
      plain = plain && (m.valid_mask & 0xFu) == 0xFu && !m.stale;
    REQUIRE(plain);
    const std::vector<TickInput> ticks = poise_bench::to_tick_inputs(trace);
    Replay r;
    replay(lib, hw, nv, ticks, r);
    report(std::string("balance trace"), r);
    CHECK(r.max_abs_tau > 0.05);                     // the robot is actually driven
    CHECK(r.integral_max - r.integral_min > 0.5);    // law (26) integrates (the slope changes)
    CHECK(r.invalid == 0);                           // valid input throughout
    CHECK(r.safe == 0);                              // the robot stands: double support throughout
  }

  SUBCASE("seeded synthetic sequence: saturation, anti-windup, rejected readings, invalid frames, safe state") {
    const std::vector<Segment> segments = synthetic_sequence(20240611u);
    long long law_frozen = 0, unloaded = 0;  // over all segments
    for (const Segment& g : segments) {
      Replay r;
      replay(lib, hw, nv, g.ticks, r);
      report(g.name, r);
      law_frozen += r.law_frozen;
      unloaded += r.unloaded;
      if (g.name == "saturation") {
        CHECK(r.law_clamped > 100);   // the integral reached its limit
        CHECK(r.law_saturated > 100); // the law's output reached its limit
        CHECK(r.saturated > 100);     // joint torque limits
        CHECK(r.integral_max >= config.double_support.law.integral_limit);
        CHECK(r.integral_min <= -config.double_support.law.integral_limit);
      }
      if (g.name == "faults") {
        CHECK(r.invalid > 20);
        CHECK(r.reconstructed > 100);  // the sensor monitor rebuilt rejected readings
        CHECK(r.safe == 0);
      }
      if (g.name == "sensors_lost") {
        CHECK(r.held > 100);
        CHECK(r.lost > 0);
      }
      if (g.name != "saturation" && g.name != "faults") CHECK(r.safe > 100);
    }
    CHECK(law_frozen > 100);  // anti-windup and unloaded ticks froze the integral
    CHECK(unloaded > 100);    // the CoP was not computed (airborne, sensors lost)
  }
}
