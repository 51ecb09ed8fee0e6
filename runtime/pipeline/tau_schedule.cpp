#include "toho/tau_schedule.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstddef>
#include <string>
#include <system_error>

#include "runtime/math/shortest_number.hpp"
#include "toho/error.hpp"

namespace toho {
namespace {

using runtime::shortest_text;

[[noreturn]] void fail(std::string_view function, const std::string& what) {
  throw Error(std::string(function) + ": " + what);
}

void check_frames(uint32_t frames, uint32_t minimum, std::string_view function) {
  if (frames < minimum) {
    fail(function, "frames is " + std::to_string(frames) + ", needs at least " + std::to_string(minimum));
  }
  if (frames > max_tau_frames) {
    fail(function, "frames is " + std::to_string(frames) + ", over the " + std::to_string(max_tau_frames) + " limit");
  }
}

void check_positive(double value, std::string_view name, std::string_view function) {
  if (!std::isfinite(value) || value <= 0) {
    fail(function, std::string(name) + " is " + shortest_text(value) + ", needs a finite value > 0");
  }
}

// A frame count computed in double (round(...) + 1), checked before it becomes an integer so that
// an infinite or huge count is an error, not undefined behaviour.
uint32_t checked_count(double count, std::string_view function, const std::string& from) {
  if (!(count <= max_tau_frames)) {
    fail(function,
         from + " gives " + shortest_text(count) + " frames, over the " + std::to_string(max_tau_frames) + " limit");
  }
  return static_cast<uint32_t>(count);
}

// One checker for float schedules and the caller's doubles: a double is checked before it is
// narrowed, since narrowing a value outside float's range is undefined.
template <typename T>
void check_values(std::span<const T> values, std::string_view what) {
  if (values.empty()) throw Error(std::string(what) + ": no values, a tau schedule needs at least one");
  // The message is built only for the value that fails: building it for every value was most
  // of the time of a 10^7-frame schedule (tau_spec_fuzz timed out on "uniform:10000000").
  const auto where = [&](size_t i) { return std::string(what) + ": value " + std::to_string(i) + " is "; };
  for (size_t i = 0; i < values.size(); ++i) {
    const T value = values[i];
    if (std::isnan(value)) throw Error(where(i) + "NaN, not a number in [0, 1]");
    if (value < 0 || value > 1) throw Error(where(i) + shortest_text(value) + ", outside [0, 1]");
  }
}

// Narrows a schedule computed in double; the endpoints are pinned because callers rely on them
// being exact.
std::vector<float> finish(const std::vector<double>& tau, std::string_view function) {
  std::vector<float> out(tau.size());
  for (size_t i = 0; i < tau.size(); ++i) out[i] = static_cast<float>(std::clamp(tau[i], 0.0, 1.0));
  out.front() = 0.0f;
  if (out.size() > 1) out.back() = 1.0f;
  validate_tau(out, function);
  return out;
}

// Geometric intervals in closed form: tau_i = (q^i - 1) / (q^m - 1), m = frames - 1. Written
// with expm1 so that q near 1 stays accurate and large q^m does not overflow.
std::vector<double> geometric(uint32_t frames, double ratio) {
  const double m = frames - 1;
  const double log_q = std::log(ratio);
  std::vector<double> tau(frames);
  double previous = 0;
  for (uint32_t index = 0; index < frames; ++index) {
    const double i = index;
    double value;
    if (log_q == 0) {
      value = i / m;
    } else if (log_q > 0) {
      // Divided through by q^m: q^(i - m) (1 - q^-i) / (1 - q^-m), every factor at most 1.
      value = std::exp((i - m) * log_q) * (std::expm1(-i * log_q) / std::expm1(-m * log_q));
    } else {
      value = std::expm1(i * log_q) / std::expm1(m * log_q);
    }
    // Rounding must not undo monotonicity where intervals fall below one ulp.
    previous = std::max(previous, value);
    tau[index] = previous;
  }
  return tau;
}

std::vector<float> dense(uint32_t frames, double ratio, bool at_start, std::string_view function) {
  check_frames(frames, 1, function);
  check_positive(ratio, "ratio", function);
  if (frames == 1) return finish({0.0}, function);
  std::vector<double> tau = geometric(frames, ratio);
  if (!at_start) {
    std::reverse(tau.begin(), tau.end());
    for (double& value : tau) value = 1 - value;
  }
  return finish(tau, function);
}

// One piece of the speed curve, from knot a to knot b, with v(x) = v_a + slope (x - a).
struct SpeedPiece {
  double a, b, v_a, slope;

