// SPDX-License-Identifier: MIT
#pragma once

/// @file cop_estimator.hpp
/// Center of pressure (= ZMP) from N vertical contact forces: eqs. (16), (18), (19).
///
/// Formula. With accepted forces F_i >= 0 at coordinates x_i (contact geometry policy):
///   F_all = sum_i F_i                                  (eq. 19)
///   P_CoP = sum_i F_i x_i / F_all                       (eqs. 16, 18)
/// and for each foot f, over its own points, F_f = sum F_i and
///   P_f = sum F_i x_i / F_f (same frame),  p_f = P_f - ankle_f (relative to its ankle).
///
/// Frames. Coordinates are those of the geometry (docs/conventions.md): in double support,
/// origin at the ankles' midpoint, +x toward the left foot.
///
/// Assumptions. Only vertical force components are used (the soles are flat on level ground
/// in the ground frame; on a slope the ground frame is tilted with the slope, eqs. 50-51);
/// the points lie on one line through the ankles.
///
/// Rejection rules (each reported in `CopEstimate::status`):
/// - a point whose bit in `valid_mask` is clear is excluded (Status::point_excluded);
/// - a non-finite reading excludes that point (Status::non_finite_input | point_excluded);
/// - a reading in [-negative_tolerance, 0) is clipped to 0 (Status::negative_force);
///   below -negative_tolerance it is a sensor fault and the point is excluded;
/// - a reading above max_force is out of range and the point is excluded;
/// - total accepted force below min_force: Status::unloaded, `loaded == false`, and the CoP
///   is *not* computed from noise: `cop` is the midpoint of the ankles (mean ankle
///   coordinate). Likewise a foot below min_foot_force reports Status::foot_unloaded and its
///   own CoP is its ankle (p_f = 0).
/// All outputs are finite for any input.

#include <poise/contact/concepts.hpp>
#include <poise/core/scalar.hpp>
#include <poise/core/status.hpp>
#include <poise/core/validation.hpp>

#include <Eigen/Core>

#include <array>
#include <cstdint>
#include <limits>

namespace poise {

/// Configuration of a CopEstimator.
template <typename Scalar>
struct CopEstimatorConfig {
  /// [N] total force below which the CoP is not computed. Relative: 3.95 % of the weight
  /// (make_stepping_config)
  Scalar min_force = Scalar(2.0);
  /// [N] per-foot force below which that foot is unloaded. Relative: 0.99 % of the weight
  Scalar min_foot_force = Scalar(0.5);
  Scalar negative_tolerance = Scalar(0.5);  ///< [N] readings in [-tol, 0) are clipped to 0. The cells' (robot-independent)
  Scalar max_force = Scalar(1.0e4);      ///< [N] readings above are out of range (excluded). The cells

  /// Reports every invalid field.
  ValidationReport validate() const noexcept {
    ValidationReport r;
    r.require(is_finite(min_force) && min_force > Scalar(0), "cop.min_force",
              "must be finite and > 0");
    r.require(is_finite(min_foot_force) && min_foot_force > Scalar(0), "cop.min_foot_force",
              "must be finite and > 0");
    r.require(is_finite(negative_tolerance) && !(negative_tolerance < Scalar(0)),
              "cop.negative_tolerance", "must be finite and >= 0");
    // Bounded so that no sum of accepted readings can overflow, even in float.
    r.require(is_finite(max_force) && max_force > min_force && !(Scalar(1e9) < max_force),
              "cop.max_force", "must be finite, > min_force and <= 1e9");
    return r;
  }
};

/// Output of CopEstimator::update. Every field is finite whatever the input.
template <typename Scalar, int Points, int Feet>
struct CopEstimate {
  Scalar cop = Scalar(0);          ///< [m] total CoP P_CoP (eq. 18); ankle midpoint if unloaded
  Scalar total_force = Scalar(0);  ///< [N] F_all over accepted points (eq. 19)
  bool loaded = false;             ///< total_force >= min_force
  Eigen::Matrix<Scalar, Feet, 1> foot_force = Eigen::Matrix<Scalar, Feet, 1>::Zero();  ///< [N]
  Eigen::Matrix<Scalar, Feet, 1> foot_cop = Eigen::Matrix<Scalar, Feet, 1>::Zero();  ///< [m] each foot's CoP, same frame as `cop`
  Eigen::Matrix<Scalar, Feet, 1> foot_cop_local = Eigen::Matrix<Scalar, Feet, 1>::Zero();  ///< [m] foot CoP minus its ankle coordinate
  std::array<bool, Feet> foot_loaded{};  ///< foot_force >= min_foot_force
  Eigen::Matrix<Scalar, Points, 1> accepted = Eigen::Matrix<Scalar, Points, 1>::Zero();  ///< [N] forces used (clipped, 0 where excluded)
  std::uint32_t excluded_mask = 0;  ///< bit i set: point i excluded (mask, non-finite, fault)
  Status status = Status::unloaded;
};

/// CoP estimator over a contact geometry policy (see contact/concepts.hpp).
/// Stateless apart from its configuration and geometry; `update` is noexcept and does not
/// allocate.
template <typename Scalar, template <typename> class Geometry>
class CopEstimator {
 public:
  using GeometryType = Geometry<Scalar>;
  static_assert(ContactGeometryCheck<GeometryType>::value, "");
  static_assert(std::is_same<typename GeometryType::Scalar, Scalar>::value,
                "poise contact geometry: Geometry<S>::Scalar must be S");
  static_assert(check_geometry_counts<GeometryType>(),
                "poise contact geometry: foot_of(i) must be in [0, feet) and non-decreasing");
  static constexpr int points = GeometryType::points;
  static constexpr int feet = GeometryType::feet;
  using Forces = Eigen::Matrix<Scalar, points, 1>;
  using Estimate = CopEstimate<Scalar, points, feet>;
  using Config = CopEstimatorConfig<Scalar>;
  /// Mask with every point usable.
  static constexpr std::uint32_t all_points =
      points == 32 ? 0xFFFFFFFFu : ((std::uint32_t{1} << points) - 1u);

