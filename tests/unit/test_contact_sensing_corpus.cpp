// SPDX-License-Identifier: MIT
// ContactSensing replayed over the recorded corpus (tests/data/contact_sensing, written by
// scripts/make_sensing_corpus.py): the readings of Box2D and MuJoCo runs with a +-3 N offset,
// among them the traced falls of the rule-based offset estimation and the MuJoCo cases
// (docs/robustness.md). Each case must end with every offset within 0.3 N of the injected
// one (0.5 N at 2 N of noise) and the normal load within 1 %, two single supports of each
// foot after the onset; over the corpus's noisy cases the true CoP lies within 2 sigma of the
// estimate on 90-99 % of the double-support ticks after the onsets (over the noise-free ones
// on at least 90 %). And on one case the filter, made
// recursive least squares, equals the batch solution of the same equations.
#include <doctest/doctest.h>
#include <poise/contact/double_support.hpp>
#include <poise/contact/edge_pair.hpp>
#include <poise/control/phase_machine.hpp>
#include <poise/control/stepping_model.hpp>
#include <poise/estimation/contact_sensing.hpp>

#include "contact_sensing_support.hpp"

#include <algorithm>
#include <filesystem>
#include <string>
#include <vector>

namespace {

template <typename S>
using Layout = poise::TwoFeet<S, poise::EdgePair>;

std::vector<std::string> corpus_files() {
  std::vector<std::string> out;
  const std::filesystem::path dir = std::filesystem::path(POISE_TEST_DATA_DIR) / "contact_sensing";
  if (!std::filesystem::exists(dir)) return out;
  for (const auto& e : std::filesystem::directory_iterator(dir))
    if (e.path().extension() == ".txt") out.push_back(e.path().string());
  std::sort(out.begin(), out.end());
  return out;
}

/// The contact state the controller gives the estimator: the swing foot's cells from
/// air_settle into single support until the model's air_end (SteppingModel of the reference
/// robot, the corpus's).
struct ContactState {
  double air_settle = 0.25, air_end = 0;
  int phase = -1;
  long long since = 0;
  std::uint32_t air(int ph, long long t_ms, bool& single) {
    if (ph != phase) {
      phase = ph;
      since = t_ms;
    }
    const double pt = 1e-3 * double(t_ms - since);
    single = poise::is_single_support(poise::Phase(ph));
    if (!single || pt < air_settle || !(pt < air_end)) return 0u;
    return poise::Phase(ph) == poise::Phase::single_right ? 0xCu : 0x3u;  // the other foot's cells
  }
};

double reference_air_end() {
  const poise::LateralSteppingConfig<double> cfg;
  const poise::SteppingModel<double, poise::DefaultSteppingPolicies<double>> model(cfg);
  return model.air_end().seconds<double>();
}

}  // namespace

TEST_CASE("contact sensing corpus: every case's offsets and load, the CoP's calibration") {
  const auto files = corpus_files();
  REQUIRE(files.size() >= 20);
  const Layout<double> geo(0.07, poise::EdgePair<double>(0.02));
  const double air_end = reference_air_end();
  long long ds = 0, covered = 0, ds_clean = 0, covered_clean = 0;
  int checked = 0;
  for (const auto& path : files) {
    poise_test::CorpusCase c;
    REQUIRE(poise_test::read_corpus_case(path, c));
    CAPTURE(path);
    poise::ContactSensingConfig<double> cfg;
    cfg.enabled = true;
    poise::ContactSensing<double, Layout> est(geo, cfg);
    poise::ContactSensing<double, Layout>::Input in;
    poise::ContactSensing<double, Layout>::Estimate out;
    ContactState contact;
    contact.air_end = air_end;
    for (std::size_t k = 0; k < c.t_ms.size(); ++k) {
      in.forces = c.forces[k];
      bool single = false;
      in.air_mask = contact.air(c.phase[k], c.t_ms[k], single);
      in.single_support = single;
      est.update(in, 0.001, out);
      const double t = 1e-3 * double(c.t_ms[k]);
      if (t >= c.onset && poise::is_double_support(poise::Phase(c.phase[k])) && out.loaded) {
        const bool in = std::abs(c.true_cop[k] - out.cop) <= 2.0 * out.cop_std;
        if (c.noise > 0) {
          ++ds;
          covered += in ? 1 : 0;
        } else {
          ++ds_clean;
          covered_clean += in ? 1 : 0;
        }
      }
    }
    // Two single supports of each foot after the onset (the window may end at a fall).
    if (1e-3 * double(c.t_ms.back()) < c.onset + 9.5) continue;
    ++checked;
    const double tol = c.noise > 1.5 ? 0.5 : 0.3;
    for (int i = 0; i < 4; ++i) {
      CAPTURE(i);
      CHECK(std::abs(out.offsets(i) - (i == c.cell ? c.size : 0.0)) < tol);
    }
    CHECK(std::abs(out.load - c.load) / c.load < 0.01);
  }
  CHECK(checked >= 20);
  // The noisy cases: calibrated both ways. The noise-free ones: the errors are far below the
  // standard deviation the drift model keeps between swings (docs/robustness.md), so only
  // the lower bound.
  const double coverage = double(covered) / double(ds);
  const double coverage_clean = double(covered_clean) / double(ds_clean);
  CAPTURE(coverage);
  CAPTURE(coverage_clean);
  CHECK(coverage > 0.90);
  CHECK(coverage < 0.99);
  CHECK(coverage_clean > 0.90);
}

TEST_CASE("contact sensing corpus: the filter without process noise equals the batch solution") {
  // On a recorded case (1 N of noise, the offset there from its onset on), after the onset:
  // the filter made recursive least squares (contact_sensing_support.hpp) against the
  // weighted least-squares solution of the same block equations.
  const auto files = corpus_files();
  REQUIRE(!files.empty());
  poise_test::CorpusCase c;
  const auto it = std::find_if(files.begin(), files.end(),
                               [](const std::string& p) { return p.find("noise1_lo_m3_30") != std::string::npos; });
  REQUIRE(it != files.end());
  REQUIRE(poise_test::read_corpus_case(*it, c));
  const Layout<double> geo(0.07, poise::EdgePair<double>(0.02));
  ContactState contact;
  contact.air_end = reference_air_end();
  std::vector<poise_test::SensingTick<4>> ticks;
  bool started = false;
  for (std::size_t k = 0; k < c.t_ms.size(); ++k) {
    bool single = false;
    const std::uint32_t air = contact.air(c.phase[k], c.t_ms[k], single);
    const double t = 1e-3 * double(c.t_ms[k]);
    if (!started && (t < c.onset + 0.1 || single)) continue;  // start after the onset, in double support
    started = true;
    poise_test::SensingTick<4> tk;
    tk.forces = c.forces[k];
    tk.air = air;
    tk.single = single;
    ticks.push_back(tk);
  }
  REQUIRE(ticks.size() > 5000);
  const auto cmp = poise_test::compare_with_batch<Layout>(geo, poise_test::least_squares_config<double>(c.noise), c.noise, ticks);
  CHECK(cmp.state_error < 1e-6);
  CHECK(cmp.covariance_error < 1e-6);
  // The batch solution itself: the injected offset within 0.3 N (the dynamic force sum is
  // not in this model's R, so not tighter).
  CHECK(std::abs(cmp.batch(c.cell) - c.size) < 0.3);
}
