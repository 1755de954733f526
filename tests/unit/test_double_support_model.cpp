// SPDX-License-Identifier: MIT
// Unit tests of the 1-DoF double-support dynamics (eqs. 39-40), its stationary states and
// linearization (45)-(48) (poise/model/double_support_dynamics.hpp), and of law (26) around
// it: the closed loop, its stability and the gain design (poise/analysis/closed_loop.hpp,
// stability.hpp, gain_design.hpp).
//
// References are built independently in this file: link positions from ClosedChain::hips
// (eq. 31) along ClosedChain::inverse, energies and their finite differences, the virtual
// work of gravity through ClosedChain::jacobian, the ZMP from finite-differenced link
// accelerations, hand calculations for the parallelogram chain (x_f = l_B), and
// eigenvalues of matrices assembled here. All references are computed in double.
#include <doctest/doctest.h>

#include <poise/analysis/closed_loop.hpp>
#include <poise/analysis/gain_design.hpp>
#include <poise/analysis/stability.hpp>
#include <poise/model/double_support_dynamics.hpp>
#include <poise/core/autodiff.hpp>

#include <Eigen/Eigenvalues>

#include <algorithm>
#include <cmath>
#include <complex>
#include <type_traits>

namespace {

using poise::ClosedChain;
using poise::CopIntegralSign;
using poise::DoubleSupportGains;
using poise::DoubleSupportModel;
using poise::DoubleSupportModelConfig;
using poise::LinkInertia;

using Vec2d = Eigen::Vector2d;
using Mat3d = Eigen::Matrix3d;
using Vec3d = Eigen::Vector3d;

constexpr double g0 = 9.81;

template <typename T>
DoubleSupportModelConfig<T> paper_config(double x_f, double alpha, LinkInertia inertia) {
  DoubleSupportModelConfig<T> c;
  c.chain.half_stance = T(x_f);
  c.slope = T(alpha);
  c.inertia = inertia;
  return c;
}

// ---- Independent reference geometry (double) ------------------------------------------

struct RefLink {
  Vec2d r;
  double angle;  // ccw, from the geometric direction of the link
  double mass;
  double inertia;
};

struct RefBody {
  RefLink link[3];  // right leg, body, left leg
  bool ok;
};

struct RefRobot {
  double x_f;
  double alpha;
  bool rods;
  ClosedChain<double> chain;
  RefRobot(double xf, double a, bool rod)
      : x_f(xf), alpha(a), rods(rod), chain(make_params(xf)) {}
  static poise::ClosedChainParams<double> make_params(double xf) {
    poise::ClosedChainParams<double> p;
    p.half_stance = xf;
    return p;
  }
  Vec2d gravity() const { return Vec2d(-g0 * std::sin(alpha), -g0 * std::cos(alpha)); }

  // Links at sway angle phi: CoMs on the ankle->hip lines and at the hip midpoint.
  RefBody at(double phi) const {
    RefBody b{};
    const auto post = chain.inverse(phi);
    b.ok = !poise::has(post.status, poise::Status::no_solution);
    const auto h = chain.hips(post.theta);
    const auto& p = chain.params();
    const Vec2d ra(-p.half_stance, 0.0), la(p.half_stance, 0.0);
    const double f = p.leg_com / p.leg_length;
    const double i_leg = rods ? p.leg_mass * p.leg_length * p.leg_length / 12.0 : 0.0;
    const double i_body = rods ? p.body_mass * 4.0 * p.half_hip_width * p.half_hip_width / 12.0 : 0.0;
    const Vec2d dr = h.right - ra, dl = h.left - la, db = h.left - h.right;
    b.link[0] = RefLink{ra + f * dr, std::atan2(dr(1), dr(0)), p.leg_mass, i_leg};
    b.link[1] = RefLink{(h.right + h.left) / 2.0, std::atan2(db(1), db(0)), p.body_mass, i_body};
    b.link[2] = RefLink{la + f * dl, std::atan2(dl(1), dl(0)), p.leg_mass, i_leg};
    return b;
  }
  double total_mass() const {
    const auto& p = chain.params();
    return 2.0 * p.leg_mass + p.body_mass + 2.0 * p.foot_mass;
  }
  // Potential energy V = -sum m g . r [J].
  double potential(double phi) const {
    const RefBody b = at(phi);
    double v = 0.0;
    for (const auto& l : b.link) v -= l.mass * gravity().dot(l.r);
    return v;
  }
  // M(phi) = 2 T / phidot^2, T from central differences of positions and angles.
  double mass(double phi, double h = 1e-5) const {
    const RefBody a = at(phi - h), c = at(phi + h);
    double m = 0.0;
    for (int i = 0; i < 3; ++i) {
      const Vec2d v = (c.link[i].r - a.link[i].r) / (2 * h);
      const double w = (c.link[i].angle - a.link[i].angle) / (2 * h);
      m += a.link[i].mass * v.squaredNorm() + a.link[i].inertia * w * w;
    }
    return m;
  }
  double gravity_torque(double phi, double h = 1e-5) const {
    return (potential(phi + h) - potential(phi - h)) / (2 * h);
  }
  // Exact ZMP of the multibody system along phi(t) = phi + v t + a t^2 / 2, with link
  // accelerations and angular accelerations by central differences in time.
  double zmp(double phi, double v, double a, double dt = 1e-4) const {
    const RefBody b0 = at(phi - v * dt + a * dt * dt / 2);
    const RefBody b1 = at(phi);
    const RefBody b2 = at(phi + v * dt + a * dt * dt / 2);
    const Vec2d gv = gravity();
    double num = 0.0, den = 0.0;
    for (int i = 0; i < 3; ++i) {
      const Vec2d acc = (b2.link[i].r - 2 * b1.link[i].r + b0.link[i].r) / (dt * dt);
      const double wdot = (b2.link[i].angle - 2 * b1.link[i].angle + b0.link[i].angle) / (dt * dt);
      const double m = b1.link[i].mass;
      const Vec2d& r = b1.link[i].r;
      num += m * (r(0) * (acc(1) - gv(1)) - r(1) * (acc(0) - gv(0))) + b1.link[i].inertia * wdot;
      den += m * (acc(1) - gv(1));
    }
    const auto& p = chain.params();
    den += 2.0 * p.foot_mass * (-gv(1));
    return num / den;
  }
};

double rel(double a, double b) { return std::abs(a - b) / std::max(1.0, std::abs(b)); }

template <typename T>
double tol_of() {
  return std::is_same<T, float>::value ? 2e-4 : 1e-8;
}

std::complex<double> nearest(const Eigen::Matrix<std::complex<double>, 3, 1>& ev,
                             std::complex<double> z) {
  std::complex<double> best = ev(0);
  for (int i = 1; i < 3; ++i)
    if (std::abs(ev(i) - z) < std::abs(best - z)) best = ev(i);
  return best;
}

// Closed-loop matrix of (45)-(46) + law (26) built from scalars, in this file.
Mat3d test_closed_loop(double m, double gp, double s, double pbar, double kp, double kd, double kf,
                       double sigma) {
  Mat3d a = Mat3d::Zero();
  Vec3d b(0.0, 1.0 / m, -pbar);
  a(0, 1) = 1.0;
  a(1, 0) = -gp / m;
  a(2, 0) = -(s - pbar * gp);
  Eigen::RowVector3d k(-kp, -kd, sigma * kf);
  return a + b * k;
}

}  // namespace

