// SPDX-License-Identifier: MIT
#pragma once
// Test support for ContactSensing: a synthetic stepping robot, the batch weighted
// least-squares solution of the estimator's block equations (an independent derivation of
// what its Kalman filter must compute when it has no process noise, no gate and no change
// test), and a corpus reader.
#include <poise/contact/double_support.hpp>
#include <poise/estimation/contact_sensing.hpp>

#include <Eigen/Dense>

#include <cmath>
#include <cstdint>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

namespace poise_test {

/// A synthetic robot stepping in place on 4 (EdgePair) or 6 (LoadCells) cells: a 4 s cycle
/// of a 1 s shift to the right, 1 s on the right foot (the left in the air from 0.25 s to
/// 0.9 s), a 1 s shift to the left, 1 s on the left foot. The force sum is W plus a slow
/// 0.2 N swing; each foot's CoP rolls by +-5 mm about its ankle; the readings carry an
/// offset per cell and Gaussian noise. With `bump` > 0 the CoG rises by `bump` [m] and
/// back in 0.2 s (1 - cos) at every lift-off and in the middle of every shift, and the force
/// sum carries its dynamic term, W (1 + y_G'' / g): 1 mm is 5 % of W at the peak.
template <typename S, template <typename> class L>
struct SyntheticWalk {
  using Geo = L<S>;
  static constexpr int P = Geo::points;
  Geo geo;
  double weight = 50.0;
  double x_f = 0.07, l_f = 0.02;
  double bump = 0.0;  // [m]
  static constexpr double gravity = 9.81;  // [m/s^2]
  explicit SyntheticWalk(const Geo& g) : geo(g) {}

