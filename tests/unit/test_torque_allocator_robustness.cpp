// SPDX-License-Identifier: MIT
// Torque allocation of eq. (38): singular postures, bad input, per-joint limits.
// (The torque-allocator tests are three files, test_torque_allocator_*.cpp, sharing
// torque_allocator_support.hpp; one file took 2.2 GB and 150 s to compile in Debug.)
#include "torque_allocator_support.hpp"

using namespace poise_test_allocator;

// =========================================================================================
// Singular postures and bad input
// =========================================================================================

TEST_CASE_TEMPLATE("allocator: singular postures give bounded torques and Status::singular", T, float,
                   double) {
  const auto p = params_with(0.07);
  const auto c = loose_config<T>(p);
  const poise::TorqueAllocator<T> zero(c);
  const poise::TorqueAllocator<T, poise::WeightedInverse<T>, poise::LoadAwareSplit<T>> split(c);
  const double tau_phi = 3.0;
  int singular_seen = 0;
  for (double delta : {1e-2, 1e-4, 1e-6, 1e-8, 0.0}) {
    // Both hips near 0, both near pi, and one near 0 with the other near pi (J_1 + J_3 ~ 0).
    const Vec2d hips[3] = {Vec2d(delta, delta), Vec2d(pi_d - delta, pi_d - delta), Vec2d(pi_d + delta, delta)};
    for (const Vec2d& hp : hips) {
      const double sum_ankles = hp(0) + hp(1) - pi_d;  // eq. (29)
      Vec4d th(0.5 * sum_ankles + 0.2, hp(0), hp(1), 0.5 * sum_ankles - 0.2);
      typename decltype(zero)::Input in;
      in.theta = cast4<T>(th);
      in.tau_phi = T(tau_phi);
      in.foot_load << T(20), T(29);
      for (int pol = 0; pol < 2; ++pol) {
        const auto out = pol == 0 ? zero.update(in) : split.update(in);
        CHECK(poise::all_finite(out.tau));
        CHECK(poise::all_finite(out.jacobian));
        CHECK(poise::all_finite(out.sideways_force));
        CHECK(poise::all_finite(out.foot_cop_local));
        CHECK(double(out.tau.cwiseAbs().maxCoeff()) <= 1e3);
        if (pol == 0) {
          CHECK(double(out.tau.norm()) <= tau_phi / std::sqrt(2.0) * 1.001);
        }
        if (delta <= 1e-6) {
          CHECK(poise::has(out.status, poise::Status::singular));
          ++singular_seen;
        }
      }
    }
  }
  CHECK(singular_seen > 0);
}

TEST_CASE_TEMPLATE("allocator: NaN/Inf and bad loads give finite output and status bits", T, float,
                   double) {
  const auto p = params_with(0.07);
  poise::TorqueAllocatorConfig<T> c = loose_config<T>(p);
  const poise::TorqueAllocator<T> zero(c);
  const poise::TorqueAllocator<T, poise::MinimumNormInverse, poise::LoadAwareSplit<T>> split(c);
  std::mt19937 rng(23);
  const Vec4d th = random_posture(rng, p);
  typename decltype(zero)::Input good;
  good.theta = cast4<T>(th);
  good.tau_phi = T(2);
  good.foot_load << T(20), T(29);
  const T nan = std::numeric_limits<T>::quiet_NaN();
  const T inf = std::numeric_limits<T>::infinity();
  auto check_all_finite = [](const auto& o) {
    CHECK(poise::all_finite(o.tau));
    CHECK(poise::all_finite(o.jacobian));
    CHECK(poise::all_finite(o.generalized_inverse));
    CHECK(poise::all_finite(o.null_space_vector));
    CHECK(poise::all_finite(o.foot_cop_local));
    CHECK(poise::all_finite(o.foot_cop_inward));
    CHECK(poise::all_finite(o.sideways_force));
    CHECK(poise::is_finite(o.tau_phi_achieved));
  };
  for (int pol = 0; pol < 2; ++pol) {
    auto run = [&](const typename decltype(zero)::Input& in) { return pol == 0 ? zero.update(in) : split.update(in); };
    CHECK(run(good).status == poise::Status::ok);
    for (const T bad : {nan, inf, T(-inf)}) {
      for (int field = 0; field < 7; ++field) {
        auto in = good;
        if (field < 4) in.theta(field) = bad;
        else if (field == 4) in.tau_phi = bad;
        else in.foot_load(field - 5) = bad;
        const auto o = run(in);
        check_all_finite(o);
        CHECK(poise::has(o.status, poise::Status::non_finite_input));
        CHECK(o.tau.isZero());
      }
    }
    // Zero and negative loads: finite, flagged; the split gives that ankle no torque.
    for (const T load : {T(0), T(-3), T(0.1)}) {
      auto in = good;
      in.foot_load(0) = load;
      const auto o = run(in);
      check_all_finite(o);
      CHECK(poise::has(o.status, poise::Status::foot_unloaded));
      CHECK(poise::has(o.status, poise::Status::negative_force) == (load < T(0)));
      CHECK(o.foot_cop_local(0) == T(0));
      if (pol == 1) {
        CHECK(std::abs(double(o.tau(0))) <= 0.8 * 0.02 * std::max(0.0, double(load)) + 1e-6);
        CHECK(double(o.tau_phi_achieved) == doctest::Approx(2.0).epsilon(1e-4));
      }
    }
    // Both feet unloaded: hips carry everything (split).
    {
      auto in = good;
      in.foot_load << T(0), T(-1);
      const auto o = run(in);
      check_all_finite(o);
      if (pol == 1) {
        CHECK(std::abs(double(o.tau(0))) < 1e-6);
        CHECK(std::abs(double(o.tau(3))) < 1e-6);
        CHECK(double(o.tau_phi_achieved) == doctest::Approx(2.0).epsilon(1e-4));
      }
    }
    // Huge finite tau_phi: saturated, finite.
    {
      auto in = good;
      in.tau_phi = T(1e30);
      const auto o = run(in);
      check_all_finite(o);
      CHECK(poise::has(o.status, poise::Status::torque_saturated));
    }
    // Out-of-range posture (hip beyond pi): flagged, still finite.
    {
      auto in = good;
      in.theta(1) = T(3.5);
      in.theta(0) = in.theta(1) + in.theta(2) - in.theta(3) - T(pi_d);
      const auto o = run(in);
      check_all_finite(o);
      CHECK(poise::has(o.status, poise::Status::out_of_range));
    }
  }
}

