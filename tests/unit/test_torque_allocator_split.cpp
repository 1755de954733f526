// SPDX-License-Identifier: MIT
// Torque allocation of eq. (38): the load-aware split against an independent QP solve; the
// weight-shift sweep; the sideways-force and foot-CoP signs against whole-robot statics.
// (The torque-allocator tests are three files, test_torque_allocator_*.cpp, sharing
// torque_allocator_support.hpp; one file took 2.2 GB and 150 s to compile in Debug.)
#include "torque_allocator_support.hpp"

using namespace poise_test_allocator;

// =========================================================================================
// Load-aware split
// =========================================================================================

TEST_CASE_TEMPLATE("allocator: load-aware split equals an independent QP solution", T, float, double) {
  std::mt19937 rng(17);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  const SplitWeights w;  // the documented defaults
  const double g = 9.81;
  int clamped = 0, free_cases = 0;
  double worst = 0, worst_cost_gap = 0;
  for (double x_f : {0.07, 0.09}) {
    const auto p = params_with(x_f);
    const poise::ClosedChain<double> chain(p);
    const poise::TorqueAllocator<T, poise::MinimumNormInverse, poise::LoadAwareSplit<T>> alloc(
        loose_config<T>(p), poise::MinimumNormInverse(), make_split<T>(w));
    for (int n = 0; n < 30; ++n) {
      const Vec4d th = random_posture(rng, p);
      const double vr = 1.0 + 47.0 * u(rng);
      const Vec2d v(vr, 49.0 - vr);
      const double tau_phi = (n % 3 == 0 ? 0.05 : 5.0) * (2.0 * u(rng) - 1.0);
      typename decltype(alloc)::Input in;
      in.theta = cast4<T>(th);
      in.tau_phi = T(tau_phi);
      in.foot_load = cast2<T>(v);
      const auto out = alloc.update(in);
      const Vec4d j = chain.jacobian(th).j;
      const bool fixed[2] = {out.ankle_limited[0], out.ankle_limited[1]};
      const Vec2d lim = w.frac * p.half_foot_width * v;
      const Vec2d value(out.tau(0) < T(0) ? -lim(0) : lim(0), out.tau(3) < T(0) ? -lim(1) : lim(1));
      const Vec4d ref = independent_split(th, j, tau_phi, v, p, g, w, fixed, value);
      const Vec4d tau = out.tau.template cast<double>();
      worst = std::max(worst, (tau - ref).cwiseAbs().maxCoeff() / (1.0 + ref.cwiseAbs().maxCoeff()));
      // The unclamped optimum violates exactly the limits that were clamped (first pass).
      const bool none[2] = {false, false};
      const Vec4d free_opt = independent_split(th, j, tau_phi, v, p, g, w, none, Vec2d::Zero());
      if (fixed[0] || fixed[1]) {
        ++clamped;
        CHECK((std::abs(free_opt(0)) > lim(0) * 0.999 || std::abs(free_opt(3)) > lim(1) * 0.999));
      } else {
        ++free_cases;
        CHECK(std::abs(free_opt(0)) <= lim(0) * 1.001);
        CHECK(std::abs(free_opt(3)) <= lim(1) * 1.001);
      }
      // Compare with the exact box-constrained optimum (all 9 active sets enumerated; when
      // nothing was clamped the feasible unconstrained optimum is already the optimum).
      if (!fixed[0] && !fixed[1]) continue;
      double best = std::numeric_limits<double>::infinity();
      for (int a = -1; a <= 1; ++a) {
        for (int b = -1; b <= 1; ++b) {
          const bool f2[2] = {a != 0, b != 0};
          const Vec4d cand = independent_split(th, j, tau_phi, v, p, g, w, f2, Vec2d(a * lim(0), b * lim(1)));
          if (std::abs(cand(0)) > lim(0) * (1 + 1e-9) + 1e-12 || std::abs(cand(3)) > lim(1) * (1 + 1e-9) + 1e-12) continue;
          if (std::abs(j.dot(cand) - tau_phi) > 1e-9) continue;
          best = std::min(best, split_cost(cand, th, v, p, g, w));
        }
      }
      const double mine = split_cost(tau, th, v, p, g, w);
      worst_cost_gap = std::max(worst_cost_gap, (mine - best) / (1.0 + best));
    }
  }
  MESSAGE("split vs independent QP: max rel. error " << worst << " (" << clamped << " clamped, "
                                                     << free_cases << " free); max relative cost gap to the box-constrained optimum "
                                                     << worst_cost_gap);
  CHECK(clamped > 5);
  CHECK(free_cases > 5);
  CHECK(worst < (is_float<T>() ? 2e-3 : 1e-8));
  CHECK(worst_cost_gap < (is_float<T>() ? 1e-2 : 1e-7));
}

