// SPDX-License-Identifier: MIT
// The robustness invariant as seeded property tests (std::mt19937_64, fixed seeds), for float
// and double: every public update function (CopEstimator, IntegralCopLaw, TorqueAllocator,
// PhaseMachine, ClosedChain and the single-support kinematics, LateralSteppingController)
// fed sequences that mix plausible input with NaN, +-Inf, denormals, +-huge values, negative
// and all-zero forces, stuck readings, dt in {0, -1, 1e-9, 1, NaN, ...}, far out-of-range and
// singular postures, with valid and invalid configurations. Asserted after every update:
// finite and bounded outputs, finite internal state, the exact status bits of the bad input,
// and that validate() names each rejected field. The last cases are the regressions of the
// bugs the fuzzer (tests/fuzz) found; the same decoder and checks as the fuzzer also run here
// on seeded random bytes.
#include <doctest/doctest.h>
#include <poise/poise.hpp>

#include "../../examples/scripted_plant.hpp"
#include "../fuzz/fuzz_core.hpp"

#include <cmath>
#include <cstdint>
#include <limits>
#include <random>
#include <string>
#include <vector>

namespace {

using poise::has;
using poise::Phase;
using poise::Status;

template <typename T>
using Vec4 = Eigen::Matrix<T, 4, 1>;
template <typename T>
using Vec2 = Eigen::Matrix<T, 2, 1>;

template <typename T>
T nan_v() {
  return std::numeric_limits<T>::quiet_NaN();
}
template <typename T>
T inf_v() {
  return std::numeric_limits<T>::infinity();
}
template <typename T>
T abs_v(const T& x) {
  return x < T(0) ? T(-x) : x;
}

/// Counts invariant violations and reports the first few with their seed and step.
struct Checker {
  std::uint64_t seed = 0;
  long step = 0;
  int failures = 0;
  void expect(bool ok, const char* what, int line) {
    if (ok) return;
    ++failures;
    if (failures <= 5)
      FAIL_CHECK("invariant violated at line " << line << ": " << std::string(what) << " (seed " << seed << ", step " << step << ")");
  }
  // The fuzz core's sink interface.
  void fail(const char* what, int line) { expect(false, what, line); }
};
#define POISE_EXPECT(chk, cond) (chk).expect(static_cast<bool>(cond), #cond, __LINE__)

/// Seeded source of plausible and special values.
class Source {
 public:
  explicit Source(std::uint64_t seed) : rng_(seed) {}
  double uniform(double lo, double hi) { return std::uniform_real_distribution<double>(lo, hi)(rng_); }
  int integer(int lo, int hi) { return std::uniform_int_distribution<int>(lo, hi)(rng_); }
  bool chance(double p) { return uniform(0.0, 1.0) < p; }
  std::uint32_t bits() { return static_cast<std::uint32_t>(rng_()); }
  /// NaN, +-Inf, +-denormal, +-max, +-1e30, +-0, smallest normal, -1, +-1e6, -NaN.
  template <typename T>
  T special() {
    return poise_fuzz::special_value<T>(static_cast<unsigned>(integer(0, 15)));
  }
  /// A plausible value in [lo, hi], or with probability p a special one.
  template <typename T>
  T value(double lo, double hi, double p) {
    return chance(p) ? special<T>() : T(uniform(lo, hi));
  }
  /// A time step: plausible (1 ms), or one of 0, -1, 1e-9, 1, NaN, +-Inf, denormal, huge.
  template <typename T>
  T dt(double p_bad) {
    if (!chance(p_bad)) return T(0.001);
    static const double table[] = {0.0, -1.0, 1e-9, 1.0, 0.05, 1e6, 1e-30, 0.1};
    const int k = integer(0, 11);
    if (k < 8) return T(table[k]);
    if (k == 8) return nan_v<T>();
    if (k == 9) return inf_v<T>();
    if (k == 10) return -inf_v<T>();
    return std::numeric_limits<T>::denorm_min();
  }

 private:
  std::mt19937_64 rng_;
};

template <typename T>
bool dt_valid(const T& dt, const T& max_dt) {
  return poise::is_finite(dt) && dt > T(0) && !(max_dt < dt);
}

}  // namespace

// =========================================================================================
// CopEstimator
// =========================================================================================

TEST_CASE_TEMPLATE("invariant: CopEstimator, any forces and mask: finite, bounded, exact status bits", T, float, double) {
  using Est = poise::CopEstimator<T, poise::DoubleSupportEdges>;
  const std::uint64_t seed = 0x5eed0001u;
  Source src(seed);
  Checker chk;
  chk.seed = seed;
  const T x_f = T(0.07), l_f = T(0.02);
  Est est(poise::make_double_support_edges(x_f, l_f));
  const T reach = x_f + l_f;
  typename Est::Forces previous = Est::Forces::Constant(T(12));
  typename Est::Estimate previous_estimate = est.update(previous);
  int seen_nonfinite = 0, seen_negative = 0, seen_unloaded = 0, seen_loaded = 0;
  for (long step = 0; step < 6000; ++step) {
    chk.step = step;
    if (step % 200 == 0) {  // a new valid configuration
      typename Est::Config c;
      c.min_force = T(src.uniform(0.1, 10.0));
      c.min_foot_force = T(src.uniform(0.1, 5.0));
      c.negative_tolerance = T(src.uniform(0.0, 2.0));
      c.max_force = src.chance(0.3) ? T(1e9) : T(src.uniform(100.0, 1e5));  // 1e9: the largest valid
      REQUIRE(c.validate().ok());
      est.set_config(c);
    }
    const auto& cfg = est.config();
    typename Est::Forces f;
    const int pattern = src.integer(0, 6);
    for (int i = 0; i < 4; ++i) {
      switch (pattern) {
        case 0: f(i) = T(src.uniform(0.0, 60.0)); break;                        // plausible
        case 1: {                                                                // mixed
          const int k = src.integer(0, 9);
          if (k < 3) f(i) = src.special<T>();
          else if (k == 3) f(i) = T(-src.uniform(0.0, double(cfg.negative_tolerance)));  // clipped
          else if (k == 4) f(i) = T(-src.uniform(double(cfg.negative_tolerance) + 0.01, 100.0));
          else if (k == 5) f(i) = cfg.max_force * T(src.uniform(1.01, 2.0));   // above max (may be Inf)
          else f(i) = T(src.uniform(0.0, 60.0));
          break;
        }
        case 2: f(i) = T(0); break;                                              // airborne
        case 3: f(i) = previous(i); break;                                       // stuck
        case 4: f(i) = cfg.max_force * T(src.uniform(0.5, 1.0)); break;          // huge, accepted (<= max_force)
        case 5: f(i) = std::numeric_limits<T>::denorm_min() * T(src.integer(0, 3)); break;
        default: f(i) = src.value<T>(-1.0, 60.0, 0.3); break;
      }
    }
    const std::uint32_t mask = src.chance(0.7) ? 0xFFFFFFFFu : src.bits();
    const auto e = est.update(f, mask);
    // Independent classification of each reading.
    bool any_nonfinite = false, any_negative = false;
    std::uint32_t excluded = 0;
    Vec4<T> accepted = Vec4<T>::Zero();
    for (int i = 0; i < 4; ++i) {
      const bool usable = ((mask >> i) & 1u) != 0u;
      if (!usable) {
        excluded |= 1u << i;
      } else if (!std::isfinite(double(f(i)))) {
        any_nonfinite = true;
        excluded |= 1u << i;
      } else if (f(i) < -cfg.negative_tolerance || cfg.max_force < f(i)) {
        excluded |= 1u << i;
        if (f(i) < T(0)) any_negative = true;
      } else if (f(i) < T(0)) {
        any_negative = true;
      } else {
        accepted(i) = f(i);
      }
    }
    POISE_EXPECT(chk, poise::is_finite(e.cop) && poise::is_finite(e.total_force));
    POISE_EXPECT(chk, poise::all_finite(e.foot_force) && poise::all_finite(e.foot_cop) &&
                          poise::all_finite(e.foot_cop_local) && poise::all_finite(e.accepted));
    POISE_EXPECT(chk, e.excluded_mask == excluded);
    POISE_EXPECT(chk, e.accepted == accepted);
    POISE_EXPECT(chk, has(e.status, Status::non_finite_input) == any_nonfinite);
    POISE_EXPECT(chk, has(e.status, Status::negative_force) == any_negative);
    POISE_EXPECT(chk, has(e.status, Status::point_excluded) == (excluded != 0u));
    POISE_EXPECT(chk, has(e.status, Status::unloaded) == !e.loaded);
    POISE_EXPECT(chk, !(e.total_force < T(0)));
    POISE_EXPECT(chk, !(reach * T(1.00001) < abs_v(e.cop)));
    for (int k = 0; k < 2; ++k) {
      const T ankle = k == 0 ? T(-x_f) : x_f;
      POISE_EXPECT(chk, !(l_f * T(1.00001) < abs_v(T(e.foot_cop(k) - ankle))));
    }
    if (e.loaded) {
      POISE_EXPECT(chk, !(e.total_force < cfg.min_force));
    } else {
      POISE_EXPECT(chk, e.cop == T(0));  // the midpoint of the ankles
    }
    // Eqs. (18), (19) recomputed in double from the independently classified readings and the
    // geometry's positions. Rounding bounds for T: the sums of non-negative terms within a few
    // ulp of the sum, the CoP within a few ulp of the reach (sum |F_i x_i| <= reach * F_all).
    {
      const double eps = double(std::numeric_limits<T>::epsilon());
      double sum_f = 0.0, sum_fx = 0.0;
      for (int i = 0; i < 4; ++i) {
        sum_f += double(accepted(i));
        sum_fx += double(accepted(i)) * double(est.geometry().position(i));
      }
      const double tol_f = 8.0 * eps * sum_f + 1e-30;
      POISE_EXPECT(chk, std::abs(double(e.total_force) - sum_f) <= tol_f);
      // `loaded` is total_force >= min_force, both ways; against the independent sum, both
      // ways outside the rounding band around min_force.
      POISE_EXPECT(chk, e.loaded == !(e.total_force < cfg.min_force));
      if (sum_f >= double(cfg.min_force) + tol_f) POISE_EXPECT(chk, e.loaded);
      if (sum_f < double(cfg.min_force) - tol_f) POISE_EXPECT(chk, !e.loaded);
      if (e.loaded)
        POISE_EXPECT(chk, std::abs(double(e.cop) - sum_fx / sum_f) <= 16.0 * eps * double(reach));
    }
    if (pattern == 3 && mask == 0xFFFFFFFFu) {  // stuck readings: the same estimate (stateless)
      const auto again = est.update(previous);
      POISE_EXPECT(chk, again.cop == previous_estimate.cop || !(again.cop == again.cop));
      POISE_EXPECT(chk, again.status == previous_estimate.status);
    }
    seen_nonfinite += any_nonfinite ? 1 : 0;
    seen_negative += any_negative ? 1 : 0;
    seen_unloaded += e.loaded ? 0 : 1;
    seen_loaded += e.loaded ? 1 : 0;
    if (mask == 0xFFFFFFFFu) {
      previous = f;
      previous_estimate = e;
    }
  }
  CHECK(chk.failures == 0);
  // Not vacuous: every class occurred.
  CHECK(seen_nonfinite > 100);
  CHECK(seen_negative > 100);
  CHECK(seen_unloaded > 100);
  CHECK(seen_loaded > 100);
}

