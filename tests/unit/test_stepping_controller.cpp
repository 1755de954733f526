// SPDX-License-Identifier: MIT
// The composed stepping controller on the scripted plant (examples/scripted_plant.hpp):
// configuration validation, the phase cycle, bumpless switches, bad input, the safe state.
// Closed-loop balance is tested in tests/box2d (Box2D) and tests/closed_loop (RK4 models).
#include <algorithm>
#include <doctest/doctest.h>

#include <type_traits>
#include <poise/poise.hpp>

#include "../../examples/scripted_plant.hpp"

#include <cmath>
#include <limits>
#include <string>

using poise::Phase;

TEST_CASE_TEMPLATE("controller: validate() names every bad field and an invalid config is safe", T, float, double) {
  poise::LateralSteppingConfig<T> c;
  CHECK(c.validate().ok());
  c.double_support.law.kd = T(-1);
  c.double_support.shift_time = T(0);
  c.limits.torque(2) = std::numeric_limits<T>::quiet_NaN();
  c.robot.chain.leg_length = T(0);
  c.phases.touchdown.ticks = 0;
  const auto r = c.validate();
  CHECK(r.mentions("law.kd"));
  CHECK(r.mentions("double_support.law.kd"));  // the sub-configuration's field in its group
  CHECK_FALSE(r.mentions("single_support.law.kd"));  // the other law is fine
  CHECK(r.to_string().find("double_support.law.kd: must be finite and >= 0\n") != std::string::npos);
  CHECK(r.mentions("double_support.shift_time"));
  CHECK(r.mentions("limits.torque"));
  CHECK(r.mentions("model.leg_length"));
  CHECK(r.mentions("touchdown_guard.ticks"));
  CHECK_FALSE(r.mentions("single_support.swing.hip_kp"));
  poise::LateralSteppingController<T> ctl(c);
  CHECK_FALSE(ctl.valid());
  typename poise::LateralSteppingController<T>::Measurement m;
  m.forces.setConstant(T(10));
  const auto cmd = ctl.update(m);
  CHECK(cmd.phase == Phase::safe);
  CHECK(poise::has(cmd.status, poise::Status::invalid_config));
  CHECK(cmd.tau.isZero());
  // The switch threshold must lie before the CoP target.
  poise::LateralSteppingConfig<T> d;
  d.phases.shift.threshold = T(0.08);
  CHECK(d.validate().mentions("phases.shift.threshold"));
}

TEST_CASE_TEMPLATE("controller: the scripted cycle visits every phase, alternates feet, and stops after N steps", T, float, double) {
  poise::LateralSteppingConfig<T> c;
  c.phases.steps = 3;
  poise::LateralSteppingController<T> ctl(c);
  REQUIRE(ctl.valid());
  poise_examples::ScriptedPlant<T> plant(c);
  typename poise::LateralSteppingController<T>::Command cmd;
  Phase order[32];
  int n = 0;
  Phase last = Phase::safe;
  for (int k = 0; k < 30000 && n < 32; ++k) {
    cmd = ctl.update(plant.measure(cmd));
    if (cmd.phase != last) order[n++] = last = cmd.phase;
  }
  // balance, shift L, single L, hold, shift R, single R, hold, shift L, single L, hold, balance
  const Phase expected[] = {Phase::balance, Phase::shift_to_left, Phase::single_left,
                            Phase::touchdown_hold, Phase::shift_to_right, Phase::single_right,
                            Phase::touchdown_hold, Phase::shift_to_left, Phase::single_left,
                            Phase::touchdown_hold, Phase::balance};
  REQUIRE(n == 11);
  for (int i = 0; i < n; ++i) CHECK(order[i] == expected[i]);
  CHECK(cmd.steps_completed == 3);
}

