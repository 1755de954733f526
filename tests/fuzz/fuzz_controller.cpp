// SPDX-License-Identifier: MIT
// libFuzzer harness of the robustness invariant: arbitrary bytes -> a configuration (defaults
// with perturbed fields, sometimes invalid) and a sequence of measurements (plausible postures
// and loads mixed with NaN, Inf, denormals, huge and negative values, stuck readings, bad dt),
// driving LateralSteppingController<double> / <float> or its components directly
// (fuzz_core.hpp). Any violated invariant prints what failed and traps.
#include "fuzz_core.hpp"

#include <cstddef>
#include <cstdint>
#include <cstdio>

namespace {

struct TrapSink {
  void fail(const char* what, int line) const {
    std::fprintf(stderr, "poise invariant violated (fuzz_core.hpp:%d): %s\n", line, what);
    std::fflush(stderr);
    __builtin_trap();
  }
};

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static poise_fuzz::PrototypeCache<double> cache_d;
  static poise_fuzz::PrototypeCache<float> cache_f;
  TrapSink sink;
  poise_fuzz::run_any(data, size, sink, &cache_d, &cache_f);
  return 0;
}
