// SPDX-License-Identifier: MIT
#pragma once

/// @file double_support_dynamics.hpp
/// The 1-DoF double-support dynamics of Section III.C-D (eqs. 39-40, 45-48, 50-51), derived
/// from the closed chain's kinematics (model/closed_chain.hpp) and the link masses: link
/// motion along phi, the equation of motion (39), the exact ZMP (40), the stationary
/// (static-equilibrium) states and the linearization (45)-(46) with its controllability
/// matrix (47)-(48). This is plant modelling only: it depends on `core/` and `model/`, not on
/// `control/`, and uses no eigenvalue solver. The stability analysis and the gain design of
/// law (26) are free functions over this model in `analysis/` (closed_loop.hpp,
/// stability.hpp, gain_design.hpp; docs/gain_design.md).
///
/// Frame and signs: docs/conventions.md (x toward the left foot, y along the ground normal;
/// the slope alpha is gravity tilted in the ground frame, eqs. 50-51:
/// g = (g_x, g_y) = (-g sin alpha, -g cos alpha)). Angles of links are counter-clockwise
/// (about z = x cross y).
///
/// Model choices (see docs/gain_design.md):
/// - link masses: body M with its CoM at the hip midpoint, each leg m with its CoM at l from
///   the ankle on the ankle-hip line, feet fixed on the ground (their mass m_f adds to the
///   static load only);
/// - link inertias (LinkInertia): point masses, or uniform rods (body: length 2 l_B,
///   I = M (2 l_B)^2 / 12; legs: length L, I = m L^2 / 12 about their CoM);
/// - derivatives along phi are exact: theta(phi) from ClosedChain::inverse, dtheta/dphi from
///   ClosedChain::jacobian (eq. 33) and d2theta/dphi2 by differentiating eqs. (33)-(36) once
///   more in closed form. No finite-difference step is needed (float keeps its digits), and
///   the code stays scalar-generic (float, double, AutoDiffScalar). The linearization needs
///   only first and second derivatives along phi, so no third derivative is required.
///
/// The linearization's integral state is tau_f = integral(P_d - P_CoP) dt, the sign of law
/// (26); the printed eqs. (41), (43), (44) have the opposite sign, a typo (docs/theory.md,
/// "Corrections to the printed paper"; analysis/closed_loop.hpp evaluates both).
///
/// Off the hot path (analysis and simulation), but allocation-free (fixed-size Eigen only)
/// and noexcept.

#include <poise/core/scalar.hpp>
#include <poise/core/status.hpp>
#include <poise/core/validation.hpp>
#include <poise/model/closed_chain.hpp>

#include <Eigen/Core>
#include <Eigen/LU>

#include <array>
#include <cstddef>
#include <limits>

namespace poise {

/// How the links' rotational inertia is modelled.
enum class LinkInertia : int {
  point_mass = 0,   ///< every link a point mass at its CoM (I = 0)
  uniform_rod = 1,  ///< body: rod of length 2 l_B; legs: rods of length L (I = m L^2 / 12)
};

/// Index of each moving link in DoubleSupportKinematics::links.
enum DoubleSupportLink : int { right_leg_link = 0, body_link = 1, left_leg_link = 2 };

/// Configuration of the double-support model.
template <typename Scalar>
struct DoubleSupportModelConfig {
  ClosedChainParams<Scalar> chain{};                 ///< geometry and masses (SI, see there)
  LinkInertia inertia = LinkInertia::uniform_rod;    ///< link inertia model
  Scalar gravity = Scalar(9.81);                     ///< g [m/s^2], > 0
  /// alpha [rad]: slope of the ground, > 0 when the ground rises toward +x (the left foot);
  /// enters only as tilted gravity (eqs. 50-51). |alpha| < pi/2. The controller never
  /// knows it; it is a plant parameter for analysis and simulation.
  Scalar slope = Scalar(0);

