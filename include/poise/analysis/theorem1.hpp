// SPDX-License-Identifier: MIT
#pragma once

/// @file theorem1.hpp
/// Theorem 1 of Section II as code: the local stability of the single-link ankle balance
/// under the integral-CoP law, in its force form (eq. 4) and its CoP form (eq. 17).
///
/// Model. Eq. (1): I thetaddot = A L sin(theta - theta_f) + tau, with the massless foot's
/// contact forces (eqs. 10-12) F_H - F_T = tau / l. Law (4):
///   tau = -K_d thetadot + K_p (theta_d - theta) + K_f tau_f,  tau_f' = F_H - F_T = tau / l.
/// Law (17) (CoP form, P = -tau / Fbar by eq. 16):
///   tau = -K_d thetadot + K_p (theta_d - theta) + K_fP tau_fP,  tau_fP' = P_d - P = tau / Fbar,
/// which is law (4) with K_f = K_fP l / Fbar (exactly, for a constant normal force Fbar).
///
/// Linearised about the stationary state (eq. 14: tau = 0, theta = theta_f, F_H = F_T,
/// K_f tau_f = K_p (theta_f - theta_d)), with state (Delta theta, thetadot, Delta tau_f), the
/// characteristic polynomial is (reconstructed eq. 15, derived in docs/theory.md)
///   I l s^3 + (K_d l - K_f I) s^2 + l (K_p - A L) s + K_f A L.
/// With I l > 0 its Routh-Hurwitz conditions are c2 > 0, c0 > 0, c2 c1 > c3 c0, i.e.
///   c0 > 0            <=> K_f > 0                                      (part of 6)
///   c2 > 0            <=> l K_d / I > K_f                              (part of 6)
///   c2 c1 > c3 c0     <=> (K_d l - K_f I)(K_p - A L) > I K_f A L
///                     <=> (K_d l - K_f I) K_p > K_d l A L               (7)
/// and (5) K_p > A L follows from (6)-(7) (A L > 0 holds for a valid plant). So (5)-(7)
/// together are necessary and sufficient for local asymptotic stability.
///
/// CoP form. Substituting K_f = K_fP l / Fbar (l, Fbar > 0) and multiplying by Fbar / l > 0:
///   (6) <=> 0 < K_fP < Fbar K_d / I,
///   (7) <=> (Fbar K_d - K_fP I) K_p > Fbar K_d A L   (l cancels),
///   (5) unchanged: K_p > A L.
/// `analyze_theorem1` evaluates these CoP-form expressions directly when the gains are in
/// the CoP form (the unit tests check that they agree with (5)-(7) after the substitution).
///
/// Off the hot path, but noexcept and allocation-free (fixed-size Eigen only). The roots of
/// the cubic are computed in closed form (a bracketed Newton search for one real root,
/// deflation to a quadratic, Newton polishing), internally in at least double precision.

#include <poise/core/scalar.hpp>
#include <poise/core/validation.hpp>

#include <Eigen/Core>

#include <cmath>
#include <complex>
#include <limits>
#include <type_traits>

namespace poise {

/// A and theta_f of eqs. (2)-(3) for a constant external force at the CoM.
template <typename Scalar>
struct Theorem1EffectiveWeight {
  Scalar effective_weight = Scalar(0);   ///< A [N], eq. (2)
  Scalar equilibrium_angle = Scalar(0);  ///< theta_f [rad], eq. (3)
};

/// The single-link plant of eq. (1) on a massless foot with edges at -l (heel) and +l (toe).
/// Defaults: the paper's robot (Section IV.E: M = 2.5 kg body, two legs of 1.25 kg) lumped
/// into one link of 5 kg with its CoM 0.15 m above the support ankle (body CoM at the hip,
/// L = 0.2 m; each leg CoM 0.1 m above its foot), a point mass (I = M L^2), on flat ground,
/// with the sole's half length l = l_f = 0.02 m.
template <typename Scalar>
struct Theorem1Plant {
  Scalar inertia = Scalar(0.1125);          ///< I [kg m^2], body inertia about the ankle, > 0
  Scalar com_height = Scalar(0.15);         ///< L [m], ankle to body CoM, > 0
  Scalar effective_weight = Scalar(49.05);  ///< A [N], eq. (2), > 0
  Scalar half_foot_length = Scalar(0.02);   ///< l [m], ankle to heel and to toe, > 0
  Scalar normal_force = Scalar(49.05);      ///< Fbar = F_H + F_T [N], static normal load, > 0
  Scalar equilibrium_angle = Scalar(0);     ///< theta_f [rad], eq. (3), finite

