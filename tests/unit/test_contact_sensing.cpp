// SPDX-License-Identifier: MIT
// ContactSensing (estimation/contact_sensing.hpp) against independent derivations: a batch
// least-squares solution of the same equations, seeded random offset faults checked against
// the injected truth, the CoP's standard deviation against the spread of its error, bad
// input, and float over 10^7 ticks.
#include <doctest/doctest.h>
#include <poise/contact/double_support.hpp>
#include <poise/contact/edge_pair.hpp>
#include <poise/contact/load_cells.hpp>
#include <poise/estimation/contact_sensing.hpp>

#include "contact_sensing_support.hpp"

#include <Eigen/Dense>

#include <cmath>
#include <limits>
#include <random>
#include <vector>

namespace {

template <typename S>
using Layout = poise::TwoFeet<S, poise::EdgePair>;
template <typename S>
using CellLayout = poise::TwoFeet<S, poise::LoadCells3>;

template <typename S, template <typename> class L>
struct Run {
  using Sensing = poise::ContactSensing<S, L>;
  using Input = typename Sensing::Input;
  using Estimate = typename Sensing::Estimate;
};

double true_cop(const Eigen::VectorXd& f, const Eigen::VectorXd& x) { return f.dot(x) / f.sum(); }

}  // namespace

TEST_CASE("contact sensing: equals the batch least-squares solution of its equations") {
  // No process noise, gates and change tests out of reach, the cells' noise known (its
  // estimate held at the floor): the filter is recursive least squares, so its state must
  // equal the weighted least-squares solution over every block's equations, with the same
  // prior, solved in one piece (contact_sensing_support.hpp).
  using S = double;
  const Layout<S> geo(S(0.07), poise::EdgePair<S>(S(0.02)));
  poise_test::SyntheticWalk<S, Layout> walk(geo);
  const double sigma = 0.3;
  const auto c = poise_test::least_squares_config<S>(sigma);
  const Eigen::Vector4d offsets(0.8, -1.2, 0.5, 2.0);
  std::mt19937_64 rng(7);
  std::normal_distribution<double> noise(0.0, sigma);
  std::vector<poise_test::SensingTick<4>> ticks;
  for (long long k = 0; k < 20000; ++k) {
    const auto tk = walk.at(k);
    poise_test::SensingTick<4> t;
    for (int i = 0; i < 4; ++i) t.forces(i) = tk.force(i) + offsets(i) + noise(rng);
    t.air = tk.air;
    t.single = tk.single;
    ticks.push_back(t);
  }
  const auto cmp = poise_test::compare_with_batch<Layout>(geo, c, sigma, ticks);
  CHECK(cmp.state_error < 1e-6);
  CHECK(cmp.covariance_error < 1e-6);
  // And both near the truth (20 s: five cycles of swings).
  for (int i = 0; i < 4; ++i) CHECK(std::abs(cmp.batch(i) - offsets(i)) < 0.05);
  CHECK(std::abs(cmp.batch(4) - 50.0) < 0.1);
}

