// SPDX-License-Identifier: MIT
#pragma once

/// @file scripted_plant.hpp
/// A scripted stand-in for a robot, used by the phase-timeline example and by tests: an
/// "ideal" plant whose measured CoP follows the controller's own CoP reference in double
/// support, whose posture is the closed-chain posture of the static sway angle of that CoP,
/// and whose swing foot touches down `swing_time` seconds after lift-off. It exercises every
/// phase switch deterministically without a physics engine. Not a dynamic model: closed-loop
/// behaviour is shown by the Box2D example.

#include <poise/poise.hpp>

#include <cmath>

namespace poise_examples {

template <typename Scalar>
class ScriptedPlant {
 public:
  using Controller = poise::LateralSteppingController<Scalar>;
  using Measurement = typename Controller::Measurement;
  using Command = typename Controller::Command;

  explicit ScriptedPlant(const poise::LateralSteppingConfig<Scalar>& config,
                         double swing_time = 1.2, double total_weight = 49.05)
      : chain_(config.robot.chain), x_f_(double(config.robot.chain.half_stance)), swing_time_(swing_time),
        weight_(total_weight) {}

  /// The measurement for this tick, given the previous command.
  Measurement measure(const Command& previous, double dt = 0.001) {
    Measurement m;
    m.dt = Scalar(dt);
    const poise::Phase ph = previous.phase;
    double cop = double(previous.cop_ref);
    if (poise::is_single_support(ph)) {
      if (ph != last_phase_) ss_time_ = 0.0;
      ss_time_ += dt;
    }
    last_phase_ = ph;
    // Posture: the static sway angle of the CoP (CoG above it), theta from the inverse map.
    const double phi = std::asin(std::fmax(-0.9, std::fmin(0.9, cop / 0.15)));
    const auto post = chain_.inverse(Scalar(phi));
    m.theta = post.theta;
    m.theta_dot.setZero();
    const double w = weight_;
    double fr = 0, fl = 0;  // foot loads [N]
    if (poise::is_single_support(ph)) {
      const bool left = ph == poise::Phase::single_left;
      const double swing = ss_time_ > swing_time_ ? 5.0 : 0.0;  // touchdown after swing_time
      (left ? fl : fr) = w - swing;
      (left ? fr : fl) = swing;
    } else {
      // Loads such that the total CoP is `cop` with both foot CoPs at their ankles.
      const double s = std::fmax(0.0, std::fmin(1.0, (cop + x_f_) / (2.0 * x_f_)));
      fl = w * s;
      fr = w - fl;
    }
    // Corner forces RO, RI, LI, LO with each foot's CoP at its ankle.
    m.forces << Scalar(fr / 2), Scalar(fr / 2), Scalar(fl / 2), Scalar(fl / 2);
    return m;
  }

 private:
  poise::ClosedChain<Scalar> chain_;
  double x_f_, swing_time_, weight_;
  double ss_time_ = 0.0;
  poise::Phase last_phase_ = poise::Phase::balance;
};

}  // namespace poise_examples