  ValidationReport validate() const noexcept {
    ValidationReport r = chain.validate();
    r.require(is_finite(gravity) && gravity > Scalar(0), "model.gravity",
              "must be finite and > 0");
    const Scalar half_pi = pi<Scalar>() / Scalar(2);
    r.require(is_finite(slope) && slope < half_pi && Scalar(-half_pi) < slope, "model.slope",
              "must be finite and in (-pi/2, pi/2)");
    r.require(inertia == LinkInertia::point_mass || inertia == LinkInertia::uniform_rod,
              "model.inertia", "must be point_mass or uniform_rod");
    return r;
  }
};

/// One moving link along the closed chain: CoM position and ccw angle, with their first and
/// second derivatives along phi.
template <typename Scalar>
struct LinkMotion {
  using Vec2 = Eigen::Matrix<Scalar, 2, 1>;
  Vec2 position = Vec2::Zero();    ///< r [m]
  Vec2 d_position = Vec2::Zero();  ///< dr/dphi [m/rad]
  Vec2 dd_position = Vec2::Zero(); ///< d2r/dphi2 [m/rad^2]
  Scalar angle = Scalar(0);        ///< psi, ccw, up to a constant [rad]
  Scalar d_angle = Scalar(0);      ///< dpsi/dphi [rad/rad]
  Scalar dd_angle = Scalar(0);     ///< d2psi/dphi2 [rad/rad^2]
  Scalar mass = Scalar(0);         ///< [kg]
  Scalar inertia = Scalar(0);      ///< about the CoM [kg m^2]
};

/// Posture and link motion at one sway angle.
template <typename Scalar>
struct DoubleSupportKinematics {
  using Joints = Eigen::Matrix<Scalar, 4, 1>;
  Scalar phi = Scalar(0);                   ///< [rad]
  Joints theta = Joints::Zero();            ///< theta(phi) [rad]
  Joints d_theta = Joints::Zero();          ///< J = dtheta/dphi (eq. 33)
  Joints dd_theta = Joints::Zero();         ///< dJ/dphi [1/rad]
  std::array<LinkMotion<Scalar>, 3> links{};  ///< right leg, body, left leg
  Status status = Status::ok;               ///< from the inverse map and the Jacobian
};

/// Coefficients of eqs. (39)-(40) at one sway angle.
///
/// The ZMP of eq. (40) is P_CoP = N / D with
///   N = N0 + N_a phiddot + N_v phidot^2,  D = D0 + D_a phiddot + D_v phidot^2,
///   N = sum m (x (yddot - g_y) - y (xddot - g_x)) + I psiddot,  D = sum m (yddot - g_y).
template <typename Scalar>
struct DoubleSupportTerms {
  Scalar phi = Scalar(0);              ///< [rad]
  Scalar mass = Scalar(0);             ///< M(phi) [kg m^2]
  Scalar d_mass = Scalar(0);           ///< dM/dphi [kg m^2/rad]
  Scalar gravity_torque = Scalar(0);   ///< G(phi) = dV/dphi [N m]
  Scalar d_gravity_torque = Scalar(0); ///< G' = dG/dphi [N m/rad]
  Scalar static_cop = Scalar(0);       ///< P_static = N0 / D0 [m]
  Scalar d_static_cop = Scalar(0);     ///< S = dP_static/dphi [m/rad]
  Scalar cop_accel_gain = Scalar(0);   ///< dP_CoP/dphiddot at phidot = phiddot = 0 [m s^2/rad]
  Scalar n0 = Scalar(0);               ///< [N m]
  Scalar n_a = Scalar(0);              ///< [kg m^2/rad]
  Scalar n_v = Scalar(0);              ///< [kg m^2/rad^2]
  Scalar d0 = Scalar(0);               ///< total weight along the normal [N]
  Scalar d_a = Scalar(0);              ///< [kg m/rad]
  Scalar d_v = Scalar(0);              ///< [kg m/rad^2]
  Status status = Status::ok;

