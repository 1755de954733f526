// SPDX-License-Identifier: MIT
// Section II closed loop: the single-link body of eq. (1) on a massless foot, under the
// constant external force of a slope (eqs. 50-51), balanced by poise::IntegralCopLaw in the
// force form (eq. 4) and in the CoP form (eq. 17, P from poise::CopEstimator<T, EdgePair>).
// The plant is integrated here with RK4; the law runs every 1 ms with a zero-order hold.
#include <doctest/doctest.h>

#include <poise/analysis/theorem1.hpp>
#include <poise/contact/edge_pair.hpp>
#include <poise/control/integral_cop_law.hpp>
#include <poise/estimation/cop_estimator.hpp>

#include <Eigen/Dense>

#include <algorithm>
#include <cmath>
#include <complex>
#include <string>

namespace {

// Plant: the paper's robot (Section IV.E: body 2.5 kg, two legs of 1.25 kg, leg length
// 0.2 m, leg CoM 0.1 m above the ankle) standing on one foot, lumped into one rigid link:
// M = 5 kg, CoM height L = (2.5 * 0.2 + 2 * 1.25 * 0.1) / 5 = 0.15 m, point mass
// I = M L^2 = 0.1125 kg m^2. Sagittal foot: the robot's sole is 12 cm long (Section V.A), so
// the heel and the toe are l = 0.06 m from the ankle. Massless foot (m = 0).
constexpr double body_mass = 5.0;       // M [kg]
constexpr double gravity = 9.81;        // g [m/s^2]
constexpr double com_height = 0.15;     // L [m]
constexpr double inertia = body_mass * com_height * com_height;  // I [kg m^2]
constexpr double half_foot = 0.06;      // l [m]
constexpr double control_dt = 1e-3;     // [s] law period (the paper's 1 ms sampling)
constexpr int substeps = 2;             // RK4 steps of 0.5 ms per control period

struct Slope {
  double fx;      // F_x [N], eq. (50)
  double fy;      // F_y [N], eq. (51)
  double weight;  // A [N], eq. (2)
  double theta_f; // [rad], eq. (3)
  double normal;  // static F_H + F_T = M g - F_y [N]
};

/// Eqs. (50)-(51) as printed, with eqs. (2)-(3) evaluated here from their definitions.
Slope slope(double alpha) {
  Slope s;
  s.fx = -body_mass * gravity * std::sin(alpha);          // Eq. (50)
  s.fy = -body_mass * gravity * (1.0 - std::cos(alpha));  // Eq. (51)
  const double vertical = body_mass * gravity - s.fy;
  s.weight = std::sqrt(vertical * vertical + s.fx * s.fx);  // Eq. (2)
  s.theta_f = std::asin(-s.fx / s.weight);                  // Eq. (3): sin theta_f = -F_x / A
  s.normal = vertical;
  return s;
}

/// Eq. (1), first line (not the A, theta_f form): I thetaddot = M g L sin(theta)
/// + F_x L cos(theta) - F_y L sin(theta) + tau.
double angular_acceleration(const Slope& s, double theta, double tau) {
  return (body_mass * gravity * com_height * std::sin(theta) +
          s.fx * com_height * std::cos(theta) - s.fy * com_height * std::sin(theta) + tau) /
         inertia;
}

enum class Form { force, cop };

struct Run {
  double settling_time = -1.0;   // [s] last time |theta - theta_f| exceeded 1e-3 rad
  double final_angle_error = 0;  // [rad] max |theta - theta_f| over the last second
  double final_force_diff = 0;   // [N] max |F_H - F_T| over the last second
  double final_cop = 0;          // [m] max |P| over the last second
  double final_integral = 0;     // [N m] the law's integral torque at the end
  double max_angle_error = 0;    // [rad] max |theta - theta_f| over the run
  double min_contact_force = 1e9;  // [N] min(F_H, F_T) over the run
  double max_cop = 0;            // [m] max |P| over the run
  double end_time = 0;           // [s]
  bool limited = false;          // some tick saturated or clamped
  bool fell = false;             // |theta - theta_f| exceeded 0.5 rad
};

/// One run from theta(0) = theta0 at rest. With `bumpless` the law starts with the integral
/// that makes tau(0) = 0 (IntegralCopLaw::initialize_bumpless), otherwise from a reset law.
template <typename T>
Run simulate(Form form, double kp, double kd, double kf, double alpha, double theta0,
             double t_end, bool bumpless = false) {
  const Slope s = slope(alpha);
  poise::IntegralCopLawConfig<T> cfg;
  cfg.kp = T(kp);
  cfg.kd = T(kd);
  cfg.kf = T(kf);
  cfg.tau_limit = T(20);
  cfg.integral_limit = T(50);
  cfg.max_dt = T(0.01);
  poise::IntegralCopLaw<T> law(cfg);
  REQUIRE(law.validate().ok());
  const poise::EdgePair<T> foot(T{half_foot});  // heel at -l (point 0), toe at +l (point 1)
  const poise::CopEstimator<T, poise::EdgePair> estimator(foot);
  REQUIRE(estimator.validate().ok());
  if (bumpless) REQUIRE(law.initialize_bumpless(T(0), T(theta0), T(0), T(0)) == poise::Status::ok);

  double theta = theta0;
  double omega = 0.0;
  double tau = 0.0;  // torque held by the zero-order hold
  Run run;
  const int ticks = int(std::lround(t_end / control_dt));
  const int last_second = ticks - int(std::lround(1.0 / control_dt));
  for (int k = 0; k < ticks; ++k) {
    const double t = k * control_dt;
    // Sensors at the tick, under the torque currently applied. Vertical load of the body on
    // the massless foot: f_y = M (yddot_G + g) - F_y with y_G = L cos(theta).
    const double alpha_dd = angular_acceleration(s, theta, tau);
    const double y_dd =
        -com_height * (alpha_dd * std::sin(theta) + omega * omega * std::cos(theta));
    const double f_y = body_mass * (y_dd + gravity) - s.fy;
    const double f_heel = tau / (2.0 * half_foot) + 0.5 * f_y;   // Eq. (11), m = 0
    const double f_toe = -tau / (2.0 * half_foot) + 0.5 * f_y;   // Eq. (10), m = 0

    poise::IntegralCopLawInput<T> in;
    in.q = T(theta);
    in.qdot = T(omega);
    in.q_d = T(0);
    in.dt = T(control_dt);
    double cop = 0.0;
    if (form == Form::force) {
      in.error = poise::force_error(T(f_heel), T(f_toe));  // Eq. (4): F_H - F_T
      cop = half_foot * (f_toe - f_heel) / (f_toe + f_heel);
    } else {
      Eigen::Matrix<T, 2, 1> forces;
      forces << T(f_heel), T(f_toe);
      const auto est = estimator.update(forces);
      in.error = poise::cop_error(T(0), est.cop);  // Eq. (17): P_d - P, P_d = 0
      in.integrate = est.loaded;
      cop = double(est.cop);
    }
    const auto out = law.update(in);
    REQUIRE(std::isfinite(double(out.tau)));
    if (out.status != poise::Status::ok) run.limited = true;
    tau = double(out.tau);

    const double err = std::abs(theta - s.theta_f);
    run.max_angle_error = std::max(run.max_angle_error, err);
    run.min_contact_force = std::min(run.min_contact_force, std::min(f_heel, f_toe));
    run.max_cop = std::max(run.max_cop, std::abs(cop));
    if (err > 1e-3) run.settling_time = t;
    if (k >= last_second) {
      run.final_angle_error = std::max(run.final_angle_error, err);
      run.final_force_diff = std::max(run.final_force_diff, std::abs(f_heel - f_toe));
      run.final_cop = std::max(run.final_cop, std::abs(cop));
    }
    run.end_time = t;
    if (err > 0.5) {
      run.fell = true;
      break;
    }

    // RK4 over the control period with tau held.
    const double h = control_dt / substeps;
    for (int j = 0; j < substeps; ++j) {
      const double k1t = omega;
      const double k1w = angular_acceleration(s, theta, tau);
      const double k2t = omega + 0.5 * h * k1w;
      const double k2w = angular_acceleration(s, theta + 0.5 * h * k1t, tau);
      const double k3t = omega + 0.5 * h * k2w;
      const double k3w = angular_acceleration(s, theta + 0.5 * h * k2t, tau);
      const double k4t = omega + h * k3w;
      const double k4w = angular_acceleration(s, theta + h * k3t, tau);
      theta += h / 6.0 * (k1t + 2.0 * k2t + 2.0 * k3t + k4t);
      omega += h / 6.0 * (k1w + 2.0 * k2w + 2.0 * k3w + k4w);
    }
  }
  run.final_integral = double(law.integral_torque());
  return run;
}

/// Independent check of the gains: the largest real part of the eigenvalues of the linearised
/// closed loop, state (Delta theta, thetadot, integral state), integral rate tau / l (force
/// form) or tau / Fbar (CoP form, eq. 16: P = -tau / Fbar).
double linear_max_real(const Slope& s, Form form, double kp, double kd, double kf) {
  const double al = s.weight * com_height;
  const double rate = form == Form::force ? 1.0 / half_foot : 1.0 / s.normal;
  Eigen::Matrix3d a;
  a << 0.0, 1.0, 0.0,                                                  //
      (al - kp) / inertia, -kd / inertia, kf / inertia,                //
      -kp * rate, -kd * rate, kf * rate;
  Eigen::EigenSolver<Eigen::Matrix3d> es(a, false);
  REQUIRE(es.info() == Eigen::Success);
  return es.eigenvalues().real().maxCoeff();
}

template <typename T>
poise::Theorem1Result<T> theorem1(const Slope& s, Form form, double kp, double kd, double kf) {
  const auto plant = poise::Theorem1Plant<T>::from_external_force(
      T(body_mass), T(gravity), T(s.fx), T(s.fy), T(inertia), T(com_height), T(half_foot));
  poise::Theorem1Gains<T> g;
  g.kp = T(kp);
  g.kd = T(kd);
  g.kf = T(kf);
  g.form = form == Form::force ? poise::Theorem1ErrorForm::force : poise::Theorem1ErrorForm::cop;
  return poise::analyze_theorem1(plant, g);
}

// Gains (designed with Theorem 1 for this plant, A L = 7.36 N m on flat ground):
// K_p = 50 N m/rad (> A L), K_d = 5 N m s/rad (PD damping ratio K_d / (2 sqrt(I (K_p - A L)))
// = 1.14), force form K_f = 0.5 N m/(N s): (6) needs K_f < l K_d / I = 2.67, (7) needs
// K_f < 2.27. CoP form K_fP = 400 N m/(m s) = K_f Fbar / l for K_f ~ 0.5; (6) needs
// K_fP < Fbar K_d / I = 2180 on flat ground. The violating gains: K_f = 3 > 2.67 and
// K_fP = 2600 > 2230 (the slope's Fbar is 50.0 N).
constexpr double kp_design = 50.0;
constexpr double kd_design = 5.0;
constexpr double kf_force_stable = 0.5;
constexpr double kf_force_unstable = 3.0;
constexpr double kf_cop_stable = 400.0;
constexpr double kf_cop_unstable = 2600.0;
constexpr double theta_start = 0.03;  // [rad] initial tilt, at rest, integral reset to zero

}  // namespace

