// SPDX-License-Identifier: MIT
// Per-sensor validation (SensorMonitor + CopEstimator): every fault kind on every geometry
// policy. The reference is an analytic load distribution with a known CoP (independent of the
// code): W = 50 N spread over the points with a linear law f_i = W / n + c (x_i - mean x)
// chosen so that sum f_i x_i = W P(t), P(t) a slow sinusoid, plus seeded 0.05 N noise.
#include <doctest/doctest.h>
#include <poise/contact/double_support.hpp>
#include <poise/contact/edge_pair.hpp>
#include <poise/contact/load_cells.hpp>
#include <poise/estimation/cop_estimator.hpp>
#include <poise/estimation/sensor_monitor.hpp>

#include <cmath>
#include <limits>
#include <random>
#include <string>

using poise::Status;

namespace {

/// Truth generator: forces with sum W and CoP P(k).
template <typename G>
struct Truth {
  using S = typename G::Scalar;
  static constexpr int n = G::points;
  G g;
  double weight = 50.0;
  std::mt19937_64 rng{42};
  std::normal_distribution<double> noise{0.0, 0.05};
  double mean_x = 0.0, spread = 0.0, lo = 0.0, hi = 0.0;
  explicit Truth(const G& geometry) : g(geometry) {
    lo = hi = static_cast<double>(g.position(0));
    for (int i = 0; i < n; ++i) {
      const double x = static_cast<double>(g.position(i));
      mean_x += x / n;
      lo = std::min(lo, x);
      hi = std::max(hi, x);
    }
    for (int i = 0; i < n; ++i) {
      const double d = static_cast<double>(g.position(i)) - mean_x;
      spread += d * d;
    }
  }
  /// CoP at tick k: within the middle third of the support, so every force stays > 0.
  double cop(int k) const { return mean_x + 0.25 * (hi - lo) / 2.0 * std::sin(0.002 * k); }
  Eigen::Matrix<S, n, 1> forces(int k, Eigen::Matrix<double, n, 1>* exact = nullptr) {
    const double p = cop(k);
    const double c = weight * (p - mean_x) / spread;
    Eigen::Matrix<S, n, 1> f;
    for (int i = 0; i < n; ++i) {
      const double fi = weight / n + c * (static_cast<double>(g.position(i)) - mean_x);
      if (exact) (*exact)(i) = fi;
      f(i) = static_cast<S>(fi + noise(rng));
    }
    return f;
  }
};

/// Runs `ticks` ticks; `fault(k, f)` edits the readings. Returns the largest CoP error [m]
/// over ticks >= `from` and collects status bits seen in that range. A tick in that range
/// whose cleaned readings carry no load to score (sum <= 2 N) makes the error infinite, so a
/// small error never comes from ticks that were not scored.
template <typename G, typename Fault>
double run(const G& geometry, int ticks, int from, Fault fault, Status& seen,
           std::uint32_t& failed_seen, typename poise::SensorMonitor<typename G::Scalar, G::points>::Check* last = nullptr,
           const poise::SensorMonitorConfig<typename G::Scalar>& cfg = {}) {
  using S = typename G::Scalar;
  constexpr int n = G::points;
  Truth<G> truth(geometry);
  poise::SensorMonitor<S, n> monitor(cfg);
  const G g = geometry;
  double worst = 0.0;
  int scored = 0;
  seen = Status::ok;
  failed_seen = 0;
  for (int k = 0; k < ticks; ++k) {
    Eigen::Matrix<S, n, 1> f = truth.forces(k);
    std::uint32_t mask = 0xFFFFFFFFu;
    fault(k, f, mask);
    const auto chk = monitor.update(f, mask, S(0.001));
    // Eq. (18) on the cleaned readings, written out here (independent of CopEstimator).
    double sum = 0.0, moment = 0.0;
    for (int i = 0; i < n; ++i) {
      if (!((chk.valid_mask >> i) & 1u)) continue;
      sum += static_cast<double>(chk.forces(i));
      moment += static_cast<double>(chk.forces(i)) * static_cast<double>(g.position(i));
    }
    REQUIRE(std::isfinite(sum));
    if (k >= from) {
      seen |= chk.status;
      failed_seen |= chk.failed_mask;
      if (sum > 2.0) {
        worst = std::max(worst, std::abs(moment / sum - truth.cop(k)));
        ++scored;
      }
    }
    if (last) *last = chk;
  }
  const int in_range = ticks > from ? ticks - from : 0;
  return scored == in_range ? worst : std::numeric_limits<double>::infinity();
}

template <typename S>
poise::TwoFeet<S, poise::EdgePair> edges() {
  return poise::TwoFeet<S, poise::EdgePair>(S(0.07), poise::EdgePair<S>(S(0.02)));
}
template <typename S>
poise::TwoFeet<S, poise::LoadCells3> cells() {
  return poise::TwoFeet<S, poise::LoadCells3>(S(0.07));
}
template <typename S>
poise::EdgePair<S> one_sole() {
  return poise::EdgePair<S>(S(0.02));
}

template <typename G>
void all_fault_kinds(const G& g, const char* name) {
  using S = typename G::Scalar;
  constexpr int n = G::points;
  const double tol = std::is_same<S, float>::value ? 1.5e-3 : 1e-3;  // [m]: noise-level CoP error
  CAPTURE(std::string(name));
  const int k_fault = 1000;  // the weight estimate is valid after 200 ticks
  const int victim = n / 2;  // a loaded point (every point carries >= W / (2n) here)
  Status seen;
  std::uint32_t failed;

  SUBCASE("clean readings: no verdict, exact CoP") {
    const double e = run(g, 3000, 0, [](int, auto&, std::uint32_t&) {}, seen, failed);
    CHECK(e < tol);
    CHECK(failed == 0u);
    CHECK_FALSE(has(seen, Status::sensor_fault));
    CHECK_FALSE(has(seen, Status::reconstructed));
  }
  SUBCASE("dead cell (reads 0): rebuilt from the weight estimate") {
    double before = 0.0;
    {
      // Without the monitor the CoP is off by f_victim (x_victim - P) / (W - f_victim).
      Truth<G> t(g);
      Eigen::Matrix<double, n, 1> exact;
      t.forces(k_fault, &exact);
      double sum = 0, mom = 0;
      for (int i = 0; i < n; ++i)
        if (i != victim) {
          sum += exact(i);
          mom += exact(i) * static_cast<double>(g.position(i));
        }
      before = std::abs(mom / sum - t.cop(k_fault));
    }
    REQUIRE(before > 3.0 * tol);  // the fault matters
    const double e = run(g, 3000, k_fault + 101,
                         [&](int k, auto& f, std::uint32_t&) { if (k >= k_fault) f(victim) = S(0); },
                         seen, failed);
    CHECK(e < tol);
    CHECK(failed == (1u << victim));
    CHECK(has(seen, Status::reconstructed));
    CHECK(has(seen, Status::sensor_fault));
    CHECK_FALSE(has(seen, Status::sensor_lost));
  }
  SUBCASE("stuck cell: detected after stuck_ticks, then rebuilt") {
    S frozen = S(0);
    typename poise::SensorMonitor<S, n>::Check last;
    const double e = run(g, 3000, k_fault + 101,
                         [&](int k, auto& f, std::uint32_t&) {
                           if (k == k_fault) frozen = f(victim);
                           if (k >= k_fault) f(victim) = frozen;
                         },
                         seen, failed, &last);
    CHECK(e < tol);
    CHECK(last.stuck_mask == (1u << victim));
    CHECK(last.reconstructed == victim);
    // The boundary: the reading frozen at k_fault is unchanged from tick k_fault + 1 on, so
    // the verdict comes on tick k_fault + stuck_ticks (stuck_ticks unchanged ticks in a row;
    // the other points change with the noise on nearly every tick), not one tick earlier.
    const int stuck_ticks = poise::SensorMonitorConfig<S>().stuck_ticks;
    REQUIRE(stuck_ticks == 100);  // the comments below
    const auto freeze = [&](int k, auto& f, std::uint32_t&) {
      if (k == k_fault) frozen = f(victim);
      if (k >= k_fault) f(victim) = frozen;
    };
    // Not before stuck_ticks: runs of ticks 0 .. k_fault + 98 and 0 .. k_fault + 99 (the
    // latter with stuck_ticks - 1 = 99 unchanged ticks) give no verdict.
    Status early;
    std::uint32_t early_failed;
    run(g, k_fault + 99, k_fault, freeze, early, early_failed);
    CHECK(early_failed == 0u);
    run(g, k_fault + stuck_ticks, k_fault, freeze, early, early_failed);
    CHECK(early_failed == 0u);
    // A run of ticks 0 .. k_fault + stuck_ticks: the verdict is there on its last tick, and
    // the point rebuilt.
    typename poise::SensorMonitor<S, n>::Check at;
    Status on_time;
    std::uint32_t on_time_failed;
    run(g, k_fault + stuck_ticks + 1, k_fault, freeze, on_time, on_time_failed, &at);
    CHECK(on_time_failed == (1u << victim));
    CHECK(at.stuck_mask == (1u << victim));
    CHECK(at.failed_mask == (1u << victim));
    CHECK(at.reconstructed == victim);
  }
  SUBCASE("spike: dropped on every spiking tick, accepted again after") {
    typename poise::SensorMonitor<S, n>::Check last;
    const double e = run(g, k_fault + 3, k_fault,
                         [&](int k, auto& f, std::uint32_t&) { if (k >= k_fault) f(victim) += S(200); },
                         seen, failed, &last);
    CHECK(e < tol);
    CHECK(last.jump_mask == (1u << victim));
    CHECK(has(seen, Status::reconstructed));
    const double after = run(g, 2000, k_fault + 3,
                             [&](int k, auto& f, std::uint32_t&) {
                               if (k >= k_fault && k < k_fault + 3) f(victim) += S(200);
                             },
                             seen, failed, &last);
    CHECK(after < tol);
    CHECK(last.failed_mask == 0u);
    // And at once: on the first ticks after the spike the point is valid and unfailed again.
    const double soon = run(g, k_fault + 6, k_fault + 3,
                            [&](int k, auto& f, std::uint32_t&) {
                              if (k >= k_fault && k < k_fault + 3) f(victim) += S(200);
                            },
                            seen, failed, &last);
    CHECK(soon < tol);
    CHECK(failed == 0u);  // over ticks k_fault + 3 .. k_fault + 5
    CHECK(last.failed_mask == 0u);
    CHECK(last.jump_mask == 0u);
    CHECK(((last.valid_mask >> victim) & 1u) == 1u);
    CHECK(last.reconstructed == -1);
  }
  SUBCASE("large bias step (+20 N): rejected while it disagrees with the weight") {
    const double e = run(g, 3000, k_fault,
                         [&](int k, auto& f, std::uint32_t&) { if (k >= k_fault) f(victim) += S(20); },
                         seen, failed);
    CHECK(e < tol);
    CHECK(failed == (1u << victim));
  }
  SUBCASE("small bias (+1 N): undetectable, CoP off by about b (x_i - P) / (W + b)") {
    const double e = run(g, 3000, k_fault,
                         [&](int k, auto& f, std::uint32_t&) { if (k >= k_fault) f(victim) += S(1); },
                         seen, failed);
    CHECK(failed == 0u);
    Truth<G> t(g);
    double bound = 0.0;
    for (int i = 0; i < n; ++i)
      bound = std::max(bound, 1.0 * std::abs(static_cast<double>(g.position(i)) - t.mean_x) / 51.0);
    CHECK(e < bound * 1.3 + tol);  // the documented, bounded effect
  }
  SUBCASE("NaN and out-of-range readings: range verdict, rebuilt") {
    const S bad[] = {std::numeric_limits<S>::quiet_NaN(), std::numeric_limits<S>::infinity(), S(-30), S(2e4)};
    for (const S b : bad) {
      const double e = run(g, 1500, k_fault,
                           [&](int k, auto& f, std::uint32_t&) { if (k >= k_fault) f(victim) = b; },
                           seen, failed);
      CHECK(e < tol);
      CHECK(failed == (1u << victim));
      CHECK(has(seen, Status::sensor_fault));
    }
  }
  SUBCASE("caller's mask: a declared-dead point is rebuilt too") {
    const double e = run(g, 1500, k_fault,
                         [&](int k, auto& f, std::uint32_t& mask) {
                           if (k >= k_fault) {
                             mask &= ~(1u << victim);
                             f(victim) = S(123);  // garbage the caller told us to ignore
                           }
                         },
                         seen, failed);
    CHECK(e < tol);
    CHECK(has(seen, Status::reconstructed));
  }
  if (n >= 2) {
    SUBCASE("two dead cells: hold for hold_time, then sensor_lost and excluded") {
      const int other = (victim + 1) % n;
      typename poise::SensorMonitor<S, n>::Check last;
      run(g, k_fault + 150, k_fault, [&](int k, auto& f, std::uint32_t&) {
            if (k >= k_fault) f(victim) = f(other) = S(200);
          }, seen, failed, &last);
      // 150 ms after the fault: still holding (hold_time 0.2 s).
      CHECK(has(last.status, Status::cop_held));
      CHECK(last.held_mask != 0u);
      CHECK_FALSE(has(seen, Status::sensor_lost));
      run(g, k_fault + 260, k_fault, [&](int k, auto& f, std::uint32_t&) {
            if (k >= k_fault) f(victim) = f(other) = S(200);
          }, seen, failed, &last);
      CHECK(has(last.status, Status::sensor_lost));
      CHECK((last.valid_mask & (1u << victim)) == 0u);
      CHECK((last.valid_mask & (1u << other)) == 0u);
      CHECK(std::isfinite(static_cast<double>(last.forces.sum())));
    }
  }
}

}  // namespace

