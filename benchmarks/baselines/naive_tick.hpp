// SPDX-License-Identifier: MIT
#pragma once

/// @file naive_tick.hpp
/// Baseline "what a user might write": the same full tick as HandWrittenTick (balance
/// configuration, same torques as poise::LateralSteppingController<double>::update), written
/// the straightforward way with dynamic-size Eigen (Eigen::MatrixXd / VectorXd, allocating
/// on every tick) and singular value decompositions for eq. (38):
///
///   tau = J^+ tau_phi + (I - J^+ J) k,   J^+ from a JacobiSVD of the 1x4 row dphi-work J^T,
///
/// where the null-space vector k is the library's load-aware split (LoadAwareSplit): the
/// same weighted least-squares problem (ankle use, hip effort, friction use, subject to the
/// virtual-work constraint J^T tau = tau_phi and the clamped ankles), stacked as ||A tau + c||
/// and solved by the null-space method with SVDs (C^+ d and a null-space basis Z of the
/// constraints C from one SVD, then (A Z)^+ for the rest), no equilibration, no KKT matrix. The ankle-limit active set and every decision threshold
/// are the library's, so the torques agree up to rounding. The per-sensor validation (the
/// library's SensorMonitor) is HandWrittenMonitor: bookkeeping, no linear algebra.
///
/// update() is declared noexcept for the common interface; an allocation failure terminates.

#include "hand_written_tick.hpp"

#include <Eigen/Core>
#include <Eigen/SVD>

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <vector>

namespace poise_bench {

/// The full controller tick for a balance configuration with dynamic Eigen and SVDs.
class NaiveTick {
 public:
  explicit NaiveTick(const HandWrittenParams& params)
      : p_(params),
        points_(Eigen::Map<const Eigen::VectorXd>(params.point_x, 4)),
        limits_(Eigen::Map<const Eigen::VectorXd>(params.torque_limit, 4)),
        map_phi_(params.map_phi, params.map_phi + HandWrittenParams::map_nodes),
        map_gravity_(params.map_gravity, params.map_gravity + HandWrittenParams::map_nodes),
        last_tau_(Eigen::VectorXd::Zero(4)),
        blend_offset_(Eigen::VectorXd::Zero(4)),
        safe_posture_(Eigen::VectorXd::Zero(4)) {
    reset();
  }

  /// Back to the state after construction.
  void reset() noexcept {
    monitor_.reset();
    time_ns_ = 0;
    started_ = false;
    have_last_ = false;
    safe_ = false;
    integral_ = 0.0;
    law_last_tau_ = 0.0;
    blending_ = false;
    invalid_count_ = 0;
    airborne_count_ = 0;
    entry_pending_ = false;
    last_tau_.setZero();
    blend_offset_.setZero();
    history_.clear();
  }

