#include "cli/request_spec.hpp"

#include <cmath>
#include <sstream>

#include "cli/commands.hpp"
#include "runtime/math/shortest_number.hpp"

namespace toho::cli {

using runtime::shortest_text;

ResolvedSegment resolve_segment(const RequestSpec::Segment& segment, double fps, const std::string& what) {
  constexpr double kDefaultSeconds = 3.15;  // the default model's training segments
  ResolvedSegment r;
  std::ostringstream spec;
  try {
    if (segment.tau) {
      r.tau = parse_tau_spec(*segment.tau);
      r.spec = *segment.tau;
      // Its time: given, else what duration:S@F says, else its frames at fps.
      r.seconds = static_cast<double>(std::max<size_t>(r.tau.size(), 2) - 1) / fps;
      const auto at = segment.tau->find('@');
      if (segment.tau->rfind("duration:", 0) == 0 && at != std::string::npos) {
        r.seconds = static_cast<double>(r.tau.size() - 1) / std::stod(segment.tau->substr(at + 1));
      }
    } else if (segment.frames) {
      r.tau = tau_uniform(*segment.frames);
      spec << "uniform:" << *segment.frames;
      r.spec = spec.str();
      r.seconds = static_cast<double>(std::max<uint32_t>(*segment.frames, 2) - 1) / fps;
    } else {
      const double seconds = segment.duration.value_or(kDefaultSeconds);
      r.tau = tau_from_duration(seconds, fps);
      spec << "duration:" << shortest_text(seconds) << "@" << shortest_text(fps);
      r.spec = spec.str();
      r.seconds = seconds;
    }
  } catch (const Error& e) {
    throw UsageError(what + ": " + e.what());
  }
  if (segment.duration) r.seconds = *segment.duration;
  if (!(r.seconds > 0) || !std::isfinite(r.seconds)) throw UsageError(what + ": the duration must be > 0 seconds");
  return r;
}

void check_rotation_angle(const std::array<float, 3>& axis_angle, const std::string& where) {
  const double angle = std::sqrt(double{axis_angle[0]} * axis_angle[0] + double{axis_angle[1]} * axis_angle[1] +
                                 double{axis_angle[2]} * axis_angle[2]);
  if (!(angle <= kMaxRotationAngle)) {
    throw UsageError(where + ": an angle of " + runtime::shortest_text(angle) + " rad is over the " +
                     std::to_string(static_cast<int>(kMaxRotationAngle)) + " rad limit");
  }
}

bool is_object_scale(double scale) {
  const auto as_float = static_cast<float>(scale);
  return as_float > 0 && std::isfinite(as_float);
}

}  // namespace toho::cli
