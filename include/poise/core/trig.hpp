// SPDX-License-Identifier: MIT
#pragma once

/// @file trig.hpp
/// Sine and cosine of one angle together, for the 1 kHz tick: `sin_cos(x, s, c)`.
///
/// For double on |x| <= 64 rad and float on |x| <= 8 rad (every joint angle the controller
/// accepts; see SensingSettings::max_joint_angle), it reduces x by the nearest multiple k of
/// pi/2, r = x - k pi/2 with pi/2 split in three parts for double, four for float
/// (Cody-Waite: the products k * part are exact), so |r| <= pi/4 (+ rounding), evaluates the
/// Taylor series of sin r and cos r by Horner's rule, then picks the quadrant from k mod 4:
///
///   sin r = r - r^3/3! + r^5/5! - ... (+ r^17/17! for double, r^11/11! for float)
///   cos r = 1 - r^2/2! + r^4/4! - ... (+ r^16/16! for double, r^10/10! for float)
///
/// The truncation error is below the first omitted term, r^19/19! < 1e-19 (double) and
/// r^13/13! < 1e-11 (float) at r = pi/4, far below an ulp, so the error is that of the
/// rounding in the reduction and the evaluation: within 1.5 ulp of the exact value
/// (tests/unit/test_trig.cpp measures it against long double on the whole fast range and
/// next to every zero), where the C library's sin and cos are correctly rounded nearly
/// always: the two differ in the last bit for about one argument in seven. Cost (callgrind,
/// GCC 12 -O2, x86-64, a stand-alone call): 87 instructions for one angle, 118 for a pair on
/// SSE2, no table (glibc's sincos: about 110 per angle).
///
/// Anything else (|x| > 64, NaN, Inf, or any other scalar type such as autodiff) is
/// passed to `sin` and `cos` found by argument-dependent lookup: a NaN gives NaN, as the
/// C library does, and the callers' finiteness tests see it.

#include <poise/core/scalar.hpp>

#include <type_traits>

#if defined(__SSE2__)
#include <emmintrin.h>
#endif

