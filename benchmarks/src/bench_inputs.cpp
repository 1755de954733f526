// SPDX-License-Identifier: MIT
#include "bench_inputs.hpp"

#include <poise_sim/stepping_runner.hpp>

#include <cstdio>
#include <cstdlib>

namespace poise_bench {

namespace {

std::vector<Measurement> record(poise_sim::SteppingScenario sc) {
  std::vector<Measurement> trace;
  trace.reserve(static_cast<std::size_t>(sc.duration * 1000.0) + 16);
  sc.on_measurement = [&trace](const Measurement& m) { trace.push_back(m); };
  const poise_sim::SteppingSummary s = poise_sim::run_stepping(sc);
  if (!s.error.empty()) {
    std::fprintf(stderr, "poise-bench: recording a trace failed: %s\n", s.error.c_str());
    std::exit(1);
  }
  if (s.fell) std::fprintf(stderr, "poise-bench: warning: the recorded run fell at %.2f s\n", *s.fall_time_s);
  return trace;
}

}  // namespace

const std::vector<Measurement>& balance_trace() {
  static const std::vector<Measurement> trace = [] {
    poise_sim::SteppingScenario sc;
    sc.duration = 20.0;
    sc.slope = *poise_sim::SlopeSchedule::parse("0:0,3:0,6:0.15,10:0.15,13:-0.15,17:-0.15,20:0");
    sc.seed = 1;
    sc.force_noise = 0.3;
    sc.post_fall_time = 0.0;
    sc.configure = [](poise::LateralSteppingConfig<double>& c) { make_balance(c); };
    return record(sc);
  }();
  return trace;
}

std::vector<Measurement> record_stepping_trace(long long ticks) {
  poise_sim::SteppingScenario sc;
  sc.duration = static_cast<double>(ticks) * 0.001;
  sc.slope = poise_sim::SlopeSchedule::constant(0.1);
  sc.post_fall_time = 0.0;
  std::vector<Measurement> t = record(sc);
  if (static_cast<long long>(t.size()) > ticks) t.resize(static_cast<std::size_t>(ticks));
  return t;
}

const std::vector<Measurement>& stepping_trace() {
  static const std::vector<Measurement> trace = record_stepping_trace(60000);
  return trace;
}

std::vector<TickInput> to_tick_inputs(const std::vector<Measurement>& trace) {
  std::vector<TickInput> out(trace.size());
  for (std::size_t k = 0; k < trace.size(); ++k) {
    for (int i = 0; i < 4; ++i) {
      out[k].theta[i] = trace[k].theta(i);
      out[k].theta_dot[i] = trace[k].theta_dot(i);
      out[k].forces[i] = trace[k].forces(i);
    }
    out[k].dt = trace[k].dt;
  }
  return out;
}

}  // namespace poise_bench