TEST_CASE_TEMPLATE("allocator: eq. (38) returns the split unchanged for any generalized inverse", T,
                   float, double) {
  std::mt19937 rng(19);
  std::uniform_real_distribution<double> u(0.1, 4.0);
  const auto p = params_with(0.07);
  const poise::TorqueAllocator<T, poise::MinimumNormInverse, poise::LoadAwareSplit<T>> a(loose_config<T>(p));
  for (int n = 0; n < 10; ++n) {
    const Vec4d th = random_posture(rng, p);
    const Vec4<T> w = cast4<T>(Vec4d(u(rng), u(rng), u(rng), u(rng)));
    const poise::TorqueAllocator<T, poise::WeightedInverse<T>, poise::LoadAwareSplit<T>> b(
        loose_config<T>(p), poise::WeightedInverse<T>(w));
    typename decltype(a)::Input in;
    in.theta = cast4<T>(th);
    in.tau_phi = T(u(rng) - 2.0);
    in.foot_load << T(5 * u(rng)), T(40);
    const auto oa = a.update(in);
    const auto ob = b.update(in);
    const double tol = is_float<T>() ? 1e-4 : 1e-12;
    CHECK((oa.tau - oa.null_space_vector).cwiseAbs().maxCoeff() < T(tol));
    CHECK((ob.tau - ob.null_space_vector).cwiseAbs().maxCoeff() < T(tol));
    CHECK((oa.tau - ob.tau).cwiseAbs().maxCoeff() < T(tol));
    CHECK(!((oa.generalized_inverse - ob.generalized_inverse).cwiseAbs().maxCoeff() < T(1e-3)));
  }
}

TEST_CASE_TEMPLATE("allocator: weight-shift sweep keeps ankles within 0.8 l_f V; p = 0 does not", T,
                   float, double) {
  // A weight shift: V_R from 40 N down to 2 N, V_L = 49 N - V_R, |tau_phi| up to 5 N m,
  // sway angles across the shift, stances x_f = l_B and x_f > l_B.
  double ratio_zero = 0, ratio_split = 0, work_split = 0, cop_split = 0;
  int violations_zero = 0, small_violations_zero = 0, points = 0;
  bool all_split_ok = true;
  for (double x_f : {0.07, 0.09}) {
    const auto p = params_with(x_f);
    const poise::ClosedChain<double> chain(p);
    poise::TorqueAllocatorConfig<T> c = loose_config<T>(p);
    const poise::TorqueAllocator<T> zero(c);
    const poise::TorqueAllocator<T, poise::MinimumNormInverse, poise::LoadAwareSplit<T>> split(c);
    for (int iphi = 0; iphi <= 4; ++iphi) {
      const double phi = -0.5 + iphi * 0.25;
      const auto post = chain.inverse(phi);
      REQUIRE(post.status == poise::Status::ok);
      for (int iv = 0; iv <= 13; ++iv) {
        const double vr = 40.0 - iv * (38.0 / 13.0);
        for (int it = 0; it <= 10; ++it) {
          const double tau_phi = -5.0 + it;
          typename decltype(zero)::Input in;
          in.theta = cast4<T>(post.theta);
          in.tau_phi = T(tau_phi);
          in.foot_load << T(vr), T(49.0 - vr);
          const auto oz = zero.update(in);
          const auto os = split.update(in);
          const double cap_r = p.half_foot_width * vr, cap_l = p.half_foot_width * (49.0 - vr);
          ratio_zero = std::max({ratio_zero, std::abs(double(oz.tau(0))) / cap_r, std::abs(double(oz.tau(3))) / cap_l});
          ratio_split = std::max({ratio_split, std::abs(double(os.tau(0))) / cap_r, std::abs(double(os.tau(3))) / cap_l});
          work_split = std::max(work_split, std::abs(double(os.tau_phi_achieved) - tau_phi));
          const bool zero_violates = std::abs(double(oz.tau(0))) > 0.8 * cap_r ||
                                     std::abs(double(oz.tau(3))) > 0.8 * cap_l;
          violations_zero += zero_violates ? 1 : 0;
          if (std::abs(tau_phi) <= 1.0) small_violations_zero += zero_violates ? 1 : 0;
          ++points;
          // The predicted foot CoP stays inside 0.8 l_f.
          cop_split = std::max(cop_split, double(os.foot_cop_inward.cwiseAbs().maxCoeff()));
          all_split_ok = all_split_ok && !os.ankle_limit_missed && !poise::has(os.status, poise::Status::singular);
        }
      }
    }
  }
  MESSAGE("max |tau_A| / (l_f V): p = 0 -> " << ratio_zero << ", load-aware split -> " << ratio_split
                                             << "; p = 0 exceeds 0.8 l_f V at " << violations_zero << " of "
                                             << points << " points (" << small_violations_zero
                                             << " with |tau_phi| <= 1 N m); max |J^T tau - tau_phi| of the split = "
                                             << work_split);
  CHECK(ratio_split <= 0.8 * (1 + 1e-4));
  CHECK(cop_split <= 0.8 * 0.02 * (1 + 1e-4));  // predicted foot CoPs inside 0.8 l_f
  CHECK(all_split_ok);
  CHECK(ratio_zero > 1.0);  // p = 0 rolls the unloading foot over: the policy is needed
  CHECK(violations_zero > 0);
  CHECK(work_split < (is_float<T>() ? 1e-4 : 1e-10));
}