TEST_CASE_TEMPLATE("controller: bumpless switches (no torque jump at any transition)", T, float, double) {
  // With the blend, the torque on the switching tick equals, per joint, the median of the last
  // three ticks' torques exactly (one tick older than the last for a smooth torque; a one-tick
  // spike is not carried: the next test case), except
  // that in double support an ankle beyond 0.8 l_f V of its foot's load is brought within it,
  // its excess going to that leg's hip (limit_ankles_to_soles, its own hand-calculated unit
  // test): here at a touchdown, where the single-support ankle torque met the new loads. So
  // the switching tick must equal that median so bounded. Without the blend
  // (blend_time = 0) the same script jumps by more than 0.1 N m somewhere, so the check is not
  // vacuous.
  for (int variant = 0; variant < 2; ++variant) {
    poise::LateralSteppingConfig<T> c;
    c.phases.steps = 4;
    if (variant == 1) c.limits.blend_time = T(0);
    poise::LateralSteppingController<T> ctl(c);
    poise_examples::ScriptedPlant<T> plant(c);
    const poise::ClosedChain<T> chain(c.robot.chain);
    typename poise::LateralSteppingController<T>::Command cmd, prev, prev2, prev3;
    double max_switch_jump = 0.0;
    int switches = 0, bounded = 0;
    for (int k = 0; k < 25000; ++k) {
      prev3 = prev2;
      prev2 = prev;
      prev = cmd;
      const auto m = plant.measure(cmd);
      cmd = ctl.update(m);
      if (k > 2 && cmd.transition != poise::Transition::none) {
        ++switches;
        Eigen::Matrix<T, 4, 1> expected;  // per joint, the median of the last three ticks' torques
        for (int i = 0; i < 4; ++i) {
          T v[3] = {prev.tau(i), prev2.tau(i), prev3.tau(i)};
          std::sort(v, v + 3);
          expected(i) = v[1];
        }
        const Eigen::Matrix<T, 4, 1> median = expected;
        if (variant == 0 && poise::is_double_support(cmd.phase) &&
            poise::limit_ankles_to_soles(expected, chain.jacobian(m.theta).j, cmd.foot_load,
                                         c.robot.chain.half_foot_width, c.limits.blend_sole_fraction))
          ++bounded;
        max_switch_jump = std::fmax(max_switch_jump, double((cmd.tau - expected).cwiseAbs().maxCoeff()));
        if (variant == 0 && poise::is_double_support(cmd.phase)) {
          // Independent of the bound's code: the switching tick keeps J^T tau (eq. 37) of that
          // median, and each ankle within 0.8 l_f V of its foot's load.
          const auto j = chain.jacobian(m.theta).j;
          const double tol = std::is_same<T, float>::value ? 1e-4 : 1e-9;
          CHECK(std::abs(double(j.dot(cmd.tau) - j.dot(median))) <= tol * (1.0 + std::abs(double(j.dot(median)))));
          for (int f = 0; f < 2; ++f) {
            const double cap = 0.8 * double(c.robot.chain.half_foot_width) * std::fmax(0.0, double(cmd.foot_load(f)));
            CHECK(std::abs(double(cmd.tau(f == 0 ? 0 : 3))) <= cap * (1.0 + tol) + tol);
          }
        }
      }
    }
    if (variant == 0) MESSAGE("switches " << switches << ", of them with an ankle bounded " << bounded);
    CHECK(switches >= 10);
    if (variant == 0) {
      CHECK(max_switch_jump < 1e-6);
    } else {
      CHECK(max_switch_jump > 0.1);
    }
  }
}

TEST_CASE_TEMPLATE("controller: no lift-off on a contact glitch's readings", T, float, double) {
  // Box2D: a contact glitch read 0 N on the support foot's LO for one tick and the others at a
  // fifth of their load; the monitor failed LO and rebuilt it from the weight, that CoP passed
  // the switch threshold, and the lift-off came amid the transient. Here the scripted run
  // twice, the second with such a reading on the tick of the first run's lift-off: the
  // lift-off waits for a reading near the robot's weight (the next tick here).
  using Ctl = poise::LateralSteppingController<T>;
  typename Ctl::Config c;
  c.phases.steps = 1;
  int lift = -1, lift2 = -1;
  for (int run = 0; run < 2; ++run) {
    Ctl ctl(c);
    poise_examples::ScriptedPlant<T> plant(c);
    typename Ctl::Command cmd;
    for (int k = 0; k < 20000 && (run == 0 ? lift < 0 : lift2 < 0); ++k) {
      auto m = plant.measure(cmd);
      if (run == 1 && k == lift) {
        const int lo = cmd.support == poise::Side::left ? 3 : 0;  // the support foot's outer cell
        m.forces *= T(0.2);
        m.forces(lo) = T(0);
      }
      cmd = ctl.update(m);
      if (cmd.transition == poise::Transition::cop_threshold) (run == 0 ? lift : lift2) = k;
    }
    REQUIRE(lift > 0);
  }
  CHECK(lift2 > lift);
  CHECK(lift2 <= lift + 12);  // within the monitor's settle time (10 ms) and a tick or two
}