  struct Tick {
    Eigen::Matrix<double, P, 1> force;  // true
    bool single = false;
    std::uint32_t air = 0;
    bool double_support = true;
    double cog_velocity = 0;  // [m/s] along the normal
  };
  static std::uint32_t foot_bits(int foot) {
    std::uint32_t m = 0;
    for (int i = 0; i < P; ++i)
      if (Geo::foot_of(i) == foot) m |= 1u << i;
    return m;
  }
  Tick at(long long k) const {
    const double t = 1e-3 * double(k);
    const double c = std::fmod(t, 4.0);
    const double pi = 3.141592653589793;
    Tick out;
    double right_share = 0.5;  // of the load
    if (c < 1.0) {
      right_share = 0.0 + 0.5 * (1.0 - std::cos(pi * c));  // from the left foot to the right
    } else if (c < 2.0) {
      right_share = 1.0;
      out.single = true;
      out.double_support = false;
      if (c - 1.0 >= 0.25 && c - 1.0 < 0.9) out.air = foot_bits(1);
    } else if (c < 3.0) {
      right_share = 1.0 - 0.5 * (1.0 - std::cos(pi * (c - 2.0)));
    } else {
      right_share = 0.0;
      out.single = true;
      out.double_support = false;
      if (c - 3.0 >= 0.25 && c - 3.0 < 0.9) out.air = foot_bits(0);
    }
    double accel = 0;  // the CoG's bumps: at c = 0.5, 1, 2.5, 3 s of the cycle
    for (double start : {0.5, 1.0, 2.5, 3.0}) {
      const double tau = c - start, w = 2.0 * pi / 0.2;
      if (tau >= 0.0 && tau < 0.2) {
        out.cog_velocity = 0.5 * bump * w * std::sin(w * tau);
        accel = 0.5 * bump * w * w * std::cos(w * tau);
      }
    }
    const double total = weight * (1.0 + accel / gravity) + 0.2 * std::sin(2.0 * pi * 0.7 * t);
    for (int foot = 0; foot < 2; ++foot) {
      const double load = total * (foot == 0 ? right_share : 1.0 - right_share);
      const double roll = 0.005 * std::sin(2.0 * pi * 0.5 * t + foot);  // foot CoP about its ankle [m]
      // Distribute the load over the foot's cells: the least-norm split with the foot's CoP
      // (sum f = load, sum f (x - ankle) = load roll).
      const double ankle = double(geo.ankle(foot));
      Eigen::Matrix<double, 2, P> A = Eigen::Matrix<double, 2, P>::Zero();
      for (int i = 0; i < P; ++i)
        if (Geo::foot_of(i) == foot) {
          A(0, i) = 1.0;
          A(1, i) = double(geo.position(i)) - ankle;
        }
      const Eigen::Vector2d b(load, load * roll);
      const Eigen::Matrix<double, P, 1> f = A.transpose() * (A * A.transpose()).inverse() * b;
      for (int i = 0; i < P; ++i)
        if (Geo::foot_of(i) == foot) out.force(i) = f(i);
    }
    return out;
  }
};


template <int P>
struct SensingTick {
  Eigen::Matrix<double, P, 1> forces = Eigen::Matrix<double, P, 1>::Zero();  // raw readings [N]
  std::uint32_t air = 0;
  bool single = false;
};

/// A configuration under which the filter is recursive least squares with a known R.
template <typename S>
poise::ContactSensingConfig<S> least_squares_config(double sigma) {
  poise::ContactSensingConfig<S> c;
  c.enabled = true;
  c.cell_noise_floor = S(sigma);
  c.noise_adapt = false;  // the noise held at the floor
  c.drift_std = S(0);
  c.weight_walk_fraction = S(0);
  c.sum_dynamic_fraction = S(1e-6);
  c.lift_dynamic_fraction = S(1e-6);
  c.gate = S(1e6);
  c.cusum_threshold = S(1e9);
  return c;
}

template <int P>
struct BatchComparison {
  Eigen::Matrix<double, P + 1, 1> batch;
  double state_error = 0;       // max |filter - batch| / max |batch|
  double covariance_error = 0;  // max |dP_ij| / sqrt(P_ii P_jj)
};

/// Runs the filter over `ticks` (1 ms each) and solves the same equations in one piece:
/// blocks of 25 ticks; per block the air cells' means (rows e_i, R = air_std^2 + sigma^2 / n)
/// and then the force sum's mean, both over the block shifted one tick back (row of ones,
/// R = sigma^2 P / n + 1e-9 + (1e-6 N)^2); the
/// prior of the offsets N(0, initial_offset_std^2), of the load N(y1, (initial_load_fraction
/// y1)^2 + 1e-6) from the first block's sum y1 (the ticks must start in double support).
template <template <typename> class L>
BatchComparison<L<double>::points> compare_with_batch(const L<double>& geo, const poise::ContactSensingConfig<double>& c,
                                                      double sigma, const std::vector<SensingTick<L<double>::points>>& ticks) {
  constexpr int P = L<double>::points;
  constexpr int N = P + 1;
  poise::ContactSensing<double, L> est(geo, c);
  typename poise::ContactSensing<double, L>::Input in;
  typename poise::ContactSensing<double, L>::Estimate out;
  Eigen::Matrix<double, N, N> info = Eigen::Matrix<double, N, N>::Zero();
  Eigen::Matrix<double, N, 1> vec = Eigen::Matrix<double, N, 1>::Zero();
  for (int i = 0; i < P; ++i) info(i, i) = 1.0 / (c.initial_offset_std * c.initial_offset_std);
  bool load_prior = false;
  double sum_acc = 0;
  int sum_n = 0, n = 0;
  Eigen::Matrix<double, P, 1> air_acc = Eigen::Matrix<double, P, 1>::Zero();
  int air_n[P] = {};
  // The blocks take each tick before's readings (the filter aligns the sum with the CoG
  // velocity's median of three, and applies the caller's verdict on a reading a tick late).
  Eigen::Matrix<double, P, 1> prev_forces = Eigen::Matrix<double, P, 1>::Zero();
  std::uint32_t prev_air = 0u;
  bool have_prev = false;
  for (const auto& t : ticks) {
    in.forces = t.forces;
    in.air_mask = t.air;
    in.single_support = t.single;
    est.update(in, 0.001, out);
    if (have_prev) {
      sum_acc += prev_forces.sum();
      ++sum_n;
    }
    for (int i = 0; i < P; ++i)
      if (have_prev && ((prev_air >> i) & 1u)) {
        air_acc(i) += prev_forces(i);
        ++air_n[i];
      }
    prev_forces = t.forces;
    prev_air = t.air;
    have_prev = true;
    if (++n < 25) continue;
    for (int i = 0; i < P; ++i)
      if (air_n[i] * 2 >= n && air_n[i] > 0) {
        const double r = c.air_std * c.air_std + sigma * sigma / air_n[i];
        info(i, i) += 1.0 / r;
        vec(i) += (air_acc(i) / air_n[i]) / r;
      }
    const double y = sum_acc / sum_n;
    if (!load_prior) {
      const double s0 = c.initial_load_fraction * std::abs(y);
      info(P, P) += 1.0 / (s0 * s0 + 1e-6);
      vec(P) += y / (s0 * s0 + 1e-6);
      load_prior = true;
    }
    const double load = std::abs(vec(P) / info(P, P));  // only the scale of a negligible term
    const double r = sigma * sigma * P / sum_n + 1e-9 + std::pow(1e-6 * load, 2);
    const Eigen::Matrix<double, N, 1> h = Eigen::Matrix<double, N, 1>::Ones();
    info += h * h.transpose() / r;
    vec += h * y / r;
    sum_acc = 0;
    sum_n = n = 0;
    air_acc.setZero();
    for (int& k : air_n) k = 0;
  }
  BatchComparison<P> cmp;
  cmp.batch = info.ldlt().solve(vec);
  const Eigen::Matrix<double, N, N> cov = info.inverse();
  cmp.state_error = (est.state() - cmp.batch).cwiseAbs().maxCoeff() / cmp.batch.cwiseAbs().maxCoeff();
  for (int i = 0; i < N; ++i)
    for (int j = 0; j < N; ++j)
      cmp.covariance_error =
          std::max(cmp.covariance_error, std::abs(est.covariance()(i, j) - cov(i, j)) / std::sqrt(cov(i, i) * cov(j, j)));
  return cmp;
}

/// One case of tests/data/contact_sensing (scripts/make_sensing_corpus.py).
struct CorpusCase {
  std::string name, engine, flags;
  int cell = 0;
  double size = 0, onset = 0, noise = 0, load = 0;
  std::vector<long long> t_ms;
  std::vector<int> phase;
  std::vector<Eigen::Vector4d> forces;
  std::vector<double> true_cop;  // [m]
};

inline bool read_corpus_case(const std::string& path, CorpusCase& c) {
  std::ifstream f(path);
  if (!f) return false;
  std::string line;
  while (std::getline(f, line)) {
    if (line.empty()) continue;
    std::istringstream s(line);
    if (line[0] == '#') {
      std::string hash, key;
      s >> hash >> key;
      if (key == "engine") s >> c.engine;
      if (key == "flags") std::getline(s, c.flags);
      if (key == "fault") s >> c.cell >> c.size >> c.onset;
      if (key == "noise") s >> c.noise;
      if (key == "load") s >> c.load;
      continue;
    }
    long long t = 0;
    int ph = 0;
    Eigen::Vector4d v;
    double cop = 0;
    if (!(s >> t >> ph >> v(0) >> v(1) >> v(2) >> v(3) >> cop)) return false;
    c.t_ms.push_back(t);
    c.phase.push_back(ph);
    c.forces.push_back(v);
    c.true_cop.push_back(1e-3 * cop);
  }
  return !c.t_ms.empty() && c.load > 0;
}

}  // namespace poise_test