// =========================================================================================
// Sign check of the sideways-force model and of the foot CoP: whole-robot statics
// =========================================================================================

namespace {

struct StaticSolution {
  Vec4d tau;
  Vec2d h, v;
  double residual;
};

/// Static equilibrium of the three links (massless feet) under gravity g_vec, for joint
/// torques tau: solves the 9 link equations for the 8 contact/hip force components (least
/// squares; residual 0 iff tau is statically admissible). Moments are CCW about the origin;
/// joint moments on the links as in the brief's sign facts.
StaticSolution statics_for(const Vec4d& th, const Vec4d& tau, const poise::ClosedChainParams<double>& p,
                           const Vec2d& gvec) {
  const double L = p.leg_length, l = p.leg_com, xf = p.half_stance, m = p.leg_mass, M = p.body_mass;
  auto cross = [](const Vec2d& a, const Vec2d& b) { return a(0) * b(1) - a(1) * b(0); };
  const Vec2d ar(-xf, 0), al(xf, 0);
  const Vec2d ur(std::sin(th(0)), std::cos(th(0))), ul(-std::sin(th(3)), std::cos(th(3)));
  const Vec2d pr = ar + L * ur, pl = al + L * ul;
  const Vec2d cr = ar + l * ur, cl = al + l * ul, cb = 0.5 * (pr + pl);
  // Unknowns: HR VR HL VL hRx hRy hLx hLy (h: force of the body on the leg at its hip).
  Eigen::Matrix<double, 9, 8> a = Eigen::Matrix<double, 9, 8>::Zero();
  Eigen::Matrix<double, 9, 1> b;
  // Right leg: forces, moment.
  a(0, 0) = 1; a(0, 4) = 1; b(0) = -m * gvec(0);
  a(1, 1) = 1; a(1, 5) = 1; b(1) = -m * gvec(1);
  a(2, 1) = ar(0); a(2, 0) = -ar(1); a(2, 5) = pr(0); a(2, 4) = -pr(1);
  b(2) = -cross(cr, m * gvec) + tau(0) + tau(1);  // joint moments on the right leg: -tau_RA - tau_RH
  // Left leg.
  a(3, 2) = 1; a(3, 6) = 1; b(3) = -m * gvec(0);
  a(4, 3) = 1; a(4, 7) = 1; b(4) = -m * gvec(1);
  a(5, 3) = al(0); a(5, 2) = -al(1); a(5, 7) = pl(0); a(5, 6) = -pl(1);
  b(5) = -cross(cl, m * gvec) - tau(3) - tau(2);  // on the left leg: +tau_LA + tau_LH
  // Body: -h_R - h_L + M g = 0, moments of -h at the hips, joint moments +tau_RH - tau_LH.
  a(6, 4) = -1; a(6, 6) = -1; b(6) = -M * gvec(0);
  a(7, 5) = -1; a(7, 7) = -1; b(7) = -M * gvec(1);
  a(8, 5) = -pr(0); a(8, 4) = pr(1); a(8, 7) = -pl(0); a(8, 6) = pl(1);
  b(8) = -cross(cb, M * gvec) - tau(1) + tau(2);
  const Eigen::Matrix<double, 8, 1> x = a.colPivHouseholderQr().solve(b);
  StaticSolution s;
  s.tau = tau;
  s.h << x(0), x(2);
  s.v << x(1), x(3);
  s.residual = (a * x - b).norm();
  return s;
}

/// Static generalized force dU/dphi by central differences of the potential energy along
/// the closed-chain posture family.
double static_tau_phi(double phi, const poise::ClosedChainParams<double>& p, const Vec2d& gvec) {
  const poise::ClosedChain<double> chain(p);
  auto energy = [&](double f) {
    const Vec4d th = chain.inverse(f).theta;
    const double L = p.leg_length, l = p.leg_com, xf = p.half_stance;
    const Vec2d ur(std::sin(th(0)), std::cos(th(0))), ul(-std::sin(th(3)), std::cos(th(3)));
    const Vec2d cr = Vec2d(-xf, 0) + l * ur, cl = Vec2d(xf, 0) + l * ul;
    const Vec2d cb = 0.5 * (Vec2d(-xf, 0) + L * ur + Vec2d(xf, 0) + L * ul);
    return -(p.leg_mass * gvec.dot(cr) + p.leg_mass * gvec.dot(cl) + p.body_mass * gvec.dot(cb));
  };
  const double h = 1e-6;
  return (energy(phi + h) - energy(phi - h)) / (2 * h);
}

}  // namespace