TEST_CASE_TEMPLATE("controller: a one-tick torque spike on the tick before a lift-off is not carried into the single support", T, float, double) {
  // A contact glitch jolted the joint rates for one tick; the law's damping made tau_phi jump
  // 4 N m on the tick before a lift-off, and the single support, blended from that tick's
  // torque, began with its hips 2.9 N m off (Box2D, 4 ticks of latency). The switch continues
  // from the median of the last three ticks' torques instead. Here: the same scripted run
  // twice, the second with a rate spike on the tick before the first lift-off.
  using Ctl = poise::LateralSteppingController<T>;
  typename Ctl::Config c;
  c.phases.steps = 1;
  int lift = -1;
  Eigen::Matrix<T, 4, 1> ref_before, ref_switch, ref_after;
  for (int run = 0; run < 2; ++run) {
    Ctl ctl(c);
    poise_examples::ScriptedPlant<T> plant(c);
    typename Ctl::Command cmd;
    for (int k = 0; k < 20000; ++k) {
      auto m = plant.measure(cmd);
      if (run == 1 && k == lift - 1) m.theta_dot(0) += T(3);  // [rad/s] one tick, the right ankle (eq. 28: phi_dot)
      cmd = ctl.update(m);
      if (run == 0 && lift < 0 && cmd.transition == poise::Transition::cop_threshold) lift = k;
      if (k == lift - 1) {
        if (run == 0) ref_before = cmd.tau;
        else CHECK((cmd.tau - ref_before).cwiseAbs().maxCoeff() > T(0.3));  // the spike reaches the torque
      }
      if (k == lift) {
        if (run == 0) {
          ref_switch = cmd.tau;
        } else {
          CHECK(cmd.transition == poise::Transition::cop_threshold);  // the lift-off is where it was
          CHECK((cmd.tau - ref_switch).cwiseAbs().maxCoeff() < T(0.01));
        }
      }
      if (k == lift + 20) {  // inside the blend (blend_time 0.05 s)
        if (run == 0) ref_after = cmd.tau;
        else CHECK((cmd.tau - ref_after).cwiseAbs().maxCoeff() < T(0.02));
        if (run == 1) break;
      }
    }
    REQUIRE(lift > 3);
  }
}

TEST_CASE_TEMPLATE("controller: bad input holds the last torque, persistent bad input latches safe", T, float, double) {
  poise::LateralSteppingConfig<T> c;
  poise::LateralSteppingController<T> ctl(c);
  poise_examples::ScriptedPlant<T> plant(c);
  typename poise::LateralSteppingController<T>::Command cmd;
  for (int k = 0; k < 2000; ++k) cmd = ctl.update(plant.measure(cmd));  // into the first shift
  REQUIRE(cmd.phase == Phase::shift_to_left);
  const auto good = cmd;
  auto m = plant.measure(cmd);
  m.theta(2) = std::numeric_limits<T>::quiet_NaN();
  cmd = ctl.update(m);
  CHECK(poise::has(cmd.status, poise::Status::non_finite_input));
  CHECK((cmd.tau - good.tau).cwiseAbs().maxCoeff() == T(0));
  CHECK(cmd.phase == Phase::shift_to_left);
  // dt = 0: rejected, torque held.
  m = plant.measure(cmd);
  m.dt = T(0);
  cmd = ctl.update(m);
  CHECK(poise::has(cmd.status, poise::Status::invalid_dt));
  // A stale frame freezes the integrators: the double-support integral does not move.
  m = plant.measure(cmd);
  m.stale = true;
  const T before = ctl.double_support_law().integral_torque();
  m.forces << T(0), T(0), T(40), T(9);  // a large CoP error
  cmd = ctl.update(m);
  CHECK(poise::has(cmd.status, poise::Status::stale_input));
  CHECK(ctl.double_support_law().integral_torque() == before);
  // Persistent NaN (default invalid_ticks = 50): safe state, finite torques.
  for (int k = 0; k < 60; ++k) {
    m = plant.measure(cmd);
    m.theta_dot(0) = std::numeric_limits<T>::infinity();
    cmd = ctl.update(m);
  }
  CHECK(cmd.phase == Phase::safe);
  CHECK(poise::has(cmd.status, poise::Status::safe_state));
  CHECK(cmd.tau.allFinite());
  // Safe is latched even when the input is good again; reset() restarts.
  cmd = ctl.update(plant.measure(cmd));
  CHECK(cmd.phase == Phase::safe);
  ctl.reset();
  cmd = ctl.update(plant.measure(cmd));
  CHECK(cmd.phase == Phase::balance);
}