TEST_SUITE_BEGIN("double support model");

TEST_CASE_TEMPLATE("double support model: M and G against the energy", T, float, double) {
  for (int rod = 0; rod < 2; ++rod) {
    for (double xf : {0.07, 0.10}) {
      for (double alpha : {0.0, 0.2}) {
        const RefRobot ref(xf, alpha, rod == 1);
        const DoubleSupportModel<T> model(
            paper_config<T>(xf, alpha, rod ? LinkInertia::uniform_rod : LinkInertia::point_mass));
        for (double phi : {-0.3, 0.0, 0.15, 0.4}) {
          CAPTURE(rod);
          CAPTURE(xf);
          CAPTURE(alpha);
          CAPTURE(phi);
          const auto t = model.terms(T(phi));
          REQUIRE(poise::is_ok(t.status));
          const double m_ref = ref.mass(phi);
          const double g_ref = ref.gravity_torque(phi);
          CHECK(rel(double(t.mass), m_ref) < 20 * tol_of<T>());
          CHECK(std::abs(double(t.gravity_torque) - g_ref) < 20 * tol_of<T>());
          // Derivatives along phi: FD of the energy-based references.
          const double h = 1e-3;
          const double dm_ref = (ref.mass(phi + h) - ref.mass(phi - h)) / (2 * h);
          const double dg_ref = (ref.gravity_torque(phi + h) - ref.gravity_torque(phi - h)) / (2 * h);
          CHECK(std::abs(double(t.d_mass) - dm_ref) < 1e-5 + 20 * tol_of<T>());
          CHECK(std::abs(double(t.d_gravity_torque) - dg_ref) < 1e-5 + 200 * tol_of<T>());
          // C(phi, phidot) = (1/2) M' phidot^2.
          CHECK(double(t.coriolis(T(2))) == doctest::Approx(2.0 * double(t.d_mass)).epsilon(1e-5));
        }
      }
    }
  }
}

TEST_CASE("double support model: G equals the virtual work of gravity through J (eq. 37)") {
  // G = -sum m g . (dr/dtheta) J: partial derivatives of the open-chain CoM positions by hand,
  // J from ClosedChain::jacobian (eqs. 33-36).
  for (double alpha : {0.0, 0.2, -0.1}) {
    const RefRobot ref(0.09, alpha, true);
    const DoubleSupportModel<double> model(paper_config<double>(0.09, alpha, LinkInertia::uniform_rod));
    const auto& p = ref.chain.params();
    for (double phi : {-0.2, 0.05, 0.35}) {
      const auto th = ref.chain.inverse(phi).theta;
      const auto j = ref.chain.jacobian(th).j;
      const double sr = std::sin(th(0)), cr = std::cos(th(0));
      const double sl = std::sin(th(3)), cl = std::cos(th(3));
      Vec2d d_leg_r = p.leg_com * Vec2d(cr, -sr) * j(0);
      Vec2d d_leg_l = p.leg_com * Vec2d(-cl, -sl) * j(3);
      Vec2d d_body = p.leg_length / 2 * (Vec2d(cr, -sr) * j(0) + Vec2d(-cl, -sl) * j(3));
      const Vec2d gv = ref.gravity();
      const double g_vw = -(p.leg_mass * gv.dot(d_leg_r + d_leg_l) + p.body_mass * gv.dot(d_body));
      CHECK(model.terms(phi).gravity_torque == doctest::Approx(g_vw).epsilon(1e-12));
      // Also: holding the chain with tau_phi = G gives zero acceleration.
      CHECK(std::abs(model.acceleration(phi, 0.0, g_vw)) < 1e-10);
    }
  }
}