TEST_CASE_TEMPLATE("allocator: per-joint torque limits are applied last", T, float, double) {
  const auto p = params_with(0.07);
  poise::TorqueAllocatorConfig<T> c;
  c.model = cast_params<T>(p);
  c.torque_limit << T(0.1), T(0.5), T(8), T(0.1);
  const poise::TorqueAllocator<T> alloc(c);
  std::mt19937 rng(29);
  typename decltype(alloc)::Input in;
  in.theta = cast4<T>(random_posture(rng, p));
  in.tau_phi = T(4);
  in.foot_load << T(20), T(29);
  const auto o = alloc.update(in);
  CHECK(poise::has(o.status, poise::Status::torque_saturated));
  for (int i = 0; i < 4; ++i) CHECK(std::abs(double(o.tau(i))) <= double(c.torque_limit(i)) * (1 + 1e-6));
  CHECK(double(o.tau_phi_achieved) < 4.0);
}

TEST_CASE_TEMPLATE("allocator: validate() names the bad fields; invalid config gives zero torque", T,
                   float, double) {
  poise::TorqueAllocatorConfig<T> c;
  CHECK(c.validate().ok());
  CHECK(poise::LoadAwareSplit<T>().validate().ok());
  CHECK(poise::WeightedInverse<T>().validate().ok());
  c.torque_limit(2) = T(0);
  c.gravity = std::numeric_limits<T>::quiet_NaN();
  c.min_foot_load = T(-1);
  c.model.leg_length = T(0);
  const auto r = c.validate();
  CHECK(r.mentions("allocator.torque_limit"));
  CHECK(r.mentions("allocator.gravity"));
  CHECK(r.mentions("allocator.min_foot_load"));
  CHECK(r.mentions("model.leg_length"));

  poise::LoadAwareSplit<T> s;
  s.ankle_limit_fraction = T(1.5);
  s.load_epsilon = T(0);
  s.hip_weight = T(-1);
  s.torque_scale = std::numeric_limits<T>::infinity();
  const auto rs = s.validate();
  CHECK(rs.mentions("split.ankle_limit_fraction"));
  CHECK(rs.mentions("split.load_epsilon"));
  CHECK(rs.mentions("split.hip_weight"));
  CHECK(rs.mentions("split.torque_scale"));
  CHECK(!rs.mentions("split.ankle_weight"));

  const poise::WeightedInverse<T> wi((Vec4<T>() << T(1), T(0), T(1), T(1)).finished());
  CHECK(wi.validate().mentions("inverse.weights"));

  poise::TorqueAllocatorConfig<T> good;
  poise::TorqueAllocator<T, poise::WeightedInverse<T>, poise::LoadAwareSplit<T>> alloc(good, wi, s);
  CHECK(!alloc.validate().ok());
  typename decltype(alloc)::Input in;
  in.theta << T(0), T(pi_d / 2), T(pi_d / 2), T(0);
  in.tau_phi = T(1);
  in.foot_load << T(20), T(20);
  auto o = alloc.update(in);
  CHECK(o.status == poise::Status::invalid_config);
  CHECK(o.tau.isZero());
  alloc.set_inverse(poise::WeightedInverse<T>());
  alloc.set_null_space(poise::LoadAwareSplit<T>());
  o = alloc.update(in);
  CHECK(o.status == poise::Status::ok);
  CHECK(double(o.tau_phi_achieved) == doctest::Approx(1.0).epsilon(1e-5));
}