namespace {
struct FaultResult {
  double max_offset_error = 0;  // [N] at the end
  double load_error = 0;        // [-] relative
  long long ds_ticks = 0, covered = 0;
  bool finite = true;
  int changes = 0;
};

/// The CoG's motion: bumps of `bump` m in the walk (SyntheticWalk::bump), its velocity given
/// to the estimator when `cog`, with a one-tick outlier of `spike` m/s every 0.37 s; a
/// one-tick `glitch` N on cell 2 every 1009 ticks, which the caller's valid_mask rejects on
/// the next tick when `verdict` (as the controller passes the monitor's verdict, a tick late);
/// a load transient of `pulse` N on cell 0 for `pulse_ticks` ticks, `pulse_delay` ticks after
/// the onset.
struct Dynamics {
  double bump = 0;
  bool cog = false;
  double spike = 0;
  double glitch = 0;
  bool verdict = false;
  double pulse = 0;
  int pulse_delay = 0, pulse_ticks = 0;
};

/// One seeded fault: `size` N on `cell` from `onset` s, noise `sigma`; runs until two
/// cycles (two single supports of each foot) after the onset.
template <typename S, template <typename> class L>
FaultResult run_fault(const L<S>& geo, int cell, double size, double onset, double sigma, std::uint64_t seed,
                      double end = -1, const Dynamics& dyn = Dynamics()) {
  poise_test::SyntheticWalk<S, L> walk(geo);
  walk.bump = dyn.bump;
  constexpr int P = L<S>::points;
  poise::ContactSensingConfig<S> c;
  c.enabled = true;
  typename Run<S, L>::Sensing est(geo, c);
  typename Run<S, L>::Input in;
  typename Run<S, L>::Estimate out;
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> noise(0.0, 1.0);
  Eigen::VectorXd x(P);
  for (int i = 0; i < P; ++i) x(i) = double(geo.position(i));
  const long long ticks = (long long)(1000.0 * (end > 0 ? end : onset + 8.5));
  FaultResult r;
  for (long long k = 0; k < ticks; ++k) {
    const auto tk = walk.at(k);
    const double t = 1e-3 * double(k);
    for (int i = 0; i < P; ++i)
      in.forces(i) = S(tk.force(i) + sigma * noise(rng) + ((i == cell && t >= onset) ? size : 0.0));
    if (k % 1009 == 500) in.forces(2) = S(dyn.glitch == 0.0 ? double(in.forces(2)) : dyn.glitch);
    const long long since = k - (long long)std::llround(1000.0 * onset);
    if (since >= dyn.pulse_delay && since < dyn.pulse_delay + dyn.pulse_ticks) in.forces(0) += S(dyn.pulse);
    in.valid_mask = (dyn.verdict && dyn.glitch != 0.0 && k % 1009 == 501) ? ~4u : ~0u;
    in.air_mask = tk.air;
    in.single_support = tk.single;
    in.cog_known = dyn.cog;
    in.cog_velocity = S(tk.cog_velocity + (k % 370 == 200 ? dyn.spike : 0.0));
    est.update(in, S(0.001), out);
    r.finite = r.finite && std::isfinite(double(out.cop)) && std::isfinite(double(out.cop_std)) &&
               std::isfinite(double(out.load));
    if (tk.double_support && t > 1.0 && t >= onset) {
      const Eigen::VectorXd f = tk.force;
      ++r.ds_ticks;
      if (std::abs(true_cop(f, x) - double(out.cop)) <= 2.0 * double(out.cop_std)) ++r.covered;
    }
  }
  for (int i = 0; i < P; ++i)
    r.max_offset_error = std::max(r.max_offset_error, std::abs(double(out.offsets(i)) - (i == cell ? size : 0.0)));
  r.load_error = std::abs(double(out.load) - walk.weight) / walk.weight;
  r.changes = out.changes;
  return r;
}
}  // namespace

TEST_CASE_TEMPLATE("contact sensing: seeded random offsets are found within two cycles", S, float, double) {
  // Seeded draws: cell, sign and size (1-4 N), onset (6-14 s: any phase), noise 0-2 N. The
  // offset must be known within 0.3 N (0.5 N at 2 N of noise) and the load within 1 % two
  // cycles after the onset, whatever the phase it came in.
  const Layout<S> geo(S(0.07), poise::EdgePair<S>(S(0.02)));
  std::mt19937_64 draw(20261225);
  std::uniform_int_distribution<int> cell(0, 3);
  std::uniform_real_distribution<double> size(1.0, 4.0), onset(6.0, 14.0);
  const double sigmas[] = {0.0, 0.5, 1.0, 2.0};
  long long ds = 0, covered = 0;
  for (int n = 0; n < 24; ++n) {
    const int j = cell(draw);
    const double b = (draw() % 2 ? 1.0 : -1.0) * size(draw);
    const double t0 = onset(draw);
    const double sigma = sigmas[n % 4];
    const auto r = run_fault<S, Layout>(geo, j, b, t0, sigma, 100 + n);
    CAPTURE(n);
    CAPTURE(j);
    CAPTURE(b);
    CAPTURE(t0);
    CAPTURE(sigma);
    CHECK(r.finite);
    CHECK(r.max_offset_error < (sigma > 1.5 ? 0.5 : 0.3));
    CHECK(r.load_error < 0.01);
    if (sigma > 0) {
      ds += r.ds_ticks;
      covered += r.covered;
    }
  }
  // The CoP's 2-sigma band holds the true CoP on 90-99 % of the double-support ticks after
  // the onsets (noisy runs: the noise-free ones have almost no error to cover).
  const double coverage = double(covered) / double(ds);
  CAPTURE(coverage);
  CHECK(coverage > 0.90);
  CHECK(coverage < 0.995);
}