TEST_CASE("double support model: energy is conserved by eq. (39) with a conservative torque") {
  // tau_phi = -K (phi - phi0): E = (1/2) M phidot^2 + V + (1/2) K (phi - phi0)^2 with M and V
  // from the reference (finite differences of positions).
  for (double xf : {0.07, 0.10}) {
    const RefRobot ref(xf, 0.2, true);
    const DoubleSupportModel<double> model(paper_config<double>(xf, 0.2, LinkInertia::uniform_rod));
    const double k = 40.0, phi0 = 0.2;
    double phi = 0.45, v = 0.0;
    auto energy = [&](double ph, double w) {
      return 0.5 * ref.mass(ph) * w * w + ref.potential(ph) + 0.5 * k * (ph - phi0) * (ph - phi0);
    };
    const double e0 = energy(phi, v);
    const double dt = 1e-3;
    double max_drift = 0.0, min_phi = phi;
    auto f = [&](double ph, double w) { return model.acceleration(ph, w, -k * (ph - phi0)); };
    for (int i = 0; i < 1500; ++i) {
      const double k1p = v, k1v = f(phi, v);
      const double k2p = v + dt / 2 * k1v, k2v = f(phi + dt / 2 * k1p, v + dt / 2 * k1v);
      const double k3p = v + dt / 2 * k2v, k3v = f(phi + dt / 2 * k2p, v + dt / 2 * k2v);
      const double k4p = v + dt * k3v, k4v = f(phi + dt * k3p, v + dt * k3v);
      phi += dt / 6 * (k1p + 2 * k2p + 2 * k3p + k4p);
      v += dt / 6 * (k1v + 2 * k2v + 2 * k3v + k4v);
      max_drift = std::max(max_drift, std::abs(energy(phi, v) - e0));
      min_phi = std::min(min_phi, phi);
    }
    CHECK(min_phi < 0.0);  // it really swung through a large arc
    CHECK(max_drift < 1e-7);
  }
}

TEST_CASE_TEMPLATE("double support model: static CoP is the CoM projected along gravity", T, float, double) {
  for (double xf : {0.07, 0.10}) {
    for (double alpha : {0.0, 0.2, -0.2}) {
      const DoubleSupportModel<T> model(paper_config<T>(xf, alpha, LinkInertia::uniform_rod));
      const ClosedChain<double> chain(RefRobot::make_params(xf));
      for (double phi : {-0.25, 0.0, 0.3}) {
        const auto th = chain.inverse(phi).theta;
        const Vec2d cog = chain.cog(th);  // eqs. (21)-(22)
        const double expected = cog(0) - cog(1) * std::tan(alpha);
        CHECK(std::abs(double(model.static_cop(T(phi))) - expected) < 10 * tol_of<T>());
        const auto t = model.terms(T(phi));
        const auto c = model.cop(T(phi), T(0), t.gravity_torque);
        CHECK(std::abs(double(c.cop) - expected) < 10 * tol_of<T>());
        CHECK(std::abs(double(c.phi_ddot)) < 10 * tol_of<T>());
        CHECK(double(c.total_force) == doctest::Approx(5.0 * g0 * std::cos(alpha)).epsilon(1e-5));
      }
    }
  }
}

TEST_CASE("double support model: dynamic ZMP against finite-differenced link accelerations") {
  for (int rod = 0; rod < 2; ++rod) {
    for (double alpha : {0.0, 0.2}) {
      const RefRobot ref(0.10, alpha, rod == 1);
      const DoubleSupportModel<double> model(
          paper_config<double>(0.10, alpha, rod ? LinkInertia::uniform_rod : LinkInertia::point_mass));
      for (double phi : {-0.1, 0.25}) {
        for (double v : {0.0, 1.5}) {
          for (double a : {-20.0, 0.0, 10.0}) {
            // tau_phi producing phiddot = a, from the reference M, M', G (eq. 39).
            const double h = 1e-3;
            const double dm = (ref.mass(phi + h) - ref.mass(phi - h)) / (2 * h);
            const double tau = ref.mass(phi) * a + 0.5 * dm * v * v + ref.gravity_torque(phi);
            const auto c = model.cop(phi, v, tau);
            CAPTURE(phi);
            CAPTURE(v);
            CAPTURE(a);
            CHECK(c.phi_ddot == doctest::Approx(a).epsilon(1e-6).scale(1.0));
            CHECK(std::abs(c.cop - ref.zmp(phi, v, a)) < 2e-6);
            // Decomposition (40) holds exactly at the point, and p = dP/dtau_phi.
            const auto d = model.cop_decomposition(phi, v, tau);
            CHECK(d.p * tau + d.q + d.r == doctest::Approx(c.cop).epsilon(1e-12));
            const double dtau = 1e-4;
            const double p_fd = (model.cop(phi, v, tau + dtau).cop - model.cop(phi, v, tau - dtau).cop) / (2 * dtau);
            CHECK(d.p == doctest::Approx(p_fd).epsilon(1e-6));
            CHECK(d.p < 0.0);
          }
        }
        // At rest with tau_phi = G: Q = 0 and P G + R = P_static.
        const auto t = model.terms(phi);
        const auto d0 = model.cop_decomposition(phi, 0.0, t.gravity_torque);
        CHECK(std::abs(d0.q) < 1e-14);
        CHECK(d0.p * t.gravity_torque + d0.r == doctest::Approx(t.static_cop).epsilon(1e-12));
      }
    }
  }
}