  /// C(phi, phidot) = (1/2) M'(phi) phidot^2 [N m] (eq. 39).
  Scalar coriolis(const Scalar& phi_dot) const noexcept {
    return d_mass * phi_dot * phi_dot / Scalar(2);  // Eq. (39): C = (1/2) M' phidot^2
  }
};

/// The exact ZMP (= CoP, eq. 40) for a state and a generalized force.
template <typename Scalar>
struct DoubleSupportCop {
  Scalar cop = Scalar(0);          ///< P_CoP [m]
  Scalar total_force = Scalar(0);  ///< F_all = D [N] (eq. 19)
  Scalar phi_ddot = Scalar(0);     ///< from eq. (39) [rad/s^2]
  Status status = Status::ok;      ///< Status::unloaded when F_all <= 0 (cop = 0 then)
};

/// The paper's decomposition (40) at a point: P_CoP = p tau_phi + q + r, with
/// p = dP_CoP/dtau_phi at (phi, phidot, tau_phi), r = R(phi) = P_static - p_s G (p_s = p at
/// phidot = 0, tau_phi = G), and q the remainder (velocity terms and the curvature of the
/// rational map; q = 0 at phidot = 0, tau_phi = G).
template <typename Scalar>
struct CopDecomposition {
  Scalar p = Scalar(0);  ///< P(theta) [m/(N m)]
  Scalar q = Scalar(0);  ///< Q(theta, thetadot) [m]
  Scalar r = Scalar(0);  ///< R(theta, g, F) [m]
  Status status = Status::ok;
};

/// Stationary state for a CoP target (eqs. 42-44 with the sign of 26).
template <typename Scalar>
struct DoubleSupportStationary {
  using Joints = Eigen::Matrix<Scalar, 4, 1>;
  Scalar cop = Scalar(0);      ///< P_d [m] (P_static(phi) = P_d)
  Scalar phi = Scalar(0);      ///< phibar [rad]
  Joints theta = Joints::Zero();  ///< theta(phibar) [rad]
  Scalar tau_phi = Scalar(0);  ///< taubar_phi = G(phibar) [N m]
  Scalar d_static_cop = Scalar(0);  ///< S at phibar [m/rad] (> 0 on the usable branch)
  Status status = Status::ok;  ///< no_solution when P_d is out of reach
};

/// Linearization (45)-(46) about a stationary state.
///
/// State x = (dphi, dphidot, dtau_f) with tau_f = integral(P_d - P_CoP) dt, input
/// u = dtau_phi, output dP_CoP = c x + d u:
///   A = [[0, 1, 0], [-G'/M, 0, 0], [-(S - Pbar G'), 0, 0]],  B = (0, 1/M, -Pbar).
template <typename Scalar>
struct DoubleSupportLinearization {
  using Matrix3 = Eigen::Matrix<Scalar, 3, 3>;
  using Vector3 = Eigen::Matrix<Scalar, 3, 1>;
  using Row3 = Eigen::Matrix<Scalar, 1, 3>;
  Scalar phi = Scalar(0);            ///< phibar [rad]
  Scalar tau_phi = Scalar(0);        ///< taubar_phi = G(phibar) [N m]
  Scalar mass = Scalar(0);           ///< Mbar [kg m^2]
  Scalar d_gravity_torque = Scalar(0);  ///< G' [N m/rad] (< 0: gravity destabilizes)
  Scalar d_static_cop = Scalar(0);   ///< Sbar = d(PG + R)/dphi [m/rad]
  Scalar cop_torque_gain = Scalar(0);   ///< Pbar = dP_CoP/dtau_phi [m/(N m)] (< 0)
  Matrix3 a = Matrix3::Zero();       ///< A
  Vector3 b = Vector3::Zero();       ///< B
  Row3 c = Row3::Zero();             ///< dP_CoP/dx
  Scalar d = Scalar(0);              ///< dP_CoP/du = Pbar
  Matrix3 controllability = Matrix3::Zero();  ///< [B, AB, A^2 B] (eq. 47)
  Scalar controllability_det = Scalar(0);     ///< det (eq. 48: = Sbar / Mbar^3)
  int controllability_rank = 0;               ///< numerical rank (3 = controllable)
  Status status = Status::ok;
};

/// The 1-DoF double-support model (eqs. 39-40), its stationary states and its linearization
/// (45)-(48). Immutable after construction; the closed loop under law (26), its stability
/// and the gain design are free functions over it (analysis/closed_loop.hpp,
/// analysis/stability.hpp, analysis/gain_design.hpp).
template <typename Scalar>
class DoubleSupportModel {
 public:
  using Config = DoubleSupportModelConfig<Scalar>;
  using Chain = ClosedChain<Scalar>;
  using Joints = Eigen::Matrix<Scalar, 4, 1>;
  using Vec2 = Eigen::Matrix<Scalar, 2, 1>;
  using Kinematics = DoubleSupportKinematics<Scalar>;
  using Terms = DoubleSupportTerms<Scalar>;

