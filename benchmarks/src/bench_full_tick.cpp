// SPDX-License-Identifier: MIT
// The library's full controller update, LateralSteppingController<S>::update:
// - FullTick/<S>: the balance configuration (bench_inputs.hpp) on the recorded balance trace:
//   the tick the baselines (bench_baselines.cpp) implement too;
// - FullTick_RealRobot/double: the same with the library's default estimators on (the
//   load-cell offset estimation and the 20 Hz force low-pass, which the baselines lack);
// - FullTick_Stepping/<S>: the default (stepping) configuration on the recorded stepping
//   trace, every phase and switch included;
// - FullTick_Stepping_SensingModel/<S>: the same with the model-based contact sensing
//   (sensing.model) in place of the rule-based offsets.
// Each iteration is one update on the next sample; at the end of a trace the controller is
// reset, so the replay reproduces the closed-loop run.
#include "bench_inputs.hpp"

#include <poise/poise.hpp>

#include <benchmark/benchmark.h>

#include <cstddef>
#include <string>

namespace {

template <typename S>
void bm_full_tick(benchmark::State& state, bool stepping, bool real_robot = false, bool sensing_model = false) {
  const auto trace = poise_bench::cast_trace<S>(stepping ? poise_bench::stepping_trace()
                                                         : poise_bench::balance_trace());
  // Stepping: the defaults; balance: poise_bench::balance_config, with the library's default
  // estimators for FullTick_RealRobot (docs/robustness.md).
  poise::LateralSteppingConfig<S> config =
      stepping ? poise::LateralSteppingConfig<S>() : poise_bench::balance_config<S>(real_robot);
  if (sensing_model) {
    config.sensing.model.enabled = true;
    config.sensing.offsets.enabled = false;
  }
  poise::LateralSteppingController<S> controller(config);
  if (!controller.valid()) {
    state.SkipWithError("invalid configuration");
    return;
  }
  std::size_t k = 0;
  typename poise::LateralSteppingController<S>::Command cmd;  // caller-owned, as in a 1 kHz loop
  for (auto _ : state) {
    controller.update(trace[k], cmd);
    benchmark::DoNotOptimize(cmd);
    if (++k == trace.size()) {
      k = 0;
      controller.reset();
    }
  }
  state.counters["trace_ticks"] = static_cast<double>(trace.size());
}

template <typename S>
void bm_balance(benchmark::State& state) {
  bm_full_tick<S>(state, false);
}
template <typename S>
void bm_balance_real_robot(benchmark::State& state) {
  bm_full_tick<S>(state, false, true);
}
template <typename S>
void bm_stepping(benchmark::State& state) {
  bm_full_tick<S>(state, true);
}
template <typename S>
void bm_stepping_model(benchmark::State& state) {
  bm_full_tick<S>(state, true, false, true);
}

}  // namespace

namespace poise_bench {
void register_full_tick_benchmarks() {
  benchmark::RegisterBenchmark("FullTick/double", bm_balance<double>);
  benchmark::RegisterBenchmark("FullTick/float", bm_balance<float>);
  benchmark::RegisterBenchmark("FullTick_RealRobot/double", bm_balance_real_robot<double>);
  benchmark::RegisterBenchmark("FullTick_Stepping/double", bm_stepping<double>);
  benchmark::RegisterBenchmark("FullTick_Stepping/float", bm_stepping<float>);
  benchmark::RegisterBenchmark("FullTick_Stepping_SensingModel/double", bm_stepping_model<double>);
  benchmark::RegisterBenchmark("FullTick_Stepping_SensingModel/float", bm_stepping_model<float>);
}
}  // namespace poise_bench