TEST_CASE_TEMPLATE("double support model: stationary states (eqs. 42-44)", T, float, double) {
  for (double xf : {0.07, 0.10}) {
    for (double alpha : {0.0, 0.2, -0.2}) {
      const DoubleSupportModel<T> model(paper_config<T>(xf, alpha, LinkInertia::uniform_rod));
      for (double pd : {-0.04, 0.0, 0.03, 0.06}) {
        CAPTURE(xf);
        CAPTURE(alpha);
        CAPTURE(pd);
        const auto s = model.stationary(T(pd));
        REQUIRE(poise::is_ok(s.status));
        CHECK(std::abs(double(model.static_cop(s.phi)) - pd) < 10 * tol_of<T>());
        CHECK(double(s.d_static_cop) > 0.0);
        CHECK(std::abs(double(model.acceleration(s.phi, T(0), s.tau_phi))) < 100 * tol_of<T>());
        // The stationary integral: with it, law (26) outputs G at rest (eq. 42).
        const DoubleSupportGains<T> g{};
        const auto integral = poise::stationary_integral(s, g, T(0));
        const double tau_law = -double(g.kp) * double(s.phi) + double(g.kf) * double(integral.tau_f);
        CHECK(tau_law == doctest::Approx(double(s.tau_phi)).epsilon(1e-4).scale(1.0));
      }
    }
  }
  // Hand calculation, parallelogram (x_f = l_B): x_G = 2 rho sin phi, y_G = 2 rho cos phi with
  // rho = 0.075 m, so P_d = 0 on a slope alpha gives phi = alpha, and P_d = 0.03 on flat
  // ground gives sin phi = 0.2.
  const DoubleSupportModel<T> slope(paper_config<T>(0.07, 0.2, LinkInertia::uniform_rod));
  CHECK(double(slope.stationary(T(0)).phi) == doctest::Approx(0.2).epsilon(1e-5));
  const DoubleSupportModel<T> flat(paper_config<T>(0.07, 0.0, LinkInertia::uniform_rod));
  CHECK(double(flat.stationary(T(0.03)).phi) == doctest::Approx(std::asin(0.2)).epsilon(1e-5));
  // Out of reach: the four-bar cannot put the CoM past about 0.15 m.
  CHECK(poise::has(flat.stationary(T(0.5)).status, poise::Status::no_solution));
}

TEST_CASE("double support model: parallelogram chain by hand (x_f = l_B, phi = 0)") {
  // Legs rotate about the ankles with theta_RA = -theta_LA = phi, the body translates on a
  // circle of radius L: M = 2 (m l^2 + I_leg) + M_B L^2, G' = -(2 m l + M_B L) g,
  // S = 2 rho, Pbar = -1 / (m_total g).
  const double m = 1.25, mb = 2.5, l = 0.1, L = 0.2;
  const double i_leg = m * L * L / 12;
  const DoubleSupportModel<double> model(paper_config<double>(0.07, 0.0, LinkInertia::uniform_rod));
  const auto lin = model.linearize(model.stationary(0.0));
  CHECK(lin.mass == doctest::Approx(2 * (m * l * l + i_leg) + mb * L * L).epsilon(1e-12));
  CHECK(lin.d_gravity_torque == doctest::Approx(-(2 * m * l + mb * L) * g0).epsilon(1e-12));
  CHECK(lin.d_static_cop == doctest::Approx(0.15).epsilon(1e-12));
  CHECK(lin.cop_torque_gain == doctest::Approx(-1.0 / (5.0 * g0)).epsilon(1e-12));
  CHECK(lin.controllability_det == doctest::Approx(0.15 / std::pow(lin.mass, 3)).epsilon(1e-10));
}

TEST_CASE_TEMPLATE("double support model: A, B against finite differences of the nonlinear model", T, float, double) {
  for (double xf : {0.07, 0.10}) {
    for (double alpha : {0.0, 0.2}) {
      for (double pd : {0.0, 0.03}) {
        const DoubleSupportModel<double> ref(paper_config<double>(xf, alpha, LinkInertia::uniform_rod));
        const DoubleSupportModel<T> model(paper_config<T>(xf, alpha, LinkInertia::uniform_rod));
        const auto s = model.stationary(T(pd));
        const auto lin = model.linearize(s);
        REQUIRE(poise::is_ok(lin.status));
        // f(x, u) = (phidot, phiddot, P_d - P_CoP), x = (phi, phidot, tau_f), tau = taubar + u.
        const double phib = double(s.phi), taub = ref.terms(phib).gravity_torque;
        auto f = [&](const Vec3d& x, double u) {
          const auto c = ref.cop(phib + x(0), x(1), taub + u);
          return Vec3d(x(1), c.phi_ddot, pd - c.cop);
        };
        Mat3d a_fd;
        Vec3d b_fd;
        const double h = 1e-6;
        for (int j = 0; j < 3; ++j) {
          Vec3d e = Vec3d::Zero();
          e(j) = h;
          a_fd.col(j) = (f(e, 0.0) - f(-e, 0.0)) / (2 * h);
        }
        b_fd = (f(Vec3d::Zero(), h) - f(Vec3d::Zero(), -h)) / (2 * h);
        // The stationary state is an equilibrium (up to the rounding of phibar in T).
        CHECK(f(Vec3d::Zero(), 0.0).norm() < (std::is_same<T, float>::value ? 1e-5 : 1e-12));
        for (int i = 0; i < 3; ++i) {
          for (int j = 0; j < 3; ++j) {
            CHECK(std::abs(double(lin.a(i, j)) - a_fd(i, j)) < 1e-6 + 100 * tol_of<T>() * std::abs(a_fd(i, j)));
          }
          CHECK(std::abs(double(lin.b(i)) - b_fd(i)) < 1e-6 + 100 * tol_of<T>() * std::abs(b_fd(i)));
        }
        // Eq. (47)-(48): controllable, det = Sbar / Mbar^3 (hand formula from the FD entries).
        CHECK(lin.controllability_rank == 3);
        const double m_fd = 1.0 / b_fd(1);
        const double s_fd = -(a_fd(2, 0) - b_fd(2) * a_fd(1, 0) * m_fd);  // S = -A(2,0) + Pbar G'
        CHECK(double(lin.d_static_cop) == doctest::Approx(s_fd).epsilon(1e-5 + 100 * tol_of<T>()));
        CHECK(double(lin.controllability_det) ==
              doctest::Approx(s_fd / (m_fd * m_fd * m_fd)).epsilon(1e-5 + 100 * tol_of<T>()));
      }
    }
  }
}