  /// A and theta_f from the body mass M [kg], gravity g [m/s^2] and the constant external
  /// force at the CoM (F_x along +x [N], F_y upward [N], as in eq. 1).
  static Theorem1EffectiveWeight<Scalar> effective_weight_from(const Scalar& mass,
                                                               const Scalar& gravity,
                                                               const Scalar& force_x,
                                                               const Scalar& force_y) noexcept {
    using std::atan2;
    using std::sqrt;
    const Scalar vertical = mass * gravity - force_y;
    Theorem1EffectiveWeight<Scalar> w;
    w.effective_weight = sqrt(vertical * vertical + force_x * force_x);  // Eq. (2): A
    w.equilibrium_angle = atan2(Scalar(-force_x), vertical);  // Eq. (3): sin, cos of theta_f
    return w;
  }

  /// A full plant from physical data: body mass M [kg], gravity g [m/s^2], external force
  /// (F_x, F_y) [N], inertia I [kg m^2], CoM height L [m], half foot length l [m] and foot
  /// mass m [kg]. The static normal load is Fbar = (M + m) g - F_y (eqs. 10-11 at rest).
  static Theorem1Plant from_external_force(const Scalar& mass, const Scalar& gravity,
                                           const Scalar& force_x, const Scalar& force_y,
                                           const Scalar& inertia, const Scalar& com_height,
                                           const Scalar& half_foot_length,
                                           const Scalar& foot_mass = Scalar(0)) noexcept {
    const Theorem1EffectiveWeight<Scalar> w =
        effective_weight_from(mass, gravity, force_x, force_y);
    Theorem1Plant p;
    p.inertia = inertia;
    p.com_height = com_height;
    p.effective_weight = w.effective_weight;
    p.half_foot_length = half_foot_length;
    p.normal_force = (mass + foot_mass) * gravity - force_y;  // Eqs. (10)-(11): F_H + F_T
    p.equilibrium_angle = w.equilibrium_angle;
    return p;
  }

  /// Reports every invalid field ("plant.<name>").
  ValidationReport validate() const noexcept {
    ValidationReport r;
    r.require(is_finite(inertia) && inertia > Scalar(0), "plant.inertia",
              "must be finite and > 0");
    r.require(is_finite(com_height) && com_height > Scalar(0), "plant.com_height",
              "must be finite and > 0");
    r.require(is_finite(effective_weight) && effective_weight > Scalar(0),
              "plant.effective_weight", "must be finite and > 0");
    r.require(is_finite(half_foot_length) && half_foot_length > Scalar(0),
              "plant.half_foot_length", "must be finite and > 0");
    r.require(is_finite(normal_force) && normal_force > Scalar(0), "plant.normal_force",
              "must be finite and > 0");
    r.require(is_finite(equilibrium_angle), "plant.equilibrium_angle", "must be finite");
    return r;
  }
};

/// Which integrand the law integrates.
enum class Theorem1ErrorForm {
  force,  ///< eq. (4): e = F_H - F_T [N]; kf in [N m/(N s)]
  cop,    ///< eq. (17): e = P_d - P [m] (P from the ankle toward the toe); kf = K_fP [N m/(m s)]
};

/// Gains of law (4) or (17). Any finite values are accepted (negative ones too: the analysis
/// then reports instability).
template <typename Scalar>
struct Theorem1Gains {
  using ErrorForm = Theorem1ErrorForm;

  Scalar kp = Scalar(500);  ///< K_p [N m/rad]
  Scalar kd = Scalar(30);   ///< K_d [N m s/rad]
  Scalar kf = Scalar(1);    ///< K_f [N m/(N s)] (force form) or K_fP [N m/(m s)] (CoP form)
  ErrorForm form = ErrorForm::force;  ///< integrand of the law
  Scalar theta_d = Scalar(0);  ///< theta_d [rad], reference angle (stationary state only)

  /// Reports every invalid field ("gains.<name>").
  ValidationReport validate() const noexcept {
    ValidationReport r;
    r.require(is_finite(kp), "gains.kp", "must be finite");
    r.require(is_finite(kd), "gains.kd", "must be finite");
    r.require(is_finite(kf), "gains.kf", "must be finite");
    r.require(form == ErrorForm::force || form == ErrorForm::cop, "gains.form",
              "must be force or cop");
    r.require(is_finite(theta_d), "gains.theta_d", "must be finite");
    return r;
  }
};

/// Outcome of analyze_theorem1. Every field is finite. When `valid` is false (invalid plant
/// or gains) every condition is false and every number is zero.
template <typename Scalar>
struct Theorem1Result {
  using Complex = std::complex<Scalar>;

