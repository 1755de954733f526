// SPDX-License-Identifier: MIT
// Compile-cost probe (scripts/compile_cost.sh, docs/benchmarks.md "Compile cost"): one
// translation unit that includes <poise/runtime.hpp> and instantiates the stepping controller
// (construction, one tick), in double and float. tu_poise.cpp and tu_runtime.cpp differ only
// in the header they include. With POISE_COMPILE_COST_INCLUDE_ONLY defined only the header is
// parsed (nothing is instantiated).
#include <poise/runtime.hpp>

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
