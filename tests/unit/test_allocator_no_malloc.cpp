// SPDX-License-Identifier: MIT
#define EIGEN_RUNTIME_NO_MALLOC  // must precede every Eigen include of this translation unit
// TorqueAllocator::update does not touch the heap, for every policy combination and for
// float and double (pattern of pinocchio's unittest/crba.cpp, test_crba_malloc).
//
// Caveat (ODR): all test files are linked into one runner and the other translation units
// include Eigen without EIGEN_RUNTIME_NO_MALLOC, so Eigen's inline allocation helpers
// (aligned_malloc, check_that_malloc_is_allowed, ...) exist in two versions, with and without
// the check. The linker keeps the first one it meets: the check is live only if this file
// is linked before every other Eigen-using test file. `malloc_check_is_live()` proves it
// (a forked child that allocates while malloc is forbidden must abort). When it is not live
// the tests below only warn (nothing was verified); define POISE_STRICT_NO_MALLOC_TEST (e.g.
// when this file is built as its own test executable, the robust setup) to make that an error.
#include <doctest/doctest.h>

#include <poise/control/torque_allocator.hpp>

#include <Eigen/Core>

#include <cmath>
#include <random>

#if defined(__unix__) || defined(__APPLE__)
#include <fcntl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <csignal>
#define POISE_TEST_HAVE_FORK 1
#endif

namespace {

/// True when a heap allocation with malloc forbidden aborts in this binary (checked once).
bool malloc_check_is_live() {
#if defined(NDEBUG) || defined(EIGEN_NO_DEBUG) || !defined(POISE_TEST_HAVE_FORK)
  return false;  // eigen_assert is compiled out, or no fork() to observe the abort
#else
  static const bool live = [] {
    const pid_t pid = fork();
    if (pid < 0) return false;
    if (pid == 0) {
      std::signal(SIGABRT, SIG_DFL);  // not doctest's crash handler: just die
      const int devnull = open("/dev/null", O_WRONLY);
      if (devnull >= 0) {  // silence the expected assertion message
        dup2(devnull, 1);
        dup2(devnull, 2);
      }
      Eigen::internal::set_is_malloc_allowed(false);
      Eigen::VectorXd v(64);  // must abort
      v.setZero();
      _exit(v.size() == 64 ? 0 : 1);
    }
    int status = 0;
    if (waitpid(pid, &status, 0) != pid) return false;
    return WIFSIGNALED(status) && WTERMSIG(status) == SIGABRT;
  }();
  return live;
#endif
}

void report_dead_check() {
  const char* msg =
      "Eigen's runtime no-malloc check is NOT live in this binary (NDEBUG, no fork(), or the "
      "linker kept another translation unit's unchecked Eigen allocator): the no-malloc test "
      "verified nothing. Build tests/unit/test_allocator_no_malloc.cpp as its own executable.";
#if defined(NDEBUG)
  // Eigen's check is an eigen_assert, compiled out in release builds: nothing to verify here
  // (tests/no_alloc counts allocations with a global counter in every build type).
  (void)msg;
  MESSAGE("NDEBUG build: Eigen's no-malloc check is compiled out; see controller_no_alloc");
#elif defined(POISE_STRICT_NO_MALLOC_TEST)
  FAIL_CHECK(msg);
#else
  WARN_MESSAGE(false, msg);
#endif
}

template <typename T, typename Inv, typename Ns>
int run_without_malloc(const Inv& inv, const Ns& ns) {
  poise::TorqueAllocatorConfig<T> c;
  const poise::TorqueAllocator<T, Inv, Ns> alloc(c, inv, ns);
  REQUIRE(alloc.validate().ok());
  const poise::ClosedChain<T> chain(c.model);
  std::mt19937 rng(31);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  typename poise::TorqueAllocator<T, Inv, Ns>::Input in;
  int ok = 0;
  for (int n = 0; n < 40; ++n) {
    const auto post = chain.inverse(T(0.5 * u(rng)));
    in.theta = post.theta;
    in.tau_phi = T(5.0 * u(rng));
    const double vr = 25.0 + 24.0 * u(rng);
    in.foot_load << T(vr), T(49.0 - vr);
    if (n == 7) in.foot_load(0) = T(-1);                 // negative load
    if (n == 8) in.theta(1) = T(std::nan(""));           // non-finite input
    if (n == 9) in.theta << T(0), T(1e-7), T(1e-7), T(2e-7 - 3.14159265358979);  // singular
    Eigen::internal::set_is_malloc_allowed(false);
    const auto out = alloc.update(in);
    Eigen::internal::set_is_malloc_allowed(true);
    if (poise::all_finite(out.tau)) ++ok;
  }
  return ok;
}

}  // namespace

TEST_CASE("no-malloc: Eigen's runtime malloc check is live in this test binary") {
  if (malloc_check_is_live()) {
    MESSAGE("the no-malloc check is live: an allocation with malloc forbidden aborts");
  } else {
    report_dead_check();
  }
}

TEST_CASE_TEMPLATE("no-malloc: TorqueAllocator::update for every policy combination", T, float, double) {
  if (!malloc_check_is_live()) report_dead_check();
  const Eigen::Matrix<T, 4, 1> w = (Eigen::Matrix<T, 4, 1>() << T(3), T(1), T(1), T(3)).finished();
  CHECK(run_without_malloc<T>(poise::MinimumNormInverse(), poise::ZeroNullSpace()) == 40);
  CHECK(run_without_malloc<T>(poise::WeightedInverse<T>(w), poise::ZeroNullSpace()) == 40);
  CHECK(run_without_malloc<T>(poise::MinimumNormInverse(), poise::LoadAwareSplit<T>()) == 40);
  CHECK(run_without_malloc<T>(poise::WeightedInverse<T>(w), poise::LoadAwareSplit<T>()) == 40);
  CHECK(Eigen::internal::is_malloc_allowed());
}
