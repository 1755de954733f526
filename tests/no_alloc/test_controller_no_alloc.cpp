// SPDX-License-Identifier: MIT
// The full stepping controller does not allocate after construction (with the rule-based
// load-cell offsets and with the model-based contact sensing): 10^5 ticks through every
// phase switch and the bad-input branches (NaN, negative forces, dead sensors, invalid dt,
// stale frames, an out-of-range posture, stuck / spiking / lost load cells, the safe state),
// for float and double, with
//  - Eigen's EIGEN_RUNTIME_NO_MALLOC check armed (Eigen asserts on any heap use), and
//  - a global counter of operator new and malloc/calloc/realloc that must stay at zero.
// This is its own executable (not linked with the other tests) so that every Eigen
// allocation helper in it carries the check, and so that the replaced allocation functions
// affect nothing else.
#define EIGEN_RUNTIME_NO_MALLOC
#include <poise/runtime.hpp>  // the 1 kHz loop needs no analysis header

#include "scripted_plant.hpp"

#include <atomic>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <limits>
#include <new>

#if defined(__SANITIZE_ADDRESS__)
#define POISE_UNDER_ASAN 1
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
#define POISE_UNDER_ASAN 1
#endif
#endif
#ifndef POISE_UNDER_ASAN
#define POISE_UNDER_ASAN 0
#endif

namespace {
std::atomic<long> g_allocations{0};
std::atomic<bool> g_counting{false};
// Unused under ASan, where the counting allocation functions below are compiled out.
[[maybe_unused]] void note_allocation() noexcept {
  if (g_counting.load(std::memory_order_relaxed)) g_allocations.fetch_add(1, std::memory_order_relaxed);
}
}  // namespace

// Under AddressSanitizer the sanitizer owns the allocation functions: the counter is then
// disabled and only Eigen's check remains (the plain builds run the counter).
#if !POISE_UNDER_ASAN
// --- global operator new: count, then allocate normally -------------------------------------
void* operator new(std::size_t n) {
  note_allocation();
  if (void* p = std::malloc(n == 0 ? 1 : n)) return p;
  throw std::bad_alloc();
}
void* operator new[](std::size_t n) { return operator new(n); }
void operator delete(void* p) noexcept { std::free(p); }
void operator delete[](void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t) noexcept { std::free(p); }

// --- C allocation (glibc): interpose malloc & co. and forward to the libc implementation ----
#endif
#if defined(__GLIBC__) && !POISE_UNDER_ASAN
extern "C" {
void* __libc_malloc(std::size_t);
void* __libc_calloc(std::size_t, std::size_t);
void* __libc_realloc(void*, std::size_t);
void* malloc(std::size_t n) {
  note_allocation();
  return __libc_malloc(n);
}
void* calloc(std::size_t a, std::size_t b) {
  note_allocation();
  return __libc_calloc(a, b);
}
void* realloc(void* p, std::size_t n) {
  note_allocation();
  return __libc_realloc(p, n);
}
}
#define POISE_COUNTS_MALLOC 1
#else
#define POISE_COUNTS_MALLOC 0
#endif