  bool valid = false;       ///< plant and gains passed validate()
  bool condition5 = false;  ///< (5): K_p > A L > 0
  bool condition6 = false;  ///< (6): l K_d / I > K_f > 0 (CoP form: Fbar K_d / I > K_fP > 0)
  bool condition7 = false;  ///< (7): (K_d l - K_f I) K_p > K_d l A L (CoP form: (Fbar K_d -
                            ///< K_fP I) K_p > Fbar K_d A L)
  bool stable = false;      ///< (5) && (6) && (7): necessary and sufficient (Routh-Hurwitz)
  bool poles_valid = false;  ///< the poles were computed (false only on overflow)

  /// Eq. (15) coefficients, highest power first: [I l, K_d l - K_f I, l (K_p - A L), K_f A L]
  /// (K_f the force-form gain, see `kf_force`).
  Eigen::Matrix<Scalar, 4, 1> coefficients = Eigen::Matrix<Scalar, 4, 1>::Zero();
  /// The three closed-loop poles [1/s], sorted by real part, then imaginary part (ascending).
  Eigen::Matrix<Complex, 3, 1> poles = Eigen::Matrix<Complex, 3, 1>::Zero();
  Scalar max_real_part = Scalar(0);  ///< [1/s] largest real part of the poles

  Scalar kf_force = Scalar(0);  ///< K_f [N m/(N s)] of eq. (4) (CoP form: K_fP l / Fbar)

