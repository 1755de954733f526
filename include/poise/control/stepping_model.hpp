// SPDX-License-Identifier: MIT
#pragma once

/// @file stepping_model.hpp
/// The immutable model of the stepping controller: everything derived once from the robot
/// description and the settings, validated once, and only read by the tick (the model /
/// data split of rigid-body libraries such as pinocchio: the model here, the mutable state
/// of a run in LateralSteppingController).
///
/// | part | from | used by |
/// |---|---|---|
/// | settings and their validation | LateralSteppingConfig | every stage |
/// | CoP estimator (stateless) | contact geometry, `sensing.cop` | sense, eqs. (18)-(19) |
/// | ClosedChain | `robot.chain` | phi (25), J (33) |
/// | SingleSupportKinematics | `robot.chain` | the step (swing IK, gravity compensation) |
/// | TorqueAllocator (+ landing protection) | `robot`, `double_support`, `limits` | eq. (38) |
/// | StaticMap | ClosedChain, `robot.gravity` | feedforward of law (26), eq. (39) |
/// | time limits as Durations | `limits.blend_time`, `double_support.landing` | blend, landing fade |

#include <poise/contact/double_support.hpp>
#include <poise/control/landing_protection.hpp>
#include <poise/control/static_map.hpp>
#include <poise/control/stepping_policies.hpp>
#include <poise/control/stepping_settings.hpp>
#include <poise/control/torque_allocator.hpp>
#include <poise/core/duration.hpp>
#include <poise/core/validation.hpp>
#include <poise/estimation/cop_estimator.hpp>
#include <poise/model/closed_chain.hpp>
#include <poise/model/single_support.hpp>

#include <type_traits>

namespace poise {

template <typename Scalar, typename Policies = DefaultSteppingPolicies<Scalar>>
class SteppingModel {
  static_assert(SteppingPoliciesCheck<Policies, Scalar>::value, "poise: invalid stepping policy bundle");
  static_assert(SteppingPolicyMembersCheck<Policies, Scalar>::value, "poise: invalid stepping policy");

 public:
  template <typename S>
  using Foot = typename Policies::template Foot<S>;
  template <typename S>
  using Layout = TwoFeet<S, Policies::template Foot>;
  using Config = LateralSteppingConfig<Scalar, Policies>;
  using Geometry = Layout<Scalar>;
  using Estimator = CopEstimator<Scalar, Layout>;
  using Allocator = TorqueAllocator<Scalar, typename Policies::Inverse, typename Policies::NullSpace>;
  static constexpr int points = Geometry::points;

  /// Build and validate from the settings and a two-foot sensor layout.
  SteppingModel(const Config& config, const Geometry& geometry)
      : config_(config), estimator_(geometry, config.sensing.cop), chain_(config.robot.chain),
        kinematics_(config.robot.chain) {
    validation_ = config_.validate();
    validation_.merge(estimator_.validate());
    typename Allocator::Config ac;
    ac.model = config_.robot.chain;
    ac.torque_limit = config_.limits.torque;
    ac.gravity = config_.robot.gravity;
    ac.min_foot_load = config_.sensing.cop.min_foot_force;  // one "foot unloaded" threshold
    allocator_ = Allocator(ac, config_.double_support.inverse, config_.double_support.split);
    LandingProtection<Scalar> lp;
    lp.settings = config_.double_support.landing;
    lp.half_stance = config_.robot.chain.half_stance;
    lp.half_foot_width = config_.robot.chain.half_foot_width;
    allocator_.set_landing_protection(lp);
    validation_.merge(allocator_.validate());
    blend_time_ = Duration::threshold(config_.limits.blend_time);
    bounce_hold_ = Duration::threshold(config_.single_support.swing.bounce_hold_time);
    landing_active_ = Duration::threshold(config_.double_support.landing.active_time);
    landing_end_ = landing_active_ + Duration::threshold(config_.double_support.landing.fade_time);
    {  // the swing foot is surely in the air until 50 ms before its approach (2 mm up)
      const auto& sw = config_.single_support.swing;
      const Scalar t = sw.mode == SwingMode::task_space
                           ? Scalar(sw.lift.approach_start() - Scalar(0.05))
                           : Scalar(sw.hip_extension.up_time + sw.hip_extension.hold_time +
                                    Scalar(0.5) * sw.hip_extension.down_time);
      air_end_ = Duration::threshold(t);
    }
    if (config_.double_support.feedforward && validation_.ok() && !static_map_.build(chain_, config_.robot.gravity))
      validation_.add("double_support.feedforward", "the static map could not be built for this model");
    feedforward_ = config_.double_support.feedforward && static_map_.valid();
  }
  /// Both soles built from l_f when Foot<Scalar> is constructible from it (EdgePair), else
  /// default-constructed, at +-x_f of the robot.
  explicit SteppingModel(const Config& config = Config()) : SteppingModel(config, default_geometry(config)) {}

  const Config& config() const noexcept { return config_; }
  const ValidationReport& validation() const noexcept { return validation_; }
  bool valid() const noexcept { return validation_.ok(); }
  const Estimator& estimator() const noexcept { return estimator_; }
  const ClosedChain<Scalar>& chain() const noexcept { return chain_; }
  const SingleSupportKinematics<Scalar>& kinematics() const noexcept { return kinematics_; }
  const Allocator& allocator() const noexcept { return allocator_; }
  const StaticMap<Scalar>& static_map() const noexcept { return static_map_; }
  /// The level-ground feedforward is configured and its table was built.
  bool feedforward() const noexcept { return feedforward_; }
  Duration blend_time() const noexcept { return blend_time_; }
  /// Landing protection at full weight until this long after a touchdown...
  Duration landing_active() const noexcept { return landing_active_; }
  /// ...then faded out linearly until this long after it.
  Duration landing_end() const noexcept { return landing_end_; }
  /// Time into single support until which the swing foot is surely in the air (50 ms
  /// before the approach to the ground; joint-space swing: half way through the hip's
  /// return): load-cell offsets of that foot are taken at once until then.
  Duration air_end() const noexcept { return air_end_; }
  /// single_support.swing.bounce_hold_time as a threshold.
  Duration bounce_hold() const noexcept { return bounce_hold_; }

  /// The level-ground terms of law (26) for a CoP reference: phi_d, dphi_d/dP and the
  /// feedforward G(phi_d) of eq. (39); all zero without feedforward.
  typename StaticMap<Scalar>::Sample static_terms(const Scalar& p_ref) const noexcept {
    return feedforward_ ? static_map_.sample(p_ref) : typename StaticMap<Scalar>::Sample();
  }

 private:
  static Geometry default_geometry(const Config& c) {
    return make_geometry(c, std::is_constructible<Foot<Scalar>, Scalar>());
  }
  static Geometry make_geometry(const Config& c, std::true_type) {
    return Geometry(c.robot.chain.half_stance, Foot<Scalar>(c.robot.chain.half_foot_width));
  }
  static Geometry make_geometry(const Config& c, std::false_type) {
    return Geometry(c.robot.chain.half_stance, Foot<Scalar>());
  }

  Config config_;
  ValidationReport validation_;
  Estimator estimator_;
  ClosedChain<Scalar> chain_;
  SingleSupportKinematics<Scalar> kinematics_;
  Allocator allocator_;
  StaticMap<Scalar> static_map_;
  bool feedforward_ = false;
  Duration blend_time_{};
  Duration landing_active_{};
  Duration landing_end_{};
  Duration air_end_{};
  Duration bounce_hold_{};
};

}  // namespace poise