  explicit DoubleSupportModel(const Config& config = Config()) noexcept
      : config_(config), chain_(config.chain), config_ok_(config.validate().ok()) {
    using std::cos;
    using std::sin;
    gravity_ << -config_.gravity * sin(config_.slope), -config_.gravity * cos(config_.slope);  // Eqs. (50)-(51)
  }

  const Config& config() const noexcept { return config_; }
  const Chain& chain() const noexcept { return chain_; }
  ValidationReport validate() const noexcept { return config_.validate(); }
  /// Gravity (g_x, g_y) in the ground frame [m/s^2] (eqs. 50-51 divided by the mass).
  const Vec2& gravity() const noexcept { return gravity_; }

  /// Posture, link positions and their derivatives along phi.
  Kinematics kinematics(const Scalar& phi) const noexcept {
    Kinematics k;
    k.phi = phi;
    Motion mo;
    k.status = motion(phi, mo);
    if (has(k.status, Status::invalid_config) || has(k.status, Status::no_solution)) return k;
    for (int j = 0; j < 4; ++j) {
      k.theta(j) = mo.th[j];
      k.d_theta(j) = mo.d1[j];
      k.dd_theta(j) = mo.d2[j];
    }
    for (int i = 0; i < 3; ++i) {
      LinkMotion<Scalar>& l = k.links[static_cast<std::size_t>(i)];
      l.position(0) = mo.x[i];
      l.position(1) = mo.y[i];
      l.d_position(0) = mo.dx[i];
      l.d_position(1) = mo.dy[i];
      l.dd_position(0) = mo.ddx[i];
      l.dd_position(1) = mo.ddy[i];
      l.angle = mo.a[i];
      l.d_angle = mo.da[i];
      l.dd_angle = mo.dda[i];
      l.mass = mo.m[i];
      l.inertia = mo.in[i];
    }
    return k;
  }

  /// The coefficients of eqs. (39)-(40) at phi.
  Terms terms(const Scalar& phi) const noexcept {
    Terms t;
    t.phi = phi;
    Motion mo;
    t.status = motion(phi, mo);
    if (has(t.status, Status::invalid_config) || has(t.status, Status::no_solution)) return t;
    const Scalar gx = gravity_(0), gy = gravity_(1);
    for (int i = 0; i < 3; ++i) {
      const Scalar m = mo.m[i], in = mo.in[i];
      const Scalar x = mo.x[i], y = mo.y[i];
      const Scalar dx = mo.dx[i], dy = mo.dy[i], ddx = mo.ddx[i], ddy = mo.ddy[i];
      const Scalar da = mo.da[i], dda = mo.dda[i];
      t.mass += m * (dx * dx + dy * dy) + in * da * da;  // Eq. (39): M = sum m |dr/dphi|^2 + I (dpsi/dphi)^2
      t.d_mass += Scalar(2) * (m * (dx * ddx + dy * ddy) + in * da * dda);
      t.gravity_torque -= m * (gx * dx + gy * dy);  // Eq. (39): G = dV/dphi, V = -sum m g.r
      t.d_gravity_torque -= m * (gx * ddx + gy * ddy);
      // Eq. (40): ZMP numerator and denominator, each affine in phiddot and phidot^2.
      t.n0 += m * (x * (-gy) - y * (-gx));
      t.n_a += m * (x * dy - y * dx) + in * da;
      t.n_v += m * (x * ddy - y * ddx) + in * dda;
      t.d0 += m * (-gy);
      t.d_a += m * dy;
      t.d_v += m * ddy;
      t.d_static_cop += m * (dx * (-gy) - dy * (-gx));
    }
    // The fixed feet (at +-x_f, y = 0) add their weight; their moments cancel.
    t.d0 += Scalar(2) * config_.chain.foot_mass * (-gy);
    t.static_cop = t.n0 / t.d0;              // Eq. (40) at phidot = phiddot = 0: P_static = PG + R
    t.d_static_cop = t.d_static_cop / t.d0;  // Eq. (48): S = d(PG + R)/dphi
    t.cop_accel_gain = (t.n_a - t.static_cop * t.d_a) / t.d0;  // Eq. (49): dP/dphiddot = P M
    return t;
  }