TEST_CASE_TEMPLATE("allocator: sideways force and foot CoP signs agree with whole-robot statics", T,
                   float, double) {
  const double g = 9.81;
  const double tol_f = is_float<T>() ? 2e-3 : 1e-8;
  const double tol_s = is_float<T>() ? 1e-4 : 1e-8;
  for (double alpha : {0.0, 0.2, -0.2}) {
    // On a slope the allocator's H model (gravity along -y) is exact for massless legs only.
    auto p = params_with(0.08);
    if (alpha != 0.0) p.leg_mass = 0.0;
    const Vec2d gvec(-g * std::sin(alpha), -g * std::cos(alpha));
    const double total_mass = p.body_mass + 2 * p.leg_mass;
    const poise::ClosedChain<double> chain(p);
    const poise::TorqueAllocator<T> alloc(loose_config<T>(p));
    for (double phi : {-0.3, -0.1, 0.0, 0.15, 0.35}) {
      const Vec4d th = chain.inverse(phi).theta;
      const double tau_phi = static_tau_phi(phi, p, gvec);
      // Minimum-norm torques for the static tau_phi (independent of the loads)...
      typename decltype(alloc)::Input in;
      in.theta = cast4<T>(th);
      in.tau_phi = T(tau_phi);
      in.foot_load << T(20), T(20);
      const Vec4d tau0 = alloc.update(in).tau.template cast<double>();
      // ... are statically admissible (virtual work sign of eq. 37 and J), and so is any
      // null-space addition.
      const Vec4d j = chain.jacobian(th).j;
      const Vec4d g_min = j / j.squaredNorm();
      for (const Vec4d& extra : {Vec4d(0, 0, 0, 0), Vec4d(0.05, -0.3, 0.2, -0.04), Vec4d(-0.03, 0.5, 0.1, 0.02)}) {
        const Vec4d tau = tau0 + extra - g_min * j.dot(extra);
        const StaticSolution s = statics_for(th, tau, p, gvec);
        CHECK(s.residual < 1e-5 * (1 + std::abs(tau_phi)) * (is_float<T>() ? 100 : 1));
        // Whole robot: the feet's forces balance gravity.
        CHECK(s.v.sum() == doctest::Approx(-total_mass * gvec(1)).epsilon(tol_s));
        CHECK(s.h.sum() == doctest::Approx(-total_mass * gvec(0)).epsilon(tol_s).scale(1.0));
        if (s.v.minCoeff() < 1.0) continue;
        // The allocator's H for the statics' loads and these torques.
        const Vec2d h_model =
            alloc.force_model().force(cast4<T>(th), cast4<T>(tau), cast2<T>(s.v)).template cast<double>();
        CHECK(std::abs(h_model(0) - s.h(0)) < tol_f * 10);
        CHECK(std::abs(h_model(1) - s.h(1)) < tol_f * 10);
        CHECK(std::abs(h_model.sum() + total_mass * gvec(0)) < tol_f * 10);
        // The independent test model agrees too (flat ground; it has vertical gravity).
        const Vec2d h_test = test_sideways_force(th, tau, s.v, p, g * std::cos(alpha));
        if (alpha == 0.0) {
          CHECK((h_test - s.h).norm() < tol_s);
        }
        // Foot CoPs from the ankle torques reproduce the whole-robot ZMP:
        // sum (x_ankle + c) V = -sum m_i (x_i g_y - y_i g_x) (moments about the origin).
        const double zmp_moment = [&]() {
          const double L = p.leg_length, l = p.leg_com, xf = p.half_stance;
          const Vec2d ur(std::sin(th(0)), std::cos(th(0))), ul(-std::sin(th(3)), std::cos(th(3)));
          const Vec2d cr = Vec2d(-xf, 0) + l * ur, cl = Vec2d(xf, 0) + l * ul;
          const Vec2d cb = 0.5 * (Vec2d(-xf, 0) + L * ur + Vec2d(xf, 0) + L * ul);
          auto mom = [&](const Vec2d& r, double mass) { return mass * (r(0) * gvec(1) - r(1) * gvec(0)); };
          return -(mom(cr, p.leg_mass) + mom(cl, p.leg_mass) + mom(cb, p.body_mass));
        }();
        const double c_r = -tau(0) / s.v(0), c_l = tau(3) / s.v(1);  // the sign facts
        CHECK(((-p.half_stance + c_r) * s.v(0) + (p.half_stance + c_l) * s.v(1)) ==
              doctest::Approx(zmp_moment).epsilon(tol_s).scale(1.0));
        // ... and the allocator reports exactly these CoPs for its own torques.
        if (extra.isZero()) {
          typename decltype(alloc)::Input in2 = in;
          in2.foot_load = cast2<T>(s.v);
          const auto o = alloc.update(in2);
          CHECK(double(o.foot_cop_local(0)) == doctest::Approx(c_r).epsilon(tol_f).scale(1e-3));
          CHECK(double(o.foot_cop_local(1)) == doctest::Approx(c_l).epsilon(tol_f).scale(1e-3));
          CHECK(double(o.foot_cop_inward(1)) == doctest::Approx(-c_l).epsilon(tol_f).scale(1e-3));
          CHECK(std::abs(double(o.sideways_force(0)) - s.h(0)) < tol_f * 10);
          CHECK(std::abs(double(o.sideways_force(1)) - s.h(1)) < tol_f * 10);
        }
      }
    }
  }
}

TEST_CASE("allocator: a torque that is not statically admissible is detected by the statics") {
  // Sanity of the statics route itself: flipping the sign of tau_phi leaves a residual.
  const auto p = params_with(0.08);
  const poise::ClosedChain<double> chain(p);
  const Vec2d gvec(0, -9.81);
  const double phi = 0.2;
  const Vec4d th = chain.inverse(phi).theta;
  const Vec4d j = chain.jacobian(th).j;
  const double tp = static_tau_phi(phi, p, gvec);
  CHECK(std::abs(tp) > 0.1);
  CHECK(statics_for(th, j * (tp / j.squaredNorm()), p, gvec).residual < 1e-8);
  CHECK(statics_for(th, j * (-tp / j.squaredNorm()), p, gvec).residual > 1e-2);
}