TEST_CASE("double support model: link kinematics against the reference geometry") {
  for (double xf : {0.07, 0.10}) {
    const RefRobot ref(xf, 0.0, true);
    const DoubleSupportModel<double> model(paper_config<double>(xf, 0.0, LinkInertia::uniform_rod));
    for (double phi : {-0.3, 0.1, 0.45}) {
      const auto k = model.kinematics(phi);
      REQUIRE(poise::is_ok(k.status));
      const double h = 1e-4;
      const RefBody a = ref.at(phi - h), b = ref.at(phi), c = ref.at(phi + h);
      for (int i = 0; i < 3; ++i) {
        const auto& l = k.links[static_cast<std::size_t>(i)];
        CHECK((l.position - b.link[i].r).norm() < 1e-14);
        CHECK((l.d_position - (c.link[i].r - a.link[i].r) / (2 * h)).norm() < 1e-8);
        CHECK((l.dd_position - (c.link[i].r - 2 * b.link[i].r + a.link[i].r) / (h * h)).norm() < 1e-6);
        CHECK(l.d_angle == doctest::Approx((c.link[i].angle - a.link[i].angle) / (2 * h)).epsilon(1e-7));
        CHECK(l.dd_angle == doctest::Approx((c.link[i].angle - 2 * b.link[i].angle + a.link[i].angle) / (h * h))
                                .epsilon(1e-5)
                                .scale(1.0));
      }
      // dtheta/dphi is eq. (33); d2theta/dphi2 against central differences of it.
      const auto jm = ref.chain.jacobian(ref.chain.inverse(phi - h).theta).j;
      const auto jp = ref.chain.jacobian(ref.chain.inverse(phi + h).theta).j;
      CHECK((k.d_theta - ref.chain.jacobian(k.theta).j).norm() < 1e-14);
      CHECK((k.dd_theta - (jp - jm) / (2 * h)).norm() < 1e-6);
    }
  }
}

TEST_CASE("double support model: nonlinear closed loop (42)-(44) and its linearization") {
  for (double alpha : {0.0, 0.2}) {
    const DoubleSupportModel<double> model(paper_config<double>(0.10, alpha, LinkInertia::uniform_rod));
    const auto s = model.stationary(0.03);
    const auto lin = model.linearize(s);
    const DoubleSupportGains<double> g{};
    const double phi_d = 0.05;
    for (auto sign : {CopIntegralSign::law_26, CopIntegralSign::printed_eq41}) {
      // At the stationary integral (eq. 42 at rest) every derivative vanishes: P_CoP = P_d.
      const auto si = poise::stationary_integral(s, g, phi_d);
      CHECK(g.kf * si.tau_f == doctest::Approx(s.tau_phi - g.kp * (phi_d - s.phi)));
      const Vec3d x0(s.phi, 0.0, si.tau_f);
      CHECK(poise::closed_loop_derivative(model, x0, 0.03, g, phi_d, sign).norm() < 1e-12);
      // Its Jacobian by central differences equals the closed-loop matrix (in x = (phi,
      // phidot, tau_f) for law 26; the printed tau_f is minus ours, so conjugate by diag(1,1,-1)).
      Mat3d jac;
      const double h = 1e-7;
      for (int j = 0; j < 3; ++j) {
        Vec3d e = Vec3d::Zero();
        e(j) = h;
        jac.col(j) = (poise::closed_loop_derivative(model, x0 + e, 0.03, g, phi_d, sign) -
                      poise::closed_loop_derivative(model, x0 - e, 0.03, g, phi_d, sign)) / (2 * h);
      }
      const double sigma = sign == CopIntegralSign::law_26 ? 1.0 : -1.0;
      const Mat3d t = Vec3d(1.0, 1.0, sigma).asDiagonal();
      const Mat3d expected = t * poise::closed_loop_matrix(lin, g, sign) * t;
      CHECK((jac - expected).norm() < 1e-5 * expected.norm());
    }
  }
}