TEST_CASE_TEMPLATE("invariant: CopEstimator, invalid configurations are named and outputs stay finite", T, float, double) {
  using Est = poise::CopEstimator<T, poise::DoubleSupportEdges>;
  struct Bad {
    const char* field;
    int which;
    T value;
  };
  const Bad bad[] = {{"cop.min_force", 0, T(-1)},         {"cop.min_force", 0, nan_v<T>()},
                     {"cop.min_force", 0, T(0)},          {"cop.min_foot_force", 1, T(-0.5)},
                     {"cop.min_foot_force", 1, inf_v<T>()}, {"cop.negative_tolerance", 2, T(-1)},
                     {"cop.negative_tolerance", 2, nan_v<T>()}, {"cop.max_force", 3, T(1)},
                     {"cop.max_force", 3, inf_v<T>()},    {"cop.max_force", 3, nan_v<T>()},
                     {"cop.max_force", 3, std::numeric_limits<T>::max()}, {"cop.max_force", 3, T(2e9)}};
  Source src(0x5eed0002u);
  Checker chk;
  chk.seed = 0x5eed0002u;
  for (const Bad& b : bad) {
    typename Est::Config c;
    T* fields[] = {&c.min_force, &c.min_foot_force, &c.negative_tolerance, &c.max_force};
    *fields[b.which] = b.value;
    const auto report = c.validate();
    CHECK_MESSAGE(report.mentions(b.field), b.field);
    CHECK_FALSE(report.ok());
    Est est(poise::make_double_support_edges(T(0.07), T(0.02)), c);
    CHECK_FALSE(est.validate().ok());
    for (int k = 0; k < 200; ++k) {
      chk.step = k;
      typename Est::Forces f;
      for (int i = 0; i < 4; ++i)
        f(i) = src.chance(0.2) ? std::numeric_limits<T>::max() : src.value<T>(-1.0, 60.0, 0.3);
      const auto e = est.update(f, src.chance(0.8) ? 0xFFFFFFFFu : src.bits());
      POISE_EXPECT(chk, poise::is_finite(e.cop) && poise::is_finite(e.total_force) &&
                            poise::all_finite(e.foot_force) && poise::all_finite(e.foot_cop) &&
                            poise::all_finite(e.foot_cop_local));
      POISE_EXPECT(chk, !(T(0.09 * 1.00001) < abs_v(e.cop)));
      POISE_EXPECT(chk, !(e.total_force < T(0)));
      // An overflowing sum (possible only with an invalid max_force) is flagged.
      if (!poise::is_finite(T(e.accepted.sum())) || e.total_force == T(0)) POISE_EXPECT(chk, !e.loaded);
    }
  }
  // A corrupt geometry (NaN position) is rejected by validate() and flagged by update().
  Est broken(poise::make_double_support_edges(nan_v<T>(), T(0.02)));
  CHECK(broken.validate().mentions("geometry.position"));
  const auto e = broken.update(Est::Forces::Constant(T(10)));
  CHECK(has(e.status, Status::invalid_config));
  CHECK(e.cop == T(0));
  CHECK_FALSE(e.loaded);
  CHECK(chk.failures == 0);
}

// =========================================================================================
// IntegralCopLaw
// =========================================================================================

TEST_CASE_TEMPLATE("invariant: IntegralCopLaw, any input and dt: bounded torque and integral, exact status bits", T, float, double) {
  using Law = poise::IntegralCopLaw<T>;
  const std::uint64_t seed = 0x5eed0003u;
  Source src(seed);
  Checker chk;
  chk.seed = seed;
  Law law;
  int seen_nonfinite = 0, seen_bad_dt = 0, seen_saturated = 0, seen_clamped = 0, seen_invalid = 0;
  for (long step = 0; step < 15000; ++step) {
    chk.step = step;
    if (step % 250 == 0) {
      typename Law::Config c;
      c.kp = T(src.uniform(-50.0, 200.0));
      c.kd = T(src.uniform(0.0, 20.0));
      c.kf = src.chance(0.1) ? T(1e30) : T(src.uniform(0.0, 5000.0));
      c.tau_limit = src.chance(0.1) ? std::numeric_limits<T>::max() : T(src.uniform(0.1, 30.0));
      c.integral_limit = T(src.uniform(0.1, 30.0));
      c.max_dt = T(src.uniform(0.01, 0.2));
      if (src.chance(0.2)) {  // one invalid field: named, and the law outputs zero
        const int k = src.integer(0, 5);
        const char* names[] = {"law.kp", "law.kd", "law.kf", "law.tau_limit", "law.integral_limit", "law.max_dt"};
        T* fields[] = {&c.kp, &c.kd, &c.kf, &c.tau_limit, &c.integral_limit, &c.max_dt};
        *fields[k] = k == 0 ? (src.chance(0.5) ? nan_v<T>() : inf_v<T>()) : (src.chance(0.5) ? T(-1) : nan_v<T>());
        if (k >= 3 && src.chance(0.3)) *fields[k] = T(0);
        POISE_EXPECT(chk, c.validate().mentions(names[k]));
      }
      law.set_config(c);
      if (src.chance(0.5)) law.reset(src.value<T>(-50.0, 50.0, 0.3));
    }
    const auto& cfg = law.config();
    const bool config_ok = cfg.validate().ok();
    typename Law::Input in;
    in.q = src.value<T>(-1.0, 1.0, 0.05);
    in.qdot = src.value<T>(-5.0, 5.0, 0.05);
    in.q_d = src.value<T>(-0.5, 0.5, 0.03);
    in.error = src.value<T>(-0.1, 0.1, 0.05);
    in.dt = src.dt<T>(0.2);
    in.integrate = src.chance(0.8);
    in.tau_limit = src.chance(0.6) ? T(-1) : src.value<T>(0.0, 20.0, 0.2);
    if (src.chance(0.02)) law.initialize_bumpless(src.value<T>(-20.0, 20.0, 0.3), in.q, in.qdot, in.q_d);
    const T integral_before = law.integral_torque();
    const T tau_before = law.last_torque();
    const auto out = law.update(in);
    POISE_EXPECT(chk, poise::is_finite(out.tau) && poise::is_finite(out.integral_torque));
    POISE_EXPECT(chk, poise::is_finite(law.integral_torque()) && poise::is_finite(law.last_torque()));
    if (!config_ok) {  // zero torque, state untouched
      ++seen_invalid;
      POISE_EXPECT(chk, out.tau == T(0) && out.integral_torque == T(0));
      POISE_EXPECT(chk, out.status == Status::invalid_config);
      POISE_EXPECT(chk, law.integral_torque() == integral_before && law.last_torque() == tau_before);
      continue;
    }
    POISE_EXPECT(chk, out.tau == law.last_torque());
    POISE_EXPECT(chk, !(cfg.tau_limit < abs_v(out.tau)));
    POISE_EXPECT(chk, !(cfg.integral_limit < abs_v(law.integral_torque())));
    const bool in_finite = poise::is_finite(in.q) && poise::is_finite(in.qdot) &&
                           poise::is_finite(in.q_d) && poise::is_finite(in.error);
    if (!in_finite) {
      ++seen_nonfinite;
      // Rule 1: state untouched, the last torque held.
      POISE_EXPECT(chk, out.status == Status::non_finite_input);
      POISE_EXPECT(chk, out.tau == tau_before);
      POISE_EXPECT(chk, law.integral_torque() == integral_before);
      continue;
    }
    const bool dt_ok = dt_valid(in.dt, cfg.max_dt);
    POISE_EXPECT(chk, has(out.status, Status::invalid_dt) == !dt_ok);
    if (!dt_ok) ++seen_bad_dt;
    // set_config (and reset, initialize_bumpless, update) keep the state within the limits,
    // so a tick without integration leaves it exactly as it was.
    POISE_EXPECT(chk, !(cfg.integral_limit < abs_v(integral_before)));
    if (!dt_ok || !in.integrate) {  // rules 2, 3: no integration
      POISE_EXPECT(chk, law.integral_torque() == integral_before);
    }
    if (dt_ok && !in.integrate) POISE_EXPECT(chk, has(out.status, Status::integrator_frozen));
    if (has(out.status, Status::integrator_clamped)) {
      ++seen_clamped;
      POISE_EXPECT(chk, abs_v(law.integral_torque()) == cfg.integral_limit);
    }
    // Rule 6: this tick's limit, the tighter of the configured and the per-tick one.
    const bool tick_limit = !(in.tau_limit < T(0)) && in.tau_limit < cfg.tau_limit;
    const T limit = tick_limit ? in.tau_limit : cfg.tau_limit;
    POISE_EXPECT(chk, !(limit < abs_v(out.tau)));
    if (has(out.status, Status::torque_saturated)) {
      ++seen_saturated;
      POISE_EXPECT(chk, abs_v(out.tau) == limit);
    }
  }
  CHECK(chk.failures == 0);
  CHECK(seen_nonfinite > 500);
  CHECK(seen_bad_dt > 500);
  CHECK(seen_saturated > 500);
  CHECK(seen_clamped > 100);
  CHECK(seen_invalid > 500);
}