TEST_CASE_TEMPLATE("sensor monitor: every fault kind on every geometry policy", T, float, double) {
  all_fault_kinds(edges<T>(), "TwoFeet<EdgePair> (eq. 18 layout)");
  all_fault_kinds(poise::make_double_support_edges(T(0.07), T(0.02)), "DoubleSupportEdges");
  all_fault_kinds(cells<T>(), "TwoFeet<LoadCells3>");
  all_fault_kinds(one_sole<T>(), "EdgePair (one sole)");
}

TEST_CASE("sensor monitor: an unloaded point may read a constant zero") {
  // One foot in the air (its points read exactly 0 for seconds) while the other carries the
  // weight: no stuck verdict, because the sum still matches the weight estimate.
  using Mon = poise::SensorMonitor<double, 4>;
  Mon m;
  std::mt19937_64 rng(7);
  std::normal_distribution<double> noise(0.0, 0.05);
  for (int k = 0; k < 3000; ++k) {
    Eigen::Vector4d f;
    const double share = k < 500 ? 0.5 : 0.0;  // right foot lifts at tick 500
    f << 25.0 * share * 2 * 0.5 + noise(rng), 25.0 * share * 2 * 0.5 + noise(rng),
        (1 - share) * 25.0 + noise(rng), (1 - share) * 25.0 + noise(rng);
    if (k >= 500) f(0) = f(1) = 0.0;
    const auto c = m.update(f, 0xFu, 0.001);
    REQUIRE(c.failed_mask == 0u);
  }
}