TEST_CASE("double support model: the reference example of docs/theory.md, correction 1 (x_f = 0.10, rods, 5/10/100)") {
  // Reference numbers in docs/theory.md, correction 1: law (26) eigenvalues -35.5 and -0.22 +- 1.77j, the printed
  // (41) sign a real eigenvalue about +1.44, G' about -7.5, K_f below about 480.
  // Built here from the energy-based references at phi = 0 (P_d = 0, flat ground).
  const RefRobot ref(0.10, 0.0, true);
  const double h = 1e-4;
  const double m = ref.mass(0.0);
  const double gp = (ref.gravity_torque(h) - ref.gravity_torque(-h)) / (2 * h);
  auto p_static = [&](double phi) { return ref.zmp(phi, 0.0, 0.0); };
  const double s = (p_static(h) - p_static(-h)) / (2 * h);
  const double da = 1.0;
  const double pbar = (ref.zmp(0.0, 0.0, da) - ref.zmp(0.0, 0.0, -da)) / (2 * da) / m;
  CHECK(gp == doctest::Approx(-7.5).epsilon(0.01));
  using Poles = Eigen::Matrix<std::complex<double>, 3, 1>;
  const Poles ev26 = Eigen::EigenSolver<Mat3d>(test_closed_loop(m, gp, s, pbar, 10, 5, 100, 1.0)).eigenvalues();
  const Poles ev41 = Eigen::EigenSolver<Mat3d>(test_closed_loop(m, gp, s, pbar, 10, 5, 100, -1.0)).eigenvalues();
  CHECK(std::abs(nearest(ev26, {-35.5, 0.0}) - std::complex<double>(-35.5, 0.0)) < 0.1);
  CHECK(std::abs(nearest(ev26, {-0.22, 1.77}) - std::complex<double>(-0.22, 1.77)) < 0.01);
  CHECK(std::abs(nearest(ev26, {-0.22, -1.77}) - std::complex<double>(-0.22, -1.77)) < 0.01);
  CHECK(std::abs(nearest(ev41, {1.44, 0.0}) - std::complex<double>(1.44, 0.0)) < 0.01);

  // The library agrees with the reference construction.
  const DoubleSupportModel<double> model(paper_config<double>(0.10, 0.0, LinkInertia::uniform_rod));
  const auto lin = model.linearize(model.stationary(0.0));
  CHECK(lin.mass == doctest::Approx(m).epsilon(1e-8));
  CHECK(lin.d_gravity_torque == doctest::Approx(gp).epsilon(1e-6));
  CHECK(lin.d_static_cop == doctest::Approx(s).epsilon(1e-6));
  CHECK(lin.cop_torque_gain == doctest::Approx(pbar).epsilon(1e-6));
  const DoubleSupportGains<double> paper{};  // (K_p, K_d, K_f) = (10, 5, 100)
  const auto c26 = poise::check_gains(lin, paper);
  const auto c41 = poise::check_gains(lin, paper, CopIntegralSign::printed_eq41);
  for (int i = 0; i < 3; ++i) {
    CHECK(std::abs(nearest(ev26, c26.poles(i)) - c26.poles(i)) < 1e-6);
    CHECK(std::abs(nearest(ev41, c41.poles(i)) - c41.poles(i)) < 1e-6);
  }
  CHECK(c26.left_half_plane);
  CHECK(c26.routh.stable);
  CHECK_FALSE(c41.left_half_plane);
  CHECK_FALSE(c41.routh.stable);
  CHECK_FALSE(c41.routh.integral_positive);
  // K_f bound: the closed loop loses stability at K_f = kf_max (eigenvalues of test matrices).
  const auto lim = poise::gain_limits(lin, 5.0, 10.0);
  CHECK(lim.kf_max == doctest::Approx(480).epsilon(0.005));
  CHECK(lim.kp_min == doctest::Approx(7.5).epsilon(0.01));
  auto max_re = [&](double kf) {
    const Poles ev = Eigen::EigenSolver<Mat3d>(test_closed_loop(m, gp, s, pbar, 10, 5, kf, 1.0)).eigenvalues();
    return std::max({ev(0).real(), ev(1).real(), ev(2).real()});
  };
  CHECK(max_re(0.99 * lim.kf_max) < 0.0);
  CHECK(max_re(1.01 * lim.kf_max) > 0.0);
  MESSAGE("reference (x_f = 0.10, rods, phi = 0): poles(26) = " << c26.poles(0) << ", " << c26.poles(1) << ", "
          << c26.poles(2) << "; poles(41) = " << c41.poles(0) << ", " << c41.poles(1) << ", " << c41.poles(2)
          << "; G' = " << lin.d_gravity_torque << "; K_f max = " << lim.kf_max);
}

TEST_CASE("double support model: sign verdict and Routh-Hurwitz over a gain grid") {
  // Every gain set: the Routh-Hurwitz verdict equals the eigenvalue verdict of a matrix built
  // here; with the printed (41) sign and K_f > 0, no gain set is stable.
  for (double xf : {0.07, 0.10}) {
    for (double alpha : {0.0, 0.2}) {
      const DoubleSupportModel<double> model(paper_config<double>(xf, alpha, LinkInertia::uniform_rod));
      const auto lin = model.linearize(model.stationary(0.02));
      int stable26 = 0, stable41 = 0, total = 0;
      for (double kd : {0.5, 2.0, 5.0, 20.0}) {
        for (double kp : {2.0, 7.0, 8.0, 15.0, 60.0}) {
          for (double kf : {1.0, 30.0, 100.0, 400.0, 1500.0, 5000.0}) {
            for (double sigma : {1.0, -1.0}) {
              const DoubleSupportGains<double> g{kp, kd, kf};
              const auto sign = sigma > 0 ? CopIntegralSign::law_26 : CopIntegralSign::printed_eq41;
              const auto rh = poise::routh_hurwitz(lin, g, sign);
              const Eigen::Matrix<std::complex<double>, 3, 1> ev =
                  Eigen::EigenSolver<Mat3d>(test_closed_loop(lin.mass, lin.d_gravity_torque, lin.d_static_cop,
                                                             lin.cop_torque_gain, kp, kd, kf, sigma))
                      .eigenvalues();
              const bool lhp = ev(0).real() < 0 && ev(1).real() < 0 && ev(2).real() < 0;
              CHECK(rh.stable == lhp);
              if (sigma > 0) stable26 += lhp ? 1 : 0;
              else stable41 += lhp ? 1 : 0;
              // Characteristic polynomial a3 s^3 + a2 s^2 + a1 s + a0 vanishes at each eigenvalue.
              for (int i = 0; i < 3; ++i) {
                const std::complex<double> z = ev(i);
                const std::complex<double> val = ((rh.a3 * z + rh.a2) * z + rh.a1) * z + rh.a0;
                CHECK(std::abs(val) < 1e-8 * (1 + std::abs(rh.a0) + std::abs(rh.a1 * z) +
                                              std::abs(rh.a2 * z * z) + std::abs(rh.a3 * z * z * z)));
              }
              ++total;
            }
          }
        }
      }
      CHECK(stable26 > 0);
      CHECK(stable41 == 0);
      CHECK(total == 240);
    }
  }
}

