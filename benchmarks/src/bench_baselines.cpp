// SPDX-License-Identifier: MIT
// The two baselines of the full controller tick (benchmarks/baselines), on the same inputs as
// the library's FullTick/double: the recorded balance trace (bench_inputs.hpp), one tick per
// iteration, cycling through the trace and resetting the baseline when it wraps.
//   FullTick_HandWritten/double  plain doubles and arrays, no Eigen: the practical limit
//   FullTick_Naive/double        dynamic Eigen, allocating, SVD pseudo-inverses
// Both give the library's torques on this trace (tests/baselines, CTest baselines_equivalence).

#include "baselines/hand_written_tick.hpp"
#include "baselines/naive_tick.hpp"
#include "bench_inputs.hpp"

#include <benchmark/benchmark.h>

#include <cstddef>
#include <vector>

namespace {

const std::vector<poise_bench::TickInput>& balance_inputs() {
  static const std::vector<poise_bench::TickInput> inputs = poise_bench::to_tick_inputs(poise_bench::balance_trace());
  return inputs;
}

template <typename Tick>
void full_tick_baseline(benchmark::State& state) {
  const std::vector<poise_bench::TickInput>& inputs = balance_inputs();
  if (inputs.empty()) {
    state.SkipWithError("empty balance trace");
    return;
  }
  Tick tick(poise_bench::make_hand_written_params(poise_bench::balance_config()));
  std::size_t k = 0;
  double tau[4] = {0.0, 0.0, 0.0, 0.0};
  for (auto _ : state) {
    if (k == inputs.size()) {
      k = 0;
      tick.reset();
    }
    tick.update(inputs[k++], tau);
    benchmark::DoNotOptimize(tau);
    benchmark::ClobberMemory();
  }
  state.SetItemsProcessed(state.iterations());
}

benchmark::internal::Benchmark* const hand_written_registration =
    benchmark::RegisterBenchmark("FullTick_HandWritten/double", full_tick_baseline<poise_bench::HandWrittenTick>);
benchmark::internal::Benchmark* const naive_registration =
    benchmark::RegisterBenchmark("FullTick_Naive/double", full_tick_baseline<poise_bench::NaiveTick>);

}  // namespace