// =========================================================================================
// TorqueAllocator
// =========================================================================================

namespace {

/// Random postures: closed-chain postures, perturbed ones, singular ones (hips at 0 / pi),
/// far out of range, huge, and with special values.
template <typename T>
Vec4<T> random_posture(Source& src, const poise::ClosedChain<T>& chain, int& kind) {
  kind = src.integer(0, 6);
  Vec4<T> th = chain.inverse(T(src.uniform(-0.5, 0.5))).theta;
  switch (kind) {
    case 0: break;
    case 1:
      for (int i = 0; i < 4; ++i) th(i) += T(src.uniform(-0.3, 0.3));
      break;
    case 2: {  // J_1 + J_3 -> 0
      const double a = src.chance(0.5) ? 0.0 : 3.14159265358979323846;
      const double e = src.chance(0.5) ? 0.0 : src.uniform(-1e-7, 1e-7);
      th << T(src.uniform(-0.3, 0.3)), T(a + e), T(src.chance(0.5) ? -e : 3.14159265358979323846 - a - e),
          T(src.uniform(-0.3, 0.3));
      break;
    }
    case 3:
      for (int i = 0; i < 4; ++i) th(i) = T(src.uniform(-100.0, 100.0));
      break;
    case 4:
      for (int i = 0; i < 4; ++i) th(i) = src.chance(0.5) ? T(1e30) : std::numeric_limits<T>::max();
      if (src.chance(0.5)) th(2) = std::numeric_limits<T>::lowest();
      break;
    default: th(src.integer(0, 3)) = src.special<T>(); break;
  }
  return th;
}

template <typename T, typename Inverse, typename NullSpace>
void run_allocator(std::uint64_t seed, long steps, const Inverse& inverse, const NullSpace& null_space) {
  using Alloc = poise::TorqueAllocator<T, Inverse, NullSpace>;
  Source src(seed);
  Checker chk;
  chk.seed = seed;
  typename Alloc::Config cfg;
  Alloc alloc(cfg, inverse, null_space);
  REQUIRE(alloc.validate().ok());
  const poise::ClosedChain<T> chain(cfg.model);
  int seen_singular = 0, seen_saturated = 0, seen_nonfinite = 0, seen_exact = 0;
  for (long step = 0; step < steps; ++step) {
    chk.step = step;
    if (step % 300 == 0) {
      typename Alloc::Config c;
      for (int i = 0; i < 4; ++i) c.torque_limit(i) = T(src.uniform(0.5, 20.0));
      if (src.chance(0.2)) c.torque_limit(src.integer(0, 3)) = std::numeric_limits<T>::max();
      alloc.set_config(c);
    }
    const auto& limit = alloc.config().torque_limit;
    int kind = 0;
    typename Alloc::Input in;
    in.theta = random_posture(src, chain, kind);
    in.tau_phi = src.chance(0.1) ? (src.chance(0.5) ? src.special<T>() : T(src.uniform(-1e6, 1e6))) : T(src.uniform(-20.0, 20.0));
    for (int k = 0; k < 2; ++k) {
      const int c = src.integer(0, 9);
      in.foot_load(k) = c < 6 ? T(src.uniform(0.0, 60.0)) : c == 6 ? T(0) : c == 7 ? T(-src.uniform(0.0, 30.0)) : src.special<T>();
    }
    const auto out = alloc.update(in);
    POISE_EXPECT(chk, poise::all_finite(out.tau) && poise::all_finite(out.jacobian) &&
                          poise::all_finite(out.generalized_inverse) && poise::all_finite(out.null_space_vector) &&
                          poise::all_finite(out.foot_cop_local) && poise::all_finite(out.foot_cop_inward) &&
                          poise::all_finite(out.sideways_force) && poise::is_finite(out.tau_phi_achieved));
    for (int i = 0; i < 4; ++i) POISE_EXPECT(chk, !(limit(i) < abs_v(out.tau(i))));
    const bool in_finite = poise::all_finite(in.theta) && poise::is_finite(in.tau_phi) && poise::all_finite(in.foot_load);
    if (!in_finite) {
      ++seen_nonfinite;
      POISE_EXPECT(chk, out.status == Status::non_finite_input);
      POISE_EXPECT(chk, out.tau.isZero(0));
      continue;
    }
    POISE_EXPECT(chk, has(out.status, Status::negative_force) == (in.foot_load(0) < T(0) || in.foot_load(1) < T(0)));
    POISE_EXPECT(chk, has(out.status, Status::out_of_range) ==
                          (has(poise::ClosedChain<T>::range_status(in.theta), Status::out_of_range) ||
                           has(alloc.force_model().map(in.theta, in.foot_load.cwiseMax(T(0))).status, Status::out_of_range)));
    const auto jac = chain.jacobian(in.theta);
    POISE_EXPECT(chk, has(out.status, Status::singular) || !has(jac.status, Status::singular));
    if (has(jac.status, Status::singular)) ++seen_singular;
    bool at_limit = false;
    for (int i = 0; i < 4; ++i) at_limit = at_limit || abs_v(out.tau(i)) == limit(i);
    if (has(out.status, Status::torque_saturated)) {
      ++seen_saturated;
      POISE_EXPECT(chk, at_limit);
    } else if (!has(out.status, Status::singular) && !has(out.status, Status::non_finite_input)) {
      // Eq. (37): the torques produce tau_phi (virtual work) when nothing was limited.
      double scale = std::fabs(double(in.tau_phi));
      for (int i = 0; i < 4; ++i) scale += std::fabs(double(out.jacobian(i) * out.tau(i)));
      const double tol = (sizeof(T) == sizeof(float) ? 1e-4 : 1e-9) * (1.0 + scale);
      POISE_EXPECT(chk, std::fabs(double(out.tau_phi_achieved) - double(in.tau_phi)) <= tol);
      ++seen_exact;
    }
  }
  CHECK(chk.failures == 0);
  CHECK(seen_singular > 50);
  CHECK(seen_saturated > 50);
  CHECK(seen_nonfinite > 50);
  CHECK(seen_exact > 50);
}

}  // namespace

TEST_CASE_TEMPLATE("invariant: TorqueAllocator (load-aware split, zero null space, weighted inverse): finite, within limits", T, float, double) {
  run_allocator<T>(0x5eed0004u, 1500, poise::MinimumNormInverse(), poise::LoadAwareSplit<T>());
  run_allocator<T>(0x5eed0005u, 1500, poise::MinimumNormInverse(), poise::ZeroNullSpace());
  Vec4<T> w;
  w << T(1), T(3), T(3), T(1);
  run_allocator<T>(0x5eed0006u, 1000, poise::WeightedInverse<T>(w), poise::LoadAwareSplit<T>());
}

