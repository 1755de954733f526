// SPDX-License-Identifier: MIT
#include <poise_sim/disturbances.hpp>
#include <poise_sim/scenario.hpp>

#include <cmath>
#include <cstdio>
#include <exception>
#include <limits>
#include <utility>

namespace poise_sim {

namespace {

bool fail(std::string* error, const std::string& message) {
  if (error != nullptr) *error = message;
  return false;
}

std::string signed_number(double v) { return (v >= 0.0 ? "+" : "") + format_number(v); }

}  // namespace

const char* fault_kind_name(FaultKind kind) noexcept {
  switch (kind) {
    case FaultKind::dead:
      return "dead";
    case FaultKind::stuck:
      return "stuck";
    case FaultKind::bias:
      return "bias";
    case FaultKind::spike:
      return "spike";
    case FaultKind::nan:
      return "nan";
    case FaultKind::drift:
      return "drift";
  }
  return "unknown";
}

std::optional<FaultKind> parse_fault_kind(std::string_view name) noexcept {
  if (name == "dead") return FaultKind::dead;
  if (name == "stuck") return FaultKind::stuck;
  if (name == "bias") return FaultKind::bias;
  if (name == "spike") return FaultKind::spike;
  if (name == "nan") return FaultKind::nan;
  if (name == "drift") return FaultKind::drift;
  return std::nullopt;
}

const char* corner_name(int corner) noexcept {
  switch (corner) {
    case 0:
      return "RO";
    case 1:
      return "RI";
    case 2:
      return "LI";
    case 3:
      return "LO";
    default:
      return "??";
  }
}

std::optional<int> parse_corner(std::string_view name) noexcept {
  for (int i = 0; i < 4; ++i) {
    if (name == corner_name(i)) return i;
  }
  return std::nullopt;
}

std::string SensorFault::validate() const {
  if (kind != FaultKind::dead && kind != FaultKind::stuck && kind != FaultKind::bias &&
      kind != FaultKind::spike && kind != FaultKind::nan && kind != FaultKind::drift) {
    return "unknown fault kind";
  }
  if (corner < 0 || corner > 3) return "corner must be 0..3 (RO, RI, LI, LO)";
  if (!std::isfinite(start) || start < 0.0 || start > 1e7)
    return "start time must be finite and in [0, 1e7] s";
  if (duration && !(std::isfinite(*duration) && *duration > 0.0 && *duration <= 1e7)) {
    return "duration must be finite and in (0, 1e7] s";
  }
  if (!std::isfinite(magnitude) || std::fabs(magnitude) > 1e6)
    return "magnitude must be finite with |N| <= 1e6";
  return {};
}

std::string SensorFault::to_string() const {
  std::string s = fault_kind_name(kind);
  if (kind == FaultKind::bias || kind == FaultKind::spike || kind == FaultKind::drift)
    s += "=" + signed_number(magnitude);
  s += ":";
  s += corner_name(corner);
  s += "@" + format_number(start);
  if (duration) s += ":" + format_number(*duration);
  return s;
}

std::optional<SensorFault> parse_fault(std::string_view text, std::string* error) {
  try {
    const std::string quoted = "\"" + std::string(text) + "\"";
    const std::string form = " (expected KIND[=MAG]:TARGET@T[:DURATION], e.g. dead:RO@4.5 or bias=+5:LI@2:3)";
    const std::size_t colon = text.find(':');
    if (colon == std::string_view::npos) {
      fail(error, quoted + " has no ':'" + form);
      return std::nullopt;
    }
    std::string_view kind_part = text.substr(0, colon);
    std::string_view rest = text.substr(colon + 1);
    SensorFault f;
    std::optional<double> magnitude;
    const std::size_t eq = kind_part.find('=');
    if (eq != std::string_view::npos) {
      double m = 0.0;
      if (!parse_number(kind_part.substr(eq + 1), m)) {
        fail(error,
             quoted + ": magnitude \"" + std::string(kind_part.substr(eq + 1)) + "\" is not a finite number");
        return std::nullopt;
      }
      magnitude = m;
      kind_part = kind_part.substr(0, eq);
    }
    const auto kind = parse_fault_kind(kind_part);
    if (!kind) {
      fail(error, quoted + ": unknown fault kind \"" + std::string(kind_part) +
                      "\" (expected dead, stuck, bias, spike, nan or drift)");
      return std::nullopt;
    }
    f.kind = *kind;
    if (magnitude && f.kind != FaultKind::bias && f.kind != FaultKind::spike && f.kind != FaultKind::drift) {
      fail(error, quoted + ": only bias, spike and drift take a magnitude (=N, =N/s)");
      return std::nullopt;
    }
    if (f.kind == FaultKind::drift && !magnitude) {
      fail(error, quoted + ": drift needs its rate (drift=N_PER_S:TARGET@T)");
      return std::nullopt;
    }
    if (f.kind == FaultKind::drift) f.magnitude = *magnitude;
    if (f.kind == FaultKind::bias) f.magnitude = magnitude.value_or(SensorFault::default_bias);
    if (f.kind == FaultKind::spike) f.magnitude = magnitude.value_or(SensorFault::default_spike);
    const std::size_t at = rest.find('@');
    if (at == std::string_view::npos) {
      fail(error, quoted + " has no '@T'" + form);
      return std::nullopt;
    }
    const std::string_view target = rest.substr(0, at);
    const auto corner = parse_corner(target);
    if (!corner) {
      fail(error, quoted + ": unknown target \"" + std::string(target) + "\" (expected RO, RI, LI or LO)");
      return std::nullopt;
    }
    f.corner = *corner;
    std::string_view times = rest.substr(at + 1);
    const std::size_t c2 = times.find(':');
    double t = 0.0;
    if (!parse_number(times.substr(0, c2), t)) {
      fail(error, quoted + ": time \"" + std::string(times.substr(0, c2)) + "\" is not a finite number");
      return std::nullopt;
    }
    f.start = t;
    if (c2 != std::string_view::npos) {
      double d = 0.0;
      if (!parse_number(times.substr(c2 + 1), d)) {
        fail(error,
             quoted + ": duration \"" + std::string(times.substr(c2 + 1)) + "\" is not a finite number");
        return std::nullopt;
      }
      f.duration = d;
    } else if (f.kind == FaultKind::spike) {
      f.duration = SensorFault::default_spike_duration;
    }
    const std::string invalid = f.validate();
    if (!invalid.empty()) {
      fail(error, quoted + ": " + invalid);
      return std::nullopt;
    }
    return f;
  } catch (const std::exception& e) {
    fail(error, std::string("fault parsing failed: ") + e.what());
    return std::nullopt;
  }
}

std::string LateralPush::validate() const {
  if (!std::isfinite(impulse) || std::fabs(impulse) > 100.0)
    return "impulse must be finite with |N_S| <= 100 N s";
  if (!std::isfinite(time) || time < 0.0 || time > 1e7) return "time must be finite and in [0, 1e7] s";
  return {};
}

std::string LateralPush::to_string() const { return signed_number(impulse) + "@" + format_number(time); }

std::optional<LateralPush> parse_push(std::string_view text, std::string* error) {
  try {
    const std::string quoted = "\"" + std::string(text) + "\"";
    const std::size_t at = text.find('@');
    if (at == std::string_view::npos) {
      fail(error, quoted + " is not N_S@T (e.g. 0.8@7.1)");
      return std::nullopt;
    }
    LateralPush p;
    if (!parse_number(text.substr(0, at), p.impulse)) {
      fail(error, quoted + ": impulse \"" + std::string(text.substr(0, at)) + "\" is not a finite number");
      return std::nullopt;
    }
    if (!parse_number(text.substr(at + 1), p.time)) {
      fail(error, quoted + ": time \"" + std::string(text.substr(at + 1)) + "\" is not a finite number");
      return std::nullopt;
    }
    const std::string invalid = p.validate();
    if (!invalid.empty()) {
      fail(error, quoted + ": " + invalid);
      return std::nullopt;
    }
    return p;
  } catch (const std::exception& e) {
    fail(error, std::string("push parsing failed: ") + e.what());
    return std::nullopt;
  }
}

std::uint64_t mix_seed(std::uint64_t x) noexcept {
  x += 0x9E3779B97F4A7C15ULL;
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ULL;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBULL;
  return x ^ (x >> 31);
}

MeasurementChannel::MeasurementChannel(const MeasurementChannelConfig& config, std::mt19937_64 noise_rng,
                                       std::uint64_t seed)
    : config_(config),
      noise_rng_(std::move(noise_rng)),
      dropout_rng_(mix_seed(seed ^ 0x64726F706F7574ULL)),  // "dropout"
      noise_(0.0, config.force_noise > 0.0 ? config.force_noise : 1.0),
      started_(config.faults.size(), false),
      stuck_value_(config.faults.size(), 0.0),
      ring_(static_cast<std::size_t>(config.latency_ticks > 0 ? config.latency_ticks : 0) + 1) {
  out_.dt = config_.dt;
  for (SteppingInput& f : ring_) f.dt = config_.dt;
}

const SteppingInput& MeasurementChannel::process(const Sensors& s) {
  // 1. The load cells: truth + noise (always four draws when noisy), then the faults.
  SteppingInput frame;
  frame.dt = config_.dt;
  const bool noisy = config_.force_noise > 0.0;
  std::array<double, 4> sensed{};
  for (std::size_t i = 0; i < 4; ++i) {
    const int k = static_cast<int>(i);
    frame.theta(k) = s.theta[i];
    frame.theta_dot(k) = s.theta_dot[i];
    sensed[i] = s.force[i] + (noisy ? noise_(noise_rng_) : 0.0);
  }
  for (std::size_t j = 0; j < config_.faults.size(); ++j) {
    const SensorFault& f = config_.faults[j];
    const double eps = 1e-9;
    const bool on = s.time >= f.start - eps && (!f.duration || s.time < f.start + *f.duration - eps);
    if (!on) continue;
    const auto c = static_cast<std::size_t>(f.corner);
    if (!started_[j]) {
      started_[j] = true;
      stuck_value_[j] = sensed[c];
    }
    switch (f.kind) {
      case FaultKind::dead:
        sensed[c] = 0.0;
        break;
      case FaultKind::stuck:
        sensed[c] = stuck_value_[j];
        break;
      case FaultKind::bias:
      case FaultKind::spike:
        sensed[c] += f.magnitude;
        break;
      case FaultKind::nan:
        sensed[c] = std::numeric_limits<double>::quiet_NaN();
        break;
      case FaultKind::drift:
        sensed[c] += f.magnitude * (s.time - f.start);
        break;
    }
  }
  for (std::size_t i = 0; i < 4; ++i) frame.forces(static_cast<int>(i)) = sensed[i];

  // 2. Latency: the frame of latency_ticks ticks ago (the first frame until there is one).
  ring_[head_] = frame;
  head_ = (head_ + 1) % ring_.size();
  ++frames_;
  const std::size_t n = ring_.size();
  // Oldest frame in the buffer once it is full is at head_; before that, frame 0.
  const SteppingInput& delayed = frames_ >= static_cast<long long>(n) ? ring_[head_] : ring_[0];

  // 3. Dropout: a lost frame repeats the last delivered one, flagged stale. The first frame
  // is always delivered (there is nothing to repeat).
  const bool lost = config_.dropout > 0.0 && unit_(dropout_rng_) < config_.dropout;
  if (lost && frames_ > 1) {
    ++dropped_;
    out_.stale = true;
  } else {
    out_ = delayed;
    out_.stale = false;
  }
  return out_;
}

}  // namespace poise_sim
