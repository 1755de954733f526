// SPDX-License-Identifier: MIT
// What the LoadCellOffsets tests share (test_load_cell_offsets*.cpp).
#pragma once

#include <poise/poise.hpp>

namespace poise_test {

template <typename T>
using Offsets = poise::LoadCellOffsets<T, 4>;
template <typename T>
using F = Eigen::Matrix<T, 4, 1>;

inline poise::Duration ms(int n) { return poise::Duration::from_seconds(0.001 * n); }

/// The estimator with its online estimation on (the default; set here so that the tests do
/// not depend on it).
template <typename T>
Offsets<T> enabled() {
  Offsets<T> o;
  poise::LoadCellOffsetConfig<T> c;
  c.enabled = true;
  o.set_config(c);
  return o;
}

/// enabled(), then `ticks` ticks of `raw` in double support with the weight `w` (the noise
/// estimate and the step history settled; `air_end` as the case passes it later).
template <typename T>
Offsets<T> settled(const Eigen::Matrix<T, 4, 1>& raw, const T& w, poise::Duration air_end, int ticks = 200) {
  Offsets<T> o = enabled<T>();
  for (int k = 0; k < ticks; ++k) o.update(raw, 0u, ms(0), air_end, T(0.001), w, true);
  return o;
}

}  // namespace poise_test
