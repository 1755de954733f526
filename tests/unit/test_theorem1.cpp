// SPDX-License-Identifier: MIT
// Theorem 1 (Section II): conditions (5)-(7), the cubic of eq. (15) and its poles, checked
// against the eigenvalues of a closed-loop state matrix built here from eq. (1), law (4)/(17)
// and eqs. (10)-(12), and against hand calculations.
#include <doctest/doctest.h>

#include <poise/analysis/theorem1.hpp>

#include <Eigen/Dense>

#include <algorithm>
#include <cmath>
#include <complex>
#include <random>
#include <type_traits>

namespace {

using Complex = std::complex<double>;

/// Linearisation of eq. (1) with law (4) about theta_f, state x = (Delta theta, thetadot,
/// Delta tau_f):
///   Delta theta'  = thetadot
///   thetadot'     = (A L Delta theta - K_d thetadot - K_p Delta theta + K_f Delta tau_f) / I
///   Delta tau_f'  = F_H - F_T = tau / l                           (eqs. 10-12, massless foot)
///                 = (-K_p Delta theta - K_d thetadot + K_f Delta tau_f) / l
Eigen::Matrix3d force_form_matrix(double inertia, double al, double half_foot, double kp,
                                  double kd, double kf) {
  Eigen::Matrix3d a;
  a << 0.0, 1.0, 0.0,                                         //
      (al - kp) / inertia, -kd / inertia, kf / inertia,       //
      -kp / half_foot, -kd / half_foot, kf / half_foot;
  return a;
}

/// Law (17): tau_fP' = P_d - P with P = -tau / Fbar (eq. 16), so the third row is tau / Fbar.
Eigen::Matrix3d cop_form_matrix(double inertia, double al, double normal, double kp, double kd,
                                double kfp) {
  Eigen::Matrix3d a;
  a << 0.0, 1.0, 0.0,                                         //
      (al - kp) / inertia, -kd / inertia, kfp / inertia,      //
      -kp / normal, -kd / normal, kfp / normal;
  return a;
}

Eigen::Matrix<Complex, 3, 1> eigenvalues_of(const Eigen::Matrix3d& a) {
  Eigen::EigenSolver<Eigen::Matrix3d> es(a, false);
  REQUIRE(es.info() == Eigen::Success);
  return es.eigenvalues();
}

double max_real(const Eigen::Matrix<Complex, 3, 1>& v) {
  return std::max(v(0).real(), std::max(v(1).real(), v(2).real()));
}

double max_abs(const Eigen::Matrix<Complex, 3, 1>& v) {
  return std::max(std::abs(v(0)), std::max(std::abs(v(1)), std::abs(v(2))));
}

/// Largest distance between the library's poles and the reference eigenvalues under the best
/// pairing (all 6 permutations), so that near-ties in the sort order cannot matter.
template <typename T>
double pole_mismatch(const Eigen::Matrix<std::complex<T>, 3, 1>& poles,
                     const Eigen::Matrix<Complex, 3, 1>& ref) {
  int perm[3] = {0, 1, 2};
  double best = 1e300;
  do {
    double worst = 0.0;
    for (int i = 0; i < 3; ++i) {
      const Complex p(double(poles(i).real()), double(poles(i).imag()));
      worst = std::max(worst, std::abs(p - ref(perm[i])));
    }
    best = std::min(best, worst);
  } while (std::next_permutation(perm, perm + 3));
  return best;
}

template <typename T>
struct Tol;
template <>
struct Tol<float> {
  static constexpr double pole = 2e-5;    // relative to the largest |pole|
  static constexpr double coeff = 2e-6;   // relative to the coefficient's natural magnitude
};
template <>
struct Tol<double> {
  static constexpr double pole = 1e-7;
  static constexpr double coeff = 1e-11;
};

}  // namespace

// CHECKs that cost nothing when they pass (thousands of cases per test).
#define POISE_EXPECT(cond)  \
  do {                      \
    if (!(cond)) CHECK(cond); \
  } while (false)
#define POISE_EXPECT_MSG(cond, ...)                 \
  do {                                              \
    if (!(cond)) CHECK_MESSAGE(cond, __VA_ARGS__); \
  } while (false)

