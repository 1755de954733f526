// SPDX-License-Identifier: MIT
// SlopeSchedule: parsing "T:RAD,..." and piecewise-linear interpolation.

#include <poise_sim/scenario.hpp>

#include <doctest/doctest.h>

#include <string>

using poise_sim::SlopeSchedule;

TEST_CASE("slope schedule: valid strings") {
  std::string error;
  const auto s = SlopeSchedule::parse("0:0,5:0.2,20:0.2,25:-0.1", &error);
  REQUIRE_MESSAGE(s, error);
  REQUIRE(s->points().size() == 4);
  CHECK(s->points()[1].time == 5.0);
  CHECK(s->points()[3].slope == -0.1);
  CHECK(s->max_abs() == doctest::Approx(0.2));

  const auto one = SlopeSchedule::parse(" 2.5 : +0.3 ");
  REQUIRE(one);
  CHECK(one->at(-1.0) == doctest::Approx(0.3));
  CHECK(one->at(100.0) == doctest::Approx(0.3));

  const auto exp = SlopeSchedule::parse("0:1e-1,1e1:-2.5E-1");
  REQUIRE(exp);
  CHECK(exp->at(5.0) == doctest::Approx(-0.075));

  // Round trip through the text form.
  const auto back = SlopeSchedule::parse(s->to_string());
  REQUIRE(back);
  CHECK(back->points().size() == 4);
  for (double t : {-1.0, 0.0, 2.5, 7.0, 22.5, 30.0}) CHECK(back->at(t) == s->at(t));
}

TEST_CASE("slope schedule: interpolation, constant outside, steps") {
  const auto s = SlopeSchedule::parse("1:0,5:0.2,20:0.2,25:-0.1");
  REQUIRE(s);
  CHECK(s->at(0.0) == 0.0);         // before the first point
  CHECK(s->at(1.0) == 0.0);
  CHECK(s->at(3.0) == doctest::Approx(0.1));
  CHECK(s->at(5.0) == doctest::Approx(0.2));
  CHECK(s->at(12.0) == doctest::Approx(0.2));
  CHECK(s->at(22.5) == doctest::Approx(0.05));
  CHECK(s->at(25.0) == doctest::Approx(-0.1));
  CHECK(s->at(1e6) == doctest::Approx(-0.1));  // after the last point

  const auto step = SlopeSchedule::parse("0:0,2:0,2:0.3");
  REQUIRE(step);
  CHECK(step->at(1.999) == 0.0);
  CHECK(step->at(2.0) == doctest::Approx(0.3));
  CHECK(step->at(3.0) == doctest::Approx(0.3));

  CHECK(SlopeSchedule().at(3.0) == 0.0);
  CHECK(SlopeSchedule::constant(-0.2).at(-5.0) == -0.2);
  CHECK(SlopeSchedule::constant(-0.2).at(5.0) == -0.2);
}

TEST_CASE("slope schedule: invalid strings are reported with a message") {
  struct Case {
    const char* text;
    const char* expect;  // substring of the message
  };
  const Case cases[] = {
      {"", "empty"},
      {"   ", "empty"},
      {"0:0,", "entry 2"},
      {",0:0", "entry 1"},
      {"0:0,,1:1", "empty entry"},
      {"0.2", "TIME:SLOPE"},
      {"0:0,1", "TIME:SLOPE"},
      {"a:0.1", "time"},
      {"0:abc", "slope"},
      {"0:0.1x", "slope"},
      {"0:", "slope"},
      {":0.1", "time"},
      {"0:nan", "slope"},
      {"inf:0", "time"},
      {"0:1.6", "pi/2"},
      {"0:-2", "pi/2"},
      {"5:0,1:0.2", "decreases"},
      {"0:0.1:0.2", "slope"},
  };
  for (const Case& c : cases) {
    CAPTURE(c.text);
    std::string error;
    const auto s = SlopeSchedule::parse(c.text, &error);
    CHECK_FALSE(s);
    CHECK_MESSAGE(error.find(c.expect) != std::string::npos, error);
  }
  CHECK_FALSE(SlopeSchedule::parse("x"));  // a null error pointer is fine
}
