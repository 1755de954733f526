// SPDX-License-Identifier: MIT
// One benchmark per component, for float and double, on inputs taken from the recorded
// closed-loop traces (bench_inputs.hpp): each iteration uses the next sample, so nothing
// can be folded, and every result goes through benchmark::DoNotOptimize.
#include "bench_inputs.hpp"

#include <poise/poise.hpp>

#include <benchmark/benchmark.h>

#include <cstddef>
#include <string>
#include <vector>

namespace {

using poise_bench::cast_trace;

template <typename S>
const std::vector<typename poise::LateralSteppingController<S>::Measurement>& trace_of() {
  static const auto t = cast_trace<S>(poise_bench::stepping_trace());
  return t;
}

template <typename S>
const char* scalar_name() {
  return sizeof(S) == sizeof(float) ? "float" : "double";
}

// --- CoP estimator, for each geometry policy (eqs. 16, 18, 19) ---------------------------

template <typename S, template <typename> class G>
void bm_cop_estimator(benchmark::State& state, const G<S>& geometry) {
  using Estimator = poise::CopEstimator<S, G>;
  constexpr int N = Estimator::points;
  const auto& trace = trace_of<S>();
  Estimator estimator(geometry);
  std::vector<typename Estimator::Forces> forces(trace.size());
  for (std::size_t k = 0; k < trace.size(); ++k)
    for (int i = 0; i < N; ++i) forces[k](i) = trace[k].forces(i % 4) * S(4) / S(N);
  std::size_t k = 0;
  for (auto _ : state) {
    auto est = estimator.update(forces[k]);
    benchmark::DoNotOptimize(est);
    if (++k == forces.size()) k = 0;
  }
}

template <typename S>
void bm_cop_double_support_edges(benchmark::State& state) {
  bm_cop_estimator<S, poise::DoubleSupportEdges>(state, poise::make_double_support_edges(S(0.07), S(0.02)));
}
template <typename S>
void bm_cop_double_support_load_cells(benchmark::State& state) {
  bm_cop_estimator<S, poise::DoubleSupportLoadCells>(state, poise::DoubleSupportLoadCells<S>(S(0.07)));
}
template <typename S>
void bm_cop_edge_pair(benchmark::State& state) {
  bm_cop_estimator<S, poise::EdgePair>(state, poise::EdgePair<S>(S(0.02)));
}

// --- Sensor monitor ---------------------------------------------------------------------

template <typename S>
void bm_sensor_monitor(benchmark::State& state) {
  const auto& trace = trace_of<S>();
  poise::SensorMonitor<S, 4> monitor;
  std::size_t k = 0;
  for (auto _ : state) {
    auto c = monitor.update(trace[k].forces, trace[k].valid_mask, trace[k].dt);
    benchmark::DoNotOptimize(c);
    if (++k == trace.size()) k = 0;
  }
}

// --- Integral-CoP law (26) --------------------------------------------------------------

template <typename S>
void bm_integral_cop_law(benchmark::State& state) {
  const auto& trace = trace_of<S>();
  poise::CopEstimator<S, poise::DoubleSupportEdges> estimator(
      poise::make_double_support_edges(S(0.07), S(0.02)));
  std::vector<typename poise::IntegralCopLaw<S>::Input> in(trace.size());
  for (std::size_t k = 0; k < trace.size(); ++k) {
    in[k].q = poise::ClosedChain<S>::phi(trace[k].theta);
    in[k].qdot = poise::ClosedChain<S>::phi_rate(trace[k].theta_dot);
    in[k].q_d = S(0);
    in[k].error = poise::cop_error(S(0), estimator.update(trace[k].forces).cop);
    in[k].dt = trace[k].dt;
  }
  poise::LateralSteppingConfig<S> cfg;
  poise::IntegralCopLaw<S> law(cfg.double_support.law);
  std::size_t k = 0;
  for (auto _ : state) {
    auto out = law.update(in[k]);
    benchmark::DoNotOptimize(out);
    if (++k == in.size()) k = 0;
  }
}

// --- Generalized-coordinate mapper: phi, phi rate (eqs. 25, 28) and J (eqs. 33-36) --------

template <typename S>
void bm_mapper_phi(benchmark::State& state) {
  const auto& trace = trace_of<S>();
  std::size_t k = 0;
  for (auto _ : state) {
    S phi = poise::ClosedChain<S>::phi(trace[k].theta);
    S rate = poise::ClosedChain<S>::phi_rate(trace[k].theta_dot);
    benchmark::DoNotOptimize(phi);
    benchmark::DoNotOptimize(rate);
    if (++k == trace.size()) k = 0;
  }
}

template <typename S>
void bm_mapper_jacobian(benchmark::State& state) {
  const auto& trace = trace_of<S>();
  poise::ClosedChain<S> chain{poise::ClosedChainParams<S>()};
  std::size_t k = 0;
  for (auto _ : state) {
    auto j = chain.jacobian(trace[k].theta);
    benchmark::DoNotOptimize(j);
    if (++k == trace.size()) k = 0;
  }
}

// --- Jacobian torque allocator (eq. 38) -------------------------------------------------

template <typename S, typename NullSpace>
void bm_allocator(benchmark::State& state, const NullSpace& null_space) {
  const auto& trace = trace_of<S>();
  using Alloc = poise::TorqueAllocator<S, poise::MinimumNormInverse, NullSpace>;
  // tau_phi and the loads as the controller produced them on this trace.
  std::vector<typename Alloc::Input> in(trace.size());
  poise::LateralSteppingController<S> controller;
  for (std::size_t k = 0; k < trace.size(); ++k) {
    const auto cmd = controller.update(trace[k]);
    in[k].theta = trace[k].theta;
    in[k].tau_phi = cmd.tau_phi;
    in[k].foot_load = cmd.foot_load;
  }
  typename Alloc::Config cfg;
  Alloc alloc(cfg, poise::MinimumNormInverse(), null_space);
  std::size_t k = 0;
  for (auto _ : state) {
    auto out = alloc.update(in[k]);
    benchmark::DoNotOptimize(out);
    if (++k == in.size()) k = 0;
  }
}
template <typename S>
void bm_allocator_zero_null_space(benchmark::State& state) {
  bm_allocator<S>(state, poise::ZeroNullSpace());
}
template <typename S>
void bm_allocator_load_aware(benchmark::State& state) {
  bm_allocator<S>(state, poise::default_null_space<S, poise::LoadAwareSplit<S>>());
}

// --- Phase state machine ----------------------------------------------------------------

template <typename S>
void bm_phase_machine(benchmark::State& state) {
  const auto& trace = trace_of<S>();
  poise::CopEstimator<S, poise::DoubleSupportEdges> estimator(
      poise::make_double_support_edges(S(0.07), S(0.02)));
  std::vector<poise::GuardInput<S>> in(trace.size());
  for (std::size_t k = 0; k < trace.size(); ++k) {
    const auto est = estimator.update(trace[k].forces);
    in[k].cop = est.cop;
    in[k].cop_valid = est.loaded;
    in[k].total_load = est.total_force;
    in[k].swing_load = est.foot_force(k / 5000 % 2);
    in[k].phi = poise::ClosedChain<S>::phi(trace[k].theta);
  }
  poise::PhaseMachine<S> machine;
  std::size_t k = 0;
  for (auto _ : state) {
    auto tr = machine.update(in[k], S(0.001));
    benchmark::DoNotOptimize(tr);
    if (++k == in.size()) {
      k = 0;
      machine.reset();
    }
  }
}

template <typename S>
void register_components() {
  const std::string s = scalar_name<S>();
  benchmark::RegisterBenchmark(("CopEstimator_DoubleSupportEdges/" + s).c_str(), bm_cop_double_support_edges<S>);
  benchmark::RegisterBenchmark(("CopEstimator_TwoLoadCells3/" + s).c_str(), bm_cop_double_support_load_cells<S>);
  benchmark::RegisterBenchmark(("CopEstimator_EdgePair/" + s).c_str(), bm_cop_edge_pair<S>);
  benchmark::RegisterBenchmark(("SensorMonitor/" + s).c_str(), bm_sensor_monitor<S>);
  benchmark::RegisterBenchmark(("IntegralCopLaw/" + s).c_str(), bm_integral_cop_law<S>);
  benchmark::RegisterBenchmark(("Mapper_Phi/" + s).c_str(), bm_mapper_phi<S>);
  benchmark::RegisterBenchmark(("Mapper_Jacobian/" + s).c_str(), bm_mapper_jacobian<S>);
  benchmark::RegisterBenchmark(("Allocator_MinimumNorm/" + s).c_str(), bm_allocator_zero_null_space<S>);
  benchmark::RegisterBenchmark(("Allocator_LoadAwareSplit/" + s).c_str(), bm_allocator_load_aware<S>);
  benchmark::RegisterBenchmark(("PhaseMachine/" + s).c_str(), bm_phase_machine<S>);
}

}  // namespace

namespace poise_bench {
void register_component_benchmarks() {
  register_components<double>();
  register_components<float>();
}
}  // namespace poise_bench