  void update(const TickInput& in, double tau_out[4]) noexcept {
    if (!p_.valid) {
      for (int i = 0; i < 4; ++i) tau_out[i] = 0.0;
      return;
    }
    const Eigen::VectorXd theta = Eigen::Map<const Eigen::VectorXd>(in.theta, 4);
    const Eigen::VectorXd theta_dot = Eigen::Map<const Eigen::VectorXd>(in.theta_dot, 4);

    const bool input_ok = theta.allFinite() && theta_dot.allFinite() &&
                          theta.cwiseAbs().maxCoeff() <= p_.max_joint_angle;
    const bool dt_ok = std::isfinite(in.dt) && in.dt > 0.0 && in.dt <= p_.max_dt;
    const double dt = dt_ok ? in.dt : 0.0;
    time_ns_ += dt_ok ? hand_written_detail::ns_of(in.dt) : 0;  // exact, as poise::Duration
    // Per-sensor validation (the hand-written monitor: logic only, no linear algebra).
    double cleaned[4];
    unsigned mask = 0xFu;
    const bool sensors_ok = monitor_.update(p_, in.forces, dt, cleaned, mask);
    const Eigen::VectorXd forces = Eigen::Map<const Eigen::VectorXd>(cleaned, 4);
    if (!(input_ok && dt_ok)) {
      if (!safe_) {
        airborne_count_ = 0;
        invalid_count_ = std::min(invalid_count_ + 1, p_.invalid_ticks);
        if (invalid_count_ >= p_.invalid_ticks) safe_ = entry_pending_ = true;  // entry on the next valid tick
      }
      for (int i = 0; i < 4; ++i) tau_out[i] = last_tau_(i);
      if (have_last_) remember(last_tau_);  // the held torque is this tick's too
      return;
    }

    // CoP from the accepted readings, eqs. (18), (19).
    Eigen::VectorXd accepted(4);
    for (int i = 0; i < 4; ++i) {
      const double f = forces(i);
      accepted(i) = (mask >> i & 1u) != 0u && f >= 0.0 && f <= p_.max_force ? f : 0.0;
    }
    Eigen::VectorXd foot_load(2);
    foot_load << accepted.head(2).sum(), accepted.tail(2).sum();
    const double total = foot_load.sum();  // Eq. (19): F_all
    const bool loaded = total >= p_.min_force;
    const double cop = loaded ? accepted.dot(points_) / total : 0.0;  // Eq. (18): CoP of the four points
    const double phi = 0.5 * theta(0) - 0.5 * theta(3);              // Eq. (25): sway angle
    const double phi_dot = 0.5 * theta_dot(0) - 0.5 * theta_dot(3);  // Eq. (28): its rate

    // Safety guard.
    bool entered_safe = false;
    if (!safe_) {
      if (sensors_ok) {
        invalid_count_ = 0;
        airborne_count_ = total < p_.min_total_load ? std::min(airborne_count_ + 1, p_.airborne_ticks) : 0;
      } else {  // lost sensors count as invalid input
        invalid_count_ = std::min(invalid_count_ + 1, p_.invalid_ticks);
        airborne_count_ = 0;
      }
      const bool fell = sensors_ok && std::abs(phi) > p_.phi_limit;
      if (invalid_count_ >= p_.invalid_ticks || airborne_count_ >= p_.airborne_ticks || fell)
        safe_ = entered_safe = true;
    }
    const bool pending = entry_pending_ && !entered_safe;
    const bool had_started = started_;
    if (!started_) {
      started_ = true;
      ramp_start_ = loaded ? cop : 0.0;
      phase_t0_ns_ = time_ns_;
      double phi_d = 0.0, ff = 0.0;
      if (p_.feedforward) {
        phi_d = lookup(map_phi_, ramp_start_);
        ff = lookup(map_gravity_, ramp_start_);
      }
      // Bumpless start of law (26) from zero torque.
      const double pd = p_.kp * (phi_d - phi);
      const double wanted = -ff - pd;
      const bool clamped = std::abs(wanted) > p_.integral_limit;
      integral_ = std::max(-p_.integral_limit, std::min(p_.integral_limit, wanted));
      law_last_tau_ = std::max(-p_.law_tau_limit, std::min(p_.law_tau_limit, clamped ? pd + integral_ : -ff));
    }
    if (entered_safe || pending || (safe_ && !had_started)) {  // entry action of the safe state
      phase_t0_ns_ = time_ns_;
      safe_posture_ = theta;
    }
    entry_pending_ = false;

    Eigen::VectorXd tau(4);
    if (safe_) {
      tau = p_.safe_kp * (safe_posture_ - theta) - p_.safe_kd * theta_dot;
    } else {
      tau = balance(theta, cop, loaded && sensors_ok, foot_load, phi, phi_dot, in.dt);
    }

    for (int i = 0; i < 4; ++i)  // a non-finite torque must not reach the blend offset (state)
      if (!std::isfinite(tau(i))) tau(i) = 0.0;
    if ((entered_safe || pending) && have_last_) {
      // From the median of the last three ticks' torques (the last one until three exist).
      Eigen::VectorXd from = last_tau_;
      if (history_.size() >= 3) {
        for (int i = 0; i < 4; ++i) {
          std::vector<double> v;
          for (std::size_t j = history_.size() - 3; j < history_.size(); ++j) v.push_back(history_[j](i));
          std::sort(v.begin(), v.end());
          from(i) = v[1];
        }
      }
      blend_offset_ = from - tau;
      blend_start_ns_ = time_ns_;
      blending_ = true;
    }
    if (blending_) {
      const std::int64_t since = time_ns_ - blend_start_ns_;
      if (since < p_.blend_ns) {
        tau += blend_offset_ * (1.0 - hand_written_detail::seconds_of(since) / p_.blend_time);
      } else {
        blending_ = false;
      }
    }
    clamp_to_limits(tau);  // the one torque limit, after the blend
    last_tau_ = tau;
    have_last_ = true;
    remember(tau);
    for (int i = 0; i < 4; ++i) tau_out[i] = tau(i);
  }