  /// phiddot from eq. (39): (tau_phi - C - G) / M.
  Scalar acceleration(const Scalar& phi, const Scalar& phi_dot, const Scalar& tau_phi) const noexcept {
    return acceleration(terms(phi), phi_dot, tau_phi);
  }
  /// The same from precomputed terms.
  static Scalar acceleration(const Terms& t, const Scalar& phi_dot, const Scalar& tau_phi) noexcept {
    if (!(t.mass > Scalar(0))) return Scalar(0);
    return (tau_phi - t.coriolis(phi_dot) - t.gravity_torque) / t.mass;  // Eq. (39)
  }

  /// The exact ZMP (eq. 40) at (phi, phidot) under the generalized force tau_phi.
  DoubleSupportCop<Scalar> cop(const Scalar& phi, const Scalar& phi_dot,
                               const Scalar& tau_phi) const noexcept {
    return cop(terms(phi), phi_dot, tau_phi);
  }
  /// The same from precomputed terms.
  static DoubleSupportCop<Scalar> cop(const Terms& t, const Scalar& phi_dot,
                                      const Scalar& tau_phi) noexcept {
    DoubleSupportCop<Scalar> out;
    out.status = t.status;
    if (has(t.status, Status::invalid_config) || has(t.status, Status::no_solution)) return out;
    const Scalar acc = acceleration(t, phi_dot, tau_phi);  // Eq. (39)
    const Scalar v2 = phi_dot * phi_dot;
    const Scalar num = t.n0 + t.n_a * acc + t.n_v * v2;  // Eq. (40): sum m (x (yddot - g_y) - y (xddot - g_x)) + I psiddot
    const Scalar den = t.d0 + t.d_a * acc + t.d_v * v2;  // Eq. (19): F_all = sum m (yddot - g_y)
    out.phi_ddot = acc;
    out.total_force = den;
    if (!(den > Scalar(0))) {
      out.status |= Status::unloaded;
      return out;
    }
    out.cop = num / den;  // Eq. (40): P_CoP = P_ZMP
    return out;
  }

  /// The decomposition (40) P_CoP = P tau_phi + Q + R at (phi, phidot, tau_phi).
  CopDecomposition<Scalar> cop_decomposition(const Scalar& phi, const Scalar& phi_dot,
                                             const Scalar& tau_phi) const noexcept {
    CopDecomposition<Scalar> out;
    const Terms t = terms(phi);
    const DoubleSupportCop<Scalar> c = cop(t, phi_dot, tau_phi);
    out.status = c.status;
    if (!(t.mass > Scalar(0)) || !(c.total_force > Scalar(0))) {
      out.status |= Status::no_solution;
      return out;
    }
    // d(N/D)/dtau = (N_a D - N D_a) / (D^2 M), since dphiddot/dtau = 1/M.
    out.p = (t.n_a - c.cop * t.d_a) / (c.total_force * t.mass);  // Eq. (40): P(theta)
    const Scalar p_static = t.cop_accel_gain / t.mass;
    out.r = t.static_cop - p_static * t.gravity_torque;  // Eq. (40): R(theta, g, F)
    out.q = c.cop - out.p * tau_phi - out.r;             // Eq. (40): Q(theta, thetadot)
    return out;
  }

  /// Static CoP (= ground projection of the CoM along gravity) at phi [m].
  Scalar static_cop(const Scalar& phi, Status* status = nullptr) const noexcept {
    const ChainPosture<Scalar> post = config_ok_ ? chain_.inverse(phi) : ChainPosture<Scalar>{};
    Status st = config_ok_ ? post.status : Status::invalid_config;
    if (status != nullptr) *status = st;
    if (!config_ok_ || has(st, Status::no_solution)) return Scalar(0);
    return static_cop_of(post.theta);
  }

