// Tau schedules: exact endpoints, counts, the shapes of Fig. 4 (speed, dense start, dense end),
// speed curves, the text form and its errors.
#include "toho/tau_schedule.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <limits>
#include <string>
#include <vector>

#include "tests/expect_error.hpp"
#include "toho/error.hpp"

namespace toho {
namespace {

using toho::testing::expect_error_containing;

void expect_spec_error(const std::string& spec, const std::string& fragment) {
  SCOPED_TRACE("spec: " + spec);
  expect_error_containing([&] { parse_tau_spec(spec); }, fragment);
  expect_error_containing([&] { parse_tau_spec(spec); }, "tau spec \"" + spec + "\"");
  expect_error_containing([&] { parse_tau_spec(spec); }, "accepted forms: N, uniform:N, list:");
}

// Endpoints exact, values in [0, 1], never decreasing.
void expect_schedule(const std::vector<float>& tau, size_t frames) {
  ASSERT_EQ(tau.size(), frames);
  EXPECT_EQ(tau.front(), 0.0f);
  if (frames > 1) {
    EXPECT_EQ(tau.back(), 1.0f);
  }
  for (size_t i = 1; i < tau.size(); ++i) EXPECT_LE(tau[i - 1], tau[i]) << "at " << i;
}

std::vector<double> intervals(const std::vector<float>& tau) {
  std::vector<double> out;
  for (size_t i = 1; i < tau.size(); ++i) out.push_back(static_cast<double>(tau[i]) - tau[i - 1]);
  return out;
}

void expect_same(const std::vector<float>& actual, const std::vector<float>& expected) {
  ASSERT_EQ(actual.size(), expected.size());
  for (size_t i = 0; i < actual.size(); ++i) EXPECT_FLOAT_EQ(actual[i], expected[i]) << "at " << i;
}

TEST(TauUniform, EndpointsAndSpacing) {
  EXPECT_EQ(tau_uniform(1), std::vector<float>{0.0f});
  EXPECT_EQ(tau_uniform(2), (std::vector<float>{0.0f, 1.0f}));
  EXPECT_EQ(tau_uniform(5), (std::vector<float>{0.0f, 0.25f, 0.5f, 0.75f, 1.0f}));
  for (uint32_t frames : {3u, 7u, 61u, 1000u, 12345u}) {
    const auto tau = tau_uniform(frames);
    expect_schedule(tau, frames);
    for (uint32_t i = 0; i < frames; ++i) {
      EXPECT_FLOAT_EQ(tau[i], static_cast<float>(static_cast<double>(i) / (frames - 1)));
    }
  }
}

TEST(TauUniform, RejectsBadCounts) {
  expect_error_containing([] { tau_uniform(0); }, "tau_uniform: frames is 0, needs at least 1");
  expect_error_containing([] { tau_uniform(max_tau_frames + 1); }, "over the 10000000 limit");
}

TEST(TauDuration, CountsIncludeBothEndpoints) {
  expect_schedule(tau_from_duration(2.0, 30.0), 61);
  expect_schedule(tau_from_duration(1.0, 24.0), 25);
  expect_schedule(tau_from_duration(0.5, 60.0), 31);
  expect_schedule(tau_from_duration(1.0 / 3.0, 30.0), 11);  // 9.999... rounds to 10 intervals
  expect_schedule(tau_from_duration(0.01, 30.0), 1);        // shorter than half a frame: one pose
  EXPECT_EQ(tau_from_duration(2.0, 30.0), tau_uniform(61));
}

TEST(TauDuration, RejectsBadValues) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  expect_error_containing([] { tau_from_duration(0.0, 30.0); },
                          "tau_from_duration: seconds is 0, needs a finite value > 0");
  expect_error_containing([] { tau_from_duration(-1.0, 30.0); }, "seconds is -1");
  expect_error_containing([&] { tau_from_duration(nan, 30.0); }, "seconds is nan");
  expect_error_containing([&] { tau_from_duration(2.0, inf); }, "fps is inf");
  expect_error_containing([] { tau_from_duration(2.0, 0.0); }, "fps is 0");
  expect_error_containing([] { tau_from_duration(1e6, 30.0); },
                          "1e+06 s at 30 fps gives 30000001 frames, over the 10000000 limit");
  expect_error_containing([] { tau_from_duration(1e300, 1e300); }, "frames, over the 10000000 limit");
}

TEST(TauSpeed, FasterMeansFewerFrames) {
  expect_schedule(tau_speed(61, 1.0), 61);
  expect_schedule(tau_speed(61, 2.0), 31);  // Fig. 4b: twice the speed, half the samples
  expect_schedule(tau_speed(61, 0.5), 121);
  expect_schedule(tau_speed(61, 3.0), 21);
  expect_schedule(tau_speed(61, 1000.0), 2);  // never fewer than the two endpoints
  expect_schedule(tau_speed(1, 1.0), 2);
  EXPECT_EQ(tau_speed(61, 2.0), tau_uniform(31));
}

TEST(TauSpeed, RejectsBadValues) {
  expect_error_containing([] { tau_speed(0, 1.0); }, "tau_speed: frames is 0");
  expect_error_containing([] { tau_speed(61, 0.0); }, "tau_speed: speed is 0, needs a finite value > 0");
  expect_error_containing([] { tau_speed(61, -2.0); }, "speed is -2");
  expect_error_containing([] { tau_speed(61, std::nan("")); }, "speed is nan");
  expect_error_containing([] { tau_speed(1000, 1e-6); }, "speed 1e-06 on 1000 base frames gives");
}

TEST(TauDense, StartIntervalsGrowByTheRatio) {
  for (double q : {1.2, 1.05, 0.8, 2.0}) {
    SCOPED_TRACE("q = " + std::to_string(q));
    const auto tau = tau_dense_start(20, q);
    expect_schedule(tau, 20);
    const auto d = intervals(tau);
    for (size_t k = 1; k < d.size(); ++k) EXPECT_NEAR(d[k] / d[k - 1], q, 1e-4 * q) << "interval " << k;
  }
  const auto d = intervals(tau_dense_start(10, 1.5));
  EXPECT_LT(d.front(), d.back());  // q > 1: dense at the start
}

TEST(TauDense, EndIsTheMirrorImage) {
  for (double q : {1.2, 1.05, 0.8, 2.0}) {
    SCOPED_TRACE("q = " + std::to_string(q));
    const auto start = tau_dense_start(20, q);
    const auto end = tau_dense_end(20, q);
    expect_schedule(end, 20);
    for (size_t i = 0; i < end.size(); ++i) EXPECT_NEAR(end[i], 1.0f - start[end.size() - 1 - i], 1e-6) << "at " << i;
    const auto d = intervals(end);
    for (size_t k = 1; k < d.size(); ++k) EXPECT_NEAR(d[k] / d[k - 1], 1 / q, 1e-4 / q) << "interval " << k;
  }
  const auto d = intervals(tau_dense_end(10, 1.5));
  EXPECT_GT(d.front(), d.back());  // q > 1: dense at the end
}

TEST(TauDense, RatioOneIsUniformAndExtremesStayValid) {
  EXPECT_EQ(tau_dense_start(33, 1.0), tau_uniform(33));
  EXPECT_EQ(tau_dense_end(33, 1.0), tau_uniform(33));
  expect_same(tau_dense_start(33, 1.0 + 1e-12), tau_uniform(33));  // no cancellation near 1
  EXPECT_EQ(tau_dense_start(1, 2.0), std::vector<float>{0.0f});
  EXPECT_EQ(tau_dense_end(2, 2.0), (std::vector<float>{0.0f, 1.0f}));
  // q^(frames - 1) far beyond double's range: still a valid schedule, no overflow.
  expect_schedule(tau_dense_start(5000, 1.5), 5000);
  expect_schedule(tau_dense_end(5000, 1.5), 5000);
  expect_schedule(tau_dense_start(5000, 1e-3), 5000);
}

TEST(TauDense, RejectsBadRatios) {
  expect_error_containing([] { tau_dense_start(10, 0.0); }, "tau_dense_start: ratio is 0, needs a finite value > 0");
  expect_error_containing([] { tau_dense_end(10, -1.5); }, "tau_dense_end: ratio is -1.5");
  expect_error_containing([] { tau_dense_start(10, std::numeric_limits<double>::infinity()); }, "ratio is inf");
  expect_error_containing([] { tau_dense_end(10, std::nan("")); }, "ratio is nan");
  expect_error_containing([] { tau_dense_start(0, 2.0); }, "tau_dense_start: frames is 0");
}

TEST(TauSpeedCurve, ConstantSpeedIsUniform) {
  const SpeedPoint two_knots[] = {{0.0, 2.0}, {1.0, 2.0}};
  expect_same(tau_speed_curve(two_knots, 61), tau_uniform(61));
  const SpeedPoint three_knots[] = {{0.0, 3.0}, {0.3, 3.0}, {1.0, 3.0}};
  expect_same(tau_speed_curve(three_knots, 101), tau_uniform(101));
  EXPECT_EQ(tau_speed_curve(two_knots, 1), std::vector<float>{0.0f});
}

TEST(TauSpeedCurve, LinearRampMatchesTheClosedForm) {
  // v(s) = 1 + s: time to tau is ln(1 + tau), total ln 2; the middle frame is at half of it,
  // where 1 + tau = sqrt(2).
  const SpeedPoint ramp[] = {{0.0, 1.0}, {1.0, 2.0}};
  const auto tau = tau_speed_curve(ramp, 101);
  expect_schedule(tau, 101);
  EXPECT_NEAR(tau[50], std::sqrt(2.0) - 1, 1e-6);
  for (size_t i = 0; i < tau.size(); ++i) {
    EXPECT_NEAR(tau[i], std::exp(std::log(2.0) * static_cast<double>(i) / 100) - 1, 1e-6) << "at " << i;
  }
  // Faster at the end: intervals grow.
  const auto d = intervals(tau);
  EXPECT_GT(d.back(), 1.9 * d.front());
}

TEST(TauSpeedCurve, TwoLevelsShareTheFramesByTime) {
  // Speed 1 on [0, 0.5], 3 after a steep ramp: the second half takes (0.5 / 3) / (0.5 + 0.5 / 3)
  // = a quarter of the time, so a quarter of the frames.
  const SpeedPoint points[] = {{0.0, 1.0}, {0.5, 1.0}, {0.5001, 3.0}, {1.0, 3.0}};
  const uint32_t frames = 401;
  const auto tau = tau_speed_curve(points, frames);
  expect_schedule(tau, frames);
  size_t second_half = 0;
  for (float value : tau) second_half += value > 0.5f ? 1 : 0;
  EXPECT_NEAR(static_cast<double>(second_half), (frames - 1) / 4.0, 1.0);
  // Tau advances three times further per frame in the fast half.
  EXPECT_NEAR(tau[10] - tau[9], 1.0 / 600, 1e-5);
  EXPECT_NEAR(tau[390] - tau[389], 3.0 / 600, 1e-5);
}

TEST(TauSpeedCurve, RejectsBadPoints) {
  auto with = [](std::vector<SpeedPoint> points) { return [points] { tau_speed_curve(points, 10); }; };
  expect_error_containing(with({{0.0, 1.0}}), "tau_speed_curve: 1 speed points, needs at least 2");
  expect_error_containing(with({{0.1, 1.0}, {1.0, 1.0}}), "the first point's tau is 0.1, must be 0");
  expect_error_containing(with({{0.0, 1.0}, {0.9, 1.0}}), "the last point's tau is 0.9, must be 1");
  expect_error_containing(with({{0.0, 1.0}, {0.5, 1.0}, {0.5, 2.0}, {1.0, 1.0}}),
                          "point 2 has tau 0.5, not above point 1's 0.5 (tau must be strictly increasing)");
  expect_error_containing(with({{0.0, 1.0}, {0.5, 0.0}, {1.0, 1.0}}), "point 1 speed is 0, needs a finite value > 0");
  expect_error_containing(with({{0.0, 1.0}, {1.0, -2.0}}), "point 1 speed is -2");
  expect_error_containing(with({{0.0, std::nan("")}, {1.0, 1.0}}), "point 0 speed is nan");
  expect_error_containing(with({{0.0, 1.0}, {std::nan(""), 1.0}}), "point 1 has tau nan");
  const SpeedPoint ok[] = {{0.0, 1.0}, {1.0, 1.0}};
  expect_error_containing([&] { tau_speed_curve(ok, 0); }, "tau_speed_curve: frames is 0");
}

TEST(TauExplicit, ConvertsAndValidates) {
  const std::vector<double> values = {0.5, 0.0, 1.0, 0.25};  // any order
  EXPECT_EQ(tau_explicit(values), (std::vector<float>{0.5f, 0.0f, 1.0f, 0.25f}));
  expect_error_containing([] { tau_explicit({}); }, "tau_explicit: no values");
  expect_error_containing(
      [] {
        tau_explicit(std::vector<double>{0.0, 1.0 + 1e-12});
      },
      "value 1 is 1.000000000001, outside [0, 1]");
  expect_error_containing([] { tau_explicit(std::vector<double>{0.0, 1e300}); }, "value 1 is 1e+300, outside [0, 1]");
  expect_error_containing([] { tau_explicit(std::vector<double>{-0.5}); }, "value 0 is -0.5, outside [0, 1]");
  expect_error_containing([] { tau_explicit(std::vector<double>{0.0, 0.5, std::nan("")}); }, "value 2 is NaN");
}

TEST(ValidateTau, NamesWhatIndexAndValue) {
  std::vector<float> tau(10, 0.5f);
  validate_tau(tau, "ok");
  tau[7] = 1.5f;
  expect_error_containing([&] { validate_tau(tau, "tau for segment 2"); },
                          "tau for segment 2: value 7 is 1.5, outside [0, 1]");
  tau[7] = -0.25f;
  expect_error_containing([&] { validate_tau(tau, "tau for segment 2"); }, "value 7 is -0.25, outside [0, 1]");
  tau[7] = std::numeric_limits<float>::infinity();
  expect_error_containing([&] { validate_tau(tau, "x"); }, "x: value 7 is inf, outside [0, 1]");
  tau[7] = std::nanf("");
  expect_error_containing([&] { validate_tau(tau, "tau for segment 2"); },
                          "tau for segment 2: value 7 is NaN, not a number in [0, 1]");
  expect_error_containing([] { validate_tau({}, "tau for segment 0"); }, "tau for segment 0: no values");
  // Exactly 0 and 1 are inside; order is free.
  validate_tau(std::vector<float>{1.0f, 0.0f, 1.0f}, "bounds");
}

TEST(ParseTauSpec, EveryForm) {
  EXPECT_EQ(parse_tau_spec("61"), tau_uniform(61));
  EXPECT_EQ(parse_tau_spec(" 61 "), tau_uniform(61));
  EXPECT_EQ(parse_tau_spec("uniform:5"), tau_uniform(5));
  EXPECT_EQ(parse_tau_spec("list:0,0.25,1"), (std::vector<float>{0.0f, 0.25f, 1.0f}));
  EXPECT_EQ(parse_tau_spec("list: 1, 0.5 ,0"), (std::vector<float>{1.0f, 0.5f, 0.0f}));
  EXPECT_EQ(parse_tau_spec("list:1e-1"), std::vector<float>{0.1f});
  EXPECT_EQ(parse_tau_spec("speed:2@61"), tau_speed(61, 2.0));
  EXPECT_EQ(parse_tau_spec("speed:0.5@61").size(), 121u);
  EXPECT_EQ(parse_tau_spec("dense-start:20:1.2"), tau_dense_start(20, 1.2));
  EXPECT_EQ(parse_tau_spec("dense-end:20:1.2"), tau_dense_end(20, 1.2));
  const SpeedPoint points[] = {{0.0, 1.0}, {0.5, 1.0}, {0.5001, 3.0}, {1.0, 3.0}};
  EXPECT_EQ(parse_tau_spec("curve:0=1,0.5=1,0.5001=3,1=3@401"), tau_speed_curve(points, 401));
  EXPECT_EQ(parse_tau_spec("duration:2@30"), tau_uniform(61));
  EXPECT_EQ(parse_tau_spec("duration:1.5@24"), tau_uniform(37));
}

TEST(ParseTauSpec, MalformedSpecsSayWhatIsWrong) {
  expect_spec_error("", "the spec is empty");
  expect_spec_error("   ", "the spec is empty");
  expect_spec_error("abc", "\"abc\" is neither a frame count nor a known form");
  expect_spec_error("-3", "\"-3\" is neither a frame count nor a known form");
  expect_spec_error("12x", "neither a frame count nor a known form");
  expect_spec_error("0", "tau_uniform: frames is 0");
  expect_spec_error("wobble:3", "unknown form \"wobble\"");
  expect_spec_error("uniform:", "frame count is missing");
  expect_spec_error("uniform:12x", "frame count \"12x\" is not a whole number");
  expect_spec_error("uniform:2.5", "frame count \"2.5\" is not a whole number");
  expect_spec_error("uniform:-3", "frame count \"-3\" is not a whole number");
  expect_spec_error("uniform:99999999999", "frame count \"99999999999\" is too large");
  expect_spec_error("uniform:20000000", "over the 10000000 limit");
  expect_spec_error("list:", "the list is empty");
  expect_spec_error("list:0,,1", "list value 1 is missing");
  expect_spec_error("list:0,abc", "list value 1 \"abc\" is not a number");
  expect_spec_error("list:0,0.5x", "list value 1 \"0.5x\" is not a number");
  expect_spec_error("list:0,1.5", "tau_explicit: value 1 is 1.5, outside [0, 1]");
  expect_spec_error("list:nan", "list value 0 \"nan\" is not a finite number");
  expect_spec_error("list:1e999", "list value 0 \"1e999\" is out of range");
  expect_spec_error("speed:2", "missing '@N'");
  expect_spec_error("speed:2@61@3", "more than one '@'");
  expect_spec_error("speed:x@61", "speed \"x\" is not a number");
  expect_spec_error("speed:@61", "speed is missing");
  expect_spec_error("speed:2@", "base frame count is missing");
  expect_spec_error("speed:0@61", "tau_speed: speed is 0, needs a finite value > 0");
  expect_spec_error("speed:inf@61", "speed \"inf\" is not a finite number");
  expect_spec_error("dense-start:10", "expected N:Q (frames and ratio), got 1 field(s)");
  expect_spec_error("dense-end:10:1:3", "expected N:Q (frames and ratio), got 3 field(s)");
  expect_spec_error("dense-start:10:0", "tau_dense_start: ratio is 0");
  expect_spec_error("dense-end:ten:2", "frame count \"ten\" is not a whole number");
  expect_spec_error("dense-end:10:q", "ratio \"q\" is not a number");
  expect_spec_error("curve:0=1,1=2", "missing '@N'");
  expect_spec_error("curve:@10", "the curve has no points");
  expect_spec_error("curve:0=1,1@10", "curve point 1 \"1\" is not TAU=SPEED");
  expect_spec_error("curve:0=1,1=@10", "curve point 1 speed is missing");
  expect_spec_error("curve:0=1,x=2@10", "curve point 1 tau \"x\" is not a number");
  expect_spec_error("curve:0=1,0.5=2@10", "the last point's tau is 0.5, must be 1");
  expect_spec_error("curve:0=1,1=-1@10", "point 1 speed is -1");
  expect_spec_error("curve:0=1,1=1@0", "tau_speed_curve: frames is 0");
  expect_spec_error("duration:2", "missing '@FPS'");
  expect_spec_error("duration:2@0", "tau_from_duration: fps is 0");
  expect_spec_error("duration:-1@30", "seconds is -1");
  expect_spec_error("duration:2s@30", "seconds \"2s\" is not a number");
  expect_spec_error("duration:1e9@30", "over the 10000000 limit");
}

}  // namespace
}  // namespace toho