TEST_CASE_TEMPLATE("double support model: LQ design solves the CARE and stabilizes", T, float, double) {
  for (double xf : {0.07, 0.10}) {
    for (double alpha : {0.0, 0.2}) {
      const DoubleSupportModel<T> model(paper_config<T>(xf, alpha, LinkInertia::uniform_rod));
      const auto s = model.stationary(T(0.03));
      const auto lin = model.linearize(s);
      poise::LqWeights<T> w;  // defaults: diag(100, 1, 1e5), R = 1
      const auto d = poise::design_lq(model, s, w);
      CAPTURE(xf);
      CAPTURE(alpha);
      REQUIRE(poise::is_ok(d.status));
      // CARE residual in physical units, from the linearization (checked against FD above).
      const Mat3d a = lin.a.template cast<double>();
      const Vec3d b = lin.b.template cast<double>();
      const Mat3d p = d.riccati.template cast<double>();
      const Mat3d q = w.state_weights.template cast<double>().asDiagonal();
      const double r = double(w.input_weight);
      const Mat3d res = a.transpose() * p + p * a - p * b * b.transpose() * p / r + q;
      // Relative to the size of the terms (the state units differ by orders of magnitude).
      const Mat3d pa = a.transpose() * p;
      const Mat3d pbbp = p * b * b.transpose() * p / r;
      for (int i = 0; i < 3; ++i) {
        for (int j = 0; j < 3; ++j) {
          const double scale = std::abs(pa(i, j)) + std::abs(pa(j, i)) + std::abs(pbbp(i, j)) + q(i, j) +
                               std::sqrt(q(i, i) * q(j, j));
          CHECK(std::abs(res(i, j)) < (std::is_same<T, float>::value ? 1e-3 : 1e-9) * scale);
        }
      }
      // P symmetric positive definite, K = R^-1 B^T P.
      CHECK((p - p.transpose()).norm() < 1e-9 * p.norm());
      CHECK(Eigen::SelfAdjointEigenSolver<Mat3d>(p).eigenvalues().minCoeff() > 0.0);
      const Eigen::RowVector3d k = b.transpose() * p / r;
      CHECK(double(d.gains.kp) == doctest::Approx(k(0)).epsilon(std::is_same<T, float>::value ? 1e-3 : 1e-9));
      CHECK(double(d.gains.kd) == doctest::Approx(k(1)).epsilon(std::is_same<T, float>::value ? 1e-3 : 1e-9));
      CHECK(double(d.gains.kf) == doctest::Approx(-k(2)).epsilon(std::is_same<T, float>::value ? 1e-3 : 1e-9));
      // Hand result: A has a zero third column, so the (3,3) entry of the CARE reads
      // q3 - (B^T P)_3^2 / R = 0: K_f = sqrt(q3 / R).
      CHECK(double(d.gains.kf) == doctest::Approx(std::sqrt(1e5)).epsilon(1e-4));
      // Stable poles (eigenvalues of A - B K built here).
      const Eigen::Matrix<std::complex<double>, 3, 1> ev = Eigen::EigenSolver<Mat3d>(a - b * k).eigenvalues();
      for (int i = 0; i < 3; ++i) CHECK(ev(i).real() < -1.0);
      CHECK(d.check.left_half_plane);
      CHECK(d.check.routh.stable);
      if (std::is_same<T, double>::value) {
        MESSAGE("LQ diag(100, 1, 1e5), R = 1 at x_f = " << xf << ", alpha = " << alpha << ", P_d = 0.03: K_p = "
                << d.gains.kp << ", K_d = " << d.gains.kd << ", K_f = " << d.gains.kf << ", poles " << d.check.poles(0)
                << " " << d.check.poles(1) << " " << d.check.poles(2) << ", iterations " << d.iterations);
      }
    }
  }
  // Bad weights are rejected.
  poise::LqWeights<T> bad;
  bad.state_weights(1) = T(0);
  CHECK(bad.validate().mentions("lq.state_weights"));
  const DoubleSupportModel<T> model(paper_config<T>(0.07, 0.0, LinkInertia::uniform_rod));
  CHECK(poise::has(poise::design_lq(model, model.stationary(T(0)), bad).status, poise::Status::invalid_config));
}