  /// The stationary state for the CoP target P_d: P_static(phi) = P_d on the branch where
  /// S = dP_static/dphi > 0 (the one through the upright posture), tau_phi = G(phi)
  /// (eqs. 42-44: phidot = 0 and dtau_f/dt = 0 mean P_CoP = P_d).
  ///
  /// Search: 256 intervals over (-pi/2, pi/2), then bisection safeguarded Newton on the
  /// bracket of an increasing crossing nearest to phi = 0. Status::no_solution if P_d is
  /// outside the reachable range of that branch.
  DoubleSupportStationary<Scalar> stationary(const Scalar& cop_target) const noexcept {
    using std::abs;
    DoubleSupportStationary<Scalar> out;
    out.cop = cop_target;
    if (!config_ok_) {
      out.status = Status::invalid_config;
      return out;
    }
    if (!is_finite(cop_target)) {
      out.status = Status::non_finite_input | Status::no_solution;
      return out;
    }
    constexpr int intervals = 256;
    const Scalar half_pi = pi<Scalar>() / Scalar(2);
    const Scalar step = Scalar(2) * half_pi / Scalar(intervals);
    bool found = false;
    Scalar lo = Scalar(0), hi = Scalar(0), flo = Scalar(0), fhi = Scalar(0);
    bool prev_ok = false;
    Scalar prev_phi = Scalar(0), prev_f = Scalar(0);
    for (int i = 1; i < intervals; ++i) {
      const Scalar ph = -half_pi + step * Scalar(i);
      Status st = Status::ok;
      const Scalar f = static_cop(ph, &st) - cop_target;
      const bool ok = is_ok(st);
      if (ok && prev_ok && !(prev_f > Scalar(0)) && !(f < Scalar(0)) && prev_f < f) {
        const Scalar dist_new = abs(prev_phi + ph);
        const Scalar dist_old = abs(lo + hi);
        if (!found || dist_new < dist_old) {
          lo = prev_phi;
          hi = ph;
          flo = prev_f;
          fhi = f;
          found = true;
        }
      }
      prev_ok = ok;
      prev_phi = ph;
      prev_f = f;
    }
    if (!found) {
      out.status = Status::no_solution;
      return out;
    }
    // Safeguarded Newton on [lo, hi] (f(lo) <= 0 <= f(hi)).
    const Scalar tol =
        Scalar(4) * std::numeric_limits<typename ScalarTraits<Scalar>::Real>::epsilon();
    Scalar x = flo == fhi ? lo : lo - flo * (hi - lo) / (fhi - flo);
    for (int it = 0; it < 100; ++it) {
      const Terms t = terms(x);
      const Scalar f = t.static_cop - cop_target;
      if (f == Scalar(0)) break;
      if (f < Scalar(0)) {
        lo = x;
      } else {
        hi = x;
      }
      Scalar next = x - f / t.d_static_cop;
      if (!is_finite(next) || !(next > lo && next < hi)) next = (lo + hi) / Scalar(2);
      const bool done = !(abs(next - x) > tol * (Scalar(1) + abs(x)));
      x = next;
      if (done) break;
    }
    const Terms t = terms(x);
    out.phi = x;
    out.theta = chain_.inverse(x).theta;
    out.tau_phi = t.gravity_torque;  // Eq. (42) at rest: taubar_phi = G(phibar)
    out.d_static_cop = t.d_static_cop;
    out.status = t.status;
    return out;
  }

  /// Linearization (45)-(46) about a stationary state, with the controllability matrix (47)
  /// and its determinant (48).
  DoubleSupportLinearization<Scalar> linearize(
      const DoubleSupportStationary<Scalar>& s) const noexcept {
    DoubleSupportLinearization<Scalar> lin;
    lin.phi = s.phi;
    const Terms t = terms(s.phi);
    lin.status = t.status;
    if (has(t.status, Status::invalid_config) || has(t.status, Status::no_solution) ||
        !(t.mass > Scalar(0))) {
      lin.status |= Status::no_solution;
      return lin;
    }
    const Scalar m = t.mass;
    const Scalar gp = t.d_gravity_torque;
    const Scalar pbar = t.cop_accel_gain / m;  // Eq. (40): Pbar = dP_CoP/dtau_phi
    const Scalar sbar = t.d_static_cop;
    lin.tau_phi = t.gravity_torque;
    lin.mass = m;
    lin.d_gravity_torque = gp;
    lin.d_static_cop = sbar;
    lin.cop_torque_gain = pbar;
    // Eq. (45): Mbar dphiddot + G' dphi = dtau_phi.
    lin.a(0, 1) = Scalar(1);
    lin.a(1, 0) = -gp / m;
    lin.b(1) = Scalar(1) / m;
    // Eq. (46), sign of (26): dtau_f' = -dP_CoP = -(Sbar - Pbar G') dphi - Pbar dtau_phi.
    lin.c(0) = sbar - pbar * gp;
    lin.d = pbar;
    lin.a(2, 0) = -lin.c(0);
    lin.b(2) = -pbar;
    lin.controllability.col(0) = lin.b;  // Eq. (47): [B, AB, A^2 B]
    lin.controllability.col(1) = lin.a * lin.b;
    lin.controllability.col(2) = lin.a * lin.controllability.col(1);
    lin.controllability_det = lin.controllability.determinant();  // Eq. (48): Sbar / Mbar^3
    lin.controllability_rank = rank3(lin.controllability);
    return lin;
  }

