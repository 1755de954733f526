// SPDX-License-Identifier: MIT
#pragma once

/// @file static_map.hpp
/// The static (quasi-stationary) map of the double-support chain on *level* ground, tabulated
/// once at configuration time: for a CoP target P, the sway angle phi at which the CoG is
/// above P (x_G(phi) = P, eqs. 20-25) and the generalized gravity force G(phi) = dV/dphi of
/// eq. (39) with V = m_total g y_G. The stepping controller uses it for an optional
/// feedforward of law (26): phi_d = phi_static(P_d) and tau_ff = G(phi_d), so the integral
/// term only has to supply what the level-ground model misses (slope, mass errors). It is
/// an extension of the paper, off by default in the paper-pure configuration.
///
/// The table is uniform in P, so a lookup is one linear interpolation (noexcept, O(1)).

#include <poise/core/scalar.hpp>
#include <poise/model/closed_chain.hpp>

#include <array>

namespace poise {

template <typename Scalar, int Nodes = 65>
class StaticMap {
  static_assert(Nodes >= 3, "poise StaticMap: at least 3 nodes");

 public:
  StaticMap() = default;

  /// Tabulate for a chain and gravity g [m/s^2]. P covers the CoG positions reachable with
  /// |phi| <= phi_max [rad]. Returns false (and leaves the map empty) when the chain has no
  /// posture at phi_max, the CoG is not monotonic in phi or a table entry is not finite.
  bool build(const ClosedChain<Scalar>& chain, const Scalar& g, const Scalar& phi_max = Scalar(0.9)) noexcept {
    valid_ = false;
    g_ = g;
    Scalar hi = phi_max;
    // Shrink phi_max until a posture exists there.
    for (int k = 0; k < 40 && (chain.inverse(hi).status != Status::ok); ++k) hi = hi * Scalar(0.95);
    if (chain.inverse(hi).status != Status::ok || chain.inverse(Scalar(-hi)).status != Status::ok)
      return false;
    const Scalar p_hi = cog_x(chain, hi);
    const Scalar p_lo = cog_x(chain, Scalar(-hi));
    if (!(p_lo < p_hi)) return false;
    p_min_ = p_lo;
    p_step_ = (p_hi - p_lo) / Scalar(Nodes - 1);
    for (int i = 0; i < Nodes; ++i) {
      const Scalar target = p_lo + p_step_ * Scalar(i);
      // Bisection on the monotonic x_G(phi) (off the hot path).
      Scalar a = -hi, b = hi;
      for (int it = 0; it < 60; ++it) {
        const Scalar mid = Scalar(0.5) * (a + b);
        if (cog_x(chain, mid) < target) a = mid; else b = mid;
      }
      phi_[i] = Scalar(0.5) * (a + b);
      gravity_[i] = gravity_force(chain, phi_[i]);
    }
    for (int i = 1; i < Nodes; ++i)
      if (!(phi_[i - 1] < phi_[i])) return false;
    for (int i = 0; i < Nodes; ++i)  // a huge g * mass overflows G: no table (eq. 39)
      if (!is_finite(gravity_[i]) || !is_finite(phi_[i])) return false;
    valid_ = true;
    return true;
  }

  bool valid() const noexcept { return valid_; }

  /// phi [rad] with x_G(phi) = P on level ground (clamped to the table's range).
  Scalar phi(const Scalar& cop) const noexcept { return lookup(phi_, cop); }
  /// dphi/dP [rad/m] of the static map at P (slope of the table segment).
  Scalar phi_slope(const Scalar& cop) const noexcept {
    if (!valid_ || !is_finite(cop)) return Scalar(0);
    const int i = segment(cop);
    return (phi_[i + 1] - phi_[i]) / p_step_;
  }
  /// Generalized gravity force G [N m] at phi(P) (eq. 39, level ground).
  Scalar gravity(const Scalar& cop) const noexcept { return lookup(gravity_, cop); }
  /// phi, dphi/dP and G at one P (the three lookups above from one table position).
  struct Sample {
    Scalar phi = Scalar(0);        ///< [rad]
    Scalar phi_slope = Scalar(0);  ///< [rad/m]
    Scalar gravity = Scalar(0);    ///< [N m] eq. (39)
  };
  Sample sample(const Scalar& cop) const noexcept {
    Sample out;
    if (!valid_ || !is_finite(cop)) return out;
    const Scalar s = position(cop);
    int i = static_cast<int>(value_of(s));
    if (i > Nodes - 2) i = Nodes - 2;
    const Scalar f = s - Scalar(i);
    const Scalar dphi = phi_[i + 1] - phi_[i];
    out.phi = phi_[i] + dphi * f;
    out.phi_slope = dphi / p_step_;
    out.gravity = gravity_[i] + (gravity_[i + 1] - gravity_[i]) * f;
    return out;
  }
  /// Range of P covered [m].
  Scalar cop_min() const noexcept { return p_min_; }
  Scalar cop_max() const noexcept { return p_min_ + p_step_ * Scalar(Nodes - 1); }

 private:
  static Scalar cog_x(const ClosedChain<Scalar>& chain, const Scalar& phi_value) noexcept {
    return chain.cog(chain.inverse(phi_value).theta)(0);  // Eq. (21)
  }
  /// G(phi) = d(m_total g y_G)/dphi at the posture of the inverse map, in closed form
  /// (ClosedChain::gravity_force; a central difference lost up to 3e-3 N m in float).
  Scalar gravity_force(const ClosedChain<Scalar>& chain, const Scalar& phi_value) const noexcept {
    return chain.gravity_force(chain.inverse(phi_value).theta, g_);  // Eq. (39): G = dV/dphi
  }
  Scalar position(const Scalar& cop) const noexcept {
    Scalar s = (cop - p_min_) / p_step_;
    if (s < Scalar(0)) s = Scalar(0);
    if (s > Scalar(Nodes - 1)) s = Scalar(Nodes - 1);
    return s;
  }
  int segment(const Scalar& cop) const noexcept {
    int i = static_cast<int>(value_of(position(cop)));
    return i > Nodes - 2 ? Nodes - 2 : i;
  }
  Scalar lookup(const std::array<Scalar, Nodes>& table, const Scalar& cop) const noexcept {
    if (!valid_ || !is_finite(cop)) return Scalar(0);
    const Scalar s = position(cop);
    const int i = segment(cop);
    const Scalar f = s - Scalar(i);
    return table[i] + (table[i + 1] - table[i]) * f;
  }

  std::array<Scalar, Nodes> phi_{};
  std::array<Scalar, Nodes> gravity_{};
  Scalar p_min_ = Scalar(0);
  Scalar p_step_ = Scalar(1);
  Scalar g_ = Scalar(0);
  bool valid_ = false;
};

}  // namespace poise