 private:
  static constexpr double pi_ = 3.14159265358979323846264338327950288;

  void clamp_to_limits(Eigen::VectorXd& tau) const {
    for (int i = 0; i < 4; ++i) {
      if (tau(i) > limits_(i)) tau(i) = limits_(i);
      if (tau(i) < -limits_(i)) tau(i) = -limits_(i);
      if (!std::isfinite(tau(i))) tau(i) = 0.0;
    }
  }

  /// Linear interpolation in the feedforward table, P clamped to its range.
  double lookup(const std::vector<double>& table, double c) const {
    const int n = static_cast<int>(table.size());
    const double s = std::max(0.0, std::min(double(n - 1), (c - p_.map_p_min) / p_.map_p_step));
    const int i = std::min(static_cast<int>(s), n - 2);
    return table[static_cast<std::size_t>(i)] +
           (table[static_cast<std::size_t>(i) + 1] - table[static_cast<std::size_t>(i)]) * (s - i);
  }
  double slope(double c) const {
    const int n = static_cast<int>(map_phi_.size());
    const double s = std::max(0.0, std::min(double(n - 1), (c - p_.map_p_min) / p_.map_p_step));
    const auto i = static_cast<std::size_t>(std::min(static_cast<int>(s), n - 2));
    return (map_phi_[i + 1] - map_phi_[i]) / p_.map_p_step;
  }

  Eigen::VectorXd balance(const Eigen::VectorXd& theta, double cop, bool integrate,
                          const Eigen::VectorXd& foot_load, double phi, double phi_dot, double dt) {
    // CoP reference: smooth ramp from the first CoP to the midpoint.
    const double s = hand_written_detail::seconds_of(time_ns_ - phase_t0_ns_) / p_.balance_time;
    double blend = 1.0, blend_rate = 0.0;
    if (s <= 0.0) {
      blend = 0.0;
    } else if (s < 1.0) {
      blend = 0.5 * (1.0 - std::cos(pi_ * s));
      blend_rate = 0.5 * pi_ * std::sin(pi_ * s);
    }
    const double p_ref = ramp_start_ + (0.0 - ramp_start_) * blend;
    double phi_d = 0.0, ff = 0.0, phi_d_rate = 0.0;
    if (p_.feedforward) {
      phi_d = lookup(map_phi_, p_ref);
      ff = lookup(map_gravity_, p_ref);
      phi_d_rate = slope(p_ref) * ((0.0 - ramp_start_) * blend_rate / p_.balance_time);
    }
    // Law (26) with conditional integration and clamps.
    const double qdot = phi_dot - phi_d_rate;
    double tau_law = law_last_tau_;
    if (std::isfinite(qdot)) {
      const double pd = -p_.kd * qdot + p_.kp * (phi_d - phi);
      if (integrate && dt <= p_.law_max_dt) {
        const double step = p_.kf * (p_ref - cop) * dt;  // Eq. (26): K_f * integral(P_d - P_CoP) dt
        const double unsat = pd + integral_;
        const bool windup = (step > 0.0 && unsat >= p_.law_tau_limit) || (step < 0.0 && unsat <= -p_.law_tau_limit);
        if (!windup) integral_ += step;
      }
      integral_ = std::max(-p_.integral_limit, std::min(p_.integral_limit, integral_));
      tau_law = std::max(-p_.law_tau_limit, std::min(p_.law_tau_limit, pd + integral_));
      law_last_tau_ = tau_law;
    }
    const double tau_phi = tau_law + ff;

    // Jacobian, eqs. (33)-(36).
    const double j1 = p_.two_half_hip_width * std::sin(theta(2));          // Eq. (34)
    const double j2 = p_.leg_length * std::sin(theta(1) + theta(2));       // Eq. (35)
    const double j3 = p_.two_half_hip_width * std::sin(theta(1));          // Eq. (36)
    double den = j1 + j3;
    if (std::abs(den) <= p_.singular_threshold) den = den < 0.0 ? -p_.singular_threshold : p_.singular_threshold;
    Eigen::VectorXd j(4);
    j << j1, j1 - j2, j2 - j3, -j3;
    j *= 2.0 / den;  // Eq. (33)

    const double j_scale = j.cwiseAbs().maxCoeff();
    const bool regular = j_scale > 1e-12 && std::abs(j(0) - j(3) - 2.0) < 1e-3;
    if (!regular) {
      // Singular band (the library's split falls back to p = 0 and its inverse is floored).
      return j * (tau_phi / std::max(2.0, j.squaredNorm()));
    }
    // Eq. (38): tau = J^+ tau_phi + (I - J^+ J^T) k with J^+ from an SVD.
    const Eigen::MatrixXd jt = j.transpose();
    const Eigen::JacobiSVD<Eigen::MatrixXd> svd(jt, Eigen::ComputeThinU | Eigen::ComputeThinV);
    const Eigen::MatrixXd j_pinv = svd.solve(Eigen::MatrixXd::Identity(1, 1));  // 4x1
    const Eigen::VectorXd k = split(theta, j, tau_phi, foot_load);
    const Eigen::MatrixXd projector = Eigen::MatrixXd::Identity(4, 4) - j_pinv * jt;
    return j_pinv * tau_phi + projector * k;  // Eq. (38)
  }