TEST_CASE_TEMPLATE("controller: torque limits hold whatever the input", T, float, double) {
  poise::LateralSteppingConfig<T> c;
  poise::LateralSteppingController<T> ctl(c);
  poise_examples::ScriptedPlant<T> plant(c);
  typename poise::LateralSteppingController<T>::Command cmd;
  for (int k = 0; k < 12000; ++k) {
    auto m = plant.measure(cmd);
    if (k % 7 == 0) m.theta_dot(k % 4) = T(1e6);            // absurd but finite rates
    if (k % 11 == 0) m.forces(k % 4) = T(5e3);              // large spikes
    cmd = ctl.update(m);
    for (int i = 0; i < 4; ++i) {
      REQUIRE(std::isfinite(double(cmd.tau(i))));
      REQUIRE(std::fabs(double(cmd.tau(i))) <= double(c.limits.torque(i)) * (1 + 1e-6));
    }
  }
}

TEST_CASE_TEMPLATE("controller: a cell dying under a loaded foot is failed and rebuilt from the weight", T, float,
                   double) {
  // The monitor's own dead-cell verdict needs the sum below the weight by its band (10 % of
  // W); a cell carrying less dies unseen. The controller fails it for the monitor after
  // stuck_ticks / 5 ticks of a zero reading matched by the sum's deficit, and the CoP is the
  // one of the true forces again (hand formula: sum F_i x_i / sum F_i, eq. 18). The force
  // low-pass is off here (it would spread the drop over its time constant and the counts
  // below are in ticks of the unfiltered sum).
  poise::LateralSteppingConfig<T> c;
  c.sensing.force_filter_hz = T(0);
  poise::LateralSteppingController<T> ctl(c);
  poise_examples::ScriptedPlant<T> plant(c);
  typename poise::LateralSteppingController<T>::Command cmd;
  for (int k = 0; k < 2000; ++k) cmd = ctl.update(plant.measure(cmd));  // into the first shift
  REQUIRE(cmd.phase == Phase::shift_to_left);
  // On into the shift until RO (on the right foot, which unloads) carries less than 80 % of
  // the monitor's band: the monitor alone would not see it die.
  auto m = plant.measure(cmd);
  const auto sum_of = [](const auto& f) { return double(f(0)) + double(f(1)) + double(f(2)) + double(f(3)); };
  for (int k = 0; k < 5000 && double(m.forces(0)) > 0.8 * double(c.sensing.sensors.band_fraction) * sum_of(m.forces);
       ++k) {
    cmd = ctl.update(m);
    m = plant.measure(cmd);
  }
  REQUIRE(cmd.phase == Phase::shift_to_left);
  const double lost = double(m.forces(0));
  REQUIRE(lost > 2.0 * double(c.sensing.sensors.min_band));
  double total = 0.0;
  for (int i = 0; i < 4; ++i) total += double(m.forces(i));
  REQUIRE(lost < double(c.sensing.sensors.band_fraction) * total);  // below the monitor's band
  const auto& geo = ctl.estimator().geometry();
  const int confirm = c.sensing.sensors.stuck_ticks / 5;
  int failed_at = -1;
  double cop_true = 0.0, cop_dead = 0.0, cop_seen = 0.0;
  for (int k = 0; k < confirm + 5; ++k) {
    m = plant.measure(cmd);
    double num = 0.0, den = 0.0, num_dead = 0.0, den_dead = 0.0;
    for (int i = 0; i < 4; ++i) {
      num += double(m.forces(i)) * double(geo.position(i));
      den += double(m.forces(i));
      if (i != 0) {
        num_dead += double(m.forces(i)) * double(geo.position(i));
        den_dead += double(m.forces(i));
      }
    }
    cop_true = num / den;
    cop_dead = num_dead / den_dead;
    m.forces(0) = T(0);  // dead
    cmd = ctl.update(m);
    cop_seen = double(cmd.cop);
    if (failed_at < 0 && (cmd.failed_points & 1u)) failed_at = k;
    if (k == 0) CHECK(cop_seen == doctest::Approx(cop_dead).epsilon(1e-4));  // not yet failed: off
    CHECK(cmd.phase == Phase::shift_to_left);
  }
  // Confirmed on the confirm-th tick of the zero reading (its first tick counts as one),
  // after that tick's monitor run: failed for the monitor from the next tick on.
  CHECK(failed_at == confirm);
  CHECK(poise::has(cmd.sensor_status, poise::Status::reconstructed));
  // The rebuilt load is W - (the others), W the monitor's low-passed weight: the CoP is the
  // true one to 0.25 mm (the dead reading moved it by (x_RO - P) F_RO / (W - F_RO), over 5 mm).
  CHECK(std::abs(cop_dead - cop_true) > 5e-3);
  CHECK(std::abs(cop_seen - cop_true) < 2.5e-4);
  // The cell reads again: released by that tick, so the next monitor run uses it.
  cmd = ctl.update(plant.measure(cmd));
  cmd = ctl.update(plant.measure(cmd));
  CHECK((cmd.failed_points & 1u) == 0u);
}

