// SPDX-License-Identifier: MIT
#include <poise_sim/scenario.hpp>

#include <poise_sim/engines.hpp>

#include <algorithm>
#include <charconv>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <exception>
#include <system_error>

namespace poise_sim {

namespace {

constexpr double kHalfPi = 1.57079632679489661923;

std::string_view trim(std::string_view s) {
  const auto space = [](char c) { return c == ' ' || c == '\t' || c == '\n' || c == '\r'; };
  while (!s.empty() && space(s.front())) s.remove_prefix(1);
  while (!s.empty() && space(s.back())) s.remove_suffix(1);
  return s;
}

bool fail(std::string* error, const std::string& message) {
  if (error != nullptr) *error = message;
  return false;
}

}  // namespace

// Locale-independent parse of a whole token as a finite double.
bool parse_number(std::string_view s, double& out) {
  s = trim(s);
  if (!s.empty() && s.front() == '+') s.remove_prefix(1);
  if (s.empty()) return false;
  double v = 0.0;
  const auto [ptr, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
  if (ec != std::errc() || ptr != s.data() + s.size() || !std::isfinite(v)) return false;
  out = v;
  return true;
}

bool parse_unsigned(std::string_view s, unsigned long long& out) {
  if (!s.empty() && s.front() == '+') s.remove_prefix(1);
  if (s.empty()) return false;
  unsigned long long v = 0;
  const auto [ptr, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
  if (ec != std::errc() || ptr != s.data() + s.size()) return false;
  out = v;
  return true;
}

std::string format_number(double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.10g", v);
  return buf;
}

SlopeSchedule SlopeSchedule::constant(double alpha) {
  SlopeSchedule s;
  s.points_.push_back(Point{0.0, alpha});
  return s;
}

std::optional<SlopeSchedule> SlopeSchedule::parse(std::string_view text, std::string* error) {
  try {
    SlopeSchedule out;
    if (trim(text).empty()) {
      fail(error, "slope schedule: empty (expected \"T:RAD,T:RAD,...\")");
      return std::nullopt;
    }
    std::size_t index = 0;
    std::string_view rest = text;
    while (true) {
      const std::size_t comma = rest.find(',');
      const std::string_view entry = trim(rest.substr(0, comma));
      const std::string where = "slope schedule entry " + std::to_string(index + 1) + " \"" +
                                std::string(entry) + "\": ";
      if (entry.empty()) {
        fail(error, where + "empty entry");
        return std::nullopt;
      }
      const std::size_t colon = entry.find(':');
      if (colon == std::string_view::npos) {
        fail(error, where + "expected TIME:SLOPE");
        return std::nullopt;
      }
      Point p;
      if (!parse_number(entry.substr(0, colon), p.time)) {
        fail(error, where + "time is not a finite number");
        return std::nullopt;
      }
      if (!parse_number(entry.substr(colon + 1), p.slope)) {
        fail(error, where + "slope is not a finite number");
        return std::nullopt;
      }
      if (!(std::fabs(p.slope) < kHalfPi)) {
        fail(error, where + "|slope| must be below pi/2 rad");
        return std::nullopt;
      }
      if (!out.points_.empty() && p.time < out.points_.back().time) {
        fail(error, where + "time decreases (times must be non-decreasing)");
        return std::nullopt;
      }
      out.points_.push_back(p);
      ++index;
      if (comma == std::string_view::npos) break;
      rest = rest.substr(comma + 1);
    }
    return out;
  } catch (const std::exception& e) {  // allocation failure only
    fail(error, std::string("slope schedule: ") + e.what());
    return std::nullopt;
  }
}

double SlopeSchedule::at(double t) const noexcept {
  if (points_.empty()) return 0.0;
  // First point strictly after t: [i-1, i] brackets t with distinct times.
  const auto it = std::upper_bound(points_.begin(), points_.end(), t,
                                   [](double v, const Point& p) { return v < p.time; });
  if (it == points_.begin()) return points_.front().slope;
  if (it == points_.end()) return points_.back().slope;
  const Point& a = *(it - 1);
  const Point& b = *it;
  const double u = (t - a.time) / (b.time - a.time);
  return a.slope + u * (b.slope - a.slope);
}

double SlopeSchedule::max_abs() const noexcept {
  double m = 0.0;
  for (const Point& p : points_) m = std::max(m, std::fabs(p.slope));
  return m;
}

std::string SlopeSchedule::to_string() const {
  std::string s;
  char buf[64];
  for (std::size_t i = 0; i < points_.size(); ++i) {
    std::snprintf(buf, sizeof buf, "%s%.17g:%.17g", i == 0 ? "" : ",", points_[i].time,
                  points_[i].slope);
    s += buf;
  }
  return s;
}

PdHoldSummary run_pd_hold(const RobotParams& params, const SlopeSchedule& slope, double duration,
                          const PdHoldOptions& options) {
  PdHoldSummary out;
  try {
    SimConfig sim = options.sim;
    sim.initial_slope = slope.at(0.0);
    std::unique_ptr<Plant> robot = make_plant(options.engine, params, sim, &out.error);
    if (!robot) return out;
    const std::array<double, 4> theta0 = robot->initial_theta();
    const std::array<double, 2> ankle0 = robot->sensors().truth.ankle_x;
    const PdGains& k = options.gains;
    const auto steps = static_cast<long long>(std::llround(duration / sim.dt));
    const auto start = std::chrono::steady_clock::now();
    const Sensors* s = &robot->sensors();
    for (long long n = 0; n < steps; ++n) {
      robot->set_slope(slope.at(robot->time()));
      std::array<double, 4> tau{};
      for (std::size_t i = 0; i < 4; ++i) {
        tau[i] = k.kp[i] * (theta0[i] - s->theta[i]) - k.kd[i] * s->theta_dot[i];
      }
      s = &robot->step(tau);
      ++out.steps;
      for (std::size_t f = 0; f < 2; ++f) {
        out.max_foot_slip = std::max(out.max_foot_slip, std::fabs(s->truth.ankle_x[f] - ankle0[f]));
      }
      if (options.on_step) options.on_step(*robot, *s);
      if (robot->fallen() && options.stop_on_fall) break;
    }
    const auto stop = std::chrono::steady_clock::now();
    if (out.steps > 0) {
      out.wall_seconds_per_step =
          std::chrono::duration<double>(stop - start).count() / static_cast<double>(out.steps);
    }
    out.fell = robot->fallen();
    out.fall_time = robot->fall_time();
    out.fall_reason = robot->fall_reason();
    out.simulated_time = robot->time();
    out.final_theta = s->theta;
    out.final_force = s->force;
  } catch (const std::exception& e) {
    out.error = e.what();
  } catch (...) {
    out.error = "unknown error in run_pd_hold";
  }
  return out;
}

}  // namespace poise_sim