  explicit CopEstimator(const GeometryType& geometry = GeometryType(),
                        const Config& config = Config())
      : geometry_(geometry), config_(config) {}

  const GeometryType& geometry() const noexcept { return geometry_; }
  const Config& config() const noexcept { return config_; }
  void set_config(const Config& c) noexcept { config_ = c; }

  /// Geometry and configuration check (positions finite, configuration valid).
  ValidationReport validate() const noexcept {
    ValidationReport r = config_.validate();
    r.require(all_finite(geometry_.position), "geometry.position", "must be finite");
    r.require(all_finite(geometry_.ankle), "geometry.ankle", "must be finite");
    return r;
  }

  /// Estimate the CoP from the vertical forces [N] of every point.
  /// @param forces   vertical force on each point, geometry order [N]
  /// @param valid_mask bit i clear: point i is not used (dead sensor)
  Estimate update(const Forces& forces, std::uint32_t valid_mask = all_points) const noexcept {
    Estimate out;
    update(forces, out, valid_mask);
    return out;
  }

  /// In-place variant (no copy of the estimate).
  Status update(const Forces& forces, Estimate& out,
                std::uint32_t valid_mask = all_points) const noexcept {
    Status st = Status::ok;
    out.excluded_mask = 0;
    Eigen::Matrix<Scalar, feet, 1> moment = Eigen::Matrix<Scalar, feet, 1>::Zero();
    out.foot_force.setZero();
    for (int i = 0; i < points; ++i) {
      const Scalar f = forces(i);
      bool use = ((valid_mask >> i) & 1u) != 0u;
      Scalar a = Scalar(0);
      if (!use) {
        st |= Status::point_excluded;
      } else if (!is_finite(f)) {
        st |= Status::non_finite_input | Status::point_excluded;
        use = false;
      } else if (f < Scalar(-config_.negative_tolerance) || config_.max_force < f) {
        st |= Status::point_excluded | (f < Scalar(0) ? Status::negative_force : Status::ok);
        use = false;
      } else if (f < Scalar(0)) {
        st |= Status::negative_force;  // clipped to zero: a contact cannot pull
      } else {
        a = f;
      }
      if (!use) out.excluded_mask |= (std::uint32_t{1} << i);
      out.accepted(i) = a;
      const int k = GeometryType::foot_of(i);
      out.foot_force(k) += a;
      moment(k) += a * geometry_.position(i);  // Eqs. (16), (18): sum F_i x_i
    }
    Scalar total = Scalar(0);
    Scalar total_moment = Scalar(0);
    for (int k = 0; k < feet; ++k) {
      total += out.foot_force(k);
      total_moment += moment(k);
      out.foot_loaded[k] = !(out.foot_force(k) < config_.min_foot_force);
      if (out.foot_loaded[k]) {
        out.foot_cop(k) = moment(k) / out.foot_force(k);  // Eq. (16): CoP of one foot
      } else {
        out.foot_cop(k) = geometry_.ankle(k);
        st |= Status::foot_unloaded;
      }
      out.foot_cop_local(k) = out.foot_cop(k) - geometry_.ankle(k);
    }
    out.total_force = total;  // Eq. (19): F_all
    out.loaded = !(total < config_.min_force);
    if (out.loaded) {
      out.cop = total_moment / total;  // Eq. (18): CoP of all contact points
    } else {
      out.cop = geometry_.ankle.mean();
      st |= Status::unloaded;
    }
    // Guard against a corrupt geometry (NaN positions) or an overflowing sum (max_force
    // Inf or NaN), both rejected by validate().
    if (!is_finite(out.cop) || !all_finite(out.foot_cop) || !is_finite(out.total_force)) {
      out.cop = Scalar(0);
      out.total_force = Scalar(0);
      out.foot_force.setZero();
      out.foot_cop.setZero();
      out.foot_cop_local.setZero();
      out.accepted.setZero();
      for (int k = 0; k < feet; ++k) out.foot_loaded[k] = false;
      out.loaded = false;
      st |= Status::invalid_config | Status::unloaded;
    }
    out.status = st;
    return st;
  }

 private:
  GeometryType geometry_;
  Config config_;
};

}  // namespace poise