TEST_CASE_TEMPLATE("invariant: TorqueAllocator, invalid configurations and policies: named, zero torque", T, float, double) {
  using Alloc = poise::TorqueAllocator<T, poise::WeightedInverse<T>, poise::LoadAwareSplit<T>>;
  struct Case {
    const char* field;
    int which;
  };
  const Case cases[] = {{"allocator.torque_limit", 0}, {"allocator.gravity", 1}, {"allocator.min_foot_load", 2},
                        {"model.leg_length", 3},       {"model.half_hip_width", 4}, {"inverse.weights", 5},
                        {"split.hip_weight", 6},       {"split.ankle_limit_fraction", 7}, {"split.load_epsilon", 8},
                        {"model.half_stance", 9}};
  for (const Case& cs : cases) {
    typename Alloc::Config c;
    poise::WeightedInverse<T> inv;
    poise::LoadAwareSplit<T> split;
    switch (cs.which) {
      case 0: c.torque_limit(2) = T(0); break;
      case 1: c.gravity = T(-9.81); break;
      case 2: c.min_foot_load = nan_v<T>(); break;
      case 3: c.model.leg_length = T(0); break;
      case 4: c.model.half_hip_width = std::numeric_limits<T>::denorm_min(); break;
      case 5: inv.weights(1) = T(-1); break;
      case 6: split.hip_weight = T(0); break;
      case 7: split.ankle_limit_fraction = T(1.5); break;
      case 8: split.load_epsilon = nan_v<T>(); break;
      default: c.model.half_stance = T(1e30); break;
    }
    const Alloc alloc(c, inv, split);
    CHECK_MESSAGE(alloc.validate().mentions(cs.field), cs.field);
    typename Alloc::Input in;
    in.theta = poise::ClosedChain<T>().inverse(T(0.1)).theta;
    in.tau_phi = T(3);
    in.foot_load << T(20), T(30);
    const auto out = alloc.update(in);
    CHECK(out.status == Status::invalid_config);
    CHECK(out.tau.isZero(0));
  }
}

// =========================================================================================
// ClosedChain and the single-support kinematics
// =========================================================================================

TEST_CASE_TEMPLATE("invariant: ClosedChain jacobian and inverse, any posture: finite, bounded, flagged", T, float, double) {
  const std::uint64_t seed = 0x5eed0007u;
  Source src(seed);
  Checker chk;
  chk.seed = seed;
  const poise::ClosedChain<T> chain;
  const poise::SingleSupportKinematics<T> kin;
  const T threshold = chain.singular_threshold();
  int seen_singular = 0, seen_no_solution = 0, seen_ok = 0;
  for (long step = 0; step < 12000; ++step) {
    chk.step = step;
    int kind = 0;
    const Vec4<T> th = random_posture(src, chain, kind);
    const auto jac = chain.jacobian(th);
    POISE_EXPECT(chk, poise::all_finite(jac.j) && poise::is_finite(jac.j1) && poise::is_finite(jac.j2) && poise::is_finite(jac.j3));
    if (!poise::all_finite(th)) {
      POISE_EXPECT(chk, jac.status == Status::non_finite_input && jac.j.isZero(0));
    } else {
      const bool singular = !(abs_v(T(jac.j1 + jac.j3)) > threshold);
      POISE_EXPECT(chk, has(jac.status, Status::singular) == singular);
      if (singular) ++seen_singular;
      // Bounded by 2 (|J1| + |J2| + |J3|) / threshold; outside the band J_RA - J_LA = 2 (eq. 33).
      const T bound = T(2) * (abs_v(jac.j1) + abs_v(jac.j2) + abs_v(jac.j3)) / threshold;
      for (int i = 0; i < 4; ++i) POISE_EXPECT(chk, !(bound * T(1.0001) < abs_v(jac.j(i))));
      if (!singular) POISE_EXPECT(chk, std::fabs(double(jac.j(0) - jac.j(3)) - 2.0) < (sizeof(T) == 4 ? 1e-3 : 1e-9));
      POISE_EXPECT(chk, poise::is_finite(poise::ClosedChain<T>::phi(th)));
    }
    // Single-support kinematics on the angles the controller lets through.
    if (poise::all_finite(th) && th.cwiseAbs().maxCoeff() < T(100)) {
      const auto q = poise::to_support(th, src.chance(0.5));
      const auto pose = kin.pose(q);
      POISE_EXPECT(chk, poise::all_finite(pose.swing_ankle) && poise::all_finite(pose.com) && poise::is_finite(pose.swing_sole_tilt));
      Vec2<T> target;
      target << T(src.uniform(-1.0, 1.0)), T(src.uniform(-1.0, 1.0));
      T hs = T(0), hw = T(0);
      kin.swing_ik(q.support_ankle, target, hs, hw);
      POISE_EXPECT(chk, poise::is_finite(hs) && poise::is_finite(hw));
      T gs = T(0), gw = T(0);
      kin.gravity_torques(q, T(9.81), gs, gw);
      POISE_EXPECT(chk, poise::is_finite(gs) && poise::is_finite(gw));
    }
    // Inverse map of any sway angle.
    const T phi = src.value<T>(-2.0, 2.0, 0.1);
    const auto post = chain.inverse(phi);
    POISE_EXPECT(chk, poise::all_finite(post.theta));
    if (!poise::is_finite(phi)) POISE_EXPECT(chk, has(post.status, Status::non_finite_input) && has(post.status, Status::no_solution));
    if (has(post.status, Status::no_solution)) {
      ++seen_no_solution;
      POISE_EXPECT(chk, post.theta.isZero(0));
    }
    if (post.status == Status::ok) {
      ++seen_ok;
      const double tol = sizeof(T) == 4 ? 1e-4 : 1e-10;
      POISE_EXPECT(chk, std::fabs(double(poise::ClosedChain<T>::closure_residual(post.theta))) < tol);
      POISE_EXPECT(chk, std::fabs(double(poise::ClosedChain<T>::phi(post.theta) - phi)) < tol);
      POISE_EXPECT(chk, chain.position_residual(post.theta).cwiseAbs().maxCoeff() < T(tol));
    }
  }
  CHECK(chk.failures == 0);
  CHECK(seen_singular > 200);
  CHECK(seen_no_solution > 200);
  CHECK(seen_ok > 2000);
}

TEST_CASE_TEMPLATE("invariant: ClosedChain, invalid parameters: named by validate(), zero Jacobian and posture", T, float, double) {
  struct Case {
    const char* field;
    int which;
    T value;
  };
  const Case cases[] = {{"model.leg_length", 0, T(0)},        {"model.leg_length", 0, nan_v<T>()},
                        {"model.leg_length", 0, T(1e30)},     {"model.half_hip_width", 1, std::numeric_limits<T>::denorm_min()},
                        {"model.half_hip_width", 1, T(-0.07)}, {"model.half_stance", 2, inf_v<T>()},
                        {"model.half_foot_width", 3, T(0)},   {"model.body_mass", 4, T(-2.5)},
                        {"model.leg_mass", 5, T(1e30)},       {"model.leg_com", 6, T(0.5)},
                        {"model.foot_mass", 7, nan_v<T>()}};
  for (const Case& cs : cases) {
    poise::ClosedChainParams<T> p;
    T* fields[] = {&p.leg_length, &p.half_hip_width, &p.half_stance, &p.half_foot_width,
                   &p.body_mass,  &p.leg_mass,       &p.leg_com,     &p.foot_mass};
    *fields[cs.which] = cs.value;
    CHECK_MESSAGE(p.validate().mentions(cs.field), cs.field);
    const poise::ClosedChain<T> chain(p);
    CHECK_FALSE(chain.valid());
    const auto jac = chain.jacobian(poise::ClosedChain<T>().inverse(T(0.1)).theta);
    CHECK(jac.status == Status::invalid_config);
    CHECK(jac.j.isZero(0));
    const auto post = chain.inverse(T(0.1));
    CHECK(has(post.status, Status::invalid_config));
    CHECK(has(post.status, Status::no_solution));
    CHECK(post.theta.isZero(0));
  }
  CHECK(poise::ClosedChain<T>().valid());
}

// =========================================================================================
// PhaseMachine
// =========================================================================================