TEST_CASE_TEMPLATE("contact sensing: the CoG's velocity predicts the force sum's dynamic term", S, float, double) {
  // The CoG rises 1.6 mm and back in 0.2 s at every lift-off and mid-shift: the force sum
  // swings by 8 % of W, beyond what the model allows for without the kinematics (1 % of W
  // in double support, 5 % in a lift-off's window). Given the CoG's velocity, the estimator
  // subtracts N a / g: no change is taken on a fault-free walk, also with one-tick outliers
  // of the velocity (a contact impulse in the joint rates), and seeded offsets are found as
  // without the bumps. Without the velocity the same walk raises false changes: the bumps
  // are a real test of the term.
  const Layout<S> geo(S(0.07), poise::EdgePair<S>(S(0.02)));
  Dynamics with;
  with.bump = 0.0016;
  with.cog = true;
  with.spike = 0.05;
  Dynamics without = with;
  without.cog = false;
  for (const double sigma : {0.0, 0.5}) {
    CAPTURE(sigma);
    const auto clean = run_fault<S, Layout>(geo, 0, 0.0, 1e9, sigma, 41, 30.0, with);
    CHECK(clean.finite);
    CHECK(clean.changes == 0);
    CHECK(clean.max_offset_error < 0.2);
    CHECK(clean.load_error < 0.005);
    const auto fooled = run_fault<S, Layout>(geo, 0, 0.0, 1e9, sigma, 41, 30.0, without);
    CHECK(fooled.changes > 0);
  }
  std::mt19937_64 draw(20261226);
  std::uniform_int_distribution<int> cell(0, 3);
  std::uniform_real_distribution<double> size(1.0, 4.0), onset(6.0, 14.0);
  for (int n = 0; n < 12; ++n) {
    const int j = cell(draw);
    const double b = (draw() % 2 ? 1.0 : -1.0) * size(draw);
    const double t0 = onset(draw);
    const double sigma = n % 2 ? 1.0 : 0.5;
    const auto r = run_fault<S, Layout>(geo, j, b, t0, sigma, 500 + n, -1, with);
    CAPTURE(n);
    CAPTURE(j);
    CAPTURE(b);
    CAPTURE(t0);
    CHECK(r.finite);
    CHECK(r.max_offset_error < 0.3);
    CHECK(r.load_error < 0.01);
  }
}

TEST_CASE_TEMPLATE("contact sensing: a reading the caller rejects a tick late is not taken for a jump", S, float,
                   double) {
  // A one-tick -40 N reading of one cell every ~1 s (the no-alloc test's scripted bad input),
  // with the CoG's velocity given (the sum's variance is then tight): the force sum's block
  // takes the tick before's readings, so a verdict that comes a tick late (the controller's
  // monitor) still keeps the reading out. Without the verdict the same walk raises changes.
  const Layout<S> geo(S(0.07), poise::EdgePair<S>(S(0.02)));
  Dynamics told;
  told.bump = 0.0016;
  told.cog = true;
  told.glitch = -40.0;
  told.verdict = true;
  Dynamics untold = told;
  untold.verdict = false;
  const auto clean = run_fault<S, Layout>(geo, 0, 0.0, 1e9, 0.0, 43, 30.0, told);
  CHECK(clean.finite);
  CHECK(clean.changes == 0);
  CHECK(clean.max_offset_error < 0.2);
  const auto fooled = run_fault<S, Layout>(geo, 0, 0.0, 1e9, 0.0, 43, 30.0, untold);
  CHECK(fooled.changes > 0);
}

TEST_CASE_TEMPLATE("contact sensing: a transient after a jump does not take its place", S, float, double) {
  // +3 N on LI in a weight shift (double support, 8.4 s), and 18 ms later a load transient
  // on RO (+8 N for 8 ticks, like a controller's reaction). The transient's signature is
  // larger than the jump's, and at one tick it fits a step of RO better than "no step"
  // does; the jump's own signature fits LI at the step, half a window before it and a
  // window after it (the step's three ticks of evidence), and the transient fits RO at
  // none of the other two. 0.8 s later, before any swing: the jump is on LI. (Taken at one
  // tick only, as before, the evidence put 0.76 N on LI and 2.3 N on the right foot.)
  const Layout<S> geo(S(0.07), poise::EdgePair<S>(S(0.02)));
  Dynamics transient;
  transient.cog = true;
  transient.pulse = 8.0;
  transient.pulse_delay = 18;
  transient.pulse_ticks = 8;
  const auto r = run_fault<S, Layout>(geo, 2, 3.0, 8.4, 0.0, 45, 9.2, transient);
  CHECK(r.finite);
  CHECK(r.max_offset_error < 0.3);  // every cell: LI within 0.3 N of 3 N, the others of 0
}

