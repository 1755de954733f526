// SPDX-License-Identifier: MIT
// poise::sin_cos (core/trig.hpp) against long double sinl/cosl: the error in ulps of the
// result over the whole fast range (seeded random arguments) and on every float/double
// next to each zero of sin and cos there, where a reduction error shows most; the pair form
// equal bit for bit to the one-angle form; the fallback outside the fast range (NaN, Inf,
// large angles) equal to the C library; and an autodiff derivative against cos x, -sin x.
#include <doctest/doctest.h>
#include <poise/core/autodiff.hpp>
#include <poise/core/trig.hpp>

#include <cmath>
#include <cstdint>
#include <limits>
#include <random>

namespace {

// |got - exact| in units of the last place of the exact value rounded to T.
template <typename T>
double ulp_error(T got, long double exact) {
  const T rounded = static_cast<T>(exact);
  const T mag = std::fabs(rounded);
  const T ulp = std::nextafter(mag, std::numeric_limits<T>::infinity()) - mag;
  return static_cast<double>(std::fabs(static_cast<long double>(got) - exact) / static_cast<long double>(ulp));
}

template <typename T>
T fast_range() {
  return poise::trig_detail::Kernel<T>::max_arg;
}

// The bound the file comment of core/trig.hpp states.
constexpr double max_ulps = 1.5;

template <typename T>
void check_random(std::uint64_t seed, int n) {
  std::mt19937_64 rng(seed);
  const double range = static_cast<double>(fast_range<T>());
  std::uniform_real_distribution<double> angle(-range, range);
  double worst_s = 0, worst_c = 0;
  for (int i = 0; i < n; ++i) {
    const T x = static_cast<T>(angle(rng));
    T s, c;
    poise::sin_cos(x, s, c);
    const long double xl = static_cast<long double>(x);
    worst_s = std::fmax(worst_s, ulp_error(s, sinl(xl)));
    worst_c = std::fmax(worst_c, ulp_error(c, cosl(xl)));
  }
  CHECK(worst_s <= max_ulps);
  CHECK(worst_c <= max_ulps);
}

// Every representable argument within `count` steps either side of each k pi/2 in range.
template <typename T>
void check_near_zeros(int count) {
  const long double half_pi = 1.570796326794896619231321691639751442L;
  const int kmax = static_cast<int>(static_cast<long double>(fast_range<T>()) / half_pi);
  double worst = 0;
  for (int k = -kmax; k <= kmax; ++k) {
    for (int dir = -1; dir <= 1; dir += 2) {
      T x = static_cast<T>(k * half_pi);
      for (int i = 0; i < count; ++i) {
        T s, c;
        poise::sin_cos(x, s, c);
        const long double xl = static_cast<long double>(x);
        worst = std::fmax(worst, std::fmax(ulp_error(s, sinl(xl)), ulp_error(c, cosl(xl))));
        x = std::nextafter(x, dir * std::numeric_limits<T>::infinity());
      }
    }
  }
  CHECK(worst <= max_ulps);
}

template <typename T>
bool same(T a, T b) {
  return a == b || (std::isnan(a) && std::isnan(b));
}

}  // namespace

TEST_CASE_TEMPLATE("sin_cos: within 1.5 ulp of long double on the fast range", T, float, double) {
  check_random<T>(20261215u, 400000);
}

TEST_CASE_TEMPLATE("sin_cos: within 1.5 ulp next to every zero of sin and cos", T, float, double) {
  check_near_zeros<T>(20000);
}

TEST_CASE_TEMPLATE("sin_cos: hand values", T, float, double) {
  T s, c;
  poise::sin_cos(T(0), s, c);
  CHECK(s == T(0));
  CHECK(c == T(1));
  // 30 degrees: sin = 1/2, cos = sqrt(3)/2.
  poise::sin_cos(static_cast<T>(0.5235987755982988731L), s, c);
  CHECK(std::fabs(double(s) - 0.5) <= 2 * double(std::numeric_limits<T>::epsilon()));
  CHECK(std::fabs(double(c) - 0.8660254037844386468) <= 2 * double(std::numeric_limits<T>::epsilon()));
}

TEST_CASE_TEMPLATE("sin_cos: the pair form equals the one-angle form bit for bit", T, float, double) {
  std::mt19937_64 rng(7u);
  const double range = static_cast<double>(fast_range<T>());
  std::uniform_real_distribution<double> angle(-1.1 * range, 1.1 * range);  // some beyond it
  int mismatches = 0;
  for (int i = 0; i < 200000; ++i) {
    T a = static_cast<T>(angle(rng)), b = static_cast<T>(angle(rng));
    if (i % 997 == 0) a = std::numeric_limits<T>::quiet_NaN();
    if (i % 1009 == 0) b = std::numeric_limits<T>::infinity();
    T s0, c0, s1, c1, e0, d0, e1, d1;
    poise::sin_cos(a, b, s0, c0, s1, c1);
    poise::sin_cos(a, e0, d0);
    poise::sin_cos(b, e1, d1);
    mismatches += !same(s0, e0) + !same(c0, d0) + !same(s1, e1) + !same(c1, d1);
  }
  CHECK(mismatches == 0);
}

TEST_CASE_TEMPLATE("sin_cos: outside the fast range, the C library's values", T, float, double) {
  const T inf = std::numeric_limits<T>::infinity();
  for (T x : {T(fast_range<T>() * T(1.01)), T(-100), T(12345.678), std::numeric_limits<T>::quiet_NaN(), inf, -inf}) {
    T s, c;
    poise::sin_cos(x, s, c);
    CHECK(same(s, T(std::sin(x))));
    CHECK(same(c, T(std::cos(x))));
  }
  T s, c;
  poise::sin_cos(std::numeric_limits<T>::quiet_NaN(), s, c);
  CHECK(std::isnan(s));  // a NaN angle gives NaN, never a finite value
  CHECK(std::isnan(c));
}

TEST_CASE("sin_cos: autodiff scalars take the ADL sin and cos, with their derivatives") {
  using AD = Eigen::AutoDiffScalar<Eigen::Matrix<double, 1, 1>>;
  for (double x : {-2.5, -0.3, 0.0, 0.7, 1.9, 3.0}) {
    AD a(x, 1, 0);
    AD s, c;
    poise::sin_cos(a, s, c);
    CHECK(s.value() == doctest::Approx(std::sin(x)).epsilon(1e-15));
    CHECK(c.value() == doctest::Approx(std::cos(x)).epsilon(1e-15));
    CHECK(s.derivatives()(0) == doctest::Approx(std::cos(x)).epsilon(1e-15));   // d sin / dx
    CHECK(c.derivatives()(0) == doctest::Approx(-std::sin(x)).epsilon(1e-15));  // d cos / dx
  }
}