TEST_CASE_TEMPLATE("theorem1: random plants and gains agree with closed-loop eigenvalues", T,
                   float, double) {
  std::mt19937 rng(20080617u);
  std::uniform_real_distribution<double> u01(0.0, 1.0);
  auto log_uniform = [&](double lo, double hi) {
    return lo * std::pow(hi / lo, u01(rng));
  };

  int stable_count = 0;
  int unstable_count = 0;
  int skipped = 0;
  int complex_count = 0;
  int cop_checked = 0;
  int cop_eigen_checked = 0;
  int cop_stable = 0;
  double worst_pole = 0.0;
  // Eigen's solver is slow in Debug builds: 5000 cases in double, 1000 in float.
  const int cases = std::is_same<T, double>::value ? 5000 : 1000;
  for (int n = 0; n < cases; ++n) {
    poise::Theorem1Plant<T> plant;
    plant.inertia = T(log_uniform(0.005, 5.0));
    plant.com_height = T(log_uniform(0.05, 1.2));
    plant.effective_weight = T(log_uniform(2.0, 800.0));
    plant.half_foot_length = T(log_uniform(0.01, 0.15));
    plant.normal_force = T(plant.effective_weight * T(log_uniform(0.7, 1.5)));
    const double inertia = double(plant.inertia);
    const double al = double(plant.effective_weight) * double(plant.com_height);
    const double hf = double(plant.half_foot_length);
    const double fbar = double(plant.normal_force);

    // Gains on the natural scales of the plant, a fraction of them negative, so that about
    // half the cases are stable and every condition fails in some of them.
    const double kd_scale = std::sqrt(inertia * al);
    poise::Theorem1Gains<T> g;
    g.kp = T(al * (-0.5 + 6.0 * u01(rng)));
    g.kd = T(kd_scale * (-1.0 + 12.0 * u01(rng)));
    g.kf = T(hf / inertia * kd_scale * (-0.3 + 3.0 * u01(rng)));
    g.form = poise::Theorem1ErrorForm::force;
    const double kp = double(g.kp);
    const double kd = double(g.kd);
    const double kf = double(g.kf);

    const auto res = poise::analyze_theorem1(plant, g);
    REQUIRE(res.valid);
    REQUIRE(res.poles_valid);

    const auto eig = eigenvalues_of(force_form_matrix(inertia, al, hf, kp, kd, kf));
    const double re_max = max_real(eig);
    const double scale = max_abs(eig);
    if (std::abs(eig(0).imag()) + std::abs(eig(1).imag()) + std::abs(eig(2).imag()) > 0.0)
      ++complex_count;

    // (a) Theorem 1 classifies exactly as the eigenvalues do, away from the boundary.
    if (std::abs(re_max) > 1e-6 * scale) {
      POISE_EXPECT_MSG(res.stable == (re_max < 0.0), "case ", n, " max Re = ", re_max);
      (re_max < 0.0 ? stable_count : unstable_count) += 1;
    } else {
      ++skipped;
    }
    // (5) is implied by (6) and (7) (paper typo list, item 5).
    if (res.condition6 && res.condition7) POISE_EXPECT(res.condition5);
    POISE_EXPECT(res.stable == (res.condition5 && res.condition6 && res.condition7));

    // (b) The poles are the eigenvalues.
    const double mismatch = pole_mismatch<T>(res.poles, eig);
    worst_pole = std::max(worst_pole, mismatch / scale);
    POISE_EXPECT_MSG(mismatch <= Tol<T>::pole * scale, "case ", n, " mismatch ", mismatch);
    POISE_EXPECT(std::abs(double(res.max_real_part) - re_max) <= Tol<T>::pole * scale);

    // The coefficients of eq. (15), normalised by I l, are those of det(sI - A):
    // s^3 - tr(A) s^2 + (sum of principal 2x2 minors) s - det(A).
    const Eigen::Matrix3d a = force_form_matrix(inertia, al, hf, kp, kd, kf);
    const double tr = a.trace();
    const double minors = a(0, 0) * a(1, 1) - a(0, 1) * a(1, 0) + a(0, 0) * a(2, 2) -
                          a(0, 2) * a(2, 0) + a(1, 1) * a(2, 2) - a(1, 2) * a(2, 1);
    const double det = a.determinant();
    const double c3 = double(res.coefficients(0));
    POISE_EXPECT(c3 == doctest::Approx(inertia * hf).epsilon(Tol<T>::coeff));
    POISE_EXPECT(std::abs(double(res.coefficients(1)) / c3 + tr) <=
          Tol<T>::coeff * (std::abs(kd) / inertia + std::abs(kf) / hf));
    POISE_EXPECT(std::abs(double(res.coefficients(2)) / c3 - minors) <=
          Tol<T>::coeff * (std::abs(kp) + al) / inertia);
    POISE_EXPECT(std::abs(double(res.coefficients(3)) / c3 + det) <=
          Tol<T>::coeff * 4.0 * (std::abs(kf) * (std::abs(kp) + al) + std::abs(kp * kf)) /
              (inertia * hf));

    // CoP form (eq. 17) with the same linearised action: K_fP = K_f Fbar / l.
    poise::Theorem1Gains<T> gc = g;
    gc.form = poise::Theorem1ErrorForm::cop;
    gc.kf = T(kf * fbar / hf * (0.5 + u01(rng)));
    const double kfp = double(gc.kf);
    const auto rc = poise::analyze_theorem1(plant, gc);
    if (n % 5 == 0) {  // eigenvalues of the CoP-form loop for a fifth of the cases
      const auto eig_c = eigenvalues_of(cop_form_matrix(inertia, al, fbar, kp, kd, kfp));
      const double re_c = max_real(eig_c);
      const double scale_c = max_abs(eig_c);
      if (std::abs(re_c) > 1e-6 * scale_c) POISE_EXPECT(rc.stable == (re_c < 0.0));
      POISE_EXPECT(pole_mismatch<T>(rc.poles, eig_c) <= Tol<T>::pole * scale_c);
      ++cop_eigen_checked;
      if (rc.stable) ++cop_stable;
    }
    POISE_EXPECT(double(rc.kf_force) == doctest::Approx(kfp * hf / fbar).epsilon(1e-6));

    // Equivalence of the CoP-form conditions with (5)-(7) after K_f = K_fP l / Fbar:
    // evaluate (5)-(7) here, in the force form, with the substituted gain, away from their
    // boundaries (relative margins below 1e-9 are rounding-dependent).
    const double kf_eq = kfp * hf / fbar;
    const double m6a = hf * kd / inertia - kf_eq;
    const double m7l = (kd * hf - kf_eq * inertia) * kp;
    const double m7r = kd * hf * al;
    const bool near6 = std::abs(m6a) <= 1e-9 * (std::abs(hf * kd / inertia) + std::abs(kf_eq));
    const bool near7 = std::abs(m7l - m7r) <= 1e-9 * (std::abs(m7l) + std::abs(m7r));
    const bool near5 = std::abs(kp - al) <= 1e-9 * (std::abs(kp) + al);
    if (!near5) POISE_EXPECT(rc.condition5 == (kp > al));
    if (!near6) POISE_EXPECT(rc.condition6 == (m6a > 0.0 && kf_eq > 0.0));
    if (!near7) POISE_EXPECT(rc.condition7 == (m7l > m7r));
    if (!near5 && !near6 && !near7) ++cop_checked;
  }
  MESSAGE("stable ", stable_count, ", unstable ", unstable_count, ", near the boundary ",
          skipped, ", with a complex pair ", complex_count, ", worst relative pole error ",
          worst_pole);
  // The sample must exercise both outcomes (otherwise (a) could not fail).
  CHECK(stable_count > cases / 5);
  CHECK(unstable_count > cases / 5);
  CHECK(complex_count > cases / 10);
  CHECK(skipped < cases / 50);
  CHECK(cop_checked > cases * 9 / 10);
  CHECK(cop_stable > cop_eigen_checked / 5);
  CHECK(cop_stable < cop_eigen_checked * 4 / 5);
}

