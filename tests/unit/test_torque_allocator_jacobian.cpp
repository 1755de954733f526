// SPDX-License-Identifier: MIT
// Torque allocation of eq. (38): Jacobian (eqs. 33-36) against finite differences, an
// independent loop-closure solve and autodiff; virtual work (eq. 37); closed-form inverses
// against a pseudo-inverse.
// (The torque-allocator tests are three files, test_torque_allocator_*.cpp, sharing
// torque_allocator_support.hpp; one file took 2.2 GB and 150 s to compile in Debug.)
#include "torque_allocator_support.hpp"

using namespace poise_test_allocator;


// =========================================================================================
// Jacobian
// =========================================================================================

TEST_CASE_TEMPLATE("allocator: J matches central differences of the closed chain (two routes)", T,
                   float, double) {
  std::mt19937 rng(11);
  const double tol = is_float<T>() ? 2e-4 : 1e-7;
  double worst_inverse = 0.0, worst_newton = 0.0;
  for (double x_f : {0.05, 0.06, 0.08, 0.09, 0.10, 0.07}) {
    const auto p = params_with(x_f);
    const poise::ClosedChain<double> chain(p);
    const poise::TorqueAllocator<T> alloc(loose_config<T>(p));
    std::uniform_real_distribution<double> u(-0.5, 0.5);
    for (int n = 0; n < 8; ++n) {
      const double phi = u(rng);
      const auto post = chain.inverse(phi);
      if (post.status != poise::Status::ok) continue;
      // Route 1: ClosedChain::inverse.
      const double h = 1e-6;
      const Vec4d fd = (chain.inverse(phi + h).theta - chain.inverse(phi - h).theta) / (2 * h);
      // Route 2: Newton on the loop residual written in this test.
      Vec4d th0, thp, thm;
      REQUIRE(newton_posture(phi, p, th0));
      REQUIRE(newton_posture(phi + h, p, thp));
      REQUIRE(newton_posture(phi - h, p, thm));
      CHECK((th0 - post.theta).norm() < 1e-10);
      const Vec4d fd_newton = (thp - thm) / (2 * h);

      typename poise::TorqueAllocator<T>::Input in;
      in.theta = cast4<T>(post.theta);
      in.tau_phi = T(1);
      in.foot_load << T(20), T(20);
      const auto out = alloc.update(in);
      const Vec4d j = out.jacobian.template cast<double>();
      worst_inverse = std::max(worst_inverse, (j - fd).cwiseAbs().maxCoeff());
      worst_newton = std::max(worst_newton, (j - fd_newton).cwiseAbs().maxCoeff());
      // Eq. (28): J_RA - J_LA = 2.
      CHECK(std::abs(j(0) - j(3) - 2.0) < tol * 10);
    }
  }
  MESSAGE("max |J - FD(inverse)| = " << worst_inverse << ", max |J - FD(Newton)| = " << worst_newton);
  CHECK(worst_inverse < (is_float<T>() ? 2e-5 * 100 : 1e-6));
  CHECK(worst_newton < (is_float<T>() ? 2e-5 * 100 : 1e-6));
}

TEST_CASE("allocator: dtheta/dphi from autodiff of ClosedChain::inverse equals jacobian()") {
  using Ad = Eigen::AutoDiffScalar<Eigen::Matrix<double, 1, 1>>;
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(-0.5, 0.5);
  for (double x_f : {0.05, 0.07, 0.09, 0.10}) {
    const auto p = params_with(x_f);
    const poise::ClosedChain<Ad> chain_ad(cast_params<Ad>(p));
    const poise::ClosedChain<double> chain(p);
    for (int n = 0; n < 6; ++n) {
      const double phi = u(rng);
      const Ad phi_ad(phi, Eigen::Matrix<double, 1, 1>::Constant(1.0));
      const auto post = chain_ad.inverse(phi_ad);
      if (post.status != poise::Status::ok) continue;
      Vec4d th, dth;
      for (int i = 0; i < 4; ++i) {
        th(i) = post.theta(i).value();
        dth(i) = post.theta(i).derivatives()(0);
      }
      const auto jac = chain.jacobian(th);
      CHECK((jac.j - dth).cwiseAbs().maxCoeff() < 1e-10);
    }
  }
}