 private:
  /// Plain-scalar kinematics along phi (no Eigen temporaries: cheap also in Debug builds).
  struct Motion {
    Scalar th[4]{}, d1[4]{}, d2[4]{};  // theta, dtheta/dphi, d2theta/dphi2
    Scalar x[3]{}, y[3]{}, dx[3]{}, dy[3]{}, ddx[3]{}, ddy[3]{};  // CoM of each link and derivatives
    Scalar a[3]{}, da[3]{}, dda[3]{};  // ccw angle of each link and derivatives
    Scalar m[3]{}, in[3]{};            // mass, inertia about the CoM
  };

  Status motion(const Scalar& phi, Motion& mo) const noexcept {
    using std::cos;
    using std::sin;
    if (!config_ok_) return Status::invalid_config;
    const ChainPosture<Scalar> post = chain_.inverse(phi);
    Status st = post.status;
    if (has(st, Status::no_solution)) return st;
    const ChainJacobian<Scalar> jac = chain_.jacobian(post.theta);
    st |= jac.status;
    for (int j = 0; j < 4; ++j) {
      mo.th[j] = post.theta(j);
      mo.d1[j] = jac.j(j);  // Eq. (33)
    }
    const ClosedChainParams<Scalar>& p = config_.chain;
    const Scalar* th = mo.th;
    const Scalar* d1 = mo.d1;
    Scalar* d2 = mo.d2;
    // Derivatives along phi of eqs. (34)-(36), then of eq. (33).
    const Scalar dj1 = Scalar(2) * p.half_hip_width * cos(th[left_hip]) * d1[left_hip];  // d/dphi Eq. (34)
    const Scalar dj2 = p.leg_length * cos(th[left_hip] + th[right_hip]) *
                       (d1[left_hip] + d1[right_hip]);  // d/dphi Eq. (35)
    const Scalar dj3 = Scalar(2) * p.half_hip_width * cos(th[right_hip]) * d1[right_hip];  // d/dphi Eq. (36)
    Scalar den = jac.j1 + jac.j3;
    if (has(jac.status, Status::singular)) {
      den = den < Scalar(0) ? Scalar(-chain_.singular_threshold()) : chain_.singular_threshold();
    }
    const Scalar kk = Scalar(2) / den;
    const Scalar dkk = -kk * (dj1 + dj3) / den;
    d2[right_ankle] = dkk * jac.j1 + kk * dj1;  // d/dphi Eq. (33)
    d2[right_hip] = dkk * (jac.j1 - jac.j2) + kk * (dj1 - dj2);
    d2[left_hip] = dkk * (jac.j2 - jac.j3) + kk * (dj2 - dj3);
    d2[left_ankle] = -(dkk * jac.j3 + kk * dj3);

    const Scalar sr = sin(th[right_ankle]), cr = cos(th[right_ankle]);
    const Scalar sl = sin(th[left_ankle]), cl = cos(th[left_ankle]);
    const Scalar r1 = d1[right_ankle], r2 = d2[right_ankle];
    const Scalar l1 = d1[left_ankle], l2 = d2[left_ankle];
    const Scalar ll = p.leg_com;
    const Scalar half_l = p.leg_length / Scalar(2);
    const bool rods = config_.inertia == LinkInertia::uniform_rod;
    const Scalar i_leg = rods ? Scalar(p.leg_mass * p.leg_length * p.leg_length / Scalar(12)) : Scalar(0);
    const Scalar i_body = rods ? Scalar(p.body_mass * p.half_hip_width * p.half_hip_width / Scalar(3))
                               : Scalar(0);  // M (2 l_B)^2 / 12

    // Right leg: CoM at (-x_f + l sin theta_RA, l cos theta_RA) (eq. 31, first line at l);
    // it turns clockwise as theta_RA grows.
    const int R = right_leg_link, B = body_link, Lg = left_leg_link;
    mo.x[R] = -p.half_stance + ll * sr;
    mo.y[R] = ll * cr;
    mo.dx[R] = ll * cr * r1;
    mo.dy[R] = -ll * sr * r1;
    mo.ddx[R] = ll * (cr * r2 - sr * r1 * r1);
    mo.ddy[R] = -ll * (sr * r2 + cr * r1 * r1);
    mo.a[R] = -th[right_ankle];
    mo.da[R] = -r1;
    mo.dda[R] = -r2;
    mo.m[R] = p.leg_mass;
    mo.in[R] = i_leg;

    // Left leg: CoM at (x_f - l sin theta_LA, l cos theta_LA); counter-clockwise with theta_LA.
    mo.x[Lg] = p.half_stance - ll * sl;
    mo.y[Lg] = ll * cl;
    mo.dx[Lg] = -ll * cl * l1;
    mo.dy[Lg] = -ll * sl * l1;
    mo.ddx[Lg] = ll * (sl * l1 * l1 - cl * l2);
    mo.ddy[Lg] = -ll * (sl * l2 + cl * l1 * l1);
    mo.a[Lg] = th[left_ankle];
    mo.da[Lg] = l1;
    mo.dda[Lg] = l2;
    mo.m[Lg] = p.leg_mass;
    mo.in[Lg] = i_leg;

    // Body: CoM at the hip midpoint; it points from the left hip to the right hip along
    // -(sin b, cos b), b = theta_LH - theta_LA (eq. 31), so its ccw angle is -b - pi/2.
    mo.x[B] = half_l * (sr - sl);
    mo.y[B] = half_l * (cr + cl);
    mo.dx[B] = half_l * (cr * r1 - cl * l1);
    mo.dy[B] = -half_l * (sr * r1 + sl * l1);
    mo.ddx[B] = half_l * (cr * r2 - sr * r1 * r1 - cl * l2 + sl * l1 * l1);
    mo.ddy[B] = -half_l * (sr * r2 + cr * r1 * r1 + sl * l2 + cl * l1 * l1);
    mo.a[B] = -(th[left_hip] - th[left_ankle]) - pi<Scalar>() / Scalar(2);
    mo.da[B] = -(d1[left_hip] - d1[left_ankle]);
    mo.dda[B] = -(d2[left_hip] - d2[left_ankle]);
    mo.m[B] = p.body_mass;
    mo.in[B] = i_body;
    return st;
  }