TEST_CASE_TEMPLATE("theorem1: the paper's single-support gains (30, 500, 1)", T, float, double) {
  // Plant: the Section IV.E robot (M = 2.5 kg body, m = 1.25 kg per leg, L = 0.2 m, leg CoM
  // 0.1 m above its foot, l_f = 0.02 m) standing on one foot, lumped into one rigid link:
  // total mass 5 kg, CoM height (2.5 * 0.2 + 1.25 * 0.1 + 1.25 * 0.1) / 5 = 0.15 m (swing leg
  // hanging parallel), point-mass inertia I = 5 * 0.15^2 = 0.1125 kg m^2, flat ground:
  // A = Fbar = 5 * 9.81 = 49.05 N, A L = 7.3575 N m, l = 0.02 m.
  const auto plant = poise::Theorem1Plant<T>::from_external_force(
      T(5), T(9.81), T(0), T(0), T(0.1125), T(0.15), T(0.02));
  CHECK(double(plant.effective_weight) == doctest::Approx(49.05).epsilon(1e-6));
  CHECK(double(plant.normal_force) == doctest::Approx(49.05).epsilon(1e-6));
  CHECK(double(plant.equilibrium_angle) == 0.0);

  const double inertia = 0.1125, al = 7.3575, hf = 0.02, fbar = 49.05;
  poise::Theorem1Gains<T> g;
  g.kd = T(30);
  g.kp = T(500);
  g.kf = T(1);

  SUBCASE("force form") {
    // Hand derivation. Eq. (15): c3 = I l = 0.00225, c2 = K_d l - K_f I = 0.4875,
    // c1 = l (K_p - A L) = 9.85285, c0 = K_f A L = 7.3575.
    // Slow root (c3 s^3 negligible there): c2 s^2 + c1 s + c0 = 0 ->
    // s1 = (-9.85285 + sqrt(97.0787 - 14.3471)) / 0.975 = (-9.85285 + 9.09569) / 0.975 = -0.7766
    // (first order, -c0/c1 = -0.7467). Deflating, c3 s^2 + (c2 + c3 s1) s - c0 / s1 =
    // 0.00225 s^2 + 0.485753 s + 9.47423: s = (-0.485753 +- 0.388185) / 0.0045 = -21.68, -194.2.
    const auto r = poise::analyze_theorem1(plant, g);
    REQUIRE(r.valid);
    CHECK(r.condition5);
    CHECK(r.condition6);
    CHECK(r.condition7);
    CHECK(r.stable);
    CHECK(double(r.coefficients(0)) == doctest::Approx(0.00225).epsilon(1e-6));
    CHECK(double(r.coefficients(1)) == doctest::Approx(0.4875).epsilon(1e-6));
    CHECK(double(r.coefficients(2)) == doctest::Approx(9.85285).epsilon(1e-6));
    CHECK(double(r.coefficients(3)) == doctest::Approx(7.3575).epsilon(1e-6));
    // Sorted by real part: fast, middle, slow; all real.
    CHECK(double(r.poles(0).real()) == doctest::Approx(-194.2).epsilon(1e-3));
    CHECK(double(r.poles(1).real()) == doctest::Approx(-21.68).epsilon(1e-3));
    CHECK(double(r.poles(2).real()) == doctest::Approx(-0.7766).epsilon(1e-3));
    for (int i = 0; i < 3; ++i) CHECK(r.poles(i).imag() == T(0));
    CHECK(double(r.max_real_part) == doctest::Approx(-0.7766).epsilon(1e-3));
    // docs/theory.md, correction 7: "a slow pole near -0.8 1/s".
    CHECK(double(r.max_real_part) < -0.7);
    CHECK(double(r.max_real_part) > -0.85);
    const auto eig = eigenvalues_of(force_form_matrix(inertia, al, hf, 500, 30, 1));
    CHECK(pole_mismatch<T>(r.poles, eig) <= Tol<T>::pole * max_abs(eig));
    MESSAGE("force-form poles: ", double(r.poles(0).real()), ", ", double(r.poles(1).real()),
            ", ", double(r.poles(2).real()));
  }

  SUBCASE("CoP form, P in metres") {
    // Same numbers read as K_fP = 1 N m/(m s): K_f = K_fP l / Fbar = 0.02 / 49.05 = 4.0775e-4.
    // c0 = K_f A L = 0.003 (= K_fP l L since A = Fbar), c1 = 9.85285, c2 = 0.599954,
    // slow root ~ -c0 / c1 = -3.0448e-4 1/s (correction c0 c2 / c1^2 = 2e-5, negligible):
    // a time constant of about 55 minutes, no usable integral action (docs/theory.md, correction 7: near -3e-4).
    // Fast pair from 0.00225 s^2 + 0.6 s + 9.853: (-0.6 +- 0.52084) / 0.0045 = -17.59, -249.0.
    g.form = poise::Theorem1ErrorForm::cop;
    const auto r = poise::analyze_theorem1(plant, g);
    REQUIRE(r.valid);
    CHECK(r.stable);
    CHECK(double(r.kf_force) == doctest::Approx(0.02 / 49.05).epsilon(1e-6));
    CHECK(double(r.coefficients(3)) == doctest::Approx(0.003).epsilon(1e-5));
    CHECK(double(r.poles(0).real()) == doctest::Approx(-249.0).epsilon(2e-3));
    CHECK(double(r.poles(1).real()) == doctest::Approx(-17.59).epsilon(2e-3));
    CHECK(double(r.poles(2).real()) == doctest::Approx(-3.0448e-4).epsilon(2e-3));
    CHECK(double(r.max_real_part) == doctest::Approx(-3.0448e-4).epsilon(2e-3));
    const auto eig = eigenvalues_of(cop_form_matrix(inertia, al, fbar, 500, 30, 1));
    // The slow pole is 1e-6 of the fast one: check it separately, relative to itself.
    double slow_ref = 0.0;
    for (int i = 0; i < 3; ++i)
      if (std::abs(eig(i)) < 1.0) slow_ref = eig(i).real();
    CHECK(double(r.poles(2).real()) == doctest::Approx(slow_ref).epsilon(1e-4));
    CHECK(pole_mismatch<T>(r.poles, eig) <= Tol<T>::pole * max_abs(eig));
    MESSAGE("CoP-form poles: ", double(r.poles(0).real()), ", ", double(r.poles(1).real()),
            ", ", double(r.poles(2).real()));
  }
}