  /// The load-aware split as an equality-constrained least-squares problem, solved by SVDs.
  Eigen::VectorXd split(const Eigen::VectorXd& theta, const Eigen::VectorXd& j, double tau_phi,
                        const Eigen::VectorXd& foot_load) const {
    // Sideways foot forces H = gain tau + offset (leg moment balance about each hip).
    Eigen::MatrixXd gain = Eigen::MatrixXd::Zero(2, 4);
    Eigen::VectorXd offset(2);
    for (int f = 0; f < 2; ++f) {
      const double th = theta(f == 0 ? 0 : 3);
      double c = std::cos(th);
      if (std::abs(c) <= p_.min_cos) c = c < 0.0 ? -p_.min_cos : p_.min_cos;
      const double sgn = f == 0 ? 1.0 : -1.0;
      gain(f, f == 0 ? 0 : 2) = gain(f, f == 0 ? 1 : 3) = sgn / (p_.leg_length * c);
      offset(f) = sgn * std::sin(th) * (p_.leg_length * (foot_load(f) - p_.foot_weight) - p_.leg_weight_lever) /
                  (p_.leg_length * c);
    }
    // Residual rows: ankle torque over what its foot carries, hip torque, friction use.
    Eigen::MatrixXd a = Eigen::MatrixXd::Zero(6, 4);
    Eigen::VectorXd c = Eigen::VectorXd::Zero(6);
    const double hip = std::sqrt(p_.hip_term);
    a(1, 1) = hip;
    a(2, 2) = hip;
    for (int f = 0; f < 2; ++f) {
      const double load = foot_load(f) + p_.load_epsilon;
      a(f == 0 ? 0 : 3, f == 0 ? 0 : 3) = std::sqrt(p_.ankle_weight) / (p_.half_foot_width * load);
      const double wf = std::sqrt(p_.friction_weight) / (p_.friction_coefficient * load);
      a.row(4 + f) = wf * gain.row(f);
      c(4 + f) = wf * offset(f);
    }
    Eigen::VectorXd limit = Eigen::VectorXd::Zero(4);
    limit(0) = p_.ankle_limit_fraction * p_.half_foot_width * std::max(0.0, foot_load(0));
    limit(3) = p_.ankle_limit_fraction * p_.half_foot_width * std::max(0.0, foot_load(1));
    const Eigen::VectorXd jn = j / j.cwiseAbs().maxCoeff();

    std::vector<int> fixed;
    Eigen::VectorXd fixed_value = Eigen::VectorXd::Zero(4);
    Eigen::VectorXd tau = constrained_least_squares(a, c, j, tau_phi, fixed, fixed_value);
    auto is_fixed = [](const std::vector<int>& v, int i) { return std::find(v.begin(), v.end(), i) != v.end(); };
    auto free_reach = [&](const std::vector<int>& v) {
      double m = 0.0;
      for (int i = 0; i < 4; ++i)
        if (!is_fixed(v, i)) m = std::max(m, std::abs(jn(i)));
      return m;
    };
    for (int pass = 0; pass < 2; ++pass) {
      std::vector<int> want = fixed;
      Eigen::VectorXd want_value = fixed_value;
      std::vector<int> added;
      for (int i : {0, 3}) {
        if (!is_fixed(want, i) && std::abs(tau(i)) > limit(i)) {
          want.push_back(i);
          added.push_back(i);
          want_value(i) = tau(i) < 0.0 ? -limit(i) : limit(i);
        }
      }
      if (added.empty()) break;
      if (!(free_reach(want) > 1e-3)) {
        // Keep only the worse new violation, if that alone leaves tau_phi reachable.
        int keep = added.front();
        for (int i : added)
          if (std::abs(tau(i)) - limit(i) > std::abs(tau(keep)) - limit(keep)) keep = i;
        want = fixed;
        want.push_back(keep);
        if (!(free_reach(want) > 1e-3)) break;
      }
      tau = constrained_least_squares(a, c, j, tau_phi, want, want_value);
      fixed = want;
      fixed_value = want_value;
    }
    return tau;
  }