TEST_CASE_TEMPLATE("single link: slope eqs. (50)-(51) and eq. (3)", T, float, double) {
  // On flat ground theta_f = 0; for alpha = 0.2, eq. (3) with (50)-(51) as printed:
  // tan theta_f = sin(alpha) / (2 - cos(alpha)) = 0.19867 / 1.01993 -> theta_f = 0.19238 rad.
  CHECK(slope(0.0).theta_f == 0.0);
  CHECK(slope(0.2).theta_f == doctest::Approx(0.19238).epsilon(1e-4));
  CHECK(slope(-0.2).theta_f == doctest::Approx(-0.19238).epsilon(1e-4));
  for (double alpha : {-0.2, 0.0, 0.2}) {
    const Slope s = slope(alpha);
    const auto w = poise::Theorem1Plant<T>::effective_weight_from(T(body_mass), T(gravity),
                                                                  T(s.fx), T(s.fy));
    CHECK(double(w.effective_weight) == doctest::Approx(s.weight).epsilon(1e-6));
    CHECK(double(w.equilibrium_angle) == doctest::Approx(s.theta_f).epsilon(1e-5).scale(1.0));
  }
}

TEST_CASE_TEMPLATE("single link: force form (4) balances on slopes", T, float, double) {
  for (double alpha : {0.2, 0.0, -0.2}) {
    CAPTURE(alpha);
    const Slope s = slope(alpha);
    const auto th = theorem1<T>(s, Form::force, kp_design, kd_design, kf_force_stable);
    REQUIRE(th.stable);
    REQUIRE(linear_max_real(s, Form::force, kp_design, kd_design, kf_force_stable) < -1.0);
    CHECK(double(th.max_real_part) ==
          doctest::Approx(linear_max_real(s, Form::force, kp_design, kd_design, kf_force_stable))
              .epsilon(1e-4));

    const Run run = simulate<T>(Form::force, kp_design, kd_design, kf_force_stable, alpha,
                                theta_start, 8.0);
    MESSAGE("force form, alpha ", alpha, ": theta_f ", s.theta_f, ", settling (1e-3 rad) ",
            run.settling_time, " s, slowest pole ", double(th.max_real_part),
            " 1/s, min contact force ", run.min_contact_force, " N");
    CHECK_FALSE(run.fell);
    CHECK_FALSE(run.limited);
    CHECK(run.settling_time < 5.0);
    CHECK(run.final_angle_error < 1e-4);  // theta -> theta_f
    CHECK(run.final_force_diff < 1e-2);   // F_H -> F_T
    // Eq. (14): the integral torque K_f tau_f -> K_p (theta_f - theta_d).
    CHECK(run.final_integral ==
          doctest::Approx(double(th.stationary_integral_torque)).epsilon(1e-3).scale(1e-3));
    // The foot stays flat (both edges loaded) throughout: eqs. (10)-(11) stay valid.
    CHECK(run.min_contact_force > 0.0);
  }
}