TEST_CASE("sensor monitor: disabled passes through; validate names fields") {
  poise::SensorMonitorConfig<double> c;
  c.enabled = false;
  poise::SensorMonitor<double, 4> m(c);
  Eigen::Vector4d f(1, std::numeric_limits<double>::quiet_NaN(), 3, 4);
  const auto chk = m.update(f, 0xBu, 0.001);
  CHECK(chk.valid_mask == 0xBu);
  CHECK(chk.status == Status::ok);
  // The readings themselves pass unchanged, the NaN included; nothing is failed or rebuilt.
  CHECK(chk.forces(0) == 1.0);
  CHECK(std::isnan(chk.forces(1)));
  CHECK(chk.forces(2) == 3.0);
  CHECK(chk.forces(3) == 4.0);
  CHECK(chk.failed_mask == 0u);
  CHECK(chk.reconstructed == -1);
  poise::SensorMonitorConfig<double> bad;
  bad.stuck_ticks = 1;
  bad.min_jump = -1;
  bad.hold_time = std::numeric_limits<double>::quiet_NaN();
  const auto r = bad.validate();
  CHECK_FALSE(r.ok());
  CHECK(r.mentions("sensors.stuck_ticks"));
  CHECK(r.mentions("sensors.min_jump"));
  CHECK(r.mentions("sensors.hold_time"));
}