  /// min ||A tau + c||^2 subject to J^T tau = tau_phi and tau_i = value_i (i in fixed), by the
  /// null-space method: C tau = d, tau = C^+ d + Z y with Z a basis of null(C) (the last
  /// columns of C's right singular vectors) and y = (A Z)^+ (-(A C^+ d + c)).
  static Eigen::VectorXd constrained_least_squares(const Eigen::MatrixXd& a, const Eigen::VectorXd& c,
                                                   const Eigen::VectorXd& j, double tau_phi,
                                                   const std::vector<int>& fixed,
                                                   const Eigen::VectorXd& value) {
    const auto m = static_cast<Eigen::Index>(1 + fixed.size());
    Eigen::MatrixXd cm = Eigen::MatrixXd::Zero(m, 4);
    Eigen::VectorXd d(m);
    cm.row(0) = j.transpose();
    d(0) = tau_phi;
    for (std::size_t r = 0; r < fixed.size(); ++r) {
      cm(static_cast<Eigen::Index>(r) + 1, fixed[r]) = 1.0;
      d(static_cast<Eigen::Index>(r) + 1) = value(fixed[r]);
    }
    const Eigen::JacobiSVD<Eigen::MatrixXd> csvd(cm, Eigen::ComputeFullU | Eigen::ComputeFullV);
    const Eigen::VectorXd tau_p = csvd.solve(d);  // C^+ d
    const Eigen::MatrixXd z = csvd.matrixV().rightCols(4 - csvd.rank());
    const Eigen::MatrixXd az = a * z;
    const Eigen::JacobiSVD<Eigen::MatrixXd> asvd(az, Eigen::ComputeThinU | Eigen::ComputeThinV);
    const Eigen::VectorXd y = asvd.solve(Eigen::VectorXd(-(a * tau_p + c)));
    return tau_p + z * y;
  }

  HandWrittenParams p_;
  HandWrittenMonitor monitor_;
  Eigen::VectorXd points_;
  Eigen::VectorXd limits_;
  std::vector<double> map_phi_;
  std::vector<double> map_gravity_;
  std::int64_t time_ns_ = 0;
  std::int64_t phase_t0_ns_ = 0;
  double ramp_start_ = 0.0;
  bool started_ = false;
  bool have_last_ = false;
  bool safe_ = false;
  bool entry_pending_ = false;
  double integral_ = 0.0;
  double law_last_tau_ = 0.0;
  Eigen::VectorXd last_tau_;
  std::vector<Eigen::VectorXd> history_;  ///< the last three ticks' torques (the switch's median)
  void remember(const Eigen::VectorXd& t) {
    history_.push_back(t);
    if (history_.size() > 3) history_.erase(history_.begin());
  }
  Eigen::VectorXd blend_offset_;
  bool blending_ = false;
  std::int64_t blend_start_ns_ = 0;
  Eigen::VectorXd safe_posture_;
  int invalid_count_ = 0;
  int airborne_count_ = 0;
};

}  // namespace poise_bench