TEST_CASE_TEMPLATE("single link: CoP form (17) with CopEstimator<EdgePair> balances", T, float,
                   double) {
  for (double alpha : {0.2, 0.0, -0.2}) {
    CAPTURE(alpha);
    const Slope s = slope(alpha);
    const auto th = theorem1<T>(s, Form::cop, kp_design, kd_design, kf_cop_stable);
    REQUIRE(th.stable);
    REQUIRE(linear_max_real(s, Form::cop, kp_design, kd_design, kf_cop_stable) < -1.0);
    CHECK(double(th.max_real_part) ==
          doctest::Approx(linear_max_real(s, Form::cop, kp_design, kd_design, kf_cop_stable))
              .epsilon(1e-4));

    const Run run = simulate<T>(Form::cop, kp_design, kd_design, kf_cop_stable, alpha,
                                theta_start, 8.0);
    MESSAGE("CoP form, alpha ", alpha, ": theta_f ", s.theta_f, ", settling (1e-3 rad) ",
            run.settling_time, " s, slowest pole ", double(th.max_real_part),
            " 1/s, min contact force ", run.min_contact_force, " N");
    CHECK_FALSE(run.fell);
    CHECK_FALSE(run.limited);
    CHECK(run.settling_time < 5.0);
    CHECK(run.final_angle_error < 1e-4);  // theta -> theta_f
    CHECK(run.final_cop < 1e-5);          // P -> P_d = 0 [m]
    CHECK(run.final_force_diff < 1e-2);
    CHECK(run.final_integral ==
          doctest::Approx(double(th.stationary_integral_torque)).epsilon(1e-3).scale(1e-3));
    CHECK(run.min_contact_force > 0.0);
  }
}