TEST_CASE_TEMPLATE("controller: a learned offset leaves the low-pass and the weight estimate at once (rules 23, 25)", T,
                   float, double) {
  // Traced (with a first version of rule 22): -3 N on LO learned 2 ms before a lift-off; the
  // 20 Hz low-pass still carried the old error, the filtered CoP was 6 mm off and allowed the
  // lift-off, and the robot fell back onto the swing foot (docs/robustness.md, "Contact
  // transients at the switches", 23). By hand: the scripted plant in its first balance phase (CoP
  // reference 0: every cell W / 4, constant; the weight estimate valid after 0.5 s); from tick
  // 700 RI reads 3 N more (the sum follows: an offset). Until it is learned the measured CoP is
  // that of the biased readings, eq. (18): 3 N * x_RI / (W + 3 N), x_RI = -(x_f - l_f); from the
  // tick it is learned, that of the true forces, 0. Rule 25: the monitor's weight estimate, which
  // the low-pass (2 s) drew toward the offset while it was being confirmed, is back at its value
  // of the tick before the step.
  poise::LateralSteppingConfig<T> c;
  REQUIRE(double(c.sensing.force_filter_hz) > 0.0);  // the default low-pass is on
  poise::LateralSteppingController<T> ctl(c);
  poise_examples::ScriptedPlant<T> plant(c);
  typename poise::LateralSteppingController<T>::Command cmd;
  const double x_ri = -(double(c.robot.chain.half_stance) - double(c.robot.chain.half_foot_width));
  int learned = -1;
  double w = 0.0, cop_before = 1.0, w_estimate = 0.0, w_drawn = 0.0;
  int after = 0;
  for (int k = 0; k < 1000 && after < 20; ++k) {
    auto m = plant.measure(cmd);
    w = double(m.forces.sum());
    if (k >= 700) m.forces(1) += T(3);
    cmd = ctl.update(m);
    REQUIRE(cmd.phase == Phase::balance);
    if (k == 699) {
      CHECK(std::fabs(double(cmd.cop)) < 1e-6);
      w_estimate = double(ctl.sensor_monitor().weight());
    }
    if (learned < 0 && ctl.load_cell_offsets().offsets()(1) != T(0)) learned = k;
    if (k >= 700 && learned < 0) {
      cop_before = double(cmd.cop);
      w_drawn = double(ctl.sensor_monitor().weight());
    }
    if (learned >= 0) {  // the tick it is learned and the 19 after
      CHECK(double(ctl.load_cell_offsets().offsets()(1)) == doctest::Approx(3.0).epsilon(1e-4));
      CHECK(std::fabs(double(cmd.cop)) < 1e-5);
      if (after == 0) CHECK(std::fabs(double(ctl.sensor_monitor().weight()) - w_estimate) < 1e-4);
      ++after;
    }
  }
  REQUIRE(learned > 700);
  CHECK(after == 20);
  CHECK(cop_before == doctest::Approx(3.0 * x_ri / (w + 3.0)).epsilon(1e-3));
  CHECK(w_drawn - w_estimate > 0.05);  // drawn toward the offset while it was confirmed
}