TEST_CASE_TEMPLATE("double support model: pole placement gives the requested poles", T, float, double) {
  using Cx = std::complex<T>;
  using Poles = Eigen::Matrix<Cx, 3, 1>;
  Poles pair, reals, not_conjugate;
  pair << Cx(-10, 0), Cx(-4, 3), Cx(-4, -3);
  reals << Cx(-2, 0), Cx(-6, 0), Cx(-15, 0);
  not_conjugate << Cx(-10, 0), Cx(-4, 3), Cx(-4, 2);
  for (double xf : {0.07, 0.10}) {
    for (double alpha : {0.0, 0.2}) {
      const DoubleSupportModel<T> model(paper_config<T>(xf, alpha, LinkInertia::uniform_rod));
      const auto s = model.stationary(T(0.03));
      const auto lin = model.linearize(s);
      for (const Poles* want : {&pair, &reals}) {
        const auto d = poise::design_pole_placement(model, s, *want);
        REQUIRE(poise::is_ok(d.status));
        const Mat3d acl = test_closed_loop(double(lin.mass), double(lin.d_gravity_torque), double(lin.d_static_cop),
                                           double(lin.cop_torque_gain), double(d.gains.kp), double(d.gains.kd),
                                           double(d.gains.kf), 1.0);
        const Eigen::Matrix<std::complex<double>, 3, 1> ev = Eigen::EigenSolver<Mat3d>(acl).eigenvalues();
        for (int i = 0; i < 3; ++i) {
          const std::complex<double> z((*want)(i).real(), (*want)(i).imag());
          CHECK(std::abs(nearest(ev, z) - z) < (std::is_same<T, float>::value ? 2e-2 : 1e-7));
        }
        // Hand derivation by matching M s^3 + (K_d + K_f Pbar M) s^2 + (K_p + G') s + K_f S with
        // M (s^3 + c2 s^2 + c1 s + c0).
        std::complex<double> p0((*want)(0).real(), (*want)(0).imag()), p1((*want)(1).real(), (*want)(1).imag()),
            p2((*want)(2).real(), (*want)(2).imag());
        const double c2 = -(p0 + p1 + p2).real(), c1 = (p0 * p1 + p0 * p2 + p1 * p2).real(), c0 = -(p0 * p1 * p2).real();
        const double m = double(lin.mass);
        const double kf = m * c0 / double(lin.d_static_cop);
        const double tol = std::is_same<T, float>::value ? 1e-3 : 1e-9;
        CHECK(double(d.gains.kf) == doctest::Approx(kf).epsilon(tol));
        CHECK(double(d.gains.kp) == doctest::Approx(m * c1 - double(lin.d_gravity_torque)).epsilon(tol));
        CHECK(double(d.gains.kd) == doctest::Approx(m * c2 - kf * double(lin.cop_torque_gain) * m).epsilon(tol));
        CHECK(d.check.left_half_plane);
        CHECK(d.check.consistent);
        if (std::is_same<T, double>::value && want == &pair) {
          MESSAGE("pole placement (-10, -4 +- 3j) at x_f = " << xf << ", alpha = " << alpha << ", P_d = 0.03: K_p = "
                  << d.gains.kp << ", K_d = " << d.gains.kd << ", K_f = " << d.gains.kf);
        }
      }
      CHECK(poise::has(poise::design_pole_placement(model, s, not_conjugate).status, poise::Status::invalid_config));
    }
  }
}

TEST_CASE("double support model: AutoDiffScalar through the model gives the same derivatives") {
  using Ad = Eigen::AutoDiffScalar<Eigen::Matrix<double, 1, 1>>;
  DoubleSupportModelConfig<Ad> c;
  c.chain.half_stance = Ad(0.10);
  c.slope = Ad(0.2);
  const DoubleSupportModel<Ad> model(c);
  const DoubleSupportModel<double> plain(paper_config<double>(0.10, 0.2, LinkInertia::uniform_rod));
  for (double phi : {-0.2, 0.1, 0.4}) {
    const Ad x(phi, Eigen::Matrix<double, 1, 1>::Constant(1.0));
    const auto t = model.terms(x);
    const auto tp = plain.terms(phi);
    CHECK(t.mass.value() == doctest::Approx(tp.mass).epsilon(1e-14));
    CHECK(t.mass.derivatives()(0) == doctest::Approx(tp.d_mass).epsilon(1e-10));
    CHECK(t.gravity_torque.derivatives()(0) == doctest::Approx(tp.d_gravity_torque).epsilon(1e-10));
    CHECK(t.static_cop.derivatives()(0) == doctest::Approx(tp.d_static_cop).epsilon(1e-10));
  }
}

TEST_CASE("double support model: configuration validation and guards") {
  DoubleSupportModelConfig<double> c;
  CHECK(c.validate().ok());
  c.gravity = 0.0;
  c.slope = 2.0;
  const auto r = c.validate();
  CHECK(r.mentions("model.gravity"));
  CHECK(r.mentions("model.slope"));
  const DoubleSupportModel<double> bad(c);
  CHECK(poise::has(bad.stationary(0.0).status, poise::Status::invalid_config));
  CHECK(poise::has(bad.terms(0.0).status, poise::Status::invalid_config));
  const DoubleSupportModel<double> good{};
  CHECK(poise::has(good.stationary(std::nan("")).status, poise::Status::non_finite_input));
  DoubleSupportGains<double> g{};
  CHECK(g.validate().ok());
  const auto law = poise::to_law_config(DoubleSupportGains<double>{21.0, 3.0, 227.0});
  CHECK(law.kp == 21.0);
  CHECK(law.kd == 3.0);
  CHECK(law.kf == 227.0);
}

TEST_SUITE_END();
