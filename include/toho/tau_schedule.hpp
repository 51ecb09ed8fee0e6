#pragma once
// Tau schedules: the time coordinates, in [0, 1] per motion segment, at which the motion
// inbetweener (an implicit neural representation) is evaluated. Any tau vector is valid, so
// frame rate and speed are chosen here rather than in the network (TOHO, Fig. 4):
//   uniform      i / (frames - 1), the network's native schedule
//   speed        a speed factor S samples (base_frames - 1) / S intervals uniformly
//   dense_start  intervals grow geometrically: slow start, fast end (Fig. 4c)
//   dense_end    the mirror image: fast start, slow end (Fig. 4d)
//   speed_curve  a piecewise-linear speed v(tau); frames equally spaced in time
// Every function returns a schedule that starts at 0 and, with two or more frames, ends at
// exactly 1.0f, and throws toho::Error naming the offending argument.
#include <cstdint>
#include <span>
#include <string_view>
#include <vector>

namespace toho {

// A guard against requests that would allocate gigabytes: 10^7 frames is over 3 days at 30 fps.
inline constexpr uint32_t max_tau_frames = 10'000'000;

// frames >= 1; frames == 1 gives {0}.
std::vector<float> tau_uniform(uint32_t frames);

// round(seconds * fps) + 1 uniform frames, both endpoints included (2 s at 30 fps is 61 frames).
std::vector<float> tau_from_duration(double seconds, double fps);

// round((base_frames - 1) / speed) + 1 uniform frames, at least 2: speed 2 plays the segment in
// half the frames.
std::vector<float> tau_speed(uint32_t base_frames, double speed);

// Intervals between consecutive tau form a geometric sequence of ratio `ratio` (> 0, finite):
// ratio > 1 puts the small intervals at the start. ratio == 1 is uniform.
std::vector<float> tau_dense_start(uint32_t frames, double ratio);
// The mirror image of tau_dense_start: tau -> 1 - tau, reversed; ratio > 1 puts the small
// intervals at the end.
std::vector<float> tau_dense_end(uint32_t frames, double ratio);

// One knot of a piecewise-linear relative speed v(tau).
struct SpeedPoint {
  double tau;
  double speed;
};

// `frames` tau values equally spaced in time, where the time to reach tau is the integral of
// 1 / v(s) from 0 to tau, so tau advances faster where the speed is higher. The knots' tau must
// be strictly increasing from exactly 0 to exactly 1, the speeds finite and > 0.
std::vector<float> tau_speed_curve(std::span<const SpeedPoint> points, uint32_t frames);

// Caller-chosen values: non-empty, each in [0, 1], any order.
std::vector<float> tau_explicit(std::span<const double> values);

// Throws unless tau is non-empty and every value is in [0, 1] (NaN is rejected). Order is free.
// `what` names the schedule in the message, e.g. "tau for segment 2: value 7 is 1.5, outside [0, 1]".
void validate_tau(std::span<const float> tau, std::string_view what);

// The text form used by CLI flags and request files:
//   N  or  uniform:N            tau_uniform(N)
//   list:0,0.25,1               tau_explicit
//   speed:S@N                   tau_speed(N, S)
//   dense-start:N:Q             tau_dense_start(N, Q)
//   dense-end:N:Q               tau_dense_end(N, Q)
//   curve:T0=V0,T1=V1,...@N     tau_speed_curve
//   duration:SECONDS@FPS        tau_from_duration
// Spaces around numbers are ignored; each number must be one whole token. A malformed spec
// throws one toho::Error quoting the spec, saying what is wrong and listing these forms.
std::vector<float> parse_tau_spec(std::string_view spec);

}  // namespace toho
