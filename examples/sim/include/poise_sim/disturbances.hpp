// SPDX-License-Identifier: MIT
#pragma once

/// @file disturbances.hpp
/// Fault injection for the closed-loop runner (stepping_runner.hpp): load-cell faults,
/// load-cell noise, measurement latency and frame dropout on the path from the plant's
/// readings to the controller, and lateral pushes on the plant. Everything is deterministic
/// for a given scenario seed. SI units and the signs of docs/conventions.md (+x toward the
/// left foot; corners RO, RI, LI, LO).
///
/// The measurement path, every control tick (MeasurementChannel::process):
///
/// ```
/// plant readings (truth) -> + Gaussian noise (force_noise, main seeded stream)
///   -> sensor faults (in the order given; at the sensor's own time)
///   -> latency ring buffer (the controller gets the frame of `latency_ticks` ticks ago)
///   -> dropout (frame lost with probability p: the previous delivered frame again, stale)
///   -> SteppingScenario::on_measurement -> controller
/// ```

#include <poise_sim/plant.hpp>

#include <poise/control/lateral_stepping_controller.hpp>

#include <array>
#include <cstdint>
#include <optional>
#include <random>
#include <string>
#include <string_view>
#include <vector>

namespace poise_sim {

/// The measurement the stepping controller receives (four corner forces).
using SteppingInput = poise::SteppingMeasurement<double, 4>;

/// What an injected load-cell fault does to its corner's reading.
enum class FaultKind : std::uint8_t {
  dead = 0,   ///< reads 0 N
  stuck = 1,  ///< keeps the value it read (after noise) on the first tick of the fault
  bias = 2,   ///< reads value + magnitude (default SensorFault::default_bias)
  spike = 3,  ///< reads value + magnitude (default SensorFault::default_spike) for a short time
  nan = 4,    ///< reads a quiet NaN
  drift = 5,  ///< reads value + magnitude * (t - start): a ramping offset, magnitude in N/s
};

/// "dead", "stuck", "bias", "spike", "nan".
const char* fault_kind_name(FaultKind kind) noexcept;
std::optional<FaultKind> parse_fault_kind(std::string_view name) noexcept;

/// Corner names in the force order of docs/conventions.md: 0 "RO", 1 "RI", 2 "LI", 3 "LO".
const char* corner_name(int corner) noexcept;
/// Inverse of corner_name (exact, upper case).
std::optional<int> parse_corner(std::string_view name) noexcept;

/// One load-cell fault. Active on the ticks whose sensor time t (the plant's time after the
/// step) satisfies start <= t < start + duration.
struct SensorFault {
  static constexpr double default_bias = 5.0;              ///< [N]
  static constexpr double default_spike = 200.0;           ///< [N]
  static constexpr double default_spike_duration = 0.005;  ///< [s] (5 ticks at 1 kHz)

  FaultKind kind = FaultKind::dead;
  int corner = 0;                  ///< 0..3: RO, RI, LI, LO
  double start = 0.0;              ///< [s] >= 0
  std::optional<double> duration;  ///< [s] > 0; nullopt: until the end of the run
  double magnitude = 0.0;          ///< [N] added by bias and spike, [N/s] rate of drift; unused by the others

  /// A fault of `kind` on `corner` from `start` with the defaults: bias +default_bias until
  /// the end, spike +default_spike for default_spike_duration, the others until the end.
  static SensorFault with_defaults(FaultKind kind, int corner, double start) noexcept {
    SensorFault f;
    f.kind = kind;
    f.corner = corner;
    f.start = start;
    if (kind == FaultKind::bias) f.magnitude = default_bias;
    if (kind == FaultKind::spike) {
      f.magnitude = default_spike;
      f.duration = default_spike_duration;
    }
    return f;
  }

  /// Empty when valid, otherwise "reason" (one line).
  std::string validate() const;
  /// The text form accepted by parse_fault (round trip).
  std::string to_string() const;
};

/// Parse "KIND[=MAG]:TARGET@T[:DURATION]", e.g. "dead:RO@4.5", "stuck:LI@2:3",
/// "bias=+5:RI@7", "spike=-300:LO@9.2:0.01", "nan:RO@3", "drift=0.05:LI@0". KIND dead, stuck,
/// bias, spike, nan, drift; "=MAG" [N] only for bias (default +5) and spike (default +200),
/// [N/s] for drift (required); TARGET RO, RI, LI, LO;
/// T [s] >= 0; DURATION [s] > 0, default: until the end, except spike: 0.005 s. Never throws;
/// on error std::nullopt and `*error` (if given) says what is wrong.
std::optional<SensorFault> parse_fault(std::string_view text, std::string* error = nullptr);

/// A lateral impulse on the body link's CoM: +x toward the left foot (docs/conventions.md).
/// Applied just before the plant step whose interval [t, t + dt) contains `time`.
struct LateralPush {
  double impulse = 0.0;  ///< [N s], |impulse| <= 100
  double time = 0.0;     ///< [s] >= 0

  std::string validate() const;
  std::string to_string() const;  ///< "N_S@T"
};

/// Parse "N_S@T", e.g. "0.8@7.1", "-1.2@4.5". Never throws.
std::optional<LateralPush> parse_push(std::string_view text, std::string* error = nullptr);

/// Settings of the measurement path (a subset of SteppingScenario).
struct MeasurementChannelConfig {
  double force_noise = 0.0;         ///< [N] std of Gaussian noise on each corner force
  std::vector<SensorFault> faults;  ///< applied in this order, after the noise
  int latency_ticks = 0;            ///< >= 0: frames arrive this many control periods late
  double dropout = 0.0;             ///< [0, 1): probability that a delivered frame is lost
  double dt = 0.001;                ///< [s] the measurement's dt
};

/// The measurement path of one run (see the file comment). Not thread-safe; one per run.
class MeasurementChannel {
 public:
  /// `noise_rng` draws the force noise (4 draws per tick, whatever the faults); the dropout
  /// draws come from a second stream seeded from `seed`, so either can be enabled without
  /// changing the other's sequence.
  MeasurementChannel(const MeasurementChannelConfig& config, std::mt19937_64 noise_rng, std::uint64_t seed);

  /// One tick: the plant's readings in, the controller's measurement out (valid until the
  /// next call).
  const SteppingInput& process(const Sensors& s);

  /// Frames lost so far (dropout).
  long long dropped_frames() const noexcept { return dropped_; }

 private:
  MeasurementChannelConfig config_;
  std::mt19937_64 noise_rng_;
  std::mt19937_64 dropout_rng_;
  std::normal_distribution<double> noise_;
  std::uniform_real_distribution<double> unit_{0.0, 1.0};
  std::vector<bool> started_;        // per fault: activated at least once (stuck value taken)
  std::vector<double> stuck_value_;  // per fault
  std::vector<SteppingInput> ring_;  // latency buffer, latency_ticks + 1 frames
  std::size_t head_ = 0;             // next write position
  long long frames_ = 0;             // frames written so far
  SteppingInput out_;
  long long dropped_ = 0;
};

/// splitmix64: a well-mixed 64-bit value from `x` (seed derivation).
std::uint64_t mix_seed(std::uint64_t x) noexcept;

}  // namespace poise_sim
