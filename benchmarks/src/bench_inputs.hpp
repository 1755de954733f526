// SPDX-License-Identifier: MIT
#pragma once

/// @file bench_inputs.hpp
/// The inputs every benchmark and both baselines share: closed-loop traces recorded from the
/// Box2D example (examples/box2d) once per process, so the values vary from call to call the
/// way they do on the robot and the compiler cannot fold them.
///
/// - balance trace: the controller configured by make_balance() (no stepping)
///   standing on a slope that changes 0 -> 0.15 -> -0.15 -> 0 rad, with 0.3 N load-cell noise
///   (seed 1), 20 s = 20000 ticks. FullTick and the baselines replay it.
/// - stepping trace: the default controller stepping on 0.1 rad, 60 s = 60000 ticks with every
///   phase and switch (FullTick_Stepping, the worst-case mode).
/// Replayed in order from a reset controller, a trace reproduces the closed-loop run exactly.

#include <poise/control/lateral_stepping_controller.hpp>

#include <cstddef>
#include <vector>

namespace poise_bench {

using Measurement = poise::LateralSteppingController<double>::Measurement;

/// Plain-array view of one measurement (the hand-written baseline's input type).
struct TickInput {
  double theta[4];      ///< [rad] RA, RH, LH, LA
  double theta_dot[4];  ///< [rad/s]
  double forces[4];     ///< [N] RO, RI, LI, LO
  double dt;            ///< [s]
};

/// Makes `c` the balance configuration of FullTick and the baselines: phase.steps = 0 (the
/// robot balances in double support; every other part of the tick runs as in stepping), the
/// joint safe hold, and neither the load-cell offset estimation nor the force low-pass (the
/// baselines implement neither). `default_estimators = true` leaves those two as the
/// library's defaults have them (FullTick_RealRobot).
template <typename Scalar>
void make_balance(poise::LateralSteppingConfig<Scalar>& c, bool default_estimators = false) {
  c.phases.steps = 0;
  if (!default_estimators) {
    c.sensing.offsets.enabled = false;
    c.sensing.force_filter_hz = Scalar(0);
  }
  c.limits.safe_hold = poise::SafeHold::joint;  // the baselines' safe state is the joint hold
}

/// The defaults made a balance configuration (make_balance), in any scalar type: the one
/// definition FullTick/<S>, FullTick_RealRobot (default_estimators), the baselines, the
/// callgrind count and the recorded balance trace share.
template <typename Scalar = double>
poise::LateralSteppingConfig<Scalar> balance_config(bool default_estimators = false) {
  poise::LateralSteppingConfig<Scalar> c;
  make_balance(c, default_estimators);
  return c;
}

/// Recorded traces (built on first use; a few seconds of simulation).
const std::vector<Measurement>& balance_trace();
const std::vector<Measurement>& stepping_trace();
/// A stepping trace of `ticks` ticks (0.1 rad slope; the worst-case mode records 10^6).
std::vector<Measurement> record_stepping_trace(long long ticks);

std::vector<TickInput> to_tick_inputs(const std::vector<Measurement>& trace);

/// The same trace in another scalar type (float benchmarks).
template <typename Scalar>
std::vector<typename poise::LateralSteppingController<Scalar>::Measurement> cast_trace(
    const std::vector<Measurement>& trace) {
  std::vector<typename poise::LateralSteppingController<Scalar>::Measurement> out(trace.size());
  for (std::size_t k = 0; k < trace.size(); ++k) {
    out[k].theta = trace[k].theta.template cast<Scalar>();
    out[k].theta_dot = trace[k].theta_dot.template cast<Scalar>();
    out[k].forces = trace[k].forces.template cast<Scalar>();
    out[k].valid_mask = trace[k].valid_mask;
    out[k].dt = static_cast<Scalar>(trace[k].dt);
    out[k].stale = trace[k].stale;
  }
  return out;
}

}  // namespace poise_bench