TEST_CASE_TEMPLATE("invariant: PhaseMachine, any guard input and dt: finite time, consistent transitions", T, float, double) {
  using Machine = poise::PhaseMachine<T>;
  const std::uint64_t seed = 0x5eed0008u;
  Source src(seed);
  Checker chk;
  chk.seed = seed;
  typename Machine::Config c;
  c.start_time = T(0.02);
  c.hold_time = T(0.01);
  c.single_support_timeout = T(0.3);
  c.shift.debounce_ticks = 3;
  c.shift.min_dwell = T(0.005);
  c.touchdown.ticks = 2;
  c.touchdown.min_time = T(0.01);
  c.safety.invalid_ticks = 5;
  c.safety.airborne_ticks = 5;
  REQUIRE(c.validate().ok());
  Machine machine(c);
  bool seen[7] = {false, false, false, false, false, false, false};
  int invalid_run = 0, airborne_run = 0;
  long safe_ticks = 0;
  // Bursts of invalid input or of zero total load, a few ticks longer than the guard's
  // invalid_ticks / airborne_ticks: the random mix alone almost never holds either for 5
  // ticks in a row (invalid input has p = 0.1 per tick).
  int burst_left = 0, burst_kind = 0, bursts = 0, burst_latches = 0;
  for (long step = 0; step < 30000; ++step) {
    chk.step = step;
    const Phase before = machine.phase();
    seen[static_cast<int>(before)] = true;
    if (before == Phase::safe && ++safe_ticks > 20) {  // keep exercising: restart
      machine.reset();
      POISE_EXPECT(chk, machine.phase() == Phase::balance && machine.time_in_phase() == T(0));
      invalid_run = airborne_run = 0;
      safe_ticks = 0;
      burst_left = 0;
      continue;
    }
    poise::GuardInput<T> gi;
    // Phase-aware plausible input (CoP toward the support, the swing foot landing) mixed
    // with special values.
    const T side = poise::side_sign<T>(machine.support());
    gi.cop = src.chance(0.05) ? src.special<T>() : T(side * T(src.uniform(0.0, 0.09)) * T(src.chance(0.8) ? 1 : -1));
    gi.cop_valid = src.chance(0.9);
    gi.swing_load = src.chance(0.05) ? src.special<T>() : T(src.chance(0.4) ? src.uniform(2.0, 30.0) : src.uniform(0.0, 1.0));
    gi.total_load = src.chance(0.03) ? T(0) : src.chance(0.02) ? src.special<T>() : T(src.uniform(20.0, 60.0));
    gi.input_valid = !src.chance(0.1);
    gi.phi = src.chance(0.002) ? T(2) : src.value<T>(-0.3, 0.3, 0.02);
    gi.time_in_phase = src.special<T>();  // overwritten by the machine
    if (burst_left == 0 && before != Phase::safe && src.chance(0.004)) {
      burst_kind = src.integer(0, 1);
      const int needed = burst_kind == 0 ? c.safety.invalid_ticks : c.safety.airborne_ticks;
      burst_left = src.integer(needed, needed + 3);
      ++bursts;
    }
    const bool in_burst = burst_left > 0;
    if (in_burst) {
      --burst_left;
      if (burst_kind == 0) {
        gi.input_valid = false;
      } else {
        gi.input_valid = true;
        gi.total_load = T(0);
      }
    }
    const T dt = src.dt<T>(0.1);
    const poise::Duration t_before = machine.phase_time();
    const poise::Transition tr = machine.update(gi, dt);
    const T t = machine.time_in_phase();
    const Phase ph = machine.phase();
    POISE_EXPECT(chk, poise::is_finite(t) && !(t < T(0)));
    POISE_EXPECT(chk, static_cast<int>(ph) >= 0 && static_cast<int>(ph) <= 6);
    POISE_EXPECT(chk, machine.steps_completed() >= 0);
    const bool dt_ok = poise::is_finite(dt) && dt > T(0);
    if (tr == poise::Transition::none) {
      POISE_EXPECT(chk, ph == before);
      // Exact time: the integer phase time advances by dt rounded to the nanosecond
      // (saturating), and not at all for a bad dt.
      const poise::Duration expected = dt_ok ? t_before + poise::Duration::from_seconds(dt) : t_before;
      POISE_EXPECT(chk, machine.phase_time() == expected);
      POISE_EXPECT(chk, t == expected.template seconds<T>());
    } else {
      POISE_EXPECT(chk, t == T(0));
      POISE_EXPECT(chk, before != Phase::safe);
    }
    if (before == Phase::safe) POISE_EXPECT(chk, ph == Phase::safe && tr == poise::Transition::none);
    // The safety guard: invalid_ticks consecutive invalid inputs, or airborne_ticks airborne.
    invalid_run = gi.input_valid ? 0 : invalid_run + 1;
    airborne_run = gi.input_valid && gi.total_load < c.safety.min_total_load ? airborne_run + 1 : 0;
    const bool guard_due = invalid_run >= c.safety.invalid_ticks || airborne_run >= c.safety.airborne_ticks;
    if (guard_due) POISE_EXPECT(chk, ph == Phase::safe);
    if (ph == Phase::safe && before != Phase::safe)
      POISE_EXPECT(chk, tr == poise::Transition::safety || tr == poise::Transition::timeout);
    if (in_burst && guard_due && before != Phase::safe && tr == poise::Transition::safety) ++burst_latches;
  }
  CHECK(chk.failures == 0);
  // Not vacuous: the guard's run counters latched the safe state from the bursts (most bursts;
  // a few end early on another safe entry: a fall, a timeout).
  MESSAGE("bursts " << bursts << ", latched by the safety guard " << burst_latches);
  CHECK(bursts > 50);
  CHECK(burst_latches > 40);
  CHECK(burst_latches * 10 > bursts * 8);
  for (int p = 0; p < 7; ++p) CHECK_MESSAGE(seen[p], poise::phase_name(static_cast<Phase>(p)));
}

TEST_CASE_TEMPLATE("invariant: PhaseMachine, invalid configurations are named", T, float, double) {
  using Config = typename poise::PhaseMachine<T>::Config;
  Config c;
  c.start_time = nan_v<T>();
  c.hold_time = T(-1);
  c.single_support_timeout = T(0);
  c.shift.threshold = inf_v<T>();
  c.shift.debounce_ticks = 0;
  c.touchdown.force_threshold = T(-1);
  c.touchdown.ticks = -3;
  c.safety.phi_limit = T(0);
  c.safety.invalid_ticks = 0;
  const auto r = c.validate();
  const char* names[] = {"phase.start_time", "phase.hold_time", "phase.single_support_timeout",
                         "shift_guard.threshold", "shift_guard.debounce_ticks",
                         "touchdown_guard.force_threshold", "touchdown_guard.ticks",
                         "safety_guard.phi_limit", "safety_guard.invalid_ticks"};
  for (const char* n : names) CHECK_MESSAGE(r.mentions(n), n);
  CHECK_FALSE(r.mentions("safety_guard.airborne_ticks"));
}

// =========================================================================================
// LateralSteppingController
// =========================================================================================

namespace {

/// One faulty tick: which fault, applied to a plausible measurement.
template <typename T>
void inject(Source& src, int fault, typename poise::LateralSteppingController<T>::Measurement& m,
            const typename poise::LateralSteppingController<T>::Measurement& stuck) {
  switch (fault) {
    case 0: m.theta(src.integer(0, 3)) = src.special<T>(); break;        // special joint angle
    case 1: m.theta_dot(src.integer(0, 3)) = src.special<T>(); break;    // special rate
    case 2: m.theta(src.integer(0, 3)) = T(src.chance(0.5) ? 10.0 : -1e6); break;  // far out of range
    case 3: m.forces(src.integer(0, 3)) = src.special<T>(); break;       // special force
    case 4: m.forces(src.integer(0, 3)) = T(-src.uniform(0.0, 30.0)); break;  // negative force
    case 5: m.forces.setZero(); break;                                    // airborne
    case 6: m = stuck; break;                                             // stuck readings
    case 7: m.dt = src.dt<T>(1.0); break;                                 // bad dt
    case 8: m.valid_mask = src.bits(); break;                             // masked points
    case 9: m.stale = true; break;                                        // stale frame
    case 10:                                                              // huge rates
      for (int i = 0; i < 4; ++i) m.theta_dot(i) = src.chance(0.5) ? std::numeric_limits<T>::max() : T(-1e30);
      break;
    default:                                                              // denormals everywhere
      m.forces.setConstant(std::numeric_limits<T>::denorm_min());
      m.theta_dot.setConstant(-std::numeric_limits<T>::denorm_min());
      break;
  }
}

/// Drive a controller with the scripted plant, injecting fault episodes; check the
/// invariant after every update (the same checks as the fuzzer, plus visited phases).
template <typename T>
void run_controller(const poise::LateralSteppingConfig<T>& config, std::uint64_t seed, long ticks,
                    double dt, bool expect_stepping) {
  using Ctl = poise::LateralSteppingController<T>;
  Source src(seed);
  Checker chk;
  chk.seed = seed;
  Ctl ctl(config);
  REQUIRE(ctl.valid());
  // The swing foot lands 0.6 s after lift-off: after the in-swing re-zeroing window (0.25-0.4
  // s, which takes a constant reading of a foot in the air for its offset, so a scripted
  // contact inside it vanished and that variant stepped only when a fault happened to reset
  // it) and after the touchdown guard's min_time (0.5 s).
  poise_examples::ScriptedPlant<T> plant(config, 0.6);
  typename Ctl::Command cmd{}, prev{};
  bool have_prev = false;
  bool seen[7] = {false, false, false, false, false, false, false};
  int fault = -1, fault_left = 0, safe_ticks = 0, faults = 0;
  typename Ctl::Measurement stuck;
  for (long k = 0; k < ticks; ++k) {
    chk.step = k;
    auto m = plant.measure(prev, dt);
    if (fault_left == 0 && src.chance(0.02)) {
      fault = src.integer(0, 11);
      fault_left = src.chance(0.25) ? src.integer(50, 90) : src.integer(1, 25);
      stuck = m;
      ++faults;
    }
    if (fault_left > 0) {
      inject<T>(src, fault, m, stuck);
      --fault_left;
    }
    cmd = ctl.update(m);
    poise_fuzz::check_controller(chk, ctl, m, cmd, prev, have_prev);
    seen[static_cast<int>(cmd.phase)] = true;
    prev = cmd;
    have_prev = true;
    if (cmd.phase == Phase::safe && ++safe_ticks > 30) {  // keep exercising: restart
      ctl.reset();
      POISE_EXPECT(chk, ctl.internal_state_finite());
      POISE_EXPECT(chk, ctl.phase_machine().phase() == Phase::balance);
      have_prev = false;
      prev = typename Ctl::Command{};
      safe_ticks = 0;
    }
  }
  CHECK(chk.failures == 0);
  CHECK(faults > ticks / 200);
  if (expect_stepping) {
    CHECK(seen[static_cast<int>(Phase::single_left)]);
    CHECK(seen[static_cast<int>(Phase::single_right)]);
    CHECK(seen[static_cast<int>(Phase::touchdown_hold)]);
    CHECK(seen[static_cast<int>(Phase::safe)]);
  }
}

}  // namespace