TEST_CASE("contact sensing: the three-cell sole (LoadCells) too") {
  using S = double;
  const CellLayout<S> geo(S(0.07), poise::LoadCells3<S>());
  for (int j = 0; j < 6; ++j) {
    const auto r = run_fault<S, CellLayout>(geo, j, j % 2 ? 2.5 : -2.5, 7.3 + 0.6 * j, 0.5, 300 + j);
    CAPTURE(j);
    CHECK(r.finite);
    CHECK(r.max_offset_error < 0.3);
    CHECK(r.load_error < 0.01);
  }
}

TEST_CASE("contact sensing: fault-free, noise-free: no change, sigma under 1 mm, the load within 0.2 %") {
  using S = double;
  const Layout<S> geo(S(0.07), poise::EdgePair<S>(S(0.02)));
  poise_test::SyntheticWalk<S, Layout> walk(geo);
  poise::ContactSensingConfig<S> c;
  c.enabled = true;
  Run<S, Layout>::Sensing est(geo, c);
  Run<S, Layout>::Input in;
  Run<S, Layout>::Estimate out;
  std::vector<double> sig;
  for (long long k = 0; k < 40000; ++k) {
    const auto tk = walk.at(k);
    in.forces = tk.force;
    in.air_mask = tk.air;
    in.single_support = tk.single;
    est.update(in, S(0.001), out);
    if (tk.double_support && k > 8000) sig.push_back(out.cop_std);
  }
  std::sort(sig.begin(), sig.end());
  CHECK(out.changes == 0);
  CHECK(out.settled);
  CHECK(sig[sig.size() / 2] < 1e-3);
  CHECK(std::abs(out.load - walk.weight) / walk.weight < 0.002);
}

TEST_CASE_TEMPLATE("contact sensing: bad input gives a finite, bounded estimate", S, float, double) {
  const Layout<S> geo(S(0.07), poise::EdgePair<S>(S(0.02)));
  poise_test::SyntheticWalk<S, Layout> walk(geo);
  poise::ContactSensingConfig<S> c;
  c.enabled = true;
  typename Run<S, Layout>::Sensing est(geo, c);
  typename Run<S, Layout>::Input in;
  typename Run<S, Layout>::Estimate out;
  const S nan = std::numeric_limits<S>::quiet_NaN(), inf = std::numeric_limits<S>::infinity();
  std::mt19937_64 rng(3);
  for (long long k = 0; k < 30000; ++k) {
    const auto tk = walk.at(k);
    for (int i = 0; i < 4; ++i) in.forces(i) = S(tk.force(i));
    in.valid_mask = ~0u;
    in.air_mask = tk.air;
    in.single_support = tk.single;
    in.cog_known = true;
    in.cog_velocity = S(tk.cog_velocity);
    S dt = S(0.001);
    switch (rng() % 40) {
      case 0: in.forces(rng() % 4) = nan; break;
      case 1: in.forces(rng() % 4) = inf; break;
      case 2: in.forces(rng() % 4) = S(-1e9); break;
      case 3: in.forces.setZero(); break;  // the robot lifted
      case 4: in.valid_mask = 0u; break;   // every cell failed
      case 5: dt = nan; break;
      case 6: dt = S(-1); break;
      case 7: in.forces(rng() % 4) = S(1e30); break;
      case 8: in.cog_velocity = nan; break;
      case 9: in.cog_velocity = S(rng() % 2 ? 1e30 : -50); break;  // the kinematics gone wrong
      case 10: in.cog_velocity = S(rng() % 2 ? 3 : -3); break;       // an acceleration of 300 g
      default: break;
    }
    est.update(in, dt, out);
    REQUIRE(std::isfinite(double(out.cop)));
    REQUIRE(std::isfinite(double(out.cop_std)));
    REQUIRE(std::isfinite(double(out.load)));
    REQUIRE(std::abs(double(out.cop)) < 1.0);
    for (int i = 0; i < 4; ++i) {
      REQUIRE(std::isfinite(double(out.forces(i))));
      REQUIRE(std::isfinite(double(out.offsets(i))));
    }
  }
  // An invalid configuration: the readings pass through, nothing is learned.
  poise::ContactSensingConfig<S> bad = c;
  bad.gate = S(-1);
  CHECK_FALSE(bad.validate().ok());
  typename Run<S, Layout>::Sensing off(geo, bad);
  CHECK_FALSE(off.valid());
  in.forces << S(10), S(12), S(14), S(16);
  in.valid_mask = ~0u;
  off.update(in, S(0.001), out);
  CHECK(double(out.forces(3)) == doctest::Approx(16.0));
  CHECK(std::isfinite(double(out.cop_std)));
}