namespace {

int failures = 0;
void check(bool ok, const char* what) {
  if (!ok) {
    std::printf("FAILED: %s\n", what);
    ++failures;
  }
}

/// `kinematics`: the model is given the CoG's velocity (sensing.model_cog). With its tighter
/// force-sum variance, the one-tick -40 N readings below stalled this run after one step
/// until the model took the monitor's verdict on them (docs/robustness.md).
template <typename T>
void run(const char* name, bool sensing_model, bool kinematics = false) {
  poise::LateralSteppingConfig<T> cfg;
  if (sensing_model) {  // the model-based contact sensing instead of the rule-based offsets
    cfg.sensing.model.enabled = true;
    cfg.sensing.offsets.enabled = false;
    cfg.sensing.model_cog = kinematics;
  }
  // The force low-pass off (20 Hz by default): it spreads the one-tick +300 N spikes below
  // into tails of about 40 ticks, and the scripted plant's support cells read exactly
  // constant, so the monitor took them as stuck and the safe state came at 4.3 s, before
  // the branches below were reached. The offset estimation stays on.
  cfg.sensing.force_filter_hz = T(0);
  poise::LateralSteppingController<T> ctl(cfg);  // construction may allocate (it does not today)
  check(ctl.valid(), "default configuration is valid");
  poise_examples::ScriptedPlant<T> plant(cfg);
  typename poise::LateralSteppingController<T>::Command cmd;
  const T nan = std::numeric_limits<T>::quiet_NaN();
  const poise::ClosedChain<T> chain(cfg.robot.chain);
  double mapper_sum = 0.0;
  int switches = 0;
  bool saw[7] = {false, false, false, false, false, false, false};
  bool finite = true;
  T stuck_value = T(0);
  int stuck_start = -1;       // first tick of the stuck-cell window (set once, see the loop)
  T prev_f3 = T(0);           // the plant's reading of cell 3 on the previous tick
  bool stuck_flagged = false; // the monitor failed and rebuilt the frozen cell in that window
  poise::Status sensor_bits = poise::Status::ok;

  // Self-test: the counter and Eigen's check are live in this binary.
  g_allocations = 0;
  g_counting = true;
  void* volatile probe = std::malloc(16);
  std::free(probe);
  int* volatile probe2 = new int(3);
  delete probe2;
  g_counting = false;
  if (!POISE_UNDER_ASAN)
    check(g_allocations.load() == (POISE_COUNTS_MALLOC ? 3 : 1), "the allocation counter sees malloc and new");

  g_allocations = 0;
  Eigen::internal::set_is_malloc_allowed(false);
  g_counting = true;
  for (int k = 0; k < 100000; ++k) {
    auto m = plant.measure(cmd);
    // Bad-input branches, short enough not to latch the safe state (except at the end).
    if (k % 997 == 0) m.forces(1) = nan;                 // a NaN reading
    if (k % 1009 == 0) m.forces(2) = T(-40);             // a large negative reading
    if (k % 1013 == 0) m.valid_mask = 0b1101u;           // a dead sensor
    if (k % 1019 == 0) m.dt = T(0);                      // invalid dt
    if (k % 1021 == 0) m.stale = true;                   // a lost frame
    if (k % 1031 == 0) m.theta(1) = T(50);               // posture out of range
    if (k % 1033 == 0) m.theta_dot(3) = std::numeric_limits<T>::infinity();
    // Sensor monitor branches: a stuck cell (stuck verdict, reconstruction), spikes (jump
    // verdicts), then two failed cells (hold, then sensor_lost -> safe) just before the end.
    // The cell is frozen during a weight shift, where it is loaded (well above the zero band)
    // and the other cells change by more than change_tolerance per tick (the middle of the
    // shift): in single support every reading is constant and no stuck verdict is possible.
    // The window opens on a smooth part of the shift (the reading moved by less than 0.1 N
    // since the previous tick, so not on the tick after a bad-input fallback); the live
    // reading is captured first, then held for 400 ticks.
    const bool shifting = cmd.phase == poise::Phase::shift_to_right || cmd.phase == poise::Phase::shift_to_left;
    const T f3 = m.forces(3);
    if (stuck_start < 0 && k >= 50000 && shifting && f3 > T(8) && std::abs(double(f3 - prev_f3)) < 0.1) {
      stuck_start = k;
      stuck_value = f3;
    }
    prev_f3 = f3;
    const bool stuck_window = stuck_start >= 0 && k < stuck_start + 400;
    if (stuck_window) m.forces(3) = stuck_value;
    if (k % 1997 == 0) m.forces(0) += T(300);
    if (k >= 98600) m.forces(0) = m.forces(3) = T(-50);  // two cells out of range
    if (k >= 99000) m.theta(0) = nan;                    // persistent fault: safe state
    const poise::Phase before = cmd.phase;
    cmd = ctl.update(m);
    sensor_bits |= cmd.sensor_status;
    if (stuck_window && (cmd.failed_points & 0b1000u) != 0u &&
        has(cmd.sensor_status, poise::Status::reconstructed))
      stuck_flagged = true;
    // The generalized-coordinate mapper on its own (eqs. 20-36), also allocation-free.
    const auto post = chain.inverse(cmd.phi);
    mapper_sum += double(chain.cog(post.theta)(0) + chain.jacobian(post.theta).j(1) +
                         chain.hips(post.theta).left(0) + chain.closure_residual(post.theta));
    if (cmd.phase != before) ++switches;
    saw[static_cast<int>(cmd.phase)] = true;
    for (int i = 0; i < 4; ++i) finite = finite && std::isfinite(double(cmd.tau(i)));
    finite = finite && std::isfinite(double(cmd.cop_std)) && std::isfinite(double(cmd.cop_model));
  }
  g_counting = false;
  Eigen::internal::set_is_malloc_allowed(true);
  std::printf("%s: %d phase switches, %ld allocations, steps %d\n", name, switches,
              g_allocations.load(), cmd.steps_completed);
  check(g_allocations.load() == 0, "no allocation in 1e5 ticks");
  check(cmd.phase == poise::Phase::safe, "a persistent fault latched the safe state");
  check(finite, "every torque finite");
  check(ctl.internal_state_finite(), "internal state finite");
  check(switches > 40, "the run went through many phase switches");
  for (int p = 0; p < 7; ++p) check(saw[p], "every phase was visited");
  check(stuck_start >= 0 && stuck_start < 90000, "the stuck-cell window started during a weight shift");
  check(stuck_flagged, "the frozen cell got a stuck verdict and was rebuilt");
  check(has(sensor_bits, poise::Status::reconstructed), "a failed cell was rebuilt");
  check(has(sensor_bits, poise::Status::cop_held), "two failed cells were held");
  check(has(sensor_bits, poise::Status::sensor_lost), "the hold ran out (sensor_lost)");
  check(std::isfinite(mapper_sum), "mapper outputs finite");
}

}  // namespace

int main() {
  run<double>("double", false);
  run<float>("float", false);
  run<double>("double, sensing model", true);
  run<float>("float, sensing model", true);
  run<double>("double, sensing model with the kinematics", true, true);
  run<float>("float, sensing model with the kinematics", true, true);
  if (failures == 0) std::printf("controller no-alloc: all checks passed\n");
  return failures == 0 ? 0 : 1;
}