TEST_CASE_TEMPLATE("invariant: controller, plausible stepping with fault episodes (default, paper, experiment variants)", T, float, double) {
  using Config = poise::LateralSteppingConfig<T>;
  run_controller<T>(Config(), 0x5eed0009u, 3000, 0.02, true);
  run_controller<T>(Config::paper(), 0x5eed000au, 2500, 0.03, true);
  Config e;
  e.single_support.mode = poise::SingleSupportMode::experiment;
  e.single_support.swing.mode = poise::SwingMode::joint_space;
  e.double_support.feedforward = false;
  e.limits.blend_time = T(0);
  run_controller<T>(e, 0x5eed000bu, 2500, 0.02, true);
  run_controller<T>(poise_fuzz::base_config<T>(3), 0x5eed000cu, 2500, 0.01, true);
}

TEST_CASE_TEMPLATE("invariant: controller, random valid configurations (gains, limits, times scaled)", T, float, double) {
  using Config = poise::LateralSteppingConfig<T>;
  Source src(0x5eed000du);
  int valid_runs = 0;
  for (int trial = 0; trial < 12; ++trial) {
    Config c = poise_fuzz::base_config<T>(static_cast<unsigned>(trial % 4));
    const auto scale = [&](T& v) { v = T(double(v) * std::pow(10.0, src.uniform(-2.0, 2.0))); };
    scale(c.double_support.law.kp);
    scale(c.double_support.law.kd);
    scale(c.double_support.law.kf);
    scale(c.single_support.law.kp);
    scale(c.single_support.law.kf);
    scale(c.single_support.swing.hip_kp);
    scale(c.single_support.swing.hip_kd);
    scale(c.limits.safe_kp);
    scale(c.limits.safe_kd);
    for (int i = 0; i < 4; ++i) c.limits.torque(i) = src.chance(0.2) ? T(1e30) : T(src.uniform(0.5, 20.0));
    c.limits.blend_time = src.chance(0.3) ? T(0) : T(src.uniform(0.0, 0.5));
    c.double_support.feedforward = src.chance(0.5);
    c.robot.chain.body_mass = T(src.uniform(0.5, 10.0));
    c.robot.chain.leg_mass = T(src.uniform(0.0, 3.0));
    c.single_support.swing.hip_gravity_compensation = src.chance(0.5);
    if (!c.validate().ok()) continue;
    poise::LateralSteppingController<T> probe(c);
    if (!probe.valid()) continue;  // e.g. no static map for this model
    ++valid_runs;
    run_controller<T>(c, 0x5eed0100u + static_cast<std::uint64_t>(trial), 600, 0.02, false);
  }
  CHECK(valid_runs >= 8);
}

TEST_CASE_TEMPLATE("invariant: controller, invalid configurations: named, zero torque, invalid_config, safe", T, float, double) {
  using Config = poise::LateralSteppingConfig<T>;
  using Ctl = poise::LateralSteppingController<T>;
  // Every scalar field of the fuzzer's field table set to NaN, +Inf and -Inf is named.
  for (int index = 0; index < 82; ++index) {
    for (unsigned special = 0; special < 3; ++special) {
      Config c;
      const char* name = "";
      T* field = poise_fuzz::scalar_field(c, index, name);
      REQUIRE(field != nullptr);
      *field = poise_fuzz::special_value<T>(special);
      CHECK_MESSAGE(c.validate().mentions(name), name, " = ", double(*field));
    }
  }
  // Negative gains, zero lengths and times, NaN parameters, integer fields: named, and the
  // controller is safe with zero torque whatever it is fed.
  struct Bad {
    const char* field;
    int which;
  };
  const Bad bad[] = {{"law.kd", 0},          {"model.leg_length", 1}, {"limits.torque", 2},     {"double_support.shift_time", 3},
                     {"sensing.max_dt", 4},          {"robot.gravity", 5},          {"cop.min_force", 6},    {"split.hip_weight", 7},
                     {"limits.safe_kp", 8},         {"limits.blend_time", 9},       {"touchdown_guard.ticks", 10},
                     {"phase.start_time", 11}, {"sensing.max_joint_angle", 12}, {"single_support.swing.lift", 13},          {"law.tau_limit", 14},
                     {"double_support.landing.cop_fraction", 15}, {"single_support.support_cop_target", 16}, {"model.half_stance", 17},
                     {"shift_guard.debounce_ticks", 18}, {"single_support.swing.hip_kd", 19}};
  Source src(0x5eed000eu);
  Checker chk;
  chk.seed = 0x5eed000eu;
  for (const Bad& b : bad) {
    Config c;
    switch (b.which) {
      case 0: c.double_support.law.kd = T(-5); break;
      case 1: c.robot.chain.leg_length = T(0); break;
      case 2: c.limits.torque(1) = T(-2); break;
      case 3: c.double_support.shift_time = T(0); break;
      case 4: c.sensing.max_dt = T(-1); break;
      case 5: c.robot.gravity = nan_v<T>(); break;
      case 6: c.sensing.cop.min_force = T(-1); break;
      case 7: c.double_support.split.hip_weight = T(0); break;
      case 8: c.limits.safe_kp = T(-30); break;
      case 9: c.limits.blend_time = nan_v<T>(); break;
      case 10: c.phases.touchdown.ticks = 0; break;
      case 11: c.phases.start_time = inf_v<T>(); break;
      case 12: c.sensing.max_joint_angle = T(0); break;
      case 13: c.single_support.swing.lift.rise_time = T(0); break;
      case 14: c.single_support.law.tau_limit = T(0); break;
      case 15: c.double_support.landing.cop_fraction = T(2); break;
      case 16: c.single_support.support_cop_target = T(1); break;
      case 17: c.robot.chain.half_stance = nan_v<T>(); break;
      case 18: c.phases.shift.debounce_ticks = -1; break;
      default: c.single_support.swing.hip_kd = T(-1); break;
    }
    CHECK_MESSAGE(c.validate().mentions(b.field), b.field);
    Ctl ctl(c);
    CHECK_FALSE(ctl.valid());
    CHECK_MESSAGE(ctl.validation().mentions(b.field), b.field);
    typename Ctl::Command prev{};
    for (int k = 0; k < 40; ++k) {
      chk.step = k;
      typename Ctl::Measurement m;
      m.theta = poise::ClosedChain<T>().inverse(src.value<T>(-0.2, 0.2, 0.2)).theta;
      for (int i = 0; i < 4; ++i) m.forces(i) = src.value<T>(0.0, 30.0, 0.2);
      m.dt = src.dt<T>(0.3);
      const auto cmd = ctl.update(m);
      poise_fuzz::check_controller(chk, ctl, m, cmd, prev, k > 0);
      POISE_EXPECT(chk, cmd.tau.isZero(0));
      prev = cmd;
    }
  }
  CHECK(chk.failures == 0);
}

TEST_CASE_TEMPLATE("invariant: the fuzzer's decoder and checks on seeded random bytes", T, float, double) {
  // Random inputs through the same path as tests/fuzz (no libFuzzer): every header bit
  // pattern, perturbed configurations, the special-value frames.
  const std::uint64_t seed = sizeof(T) == sizeof(float) ? 0x5eed0010u : 0x5eed0011u;
  std::mt19937_64 rng(seed);
  Checker chk;
  chk.seed = seed;
  poise_fuzz::PrototypeCache<T> cache;
  std::vector<std::uint8_t> data;
  for (long input = 0; input < 250; ++input) {
    chk.step = input;
    data.assign(static_cast<std::size_t>(2 + rng() % 96), 0);
    for (auto& b : data) b = static_cast<std::uint8_t>(rng());
    data[0] = static_cast<std::uint8_t>((data[0] & 0xFEu) | (sizeof(T) == sizeof(float) ? 1u : 0u));
    if (input % 3 == 0) data[1] = static_cast<std::uint8_t>(data[1] & 0xFCu);  // no perturbation: warm starts
    poise_fuzz::run_input<T>(data.data(), data.size(), chk, &cache);
  }
  CHECK(chk.failures == 0);
}

// =========================================================================================
// Regressions of the bugs the fuzzer found
// =========================================================================================

