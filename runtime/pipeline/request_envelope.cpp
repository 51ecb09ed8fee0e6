#include "runtime/pipeline/request_envelope.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string_view>

#include "runtime/object/posed_bounds.hpp"

namespace toho::runtime {
namespace {

constexpr double kDegreesPerRadian = 180.0 / 3.14159265358979323846;

std::string fixed(double value, int decimals) {
  char text[64];
  std::snprintf(text, sizeof text, "%.*f", decimals, value);
  return text;
}

// "<what> <value> <unit> is outside the model's envelope [<min>, <max>] <unit>", with two
// decimals, or as many more (up to 6) as it takes for the value not to read as the bound it
// passed: 0.0596 beside [0.06, ...], not 0.06.
std::string outside(const std::string& what, double value, const EnvelopeRange& range, const std::string& unit) {
  const double bound = value < range.min ? range.min : range.max;
  int decimals = 2;
  while (decimals < 6 && fixed(value, decimals) == fixed(bound, decimals)) ++decimals;
  const std::string suffix = unit.empty() ? "" : " " + unit;
  return what + " " + fixed(value, decimals) + suffix + " is outside the model's envelope [" +
         fixed(range.min, decimals) + ", " + fixed(range.max, decimals) + "]" + suffix;
}

}  // namespace

RequestFigures request_figures(const ObjectShape& object, const Matrix3& rotation,
                               const std::array<float, 3>& translation) {
  RequestFigures f;
  f.object_distance = std::hypot(double{translation[0]}, double{translation[2]});
  f.object_azimuth = std::atan2(double{translation[0]}, double{translation[2]}) * kDegreesPerRadian;
  f.object_height = object::posed_bounds(object.points, rotation, translation).min[1];
  const object::Bounds local = object::posed_bounds(object.points);
  for (int axis = 0; axis < 3; ++axis) f.object_size = std::max(f.object_size, local.max[axis] - local.min[axis]);
  return f;
}

std::vector<std::string> envelope_warnings(const ModelEnvelope& envelope, const RequestFigures& figures,
                                           std::span<const float> betas) {
  // The figures in kEnvelopeFields' order; betas, the last field, are checked one by one below.
  static_assert(std::string_view(kEnvelopeFields[0].key) == "object_distance" &&
                std::string_view(kEnvelopeFields[1].key) == "object_azimuth" &&
                std::string_view(kEnvelopeFields[2].key) == "object_height" &&
                std::string_view(kEnvelopeFields[3].key) == "object_size" &&
                std::string_view(kEnvelopeFields[4].key) == "betas");
  const double values[] = {figures.object_distance, figures.object_azimuth, figures.object_height, figures.object_size};
  std::vector<std::string> out;
  for (size_t i = 0; i < std::size(values); ++i) {
    const EnvelopeField& field = kEnvelopeFields[i];
    const auto& range = envelope.*(field.range);
    if (range && !range->contains(values[i])) out.push_back(outside(field.key, values[i], *range, field.unit));
  }
  if (envelope.betas) {
    for (size_t k = 0; k < betas.size(); ++k) {
      if (!envelope.betas->contains(betas[k])) {
        out.push_back(outside("betas[" + std::to_string(k) + "]", betas[k], *envelope.betas, ""));
      }
    }
  }
  return out;
}

}  // namespace toho::runtime
