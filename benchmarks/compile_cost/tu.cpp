// SPDX-License-Identifier: MIT
// Compile-cost probe (scripts/compile_cost.sh, docs/benchmarks.md "Compile cost"): one
// translation unit that includes the header POISE_COMPILE_COST_HEADER (default
// <poise/poise.hpp>; the script also compiles it with <poise/runtime.hpp>) and instantiates
// the stepping controller (construction, one tick), in double and float. With
// POISE_COMPILE_COST_INCLUDE_ONLY defined only the header is parsed (nothing instantiated).
#ifndef POISE_COMPILE_COST_HEADER
#define POISE_COMPILE_COST_HEADER <poise/poise.hpp>
#endif
#include POISE_COMPILE_COST_HEADER

#include <cstdio>

#ifndef POISE_COMPILE_COST_INCLUDE_ONLY
template <typename T>
static T one_tick() {
  poise::LateralSteppingController<T> controller;
  typename poise::LateralSteppingController<T>::Measurement m;
  m.forces.setConstant(T(12));
  return controller.update(m).tau.sum();
}

int main() {
  std::printf("%g %g\n", one_tick<double>(), double(one_tick<float>()));
  return 0;
}
#else
int main() { return 0; }
#endif