TEST_CASE_TEMPLATE("theorem1: hand-calculated cubics", T, float, double) {
  // I = 2 kg m^2, l = 0.5 m (c3 = I l = 1), A = 6 N, L = 0.5 m (A L = 3 N m), Fbar = 12 N.
  poise::Theorem1Plant<T> plant;
  plant.inertia = T(2);
  plant.half_foot_length = T(0.5);
  plant.effective_weight = T(6);
  plant.com_height = T(0.5);
  plant.normal_force = T(12);
  plant.equilibrium_angle = T(0.1);
  REQUIRE(plant.validate().ok());
  const double tol = std::is_same<T, float>::value ? 2e-5 : 1e-12;
  poise::Theorem1Gains<T> g;

  SUBCASE("poles -1, -2, -3") {
    // (s+1)(s+2)(s+3) = s^3 + 6 s^2 + 11 s + 6:
    //   K_f A L = 6 -> K_f = 2;  l (K_p - A L) = 11 -> K_p = 25;
    //   K_d l - K_f I = 6 -> K_d = (6 + 4) / 0.5 = 20.
    // (5) 25 > 3 > 0; (6) l K_d / I = 5 > 2 > 0; (7) (10 - 4) 25 = 150 > 10 * 3 = 30.
    g.kp = T(25);
    g.kd = T(20);
    g.kf = T(2);
    g.theta_d = T(0.02);
    const auto r = poise::analyze_theorem1(plant, g);
    CHECK(r.condition5);
    CHECK(r.condition6);
    CHECK(r.condition7);
    CHECK(r.stable);
    CHECK(double(r.coefficients(0)) == doctest::Approx(1.0));
    CHECK(double(r.coefficients(1)) == doctest::Approx(6.0));
    CHECK(double(r.coefficients(2)) == doctest::Approx(11.0));
    CHECK(double(r.coefficients(3)) == doctest::Approx(6.0));
    CHECK(std::abs(double(r.poles(0).real()) + 3.0) <= tol * 3);
    CHECK(std::abs(double(r.poles(1).real()) + 2.0) <= tol * 3);
    CHECK(std::abs(double(r.poles(2).real()) + 1.0) <= tol * 3);
    for (int i = 0; i < 3; ++i) CHECK(r.poles(i).imag() == T(0));
    CHECK(std::abs(double(r.max_real_part) + 1.0) <= tol * 3);
    // Eq. (14): K_f tau_f = K_p (theta_f - theta_d) = 25 * 0.08 = 2 N m, tau_f = 1 N s,
    // F_H = F_T = Fbar / 2 = 6 N.
    CHECK(double(r.stationary_angle) == doctest::Approx(0.1));
    CHECK(double(r.stationary_integral_torque) == doctest::Approx(2.0).epsilon(1e-6));
    CHECK(double(r.stationary_tau_f) == doctest::Approx(1.0).epsilon(1e-6));
    CHECK(double(r.stationary_heel_force) == doctest::Approx(6.0));
    CHECK(double(r.stationary_toe_force) == doctest::Approx(6.0));

    // The same closed loop in the CoP form: K_fP = K_f Fbar / l = 2 * 12 / 0.5 = 48.
    g.form = poise::Theorem1ErrorForm::cop;
    g.kf = T(48);
    const auto rc = poise::analyze_theorem1(plant, g);
    CHECK(rc.stable);
    CHECK(double(rc.kf_force) == doctest::Approx(2.0));
    CHECK(std::abs(double(rc.poles(0).real()) + 3.0) <= tol * 3);
    CHECK(std::abs(double(rc.poles(1).real()) + 2.0) <= tol * 3);
    CHECK(std::abs(double(rc.poles(2).real()) + 1.0) <= tol * 3);
    // tau_fP = K_p (theta_f - theta_d) / K_fP = 2 / 48 m s.
    CHECK(double(rc.stationary_tau_f) == doctest::Approx(2.0 / 48.0).epsilon(1e-6));
  }

  SUBCASE("poles -1, -1 +- 2j") {
    // (s+1)(s^2 + 2 s + 5) = s^3 + 3 s^2 + 7 s + 5: K_f = 5/3, K_p = 3 + 14 = 17,
    // K_d = (3 + 2 * 5/3) / 0.5 = 38/3.
    g.kp = T(17);
    g.kd = T(38.0 / 3.0);
    g.kf = T(5.0 / 3.0);
    const auto r = poise::analyze_theorem1(plant, g);
    CHECK(r.stable);
    // All three real parts are -1, so the sort order among them is rounding-dependent:
    // compare as a set.
    Eigen::Matrix<Complex, 3, 1> expected;
    expected << Complex(-1, -2), Complex(-1, 0), Complex(-1, 2);
    CHECK(pole_mismatch<T>(r.poles, expected) <= tol * 5);
    CHECK(std::abs(double(r.max_real_part) + 1.0) <= tol * 5);
    // The complex pair is reported exactly conjugate.
    int with_imag = 0;
    std::complex<T> pair[2];
    for (int i = 0; i < 3; ++i)
      if (r.poles(i).imag() != T(0) && with_imag < 2) pair[with_imag++] = r.poles(i);
    REQUIRE(with_imag == 2);
    CHECK(pair[0] == std::conj(pair[1]));
  }

  SUBCASE("poles +1, -2, -3: (6) fails") {
    // (s-1)(s+2)(s+3) = s^3 + 4 s^2 + s - 6: K_f = -2, K_p = 3 + 2 = 5, K_d l + 4 = 4 -> K_d = 0.
    // (5) 5 > 3 holds, (7) (0 + 4) 5 = 20 > 0 holds, (6) fails (K_f < 0).
    g.kp = T(5);
    g.kd = T(0);
    g.kf = T(-2);
    const auto r = poise::analyze_theorem1(plant, g);
    CHECK(r.condition5);
    CHECK_FALSE(r.condition6);
    CHECK(r.condition7);
    CHECK_FALSE(r.stable);
    CHECK(std::abs(double(r.max_real_part) - 1.0) <= tol * 3);
    CHECK(std::abs(double(r.poles(0).real()) + 3.0) <= tol * 3);
    CHECK(std::abs(double(r.poles(1).real()) + 2.0) <= tol * 3);
  }

  SUBCASE("the boundary of (7): poles -3, +-2j") {
    // (s+3)(s^2+4) = s^3 + 3 s^2 + 4 s + 12: K_f = 4, K_p = 3 + 8 = 11, K_d = (3 + 8)/0.5 = 22.
    // (7): (11 - 8) 11 = 33 = 22 * 0.5 * 3: equality, so (7) is false (strict).
    g.kp = T(11);
    g.kd = T(22);
    g.kf = T(4);
    auto r = poise::analyze_theorem1(plant, g);
    CHECK(r.condition5);
    CHECK(r.condition6);
    CHECK_FALSE(r.condition7);
    CHECK_FALSE(r.stable);
    CHECK(std::abs(double(r.max_real_part)) <= tol * 3);
    CHECK(std::abs(double(r.poles(2).imag()) - 2.0) <= tol * 3);
    // Either side of it: K_p = 11.5 gives 34.5 > 33 (stable), K_p = 10.5 gives 31.5 < 33.
    g.kp = T(11.5);
    r = poise::analyze_theorem1(plant, g);
    CHECK(r.stable);
    CHECK(double(r.max_real_part) < 0.0);
    g.kp = T(10.5);
    r = poise::analyze_theorem1(plant, g);
    CHECK(r.condition5);
    CHECK(r.condition6);
    CHECK_FALSE(r.condition7);
    CHECK_FALSE(r.stable);
    CHECK(double(r.max_real_part) > 0.0);
  }

  SUBCASE("a triple pole at -2") {
    // (s+2)^3 = s^3 + 6 s^2 + 12 s + 8: K_f = 8/3, K_p = 3 + 24 = 27,
    // K_d = (6 + 2 * 8/3) / 0.5 = 68/3. A triple root is ill-conditioned (error ~ eps^(1/3)).
    g.kp = T(27);
    g.kd = T(68.0 / 3.0);
    g.kf = T(8.0 / 3.0);
    const auto r = poise::analyze_theorem1(plant, g);
    CHECK(r.stable);
    REQUIRE(r.poles_valid);
    const double tol3 = std::is_same<T, float>::value ? 2e-2 : 1e-4;
    for (int i = 0; i < 3; ++i) {
      CHECK(std::abs(double(r.poles(i).real()) + 2.0) <= tol3);
      CHECK(std::abs(double(r.poles(i).imag())) <= tol3);
    }
  }

  SUBCASE("K_f = 0: a pole at the origin, not asymptotically stable") {
    g.kp = T(25);
    g.kd = T(20);
    g.kf = T(0);
    const auto r = poise::analyze_theorem1(plant, g);
    CHECK_FALSE(r.condition6);
    CHECK_FALSE(r.stable);
    CHECK(std::abs(double(r.max_real_part)) <= tol);
    CHECK(r.stationary_tau_f == T(0));
  }
}