TEST_CASE_TEMPLATE("regression: huge finite joint rates at the switch to single support: finite tau_phi and blend state", T, float, double) {
  // Bug: the phase torque was limited only after the bumpless blend. Huge finite rates times
  // the hip gains gave an infinite torque, and on a switching tick it went into the blend
  // offset (internal_state_finite() false for the rest of the run) and into tau_phi.
  using Ctl = poise::LateralSteppingController<T>;
  auto c = poise_fuzz::base_config<T>(3);  // fast stepping: debounce 1, no dwell
  c.single_support.swing.hip_kd = T(50);
  c.sensing.force_filter_hz = T(0);  // the CoP crosses the threshold on the tick it is given
  Ctl ctl(c);
  REQUIRE(ctl.valid());
  typename Ctl::Measurement m;
  const auto standing = [&](double cop) {
    typename Ctl::Measurement s;
    s.dt = T(0.02);
    s.theta = poise::ClosedChain<T>().inverse(T(0)).theta;
    const double w = 49.05, x_f = 0.07;
    const double fl = w * std::fmax(0.0, std::fmin(1.0, (cop + x_f) / (2 * x_f)));
    s.forces << T((w - fl) / 2), T((w - fl) / 2), T(fl / 2), T(fl / 2);
    return s;
  };
  typename Ctl::Command cmd;
  for (int k = 0; k < 10 && cmd.phase != Phase::shift_to_left; ++k) cmd = ctl.update(standing(0.0));
  REQUIRE(cmd.phase == Phase::shift_to_left);
  m = standing(0.085);  // past the switch threshold toward the left (support) foot
  m.theta_dot << T(0), std::numeric_limits<T>::max(), std::numeric_limits<T>::lowest(), T(0);
  cmd = ctl.update(m);
  REQUIRE(cmd.phase == Phase::single_left);
  CHECK(cmd.transition == poise::Transition::cop_threshold);
  CHECK(poise::all_finite(cmd.tau));
  CHECK(poise::is_finite(cmd.tau_phi));
  CHECK(ctl.internal_state_finite());
  for (int i = 0; i < 4; ++i) CHECK(!(c.limits.torque(i) < abs_v(cmd.tau(i))));
  // And the blend that follows stays finite and within the limits.
  for (int k = 0; k < 5; ++k) {
    cmd = ctl.update(standing(0.085));
    CHECK(poise::all_finite(cmd.tau));
    CHECK(ctl.internal_state_finite());
    for (int i = 0; i < 4; ++i) CHECK(!(c.limits.torque(i) < abs_v(cmd.tau(i))));
  }
}

TEST_CASE_TEMPLATE("regression: the safe state entered on bad input holds the posture, not theta = 0", T, float, double) {
  // Bug: persistent bad input latches the safe state on a bad tick, which returns before the
  // entry actions; the safe hold's posture was never captured, and with good input again the
  // joint hold pulled every joint toward 0 rad (hips at the torque limit, folding the body).
  using Ctl = poise::LateralSteppingController<T>;
  typename Ctl::Config c;
  c.limits.safe_hold = poise::SafeHold::joint;  // the joint hold (the balance hold: test_safe_state.cpp)
  for (int variant = 0; variant < 2; ++variant) {
    Ctl ctl(c);
    poise_examples::ScriptedPlant<T> plant(c);
    typename Ctl::Command cmd;
    const int good_ticks = variant == 0 ? 2000 : 0;  // 0: bad input from the very first tick
    for (int k = 0; k < good_ticks; ++k) cmd = ctl.update(plant.measure(cmd));
    for (int k = 0; k < 60; ++k) {
      auto m = plant.measure(cmd);
      m.theta(1) = nan_v<T>();
      cmd = ctl.update(m);
    }
    REQUIRE(cmd.phase == Phase::safe);
    const auto held = cmd.tau;
    cmd = ctl.update(plant.measure(cmd));
    CHECK(cmd.phase == Phase::safe);
    CHECK((cmd.tau - held).cwiseAbs().maxCoeff() == T(0));  // bumpless from the held torque
    for (int k = 0; k < 400; ++k) cmd = ctl.update(plant.measure(cmd));  // the blend is over
    // The plant stands still at its posture: the hold needs (almost) no torque.
    CHECK(cmd.tau.cwiseAbs().maxCoeff() < T(0.05));
    CHECK(ctl.internal_state_finite());
  }
}

TEST_CASE_TEMPLATE("regression: a phase entered on the very first or on a bad tick gets its CoP ramp", T, float, double) {
  // Bug: with start_time <= dt the machine left the balance on the very first tick, whose
  // entry action only set up the balance; the shift never got its ramp, the CoP reference
  // stayed at the midpoint and the robot never stepped. Likewise a touchdown hold elapsing
  // during bad input entered the next shift without its ramp.
  using Ctl = poise::LateralSteppingController<T>;
  {
    typename Ctl::Config c;
    c.phases.start_time = T(0);
    Ctl ctl(c);
    poise_examples::ScriptedPlant<T> plant(c);
    typename Ctl::Command cmd = ctl.update(plant.measure(typename Ctl::Command{}, 0.01));
    CHECK(cmd.phase == Phase::shift_to_left);
    bool stepped = false;
    for (int k = 0; k < 600 && !stepped; ++k) {
      cmd = ctl.update(plant.measure(cmd, 0.01));
      stepped = cmd.phase == Phase::single_left;
    }
    CHECK(stepped);
  }
  {
    typename Ctl::Config c;  // hold 0.3 s = 30 ticks of 10 ms, bad input latches after 50
    Ctl ctl(c);
    poise_examples::ScriptedPlant<T> plant(c);
    typename Ctl::Command cmd;
    for (int k = 0; k < 2000 && cmd.phase != Phase::touchdown_hold; ++k) cmd = ctl.update(plant.measure(cmd, 0.01));
    REQUIRE(cmd.phase == Phase::touchdown_hold);
    for (int k = 0; k < 40; ++k) {
      auto m = plant.measure(cmd, 0.01);
      m.theta(0) = nan_v<T>();
      cmd = ctl.update(m);
    }
    REQUIRE(cmd.phase == Phase::shift_to_right);  // entered during the bad input
    bool stepped = false;
    for (int k = 0; k < 600 && !stepped; ++k) {
      cmd = ctl.update(plant.measure(cmd, 0.01));
      stepped = cmd.phase == Phase::single_right;
    }
    CHECK(stepped);
    CHECK(ctl.internal_state_finite());
  }
}

TEST_CASE_TEMPLATE("regression: torque_saturated means an output torque is at its limit", T, float, double) {
  // The torque is limited once, after the blend (the allocator does not clamp on the
  // controller's path), and that limit flags a torque at or beyond its limit.
  using Ctl = poise::LateralSteppingController<T>;
  typename Ctl::Config c;
  c.limits.torque.setConstant(T(0.01));
  Ctl ctl(c);
  REQUIRE(ctl.valid());
  typename Ctl::Measurement m;
  m.theta = poise::ClosedChain<T>().inverse(T(0.05)).theta;  // leaning: the law pushes back
  m.forces << T(5), T(5), T(20), T(19);
  typename Ctl::Command cmd;
  for (int k = 0; k < 50; ++k) cmd = ctl.update(m);
  CHECK_FALSE(has(cmd.allocator_status, Status::torque_saturated));
  CHECK(has(cmd.status, Status::torque_saturated));
  bool at_limit = false;
  for (int i = 0; i < 4; ++i) at_limit = at_limit || abs_v(cmd.tau(i)) == c.limits.torque(i);
  CHECK(at_limit);
}

TEST_CASE_TEMPLATE("regression: IntegralCopLaw, a smaller limit in set_config bounds the held state at once", T, float, double) {
  // Bug: set_config() kept an integral and a last torque above the new limits; a tick with
  // non-finite input (state untouched) then returned them, |tau| > tau_limit.
  poise::IntegralCopLaw<T> law;
  typename poise::IntegralCopLaw<T>::Input in;
  in.error = T(1);  // K_f e dt = 0.1 N m a tick: the integral reaches its limit
  for (int k = 0; k < 200; ++k) law.update(in);
  REQUIRE(law.last_torque() == T(10));
  REQUIRE(law.integral_torque() == T(10));
  auto c = law.config();
  c.tau_limit = T(2);
  c.integral_limit = T(1);
  law.set_config(c);
  in.q = nan_v<T>();
  const auto out = law.update(in);
  CHECK(out.status == Status::non_finite_input);
  CHECK(out.tau == T(2));
  CHECK(out.integral_torque == T(1));
}

TEST_CASE_TEMPLATE("regression: huge finite rates give a finite phi_dot (eqs. 25, 28 halve before subtracting)", T, float, double) {
  Vec4<T> v;
  v << std::numeric_limits<T>::max(), T(0), T(0), std::numeric_limits<T>::lowest();
  CHECK(poise::is_finite(poise::ClosedChain<T>::phi_rate(v)));
  CHECK(poise::is_finite(poise::ClosedChain<T>::phi(v)));
  CHECK(poise::ClosedChain<T>::phi_rate(v) == std::numeric_limits<T>::max());
  Vec4<T> w;
  w << T(0.3), T(1.5), T(1.6), T(-0.1);
  CHECK(poise::ClosedChain<T>::phi(w) == T(0.2));
  // The controller reports it (the law then holds its torque: non-finite PD term).
  poise::LateralSteppingController<T> ctl;
  typename poise::LateralSteppingController<T>::Measurement m;
  m.theta = poise::ClosedChain<T>().inverse(T(0)).theta;
  m.forces.setConstant(T(12.2625));
  m.theta_dot = v;
  const auto cmd = ctl.update(m);
  CHECK(poise::is_finite(cmd.phi_dot));
  CHECK(ctl.internal_state_finite());
}