TEST_CASE("sensor monitor: smoothed readings, with the unfiltered ones for the one-reading tests") {
  // W = 50 N on four cells (20, 10, 10, 10 N) with seeded 1 N noise, smoothed as the composed
  // controller does (first order, 20 Hz, dt = 1 ms: a = dt / (tau + dt) = 0.11163). Cell 0
  // dies at tick k0: its unfiltered reading is exactly 0 from then on.
  // By hand, with `fresh`: after n ticks the smoothed cell reads 20 (1 - a)^n, so the smoothed
  // sum is below W - band (band = 0.1 W = 5 N) from n = 3 (0.75 = (1 - a)^2.43); the jump test's
  // step is then 0 - 20 (1 - a)^2 = -15.8 N, beyond the 10 N threshold (0.2 W): failed within
  // a few ticks, noise aside. Without it (the smoothed readings only), the step per tick is
  // a 20 (1 - a)^(n-1) <= 2.2 N (no jump), and the smoothed reading is constant only once it
  // snaps to 0 within 1 mN, n > ln(2e4) / -ln(1 - a) = 83.7, then needs stuck_ticks (100)
  // unchanged ticks: no verdict for at least 150 ticks.
  using Mon = poise::SensorMonitor<double, 4>;
  const double a = 0.001 / (1.0 / (2.0 * 3.141592653589793 * 20.0) + 0.001);
  CHECK(a == doctest::Approx(0.11163).epsilon(1e-4));
  const Eigen::Vector4d load(20.0, 10.0, 10.0, 10.0);
  const int k0 = 3000;
  auto run = [&](bool with_fresh, int& failed_at, double& rebuilt) {
    Mon m;
    std::mt19937_64 rng(11);
    std::normal_distribution<double> noise(0.0, 1.0);
    Eigen::Vector4d smooth = load;
    failed_at = -1;
    rebuilt = -1.0;
    for (int k = 0; k < k0 + 400; ++k) {
      Eigen::Vector4d fresh;
      for (int i = 0; i < 4; ++i) fresh(i) = load(i) + noise(rng);
      if (k >= k0) fresh(0) = 0.0;
      for (int i = 0; i < 4; ++i) {
        smooth(i) += a * (fresh(i) - smooth(i));
        if (std::abs(smooth(i) - fresh(i)) < 1e-3) smooth(i) = fresh(i);  // as filter_forces
      }
      Mon::Check c;
      if (with_fresh) {
        m.update(smooth, fresh, 0xFu, 0.001, poise::Duration::from_seconds(0.001), c);
      } else {
        m.update(smooth, 0xFu, 0.001, poise::Duration::from_seconds(0.001), c);
      }
      if (k < k0) {
        REQUIRE(c.failed_mask == 0u);  // 1 N of noise trips neither test
      } else if (failed_at < 0 && (c.failed_mask & 1u)) {
        failed_at = k - k0;
        if (c.reconstructed == 0) rebuilt = c.forces(0);
      }
    }
  };
  int fresh_at = 0, smooth_at = 0;
  double fresh_rebuilt = 0.0, smooth_rebuilt = 0.0;
  run(true, fresh_at, fresh_rebuilt);
  run(false, smooth_at, smooth_rebuilt);
  CAPTURE(fresh_at);
  CAPTURE(smooth_at);
  // Ticks counted from k0 = 0: the third tick is 2 (noise may move it by one); the smoothed
  // only: the snap at tick 83 (the 84th), then 100 unchanged ticks: 183.
  CHECK(fresh_at >= 1);
  CHECK(fresh_at <= 3);
  CHECK(fresh_rebuilt == doctest::Approx(20.0).epsilon(0.1));  // W - the others: 50 - 30 N
  CHECK(smooth_at >= 175);
  CHECK(smooth_at <= 190);
}