TEST_CASE_TEMPLATE("theorem1: eqs. (2)-(3) and validation", T, float, double) {
  SUBCASE("A and theta_f from a 3-4-5 triangle") {
    // M g = 0.4 * 10 = 4 N, F_x = 3 N, F_y = 0: A = 5 N, sin theta_f = -0.6, cos = 0.8.
    auto w = poise::Theorem1Plant<T>::effective_weight_from(T(0.4), T(10), T(3), T(0));
    CHECK(double(w.effective_weight) == doctest::Approx(5.0).epsilon(1e-6));
    CHECK(std::sin(double(w.equilibrium_angle)) == doctest::Approx(-0.6).epsilon(1e-6));
    CHECK(std::cos(double(w.equilibrium_angle)) == doctest::Approx(0.8).epsilon(1e-6));
    // F_y = 1 N upward, F_x = -4 N: M g - F_y = 3, A = 5, sin theta_f = 0.8.
    w = poise::Theorem1Plant<T>::effective_weight_from(T(0.4), T(10), T(-4), T(1));
    CHECK(double(w.effective_weight) == doctest::Approx(5.0).epsilon(1e-6));
    CHECK(std::sin(double(w.equilibrium_angle)) == doctest::Approx(0.8).epsilon(1e-6));
    CHECK(std::cos(double(w.equilibrium_angle)) == doctest::Approx(0.6).epsilon(1e-6));
    // Fbar = (M + m) g - F_y = (0.4 + 0.1) 10 - 1 = 4 N.
    const auto p = poise::Theorem1Plant<T>::from_external_force(T(0.4), T(10), T(-4), T(1),
                                                                T(0.01), T(0.2), T(0.03),
                                                                T(0.1));
    CHECK(double(p.normal_force) == doctest::Approx(4.0).epsilon(1e-6));
    CHECK(double(p.effective_weight) == doctest::Approx(5.0).epsilon(1e-6));
    CHECK(p.validate().ok());
  }

  SUBCASE("invalid plants and gains are named and give an all-false, finite result") {
    const T nan = std::numeric_limits<T>::quiet_NaN();
    const T inf = std::numeric_limits<T>::infinity();
    poise::Theorem1Plant<T> p;
    poise::Theorem1Gains<T> g;
    REQUIRE(p.validate().ok());
    REQUIRE(g.validate().ok());
    REQUIRE(poise::analyze_theorem1(p, g).stable);

    p.inertia = T(0);
    p.com_height = T(-0.1);
    p.effective_weight = nan;
    p.half_foot_length = inf;
    p.normal_force = T(0);
    p.equilibrium_angle = nan;
    const auto rep = p.validate();
    CHECK(rep.mentions("plant.inertia"));
    CHECK(rep.mentions("plant.com_height"));
    CHECK(rep.mentions("plant.effective_weight"));
    CHECK(rep.mentions("plant.half_foot_length"));
    CHECK(rep.mentions("plant.normal_force"));
    CHECK(rep.mentions("plant.equilibrium_angle"));
    CHECK(rep.size() == 6);
    const auto r = poise::analyze_theorem1(p, g);
    CHECK_FALSE(r.valid);
    CHECK_FALSE(r.stable);
    CHECK_FALSE(r.condition5);
    CHECK_FALSE(r.poles_valid);
    CHECK(r.max_real_part == T(0));
    CHECK(r.poles.squaredNorm() == T(0));

    poise::Theorem1Plant<T> ok_plant;
    g.kd = nan;
    g.kp = inf;
    const auto rg = g.validate();
    CHECK(rg.mentions("gains.kd"));
    CHECK(rg.mentions("gains.kp"));
    CHECK_FALSE(rg.mentions("gains.kf"));
    const auto r2 = poise::analyze_theorem1(ok_plant, g);
    CHECK_FALSE(r2.valid);
    CHECK_FALSE(r2.stable);
  }

  SUBCASE("huge finite gains give finite outputs") {
    poise::Theorem1Plant<T> p;
    poise::Theorem1Gains<T> g;
    g.kp = std::numeric_limits<T>::max() / T(4);
    g.kd = std::numeric_limits<T>::max() / T(4);
    g.kf = T(1);
    const auto r = poise::analyze_theorem1(p, g);
    CHECK(r.valid);
    CHECK(std::isfinite(r.max_real_part));
    CHECK(poise::all_finite(r.coefficients));
    for (int i = 0; i < 3; ++i) {
      CHECK(std::isfinite(r.poles(i).real()));
      CHECK(std::isfinite(r.poles(i).imag()));
    }
    CHECK(std::isfinite(r.stationary_integral_torque));
  }

  static_assert(noexcept(poise::analyze_theorem1(std::declval<const poise::Theorem1Plant<T>&>(),
                                                 std::declval<const poise::Theorem1Gains<T>&>())),
                "analyze_theorem1 must be noexcept");
}