TEST_CASE_TEMPLATE("single link: gains violating (6) make theta diverge", T, float, double) {
  for (double alpha : {0.2, 0.0, -0.2}) {
    CAPTURE(alpha);
    const Slope s = slope(alpha);
    for (const Form form : {Form::force, Form::cop}) {
      const double kf = form == Form::force ? kf_force_unstable : kf_cop_unstable;
      const auto th = theorem1<T>(s, form, kp_design, kd_design, kf);
      CHECK(th.condition5);
      CHECK_FALSE(th.condition6);
      CHECK_FALSE(th.stable);
      const double re = linear_max_real(s, form, kp_design, kd_design, kf);
      REQUIRE(re > 0.0);
      CHECK(double(th.max_real_part) == doctest::Approx(re).epsilon(1e-4));

      // Start 0.01 rad from theta_f at rest with the stationary integral (tau(0) = 0), so that
      // only the unstable mode can take the state away.
      const Run run = simulate<T>(form, kp_design, kd_design, kf, alpha, s.theta_f + 0.01, 4.0,
                                  true);
      const std::string name = form == Form::force ? "force" : "CoP";
      MESSAGE(name, " form, alpha ", alpha, ", unstable pole real part ", re,
              " 1/s: max |theta - theta_f| ", run.max_angle_error, " rad, max |P| ", run.max_cop,
              " m, fell ", run.fell, " at ", run.end_time, " s");
      // The 0.01 rad error grows more than tenfold.
      CHECK(run.max_angle_error > 0.1);
      if (form == Form::force) {
        CHECK(run.fell);  // |theta - theta_f| > 0.5 rad within 4 s
      } else {
        // The measured CoP cannot leave the sole, which bounds the integrand: the growing
        // oscillation drives P to the edge of the foot (|P| = l), where a real foot would
        // start to tip over (not modelled: eqs. 10-11 assume both edges in contact).
        CHECK(run.max_cop > 0.99 * half_foot);
      }
    }
  }
}