TEST_CASE("sensor monitor: the zero verdict's confirmation is stuck_ticks / 5, at least 1") {
  poise::SensorMonitorConfig<double> c;
  c.stuck_ticks = 100;
  CHECK(poise::SensorMonitor<double, 4>(c).zero_confirm_ticks() == 20);
  c.stuck_ticks = 7;  // 7 / 5 = 1
  CHECK(poise::SensorMonitor<double, 4>(c).zero_confirm_ticks() == 1);
  c.stuck_ticks = 3;  // 3 / 5 = 0: at least 1
  CHECK(poise::SensorMonitor<double, 4>(c).zero_confirm_ticks() == 1);
}

TEST_CASE("sensor monitor: a suspect point's deficit is not learned into the weight") {
  // W = 50 N on four cells (20, 15, 12, 3 N), noise-free, dt = 1 ms. From 2 s, cell 3 reads
  // 0: its 3 N are below the consistency band (max(1, 0.1 W) = 5 N) and below the jump
  // threshold (max(2, 0.2 W) = 10 N), so no test fails it. By hand, for the 3 s after:
  // - without suspects the sum (47 N) is inside the band and is learned with the 2 s time
  //   constant: W = 47 + 3 (1 - a)^3000 with a = 0.001 / 2.001, i.e. 47.6696 N;
  // - with cell 3 flagged (set_suspects) W stays exactly 50 N, so a later reconstruction of
  //   the cell (W - the others) gives its 3 N;
  // - a sum above W is still learned with the flag set (+2 N on cell 0 for 1 s: W rises by
  //   2 (1 - (1 - a)^1000) = 0.7870 N).
  using Mon = poise::SensorMonitor<double, 4>;
  const Eigen::Vector4d load(20.0, 15.0, 12.0, 3.0);
  const double a = 0.001 / (2.0 + 0.001);
  auto run = [&](std::uint32_t suspects) {
    Mon m;
    Mon::Check c;
    const poise::Duration step = poise::Duration::from_seconds(0.001);
    for (int k = 0; k < 2000; ++k) m.update(load, 0xFu, 0.001, step, c);
    REQUIRE(m.weight_valid());
    REQUIRE(m.weight() == doctest::Approx(50.0).epsilon(1e-12));
    Eigen::Vector4d dead = load;
    dead(3) = 0.0;
    m.set_suspects(suspects);
    for (int k = 0; k < 3000; ++k) {
      m.update(dead, 0xFu, 0.001, step, c);
      REQUIRE(c.failed_mask == 0u);  // no verdict either way
    }
    return m;
  };
  const Mon plain = run(0u);
  CHECK(plain.weight() == doctest::Approx(47.0 + 3.0 * std::pow(1.0 - a, 3000)).epsilon(1e-9));
  CHECK(plain.weight() == doctest::Approx(47.6696).epsilon(1e-5));
  Mon held = run(1u << 3);
  CHECK(held.weight() == 50.0);
  // Sums above W are learned with the flag set.
  Eigen::Vector4d more = load;
  more(0) += 2.0;
  Mon::Check c;
  for (int k = 0; k < 1000; ++k) held.update(more, 0xFu, 0.001, poise::Duration::from_seconds(0.001), c);
  CHECK(held.weight() - 50.0 == doctest::Approx(2.0 * (1.0 - std::pow(1.0 - a, 1000))).epsilon(1e-9));
  CHECK(held.weight() - 50.0 == doctest::Approx(0.7870).epsilon(1e-3));
  // reset() clears the flag: the same run then learns the deficit as without it.
  held.reset();
  Eigen::Vector4d dead = load;
  dead(3) = 0.0;
  for (int k = 0; k < 2000; ++k) held.update(load, 0xFu, 0.001, poise::Duration::from_seconds(0.001), c);
  for (int k = 0; k < 3000; ++k) held.update(dead, 0xFu, 0.001, poise::Duration::from_seconds(0.001), c);
  CHECK(held.weight() == doctest::Approx(47.0 + 3.0 * std::pow(1.0 - a, 3000)).epsilon(1e-9));  // as without it
}