TEST_CASE("allocator: instantiates with AutoDiffScalar; dtau/dtau_phi = G, d(J^T tau)/dtau_phi = 1") {
  using Ad = Eigen::AutoDiffScalar<Eigen::Matrix<double, 1, 1>>;
  const auto p = params_with(0.07);
  std::mt19937 rng(3);
  const Vec4d th = random_posture(rng, p);
  poise::TorqueAllocatorConfig<Ad> c;
  c.model = cast_params<Ad>(p);
  c.torque_limit.setConstant(Ad(1e3));
  typename poise::TorqueAllocator<Ad>::Input in;
  for (int i = 0; i < 4; ++i) in.theta(i) = Ad(th(i));
  in.tau_phi = Ad(1.5, Eigen::Matrix<double, 1, 1>::Constant(1.0));
  in.foot_load << Ad(10), Ad(39);

  const poise::TorqueAllocator<Ad> plain(c);
  const auto a = plain.update(in);
  CHECK(a.status == poise::Status::ok);
  for (int i = 0; i < 4; ++i) {
    CHECK(a.tau(i).derivatives()(0) == doctest::Approx(a.generalized_inverse(i).value()));
  }
  const poise::TorqueAllocator<Ad, poise::WeightedInverse<Ad>, poise::LoadAwareSplit<Ad>> split(c);
  const auto b = split.update(in);
  Ad work = Ad(0);
  for (int i = 0; i < 4; ++i) work += b.jacobian(i).value() * b.tau(i);
  CHECK(work.value() == doctest::Approx(1.5));
  CHECK(work.derivatives()(0) == doctest::Approx(1.0));
}

// =========================================================================================
// Virtual work and the projector
// =========================================================================================

namespace {

template <typename T, typename Inv, typename Ns>
void check_virtual_work(const Inv& inv, const Ns& ns, std::mt19937& rng, double& worst_work,
                        double& worst_null, double& worst_power) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (double x_f : {0.06, 0.07, 0.09}) {
    const auto p = params_with(x_f);
    const poise::TorqueAllocator<T, Inv, Ns> alloc(loose_config<T>(p), inv, ns);
    REQUIRE(alloc.validate().ok());
    for (int n = 0; n < 12; ++n) {
      const Vec4d th = random_posture(rng, p);
      typename poise::TorqueAllocator<T, Inv, Ns>::Input in;
      in.theta = cast4<T>(th);
      const double tau_phi = 5.0 * u(rng);
      in.tau_phi = T(tau_phi);
      const double vr = 2.0 + 45.0 * (0.5 + 0.5 * u(rng));
      in.foot_load << T(vr), T(49.0 - vr);
      const auto out = alloc.update(in);
      CHECK(!poise::has(out.status, poise::Status::torque_saturated));
      const Vec4d j = out.jacobian.template cast<double>();
      const Vec4d tau = out.tau.template cast<double>();
      // Eq. (37): J^T tau = tau_phi.
      worst_work = std::max(worst_work, std::abs(j.dot(tau) - tau_phi));
      CHECK(double(out.tau_phi_achieved) == doctest::Approx(tau_phi).epsilon(is_float<T>() ? 1e-4 : 1e-10).scale(1.0));
      // The projector I - G J^T does no work: J^T (I - G J^T) r = 0 for random r.
      const Vec4d g = out.generalized_inverse.template cast<double>();
      for (int k = 0; k < 3; ++k) {
        const Vec4d r = 3.0 * Vec4d(u(rng), u(rng), u(rng), u(rng));
        const Vec4<T> rt = cast4<T>(r);
        const Vec4<T> pr = rt - out.generalized_inverse * out.jacobian.dot(rt);  // (I - G J^T) r in T
        worst_null = std::max(worst_null, std::abs(out.jacobian.dot(pr)) / (1.0 + r.norm()));
      }
      CHECK(std::abs(j.dot(g) - 1.0) < (is_float<T>() ? 1e-5 : 1e-12));
      // Power: thetadot = J phidot gives thetadot . tau = phidot tau_phi.
      const double phidot = u(rng);
      const Vec4d thetadot = j * phidot;
      worst_power = std::max(worst_power, std::abs(thetadot.dot(tau) - phidot * tau_phi));
    }
  }
}

}  // namespace