  Scalar static_cop_of(const Joints& th) const noexcept {
    using std::cos;
    using std::sin;
    const ClosedChainParams<Scalar>& p = config_.chain;
    const Scalar sr = sin(th(right_ankle)), cr = cos(th(right_ankle));
    const Scalar sl = sin(th(left_ankle)), cl = cos(th(left_ankle));
    const Scalar gx = gravity_(0), gy = gravity_(1);
    const Scalar mm = p.leg_mass, mb = p.body_mass;
    const Scalar x = mm * (-p.half_stance + p.leg_com * sr) + mm * (p.half_stance - p.leg_com * sl) +
                     mb * p.leg_length * (sr - sl) / Scalar(2);
    const Scalar y = mm * p.leg_com * (cr + cl) + mb * p.leg_length * (cr + cl) / Scalar(2);
    const Scalar w = (Scalar(2) * mm + mb + Scalar(2) * p.foot_mass) * (-gy);
    return (x * (-gy) - y * (-gx)) / w;  // Eq. (40) at rest: x_G - y_G tan(alpha)
  }

  static int rank3(const Eigen::Matrix<Scalar, 3, 3>& c) noexcept {
    // Scale each row to unit max-norm so the rank is insensitive to the state units.
    Eigen::Matrix<Scalar, 3, 3> s = c;
    for (int i = 0; i < 3; ++i) {
      const Scalar n = s.row(i).cwiseAbs().maxCoeff();
      if (n > Scalar(0)) s.row(i) /= n;
    }
    Eigen::FullPivLU<Eigen::Matrix<Scalar, 3, 3>> lu(s);
    return static_cast<int>(lu.rank());
  }

  Config config_;
  Chain chain_;
  bool config_ok_ = false;
  Vec2 gravity_ = Vec2::Zero();
};

}  // namespace poise