TEST_CASE("sensor monitor: restore_weight() puts a valid estimate back, and refuses bad values") {
  // W = 50 N on four cells, noise-free, dt = 1 ms (as above). From 2 s cell 1 reads 3 N less
  // (an offset inside the band): after 1 s the low-pass has drawn W to
  // 50 - 3 (1 - (1 - a)^1000), a = 0.001 / 2.001. restore_weight(50) puts it back; NaN, Inf,
  // 0 and a negative value leave it as it is, and so does any value before the warm-up's end.
  using Mon = poise::SensorMonitor<double, 4>;
  const Eigen::Vector4d load(20.0, 15.0, 12.0, 3.0);
  const double a = 0.001 / (2.0 + 0.001);
  const poise::Duration step = poise::Duration::from_seconds(0.001);
  Mon m;
  Mon::Check c;
  m.restore_weight(50.0);  // before any reading: nothing
  CHECK_FALSE(m.weight_valid());
  CHECK(m.weight() == 0.0);
  for (int k = 0; k < 2000; ++k) m.update(load, 0xFu, 0.001, step, c);
  REQUIRE(m.weight_valid());
  Eigen::Vector4d offset = load;
  offset(1) -= 3.0;
  for (int k = 0; k < 1000; ++k) m.update(offset, 0xFu, 0.001, step, c);
  const double drawn = 50.0 - 3.0 * (1.0 - std::pow(1.0 - a, 1000));
  CHECK(m.weight() == doctest::Approx(drawn).epsilon(1e-9));
  for (double bad : {std::numeric_limits<double>::quiet_NaN(), std::numeric_limits<double>::infinity(), 0.0, -50.0}) {
    m.restore_weight(bad);
    CHECK(m.weight() == doctest::Approx(drawn).epsilon(1e-9));
  }
  m.restore_weight(50.0);
  CHECK(m.weight() == 50.0);
  CHECK(m.weight_valid());
}