TEST_CASE_TEMPLATE("allocator: virtual work J^T tau = tau_phi for every policy combination", T, float,
                   double) {
  std::mt19937 rng(7);
  double work = 0, null = 0, power = 0;
  const Vec4<T> w = (Vec4<T>() << T(4), T(1), T(2), T(0.5)).finished();
  check_virtual_work<T>(poise::MinimumNormInverse(), poise::ZeroNullSpace(), rng, work, null, power);
  check_virtual_work<T>(poise::WeightedInverse<T>(w), poise::ZeroNullSpace(), rng, work, null, power);
  check_virtual_work<T>(poise::MinimumNormInverse(), poise::LoadAwareSplit<T>(), rng, work, null, power);
  check_virtual_work<T>(poise::WeightedInverse<T>(w), poise::LoadAwareSplit<T>(), rng, work, null, power);
  MESSAGE("max |J^T tau - tau_phi| = " << work << " N m, max |J^T (I - G J^T) r| / (1+|r|) = " << null
                                       << ", max power error = " << power << " W");
  const double tol = is_float<T>() ? 2e-5 : 1e-12;
  CHECK(work < tol * 20);
  CHECK(null < tol);
  CHECK(power < tol * 20);
}

TEST_CASE_TEMPLATE("allocator: closed-form inverses equal an independent pseudo-inverse", T, float,
                   double) {
  std::mt19937 rng(13);
  std::uniform_real_distribution<double> uw(0.2, 5.0);
  const auto p = params_with(0.08);
  const poise::ClosedChain<double> chain(p);
  const double tol = is_float<T>() ? 1e-5 : 1e-13;
  for (int n = 0; n < 20; ++n) {
    const Vec4d th = random_posture(rng, p);
    const Vec4d j = chain.jacobian(th).j;
    const Eigen::MatrixXd jt = j.transpose();
    const Eigen::MatrixXd pinv = jt.completeOrthogonalDecomposition().pseudoInverse();
    const Vec4d g_min = poise::MinimumNormInverse::generalized_inverse<T>(cast4<T>(j)).template cast<double>();
    CHECK((g_min - Vec4d(pinv.col(0))).cwiseAbs().maxCoeff() < tol);
    // Weighted: G_W = W^-1/2 pinv(J^T W^-1/2), via an SVD.
    const Vec4d w(uw(rng), uw(rng), uw(rng), uw(rng));
    const Eigen::MatrixXd ws = w.cwiseInverse().cwiseSqrt().asDiagonal();
    const Eigen::MatrixXd jw = jt * ws;
    Eigen::JacobiSVD<Eigen::MatrixXd> svd(jw, Eigen::ComputeThinU | Eigen::ComputeThinV);
    const Eigen::MatrixXd pinv_w = svd.matrixV() * svd.singularValues().cwiseInverse().asDiagonal() *
                                   svd.matrixU().transpose();
    const Vec4d g_ref = ws * pinv_w.col(0);
    const poise::WeightedInverse<T> winv(cast4<T>(w));
    const Vec4d g_w = winv.generalized_inverse(cast4<T>(j)).template cast<double>();
    CHECK((g_w - g_ref).cwiseAbs().maxCoeff() < tol);
    // ... and it is the least-weighted-norm solution: perturbing along the null space of
    // J^T increases sum w tau^2.
    const Vec4d r(uw(rng) - 2.5, uw(rng) - 2.5, uw(rng) - 2.5, uw(rng) - 2.5);
    const Vec4d other = g_ref + (r - g_ref * j.dot(r)) * 0.1;
    CHECK((g_ref.cwiseAbs2().dot(w)) <= (other.cwiseAbs2().dot(w)) + 1e-15);
  }
}