TEST_CASE_TEMPLATE("regression: ClosedChain with invalid parameters or huge hip angles: finite Jacobian", T, float, double) {
  // Bugs: an invalid model (leg length NaN) gave a NaN Jacobian and posture with status ok;
  // two huge finite hip angles overflowed theta_LH + theta_RH (eq. 35) into sin(Inf) = NaN.
  poise::ClosedChainParams<T> p;
  p.leg_length = nan_v<T>();
  const poise::ClosedChain<T> bad(p);
  const auto j = bad.jacobian(Vec4<T>::Zero());
  CHECK(j.status == Status::invalid_config);
  CHECK(j.j.isZero(0));
  Vec4<T> th;
  th << T(1), std::numeric_limits<T>::max(), std::numeric_limits<T>::max(), T(8);
  const auto jh = poise::ClosedChain<T>().jacobian(th);
  CHECK(poise::all_finite(jh.j));
  CHECK(poise::is_finite(jh.j2));
  // Ordinary angles: J_2 = L sin(theta_LH + theta_RH) (eq. 35; computed from the hips'
  // sines and cosines by the angle-sum identity), to a few units in the last place.
  Vec4<T> n;
  n << T(0.1), T(1.4), T(1.8), T(-0.1);
  using std::sin;
  const T j2_sum = T(T(0.2) * sin(T(n(1) + n(2))));
  CHECK(std::abs(poise::ClosedChain<T>().jacobian(n).j2 - j2_sum) <= T(8) * std::numeric_limits<T>::epsilon() * T(0.2));
  // The allocator on such a posture: finite, zero-or-limited torques.
  poise::TorqueAllocator<T, poise::MinimumNormInverse, poise::LoadAwareSplit<T>> alloc;
  typename decltype(alloc)::Input in;
  in.theta = th;
  in.tau_phi = T(2);
  in.foot_load << T(20), T(20);
  const auto out = alloc.update(in);
  CHECK(poise::all_finite(out.tau));
  CHECK(poise::all_finite(out.jacobian));
}

TEST_CASE_TEMPLATE("regression: models out of [1e-6, 1e3] m or above 1e6 kg are rejected (overflow, zero singular threshold)", T, float, double) {
  // Bugs: valid-but-absurd models overflowed the kinematics (leg length 3e38 m: the swing-
  // foot pose and the Jacobian Inf/NaN) or zeroed the singular threshold (denormal l_B: J =
  // 2 / 0). validate() now bounds lengths and masses.
  poise::LateralSteppingConfig<T> c;
  c.robot.chain.leg_length = std::numeric_limits<T>::max();
  CHECK(c.validate().mentions("model.leg_length"));
  c = poise::LateralSteppingConfig<T>();
  c.robot.chain.half_hip_width = std::numeric_limits<T>::denorm_min();
  CHECK(c.validate().mentions("model.half_hip_width"));
  c = poise::LateralSteppingConfig<T>();
  c.robot.chain.body_mass = T(1e7);
  CHECK(c.validate().mentions("model.body_mass"));
  CHECK(poise::LateralSteppingConfig<T>().validate().ok());
  // The bounds themselves are accepted.
  poise::ClosedChainParams<T> p;
  p.half_foot_width = T(1e-6);
  p.leg_mass = T(1e6);
  CHECK(p.validate().ok());
  // swing_ik stays finite even for a chain that overflows (inf - inf in its cosine).
  poise::ClosedChainParams<T> huge;
  huge.leg_length = T(1e30);
  const poise::SingleSupportKinematics<T> kin(huge);
  Vec2<T> target;
  target << T(0.14), T(0.01);
  T hs = T(0), hw = T(0);
  const Status st = kin.swing_ik(T(0), target, hs, hw);
  CHECK(poise::is_finite(hs));
  CHECK(poise::is_finite(hw));
  if (sizeof(T) == sizeof(float)) CHECK(st == Status::no_solution);
}

TEST_CASE_TEMPLATE("regression: IntegralCopLaw overflow fallback respects this tick's torque limit", T, float, double) {
  // Bug: when the PD term overflowed (inf - inf from huge finite q and qdot), the law held its
  // last torque unclamped, above the tighter per-tick limit of the support foot's load, and
  // also reported torque_saturated.
  poise::IntegralCopLaw<T> law;
  typename poise::IntegralCopLaw<T>::Input in;
  in.q = T(-0.5);  // kp * 0.5 = 5 N m
  const auto first = law.update(in);
  REQUIRE(first.tau == T(5));
  in.q = std::numeric_limits<T>::max() / T(2);
  in.qdot = std::numeric_limits<T>::lowest() / T(2);  // -kd qdot = +Inf, kp (q_d - q) = -Inf
  in.tau_limit = T(1);
  const auto out = law.update(in);
  CHECK(has(out.status, Status::non_finite_input));
  CHECK_FALSE(has(out.status, Status::torque_saturated));
  CHECK(out.tau == T(1));
  CHECK(poise::is_finite(law.integral_torque()));
}

TEST_CASE_TEMPLATE("regression: PhaseMachine, a huge finite dt saturates the phase time", T, float, double) {
  // Bug: dt = max() was accepted (finite, > 0) and the second one made time_in_phase Inf.
  // Now the phase time is an integer count of nanoseconds that saturates at Duration::max().
  poise::PhaseMachine<T> machine;
  poise::GuardInput<T> gi;
  gi.total_load = T(40);
  machine.update(gi, std::numeric_limits<T>::max());
  CHECK(machine.phase() == Phase::shift_to_left);  // start_time passed
  machine.update(gi, std::numeric_limits<T>::max());
  machine.update(gi, std::numeric_limits<T>::max());
  CHECK(poise::is_finite(machine.time_in_phase()));
  CHECK(machine.phase_time() == poise::Duration::max());
  CHECK(double(machine.time_in_phase()) == doctest::Approx(9223372036.854775807).epsilon(1e-6));
}

TEST_CASE_TEMPLATE("regression: a static map with an overflowing gravity table is not built", T, float, double) {
  // Bug: gravity = max() (valid: finite, > 0) overflowed G(phi) of the static map; the
  // feedforward then fed NaN into tau_phi and the allocator returned zero torque with
  // tau_phi = NaN in the command. Now the map is not built and the controller is invalid.
  poise::LateralSteppingConfig<T> c;
  c.robot.gravity = std::numeric_limits<T>::max();
  REQUIRE(c.validate().ok());
  poise::StaticMap<T> map;
  CHECK_FALSE(map.build(poise::ClosedChain<T>(c.robot.chain), c.robot.gravity));
  poise::LateralSteppingController<T> ctl(c);
  CHECK_FALSE(ctl.valid());
  CHECK(ctl.validation().mentions("double_support.feedforward"));
  typename poise::LateralSteppingController<T>::Measurement m;
  m.forces.setConstant(T(12));
  const auto cmd = ctl.update(m);
  CHECK(cmd.tau.isZero(0));
  CHECK(has(cmd.status, Status::invalid_config));
  // Without the feedforward the same gravity runs, finite.
  c.double_support.feedforward = false;
  poise::LateralSteppingController<T> plain(c);
  REQUIRE(plain.valid());
  m.theta = poise::ClosedChain<T>().inverse(T(0)).theta;
  const auto cmd2 = plain.update(m);
  CHECK(poise::all_finite(cmd2.tau));
  CHECK(poise::is_finite(cmd2.tau_phi));
  CHECK(plain.internal_state_finite());
}

TEST_CASE_TEMPLATE("regression: CopEstimator, readings whose sum overflows: finite, flagged", T, float, double) {
  // Bug: max_force = max() passed validate(), and readings near it summed to Inf: total_force
  // and foot_force were Inf (the CoP of Inf / Inf was caught, the loads were not).
  using Est = poise::CopEstimator<T, poise::DoubleSupportEdges>;
  typename Est::Config c;
  c.max_force = std::numeric_limits<T>::max();
  CHECK(c.validate().mentions("cop.max_force"));
  Est est(poise::make_double_support_edges(T(0.07), T(0.02)), c);
  const auto e = est.update(Est::Forces::Constant(std::numeric_limits<T>::max()));
  CHECK(poise::is_finite(e.total_force));
  CHECK(poise::all_finite(e.foot_force));
  CHECK(poise::is_finite(e.cop));
  CHECK_FALSE(e.loaded);
  CHECK_FALSE(e.foot_loaded[0]);
  CHECK(has(e.status, Status::invalid_config));
  CHECK(has(e.status, Status::unloaded));
  // The largest valid max_force cannot overflow.
  c.max_force = T(1e9);
  CHECK(c.validate().ok());
  est.set_config(c);
  const auto f = est.update(Est::Forces::Constant(T(1e9)));
  CHECK(f.loaded);
  CHECK(f.total_force == T(4e9));
  CHECK(f.status == Status::ok);
}