namespace poise {
namespace trig_detail {

/// Coefficients and pi/2 split of the fast path; `enabled` is false for other types.
template <typename Scalar>
struct Kernel {
  static constexpr bool enabled = false;
};

template <>
struct Kernel<double> {
  static constexpr bool enabled = true;
  static constexpr double max_arg = 64.0;  ///< |x| of the fast path [rad]
  static constexpr double two_over_pi = 0x1.45f306dc9c883p-1;
  // pi/2 = p1 + p2 + p3: p1 and p2 carry 33 significant bits each, so k * p1 and k * p2
  // are exact for |k| < 2^20.
  static constexpr double p1 = 0x1.921fb544p+0;
  static constexpr double p2 = 0x1.0b4611a6p-34;
  static constexpr double p3 = 0x1.3198a2e037073p-69;
  static double reduce(double x, double k) noexcept { return ((x - k * p1) - k * p2) - k * p3; }
  static double sin_poly(double r, double r2) noexcept {  // r - r^3/3! + ... + r^17/17!
    const double p =
        -1.0 / 6.0 +
        r2 * (1.0 / 120.0 +
              r2 * (-1.0 / 5040.0 +
                    r2 * (1.0 / 362880.0 +
                          r2 * (-1.0 / 39916800.0 +
                                r2 * (1.0 / 6227020800.0 +
                                      r2 * (-1.0 / 1307674368000.0 + r2 * (1.0 / 355687428096000.0)))))));
    return r + (r * r2) * p;
  }
  static double cos_poly(double r2) noexcept {  // 1 - r^2/2! + ... + r^16/16!
    const double p =
        1.0 / 24.0 +
        r2 * (-1.0 / 720.0 +
              r2 * (1.0 / 40320.0 +
                    r2 * (-1.0 / 3628800.0 +
                          r2 * (1.0 / 479001600.0 +
                                r2 * (-1.0 / 87178291200.0 + r2 * (1.0 / 20922789888000.0))))));
    const double h = 0.5 * r2, w = 1.0 - h;  // 1 - h, and below what its rounding lost
    return w + (((1.0 - w) - h) + (r2 * r2) * p);
  }
};

template <>
struct Kernel<float> {
  static constexpr bool enabled = true;
  static constexpr float max_arg = 8.0f;  ///< |x| of the fast path [rad]
  static constexpr float two_over_pi = 0x1.45f306p-1f;
  // pi/2 = p1 + p2 + p3 + p4: p1 to p3 carry 12 significant bits each (k * p exact for
  // |k| < 2^12); a fourth part, as three leave a relative error of 1e-6 in cos x near 3 pi/2.
  static constexpr float p1 = 0x1.92p+0f;
  static constexpr float p2 = 0x1.fb4p-12f;
  static constexpr float p3 = 0x1.444p-24f;
  static constexpr float p4 = 0x1.68c234p-39f;
  static float reduce(float x, float k) noexcept { return (((x - k * p1) - k * p2) - k * p3) - k * p4; }
  static float sin_poly(float r, float r2) noexcept {  // r - r^3/3! + ... + r^11/11!
    const float p =
        -1.0f / 6.0f + r2 * (1.0f / 120.0f + r2 * (-1.0f / 5040.0f + r2 * (1.0f / 362880.0f + r2 * (-1.0f / 39916800.0f))));
    return r + (r * r2) * p;
  }
  static float cos_poly(float r2) noexcept {  // 1 - r^2/2! + ... + r^10/10!
    const float p = 1.0f / 24.0f + r2 * (-1.0f / 720.0f + r2 * (1.0f / 40320.0f + r2 * (-1.0f / 3628800.0f)));
    const float h = 0.5f * r2, w = 1.0f - h;
    return w + (((1.0f - w) - h) + (r2 * r2) * p);
  }
};

/// Nearest integer to x * 2/pi (|x| within the fast range).
template <typename Scalar>
inline int quadrant(const Scalar& x) noexcept {
  const Scalar q = x * Kernel<Scalar>::two_over_pi;
  return static_cast<int>(q < Scalar(0) ? q - Scalar(0.5) : q + Scalar(0.5));
}

/// sin and cos of x = k pi/2 + r from sin r and cos r (k & 3 is k mod 4, negative k too).
template <typename Scalar>
inline void place(int k, const Scalar& sr, const Scalar& cr, Scalar& s, Scalar& c) noexcept {
  switch (k & 3) {
    case 0: s = sr; c = cr; break;
    case 1: s = cr; c = -sr; break;
    case 2: s = -sr; c = -cr; break;
    default: s = -cr; c = sr; break;
  }
}

template <typename Scalar>
inline bool in_fast_range(const Scalar& x) noexcept {  // NaN fails both tests
  return x <= Kernel<Scalar>::max_arg && -Kernel<Scalar>::max_arg <= x;
}

#if defined(__SSE2__)
/// The constants of Kernel<double>, each twice, 16-byte aligned, read as one memory operand
/// of a packed instruction. Not const on purpose: for a constant it can see, GCC builds the
/// pair from a scalar (two instructions) instead of reading it. Never written.
struct PairConstants {
  alignas(16) double v[23][2];
};
inline PairConstants pair_constants = {{
    {Kernel<double>::p1, Kernel<double>::p1},
    {Kernel<double>::p2, Kernel<double>::p2},
    {Kernel<double>::p3, Kernel<double>::p3},
    // sin_poly, innermost first
    {1.0 / 355687428096000.0, 1.0 / 355687428096000.0},
    {-1.0 / 1307674368000.0, -1.0 / 1307674368000.0},
    {1.0 / 6227020800.0, 1.0 / 6227020800.0},
    {-1.0 / 39916800.0, -1.0 / 39916800.0},
    {1.0 / 362880.0, 1.0 / 362880.0},
    {-1.0 / 5040.0, -1.0 / 5040.0},
    {1.0 / 120.0, 1.0 / 120.0},
    {-1.0 / 6.0, -1.0 / 6.0},
    // cos_poly, innermost first
    {1.0 / 20922789888000.0, 1.0 / 20922789888000.0},
    {-1.0 / 87178291200.0, -1.0 / 87178291200.0},
    {1.0 / 479001600.0, 1.0 / 479001600.0},
    {-1.0 / 3628800.0, -1.0 / 3628800.0},
    {1.0 / 40320.0, 1.0 / 40320.0},
    {-1.0 / 720.0, -1.0 / 720.0},
    {1.0 / 24.0, 1.0 / 24.0},
    {0.5, 0.5},
    {1.0, 1.0},
    {Kernel<double>::two_over_pi, Kernel<double>::two_over_pi},
    {-0.0, -0.0},  // the sign bit
    {Kernel<double>::max_arg, Kernel<double>::max_arg},
}};

/// Kernel<double> on a pair in one SSE2 register (both in the fast range).
/// false (nothing written) unless both are in the fast range.
inline bool sin_cos_pair(double x0, double x1, double& s0, double& c0, double& s1, double& c1) noexcept {
  const auto c = [](int i) { return _mm_load_pd(pair_constants.v[i]); };
  __m128d r = _mm_set_pd(x1, x0);
  // As in_fast_range(): |x| <= max_arg in both lanes (NaN compares false).
  if (_mm_movemask_pd(_mm_cmple_pd(_mm_andnot_pd(c(21), r), c(22))) != 3) return false;
  // As quadrant(): q = x 2/pi, k = q + copysign(0.5, q) truncated.
  const __m128d x2pi = _mm_mul_pd(r, c(20));
  const __m128i ki = _mm_cvttpd_epi32(_mm_add_pd(x2pi, _mm_or_pd(c(18), _mm_and_pd(x2pi, c(21)))));
  const __m128d k = _mm_cvtepi32_pd(ki);
  r = _mm_sub_pd(r, _mm_mul_pd(k, c(0)));  // as Kernel<double>::reduce
  r = _mm_sub_pd(r, _mm_mul_pd(k, c(1)));
  r = _mm_sub_pd(r, _mm_mul_pd(k, c(2)));
  const __m128d r2 = _mm_mul_pd(r, r);
  // As Kernel<double>::sin_poly: Horner, coefficient + r2 * (...), innermost first.
  __m128d p = c(3);
  p = _mm_add_pd(c(4), _mm_mul_pd(r2, p));
  p = _mm_add_pd(c(5), _mm_mul_pd(r2, p));
  p = _mm_add_pd(c(6), _mm_mul_pd(r2, p));
  p = _mm_add_pd(c(7), _mm_mul_pd(r2, p));
  p = _mm_add_pd(c(8), _mm_mul_pd(r2, p));
  p = _mm_add_pd(c(9), _mm_mul_pd(r2, p));
  p = _mm_add_pd(c(10), _mm_mul_pd(r2, p));
  const __m128d sr = _mm_add_pd(r, _mm_mul_pd(_mm_mul_pd(r, r2), p));
  // As Kernel<double>::cos_poly.
  __m128d q = c(11);
  q = _mm_add_pd(c(12), _mm_mul_pd(r2, q));
  q = _mm_add_pd(c(13), _mm_mul_pd(r2, q));
  q = _mm_add_pd(c(14), _mm_mul_pd(r2, q));
  q = _mm_add_pd(c(15), _mm_mul_pd(r2, q));
  q = _mm_add_pd(c(16), _mm_mul_pd(r2, q));
  q = _mm_add_pd(c(17), _mm_mul_pd(r2, q));
  const __m128d h = _mm_mul_pd(c(18), r2);
  const __m128d w = _mm_sub_pd(c(19), h);
  const __m128d cr = _mm_add_pd(w, _mm_add_pd(_mm_sub_pd(_mm_sub_pd(c(19), w), h), _mm_mul_pd(_mm_mul_pd(r2, r2), q)));
  // As place(), lane by lane without branches: odd k swaps sr and cr; bit 1 of k negates
  // the sine, bit 1 of k + 1 the cosine.
  const __m128i k64 = _mm_unpacklo_epi32(ki, ki);  // each 64-bit lane: k in its low half
  const __m128i one = _mm_set1_epi32(1);
  const __m128d swap = _mm_castsi128_pd(_mm_cmpeq_epi32(_mm_and_si128(k64, one), one));
  const __m128i bit1 = _mm_set_epi32(0, 2, 0, 2);
  const __m128d neg_s = _mm_castsi128_pd(_mm_slli_epi64(_mm_and_si128(k64, bit1), 62));
  const __m128d neg_c = _mm_castsi128_pd(_mm_slli_epi64(_mm_and_si128(_mm_add_epi64(k64, _mm_set_epi32(0, 1, 0, 1)), bit1), 62));
  const __m128d sv = _mm_xor_pd(_mm_or_pd(_mm_and_pd(swap, cr), _mm_andnot_pd(swap, sr)), neg_s);
  const __m128d cv = _mm_xor_pd(_mm_or_pd(_mm_and_pd(swap, sr), _mm_andnot_pd(swap, cr)), neg_c);
  _mm_storel_pd(&s0, sv);
  _mm_storeh_pd(&s1, sv);
  _mm_storel_pd(&c0, cv);
  _mm_storeh_pd(&c1, cv);
  return true;
}
#endif

}  // namespace trig_detail

/// s = sin x, c = cos x (x in rad). See the file comment for the method, range and accuracy.
template <typename Scalar>
inline void sin_cos(const Scalar& x, Scalar& s, Scalar& c) noexcept {
  using K = trig_detail::Kernel<Scalar>;
  if constexpr (K::enabled) {
    if (trig_detail::in_fast_range(x)) {
      const int k = trig_detail::quadrant(x);
      const Scalar r = K::reduce(x, static_cast<Scalar>(k));
      const Scalar r2 = r * r;
      trig_detail::place(k, K::sin_poly(r, r2), K::cos_poly(r2), s, c);
      return;
    }
  }
  using std::cos;
  using std::sin;
  s = sin(x);
  c = cos(x);
}

/// The same for two angles at once: s_i = sin x_i, c_i = cos x_i. For double on SSE2 (every
/// x86-64) the reduction and both series run on the pair in one 128-bit register, so the
/// pair costs little more than one angle; elsewhere, two calls of the one-angle form. The
/// operations are those of the one-angle form in the same order, lane by lane (equal bit
/// for bit, unless the compiler contracts the one-angle form into fused multiply-adds).
template <typename Scalar>
inline void sin_cos(const Scalar& x0, const Scalar& x1, Scalar& s0, Scalar& c0, Scalar& s1, Scalar& c1) noexcept {
#if defined(__SSE2__)
  if constexpr (std::is_same<Scalar, double>::value) {
    if (trig_detail::sin_cos_pair(x0, x1, s0, c0, s1, c1)) return;
  }
#endif
  sin_cos(x0, s0, c0);
  sin_cos(x1, s1, c1);
}

}  // namespace poise