  // Time to go from a to x: the integral of 1 / v, (1 / slope) ln(v(x) / v_a), written as
  // (x - a) / v_a * log1p(u) / u so that a constant or nearly constant speed is exact.
  double time_to(double x) const {
    const double distance = x - a;
    const double u = slope * distance / v_a;
    return distance / v_a * (u == 0 ? 1.0 : std::log1p(u) / u);
  }

  // The inverse: v(x) = v_a e^(slope t), so x - a = v_a t expm1(w) / w with w = slope t.
  double position_at(double time) const {
    const double w = slope * time;
    const double x = a + v_a * time * (w == 0 ? 1.0 : std::expm1(w) / w);
    return std::clamp(x, a, b);
  }
};

void check_speed_points(std::span<const SpeedPoint> points, std::string_view function) {
  if (points.size() < 2) {
    fail(function, std::to_string(points.size()) + " speed points, needs at least 2 (at tau 0 and tau 1)");
  }
  for (size_t i = 0; i < points.size(); ++i) {
    const std::string where = "point " + std::to_string(i);
    if (!std::isfinite(points[i].tau)) fail(function, where + " has tau " + shortest_text(points[i].tau));
    check_positive(points[i].speed, where + " speed", function);
    if (i > 0 && !(points[i].tau > points[i - 1].tau)) {
      fail(function, where + " has tau " + shortest_text(points[i].tau) + ", not above point " + std::to_string(i - 1) +
                         "'s " + shortest_text(points[i - 1].tau) + " (tau must be strictly increasing)");
    }
  }
  if (points.front().tau != 0)
    fail(function, "the first point's tau is " + shortest_text(points.front().tau) + ", must be 0");
  if (points.back().tau != 1)
    fail(function, "the last point's tau is " + shortest_text(points.back().tau) + ", must be 1");
}

// ---- the text form -----------------------------------------------------------------------

constexpr std::string_view accepted_forms =
    "N, uniform:N, list:T0,T1,..., speed:S@N, dense-start:N:Q, dense-end:N:Q, "
    "curve:T0=V0,T1=V1,...@N, duration:SECONDS@FPS";

std::string_view trim(std::string_view text) {
  const auto first = text.find_first_not_of(" \t");
  if (first == std::string_view::npos) return {};
  const auto last = text.find_last_not_of(" \t");
  return text.substr(first, last - first + 1);
}

std::string quoted(std::string_view text) { return "\"" + std::string(text) + "\""; }

// Parse errors carry only the problem; parse_tau_spec adds the spec and the accepted forms.
[[noreturn]] void bad(const std::string& problem) { throw Error(problem); }

double parse_number(std::string_view token, std::string_view name) {
  token = trim(token);
  if (token.empty()) bad(std::string(name) + " is missing");
  double value = 0;
  const auto [end, error] = std::from_chars(token.data(), token.data() + token.size(), value);
  if (error == std::errc::result_out_of_range) bad(std::string(name) + " " + quoted(token) + " is out of range");
  if (error != std::errc() || end != token.data() + token.size()) {
    bad(std::string(name) + " " + quoted(token) + " is not a number");
  }
  if (!std::isfinite(value)) bad(std::string(name) + " " + quoted(token) + " is not a finite number");
  return value;
}

uint32_t parse_count(std::string_view token, std::string_view name) {
  token = trim(token);
  if (token.empty()) bad(std::string(name) + " is missing");
  uint32_t value = 0;
  const auto [end, error] = std::from_chars(token.data(), token.data() + token.size(), value);
  if (error == std::errc::result_out_of_range) bad(std::string(name) + " " + quoted(token) + " is too large");
  if (error != std::errc() || end != token.data() + token.size()) {
    bad(std::string(name) + " " + quoted(token) + " is not a whole number");
  }
  return value;
}

std::vector<std::string_view> split(std::string_view text, char separator) {
  std::vector<std::string_view> parts;
  for (;;) {
    const auto at = text.find(separator);
    parts.push_back(text.substr(0, at));
    if (at == std::string_view::npos) return parts;
    text.remove_prefix(at + 1);
  }
}

// "BODY@TAIL", exactly one '@'.
std::pair<std::string_view, std::string_view> split_at_sign(std::string_view text, std::string_view tail_name) {
  const auto at = text.find('@');
  if (at == std::string_view::npos) bad("missing '@" + std::string(tail_name) + "'");
  if (text.find('@', at + 1) != std::string_view::npos) bad("more than one '@'");
  return {text.substr(0, at), text.substr(at + 1)};
}

std::vector<float> parse_list(std::string_view body) {
  if (trim(body).empty()) bad("the list is empty");
  std::vector<double> values;
  for (const std::string_view item : split(body, ',')) {
    values.push_back(parse_number(item, "list value " + std::to_string(values.size())));
  }
  return tau_explicit(values);
}

std::vector<float> parse_dense(std::string_view body, bool at_start) {
  const auto fields = split(body, ':');
  if (fields.size() != 2) bad("expected N:Q (frames and ratio), got " + std::to_string(fields.size()) + " field(s)");
  const uint32_t frames = parse_count(fields[0], "frame count");
  const double ratio = parse_number(fields[1], "ratio");
  return at_start ? tau_dense_start(frames, ratio) : tau_dense_end(frames, ratio);
}

std::vector<float> parse_curve(std::string_view body) {
  const auto [knots, count] = split_at_sign(body, "N");
  if (trim(knots).empty()) bad("the curve has no points");
  std::vector<SpeedPoint> points;
  for (const std::string_view knot : split(knots, ',')) {
    const std::string name = "curve point " + std::to_string(points.size());
    const auto equals = knot.find('=');
    if (equals == std::string_view::npos) bad(name + " " + quoted(trim(knot)) + " is not TAU=SPEED");
    points.push_back(
        {parse_number(knot.substr(0, equals), name + " tau"), parse_number(knot.substr(equals + 1), name + " speed")});
  }
  return tau_speed_curve(points, parse_count(count, "frame count"));
}

std::vector<float> parse_spec_body(std::string_view spec) {
  if (trim(spec).empty()) bad("the spec is empty");
  const auto colon = spec.find(':');
  if (colon == std::string_view::npos) {
    const std::string_view token = trim(spec);
    if (token.find_first_not_of("0123456789") != std::string_view::npos) {
      bad(quoted(token) + " is neither a frame count nor a known form");
    }
    return tau_uniform(parse_count(token, "frame count"));
  }
  const std::string_view kind = trim(spec.substr(0, colon));
  const std::string_view body = spec.substr(colon + 1);
  if (kind == "uniform") return tau_uniform(parse_count(body, "frame count"));
  if (kind == "list") return parse_list(body);
  if (kind == "speed") {
    const auto [speed, frames] = split_at_sign(body, "N");
    return tau_speed(parse_count(frames, "base frame count"), parse_number(speed, "speed"));
  }
  if (kind == "dense-start") return parse_dense(body, true);
  if (kind == "dense-end") return parse_dense(body, false);
  if (kind == "curve") return parse_curve(body);
  if (kind == "duration") {
    const auto [seconds, fps] = split_at_sign(body, "FPS");
    return tau_from_duration(parse_number(seconds, "seconds"), parse_number(fps, "fps"));
  }
  bad("unknown form " + quoted(kind));
}

}  // namespace

std::vector<float> tau_uniform(uint32_t frames) {
  check_frames(frames, 1, "tau_uniform");
  std::vector<float> tau(frames, 0.0f);
  const double last = frames - 1;
  for (uint32_t i = 1; i < frames; ++i) tau[i] = static_cast<float>(i / last);
  validate_tau(tau, "tau_uniform");
  return tau;
}

std::vector<float> tau_from_duration(double seconds, double fps) {
  constexpr std::string_view function = "tau_from_duration";
  check_positive(seconds, "seconds", function);
  check_positive(fps, "fps", function);
  const double frames = std::round(seconds * fps) + 1;
  return tau_uniform(checked_count(frames, function, shortest_text(seconds) + " s at " + shortest_text(fps) + " fps"));
}

std::vector<float> tau_speed(uint32_t base_frames, double speed) {
  constexpr std::string_view function = "tau_speed";
  check_frames(base_frames, 1, function);
  check_positive(speed, "speed", function);
  const double frames = std::max(2.0, std::round((base_frames - 1) / speed) + 1);
  return tau_uniform(checked_count(
      frames, function, "speed " + shortest_text(speed) + " on " + std::to_string(base_frames) + " base frames"));
}

std::vector<float> tau_dense_start(uint32_t frames, double ratio) {
  return dense(frames, ratio, true, "tau_dense_start");
}

std::vector<float> tau_dense_end(uint32_t frames, double ratio) { return dense(frames, ratio, false, "tau_dense_end"); }

std::vector<float> tau_speed_curve(std::span<const SpeedPoint> points, uint32_t frames) {
  constexpr std::string_view function = "tau_speed_curve";
  check_speed_points(points, function);
  check_frames(frames, 1, function);

  std::vector<SpeedPiece> pieces;
  std::vector<double> start_time{0.0};  // time at which each piece begins, then the total
  for (size_t i = 0; i + 1 < points.size(); ++i) {
    const SpeedPoint& p = points[i];
    const SpeedPoint& q = points[i + 1];
    const SpeedPiece piece{p.tau, q.tau, p.speed, (q.speed - p.speed) / (q.tau - p.tau)};
    pieces.push_back(piece);
    start_time.push_back(start_time.back() + piece.time_to(piece.b));
  }
  const double total = start_time.back();
  if (!std::isfinite(total) || !(total > 0)) {
    fail(function, "the time to traverse the curve is " + shortest_text(total) + "; the speeds are too extreme");
  }

  std::vector<double> tau(frames, 0.0);
  size_t piece = 0;
  for (uint32_t i = 1; i < frames; ++i) {
    const double time = total * (static_cast<double>(i) / (frames - 1));
    // Targets increase with i, so the piece index only moves forward.
    while (piece + 1 < pieces.size() && time > start_time[piece + 1]) ++piece;
    const SpeedPiece& current = pieces[piece];
    const double local = std::clamp(time - start_time[piece], 0.0, start_time[piece + 1] - start_time[piece]);
    tau[i] = std::max(tau[i - 1], current.position_at(local));
  }
  return finish(tau, function);
}

std::vector<float> tau_explicit(std::span<const double> values) {
  check_values(values, "tau_explicit");
  std::vector<float> tau(values.size());
  for (size_t i = 0; i < values.size(); ++i) tau[i] = static_cast<float>(values[i]);
  validate_tau(tau, "tau_explicit");
  return tau;
}

void validate_tau(std::span<const float> tau, std::string_view what) { check_values(tau, what); }

std::vector<float> parse_tau_spec(std::string_view spec) {
  try {
    return parse_spec_body(spec);
  } catch (const Error& e) {
    throw Error("tau spec " + quoted(spec) + ": " + e.what() + "; accepted forms: " + std::string(accepted_forms));
  }
}

}  // namespace toho