  // Stationary state, eq. (14).
  Scalar stationary_angle = Scalar(0);  ///< theta = theta_f [rad]
  /// K_f tau_f = K_p (theta_f - theta_d) [N m]: the integral torque u_i of IntegralCopLaw.
  Scalar stationary_integral_torque = Scalar(0);
  /// tau_f = K_p (theta_f - theta_d) / K_f: [N s] (force form) or [m s] (CoP form); 0 if K_f = 0.
  Scalar stationary_tau_f = Scalar(0);
  Scalar stationary_heel_force = Scalar(0);  ///< F_H = Fbar / 2 [N]
  Scalar stationary_toe_force = Scalar(0);   ///< F_T = Fbar / 2 [N]
};

namespace detail {
namespace theorem1 {

/// Working precision: at least double.
template <typename Scalar>
using Work = typename std::conditional<(std::numeric_limits<Scalar>::digits <
                                        std::numeric_limits<double>::digits),
                                       double, Scalar>::type;

/// Horner evaluation of the monic cubic t^3 + a t^2 + b t + c and its derivative.
template <typename T>
inline void monic_cubic_eval(const T& a, const T& b, const T& c, const T& t, T& f,
                             T& df) noexcept {
  f = ((t + a) * t + b) * t + c;
  df = (T(3) * t + T(2) * a) * t + b;
}

template <typename T>
inline std::complex<T> monic_cubic_eval(const T& a, const T& b, const T& c,
                                        const std::complex<T>& t) noexcept {
  return ((t + a) * t + b) * t + c;
}

template <typename T>
inline std::complex<T> monic_cubic_derivative(const T& a, const T& b,
                                              const std::complex<T>& t) noexcept {
  return (T(3) * t + T(2) * a) * t + b;
}

/// One real root of t^3 + a t^2 + b t + c with |a|, |b|, |c| <= 1 (all roots in |t| <= 2,
/// Fujiwara's bound): safeguarded Newton iteration on the bracket [-3, 3].
template <typename T>
inline T real_root_of_scaled_cubic(const T& a, const T& b, const T& c) noexcept {
  using std::abs;
  T lo = T(-3);  // f(lo) < 0
  T hi = T(3);   // f(hi) > 0
  T t = T(0);
  T f = T(0);
  T df = T(0);
  monic_cubic_eval(a, b, c, t, f, df);
  if (f == T(0)) return t;
  if (f < T(0)) lo = t; else hi = t;
  for (int it = 0; it < 200; ++it) {
    T next = df != T(0) ? T(t - f / df) : t;
    if (!(lo < next && next < hi)) next = lo + (hi - lo) / T(2);  // bisection fallback
    if (next == t) break;  // no representable progress: converged
    t = next;
    monic_cubic_eval(a, b, c, t, f, df);
    if (f == T(0)) break;
    if (f < T(0)) lo = t; else hi = t;
    if (hi - lo <= std::numeric_limits<T>::epsilon() * abs(t)) break;
  }
  return t;
}

/// Up to three Newton polishing steps on the monic cubic, each kept only if it is small
/// (a refinement, not a jump to another root) and the residual drops.
template <typename T>
inline std::complex<T> polish_root(const T& a, const T& b, const T& c,
                                   std::complex<T> z) noexcept {
  using std::abs;
  std::complex<T> fz = monic_cubic_eval(a, b, c, z);
  for (int it = 0; it < 3; ++it) {
    const std::complex<T> d = monic_cubic_derivative(a, b, z);
    if (d == std::complex<T>(T(0), T(0))) break;
    const std::complex<T> step = fz / d;
    if (!(abs(step) <= T(0.01) * abs(z))) break;
    const std::complex<T> next = z - step;
    const std::complex<T> fn = monic_cubic_eval(a, b, c, next);
    if (!(abs(fn) < abs(fz))) break;
    z = next;
    fz = fn;
  }
  return z;
}

/// Roots of c3 s^3 + c2 s^2 + c1 s + c0 (c3 > 0). Returns false if they are not finite.
template <typename T>
inline bool cubic_roots(const T& c3, const T& c2, const T& c1, const T& c0,
                        std::complex<T> (&roots)[3]) noexcept {
  using std::abs;
  using std::cbrt;
  using std::sqrt;
  const T a0 = c2 / c3;
  const T b0 = c1 / c3;
  const T d0 = c0 / c3;
  // Scale s = sigma t so that every coefficient of the monic cubic in t is at most 1.
  const T sigma_a = abs(a0);
  const T sigma_b = sqrt(abs(b0));
  const T sigma_c = cbrt(abs(d0));
  T sigma = sigma_a;
  if (sigma < sigma_b) sigma = sigma_b;
  if (sigma < sigma_c) sigma = sigma_c;
  if (!is_finite(sigma)) return false;
  if (sigma == T(0)) {  // s^3 = 0
    for (auto& r : roots) r = std::complex<T>(T(0), T(0));
    return true;
  }
  const T a = a0 / sigma;
  const T b = (b0 / sigma) / sigma;
  const T c = ((d0 / sigma) / sigma) / sigma;
  const T r = real_root_of_scaled_cubic(a, b, c);
  // Deflation: t^3 + a t^2 + b t + c = (t - r)(t^2 + p1 t + p0).
  const T p1 = a + r;
  T p0 = r != T(0) ? T(-c / r) : b;
  if (!is_finite(p0)) p0 = b + r * p1;
  std::complex<T> z[3];
  z[0] = std::complex<T>(r, T(0));
  const T disc = p1 * p1 - T(4) * p0;
  if (disc < T(0)) {
    const T re = -p1 / T(2);
    const T im = sqrt(-disc) / T(2);
    z[1] = std::complex<T>(re, -im);
    z[2] = std::complex<T>(re, im);
  } else {
    const T q = -(p1 + (p1 < T(0) ? T(-sqrt(disc)) : sqrt(disc))) / T(2);
    const T x1 = q;
    const T x2 = q != T(0) ? T(p0 / q) : T(0);
    z[1] = std::complex<T>(x1, T(0));
    z[2] = std::complex<T>(x2, T(0));
  }
  z[0] = polish_root(a, b, c, z[0]);
  z[1] = polish_root(a, b, c, z[1]);
  if (disc < T(0)) {
    z[1] = std::complex<T>(z[1].real(), -abs(z[1].imag()));
    z[2] = std::conj(z[1]);  // keep the pair exactly conjugate
  } else {
    z[2] = polish_root(a, b, c, z[2]);
  }
  for (int i = 0; i < 3; ++i) {
    roots[i] = z[i] * sigma;
    if (!is_finite(roots[i].real()) || !is_finite(roots[i].imag())) return false;
  }
  // Sort by real part, then imaginary part.
  for (int i = 0; i < 3; ++i) {
    for (int j = i + 1; j < 3; ++j) {
      const bool swap = roots[j].real() < roots[i].real() ||
                        (roots[j].real() == roots[i].real() && roots[j].imag() < roots[i].imag());
      if (swap) {
        const std::complex<T> tmp = roots[i];
        roots[i] = roots[j];
        roots[j] = tmp;
      }
    }
  }
  return true;
}

}  // namespace theorem1
}  // namespace detail

/// Theorem 1 for `plant` under `gains`: conditions (5)-(7), the cubic of eq. (15), its poles
/// and the stationary state of eq. (14). noexcept and allocation-free.
template <typename Scalar>
Theorem1Result<Scalar> analyze_theorem1(const Theorem1Plant<Scalar>& plant,
                                        const Theorem1Gains<Scalar>& gains) noexcept {
  static_assert(std::is_floating_point<Scalar>::value,
                "poise analyze_theorem1: Scalar must be a floating-point type");
  using W = detail::theorem1::Work<Scalar>;
  Theorem1Result<Scalar> res;
  if (!plant.validate().ok() || !gains.validate().ok()) return res;
  res.valid = true;

  const W inertia = W(plant.inertia);
  const W length = W(plant.com_height);
  const W weight = W(plant.effective_weight);
  const W half_foot = W(plant.half_foot_length);
  const W normal = W(plant.normal_force);
  const W kp = W(gains.kp);
  const W kd = W(gains.kd);
  const W kf = W(gains.kf);
  const W gravity_stiffness = weight * length;  // A L [N m/rad]
  const bool cop_form = gains.form == Theorem1ErrorForm::cop;

  // Linearised force-form integral gain: K_f = K_fP l / Fbar for the CoP form (eq. 17).
  const W kf_force = cop_form ? W(kf * half_foot / normal) : kf;

  // Theorem 1, in the form of the gains.
  res.condition5 = kp > gravity_stiffness && gravity_stiffness > W(0);  // Eq. (5)
  if (cop_form) {
    // Eq. (6), CoP form: 0 < K_fP < Fbar K_d / I
    res.condition6 = normal * kd / inertia > kf && kf > W(0);
    // Eq. (7), CoP form: (Fbar K_d - K_fP I) K_p > Fbar K_d A L
    res.condition7 = (normal * kd - kf * inertia) * kp > normal * kd * gravity_stiffness;
  } else {
    // Eq. (6): l K_d / I > K_f > 0
    res.condition6 = half_foot * kd / inertia > kf && kf > W(0);
    // Eq. (7): (K_d l - K_f I) K_p > K_d l A L
    res.condition7 = (kd * half_foot - kf * inertia) * kp > kd * half_foot * gravity_stiffness;
  }
  res.stable = res.condition5 && res.condition6 && res.condition7;

  // Eq. (15): I l s^3 + (K_d l - K_f I) s^2 + l (K_p - A L) s + K_f A L.
  const W c3 = inertia * half_foot;
  const W c2 = kd * half_foot - kf_force * inertia;
  const W c1 = half_foot * (kp - gravity_stiffness);
  const W c0 = kf_force * gravity_stiffness;
  res.coefficients << Scalar(c3), Scalar(c2), Scalar(c1), Scalar(c0);
  res.kf_force = Scalar(kf_force);

  std::complex<W> roots[3];
  res.poles_valid = detail::theorem1::cubic_roots(c3, c2, c1, c0, roots);
  if (res.poles_valid) {
    W max_re = roots[0].real();
    for (int i = 0; i < 3; ++i) {
      res.poles(i) = std::complex<Scalar>(Scalar(roots[i].real()), Scalar(roots[i].imag()));
      if (max_re < roots[i].real()) max_re = roots[i].real();
    }
    res.max_real_part = Scalar(max_re);
    if (!all_finite(res.poles.real()) || !all_finite(res.poles.imag()) ||
        !is_finite(res.max_real_part)) {
      // Representable in W but not in Scalar.
      res.poles_valid = false;
      res.poles.setZero();
      res.max_real_part = Scalar(0);
    }
  }
  if (!all_finite(res.coefficients)) res.coefficients.setZero();

  // Eq. (14): stationary state tau = 0, theta = theta_f, F_H = F_T.
  const W integral_torque = kp * (W(plant.equilibrium_angle) - W(gains.theta_d));
  res.stationary_angle = plant.equilibrium_angle;
  res.stationary_integral_torque = finite_or(Scalar(integral_torque), Scalar(0));
  res.stationary_tau_f = kf != W(0) ? finite_or(Scalar(integral_torque / kf), Scalar(0))
                                    : Scalar(0);  // Eq. (14): tau_f = K_p (theta_f - theta_d) / K_f
  res.stationary_heel_force = Scalar(normal / W(2));  // Eq. (14) with (10)-(11): F_H = Fbar / 2
  res.stationary_toe_force = Scalar(normal / W(2));
  return res;
}

}  // namespace poise
