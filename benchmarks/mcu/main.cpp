// SPDX-License-Identifier: MIT
// poise_mcu_tick: the full lateral stepping controller in float, built for a Cortex-M4F
// (benchmarks/mcu/cortex_m4f.cmake). It constructs poise::LateralSteppingController<float>
// with the defaults and runs its tick on a synthetic double-support sequence: the robot
// sways slowly (a small LCG-driven random walk of the sway angle phi), the closed-chain
// posture follows phi exactly, and the four sole-edge forces carry the robot's weight with
// a CoP that drifts and some load-cell noise. Every result goes to a volatile sink so that
// nothing is optimised away.
//
// The tick lives in the noinline function poise_tick() so scripts/mcu_size.sh can measure
// it with arm-none-eabi-nm. The program is meant to be linked and measured; it also runs on
// the host (build it without the toolchain file) and under QEMU (POISE_MCU_QEMU: semihosting),
// where it prints a summary (POISE_MCU_STDOUT), and returns 0 when every command was finite
// and the controller never entered the safe state.

#include <poise/control/lateral_stepping_controller.hpp>

#include <cstdint>
#if defined(POISE_MCU_STDOUT)  // the host build and the semihosting build have a stdout
#include <cstdio>
#endif

namespace {

using Controller = poise::LateralSteppingController<float>;
using Measurement = Controller::Measurement;
using Command = Controller::Command;

/// Numerical Recipes' 32-bit linear congruential generator.
class Lcg {
 public:
  explicit Lcg(std::uint32_t seed) noexcept : state_(seed) {}
  std::uint32_t next() noexcept {
    state_ = state_ * 1664525u + 1013904223u;
    return state_;
  }
  /// Uniform in [-1, 1) from the 24 high bits.
  float symmetric() noexcept {
    const auto bits = static_cast<std::int32_t>(next() >> 8) - (std::int32_t{1} << 23);
    return static_cast<float>(bits) * (1.0f / 8388608.0f);
  }

 private:
  std::uint32_t state_;
};

/// The synthetic robot: sway random walk, exact closed-chain posture, edge forces.
class SyntheticStance {
 public:
  explicit SyntheticStance(std::uint32_t seed) noexcept : rng_(seed) {}

  Measurement next(float dt) noexcept {
    constexpr float half_pi = 1.57079632679489661923f;
    constexpr float phi_limit = 0.05f;    // [rad]
    constexpr float x_f = 0.07f;          // [m] half stance (the defaults)
    constexpr float l_f = 0.02f;          // [m] ankle to each sole edge
    constexpr float weight = 49.05f;      // [N] (2.5 + 2 * 1.25) kg * 9.81 m/s^2
    Measurement m;
    // Sway: a bounded random walk of the rate, integrated.
    phi_rate_ += 0.02f * rng_.symmetric() - 0.002f * phi_;
    if (phi_ > phi_limit && phi_rate_ > 0.0f) phi_rate_ = -phi_rate_;
    if (phi_ < -phi_limit && phi_rate_ < 0.0f) phi_rate_ = -phi_rate_;
    phi_ += phi_rate_ * dt;
    // With x_f = l_B the loop is a parallelogram: theta = (phi, pi/2 + phi, pi/2 - phi, -phi).
    m.theta << phi_, half_pi + phi_, half_pi - phi_, -phi_;
    m.theta_dot << phi_rate_, phi_rate_, -phi_rate_, -phi_rate_;
    // Total CoP drifts inside the support polygon; each foot's CoP wanders on its sole.
    cop_ += 0.0005f * rng_.symmetric();
    if (cop_ > 0.8f * x_f) cop_ = 0.8f * x_f;
    if (cop_ < -0.8f * x_f) cop_ = -0.8f * x_f;
    const float total = weight * (1.0f + 0.02f * rng_.symmetric());
    const float left = total * (cop_ + x_f) / (2.0f * x_f);  // ankles at -x_f (R), +x_f (L)
    const float right = total - left;
    const float c_r = 0.5f * l_f * rng_.symmetric();  // offset from the ankle, +x
    const float c_l = 0.5f * l_f * rng_.symmetric();
    // Edge pair at ankle -+ l_f: the outer/inner split that puts the foot's CoP at c.
    const float ro = right * (l_f - c_r) / (2.0f * l_f);  // right outer edge at -x_f - l_f
    const float ri = right - ro;
    const float li = left * (l_f - c_l) / (2.0f * l_f);   // left inner edge at x_f - l_f
    const float lo = left - li;
    m.forces << ro + 0.3f * rng_.symmetric(), ri + 0.3f * rng_.symmetric(),
        li + 0.3f * rng_.symmetric(), lo + 0.3f * rng_.symmetric();
    m.dt = dt;
    return m;
  }

 private:
  Lcg rng_;
  float phi_ = 0.0f;
  float phi_rate_ = 0.0f;
  float cop_ = 0.0f;
};

// The sink: the compiler must produce every value written here.
volatile float g_sink_tau[4];
volatile float g_sink_cop;
volatile float g_sink_phi;
volatile std::uint32_t g_sink_status;
volatile std::uint32_t g_sink_phase;

}  // namespace

/// One control tick of the controller (kept out of line so that its size can be measured).
__attribute__((noinline)) Command poise_tick(Controller& controller, const Measurement& m) noexcept {
  return controller.update(m);
}

int main() {
  Controller controller;
  SyntheticStance stance(0x5eed1234u);
  constexpr long ticks = 20000;  // 20 s at 1 kHz
  bool all_good = controller.valid();
  std::uint32_t status_bits = 0;  // union over the run
  Command cmd;
  for (long k = 0; k < ticks; ++k) {
    const Measurement m = stance.next(0.001f);
    cmd = poise_tick(controller, m);
    for (int i = 0; i < 4; ++i) g_sink_tau[i] = cmd.tau(i);
    g_sink_cop = cmd.cop;
    g_sink_phi = cmd.phi;
    g_sink_status = static_cast<std::uint32_t>(cmd.status);
    g_sink_phase = static_cast<std::uint32_t>(cmd.phase);
    status_bits |= static_cast<std::uint32_t>(cmd.status);
    all_good = all_good && poise::all_finite(cmd.tau) && cmd.phase != poise::Phase::safe;
  }
#if defined(POISE_MCU_STDOUT)
  // Integers only (printf's float arguments would be promoted to double): micro-units.
  auto micro = [](float x) { return static_cast<long>(x * 1e6f); };
  std::printf("poise_mcu_tick: %ld ticks, phase %s, status bits 0x%lx, cop %ld um, phi %ld urad\n",
              ticks, poise::phase_name(cmd.phase), static_cast<unsigned long>(status_bits),
              micro(cmd.cop), micro(cmd.phi));
  std::printf("poise_mcu_tick: tau [uN m] %ld %ld %ld %ld\n", micro(cmd.tau(0)), micro(cmd.tau(1)),
              micro(cmd.tau(2)), micro(cmd.tau(3)));
  std::printf("poise_mcu_tick: %s\n", all_good ? "ok" : "FAILED (non-finite torque or safe state)");
#endif
  return all_good ? 0 : 1;
}
