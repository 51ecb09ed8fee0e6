#pragma once
// The model's envelope (docs/WEIGHTS.md, "The envelope"): per request figure, the range its
// training data covered. A request outside it still runs; the Generator adds a warning.
// Figures are in the request's canonical frame: origin the start pelvis on the ground, +z the
// start facing, y up, +x the person's left.
#include <optional>

namespace toho {

// A closed range of finite numbers, min <= max.
struct EnvelopeRange {
  double min = 0, max = 0;
  bool contains(double value) const { return value >= min && value <= max; }
};

struct ModelEnvelope {
  std::optional<EnvelopeRange> object_distance;  // m: horizontal distance from the origin to the object's translation
  std::optional<EnvelopeRange> object_azimuth;   // degrees: atan2(x, z) of the object's translation, + to the left
  std::optional<EnvelopeRange> object_height;    // m: the object's lowest point (initial pose) above the floor y = 0
  std::optional<EnvelopeRange> object_size;      // m: the longest side of the object-local points' bounding box
  std::optional<EnvelopeRange> betas;            // every shape component
};

// The manifest's keys, in this order, with the unit its warnings print ("" for none).
struct EnvelopeField {
  const char* key;
  std::optional<EnvelopeRange> ModelEnvelope::*range;
  const char* unit;
};
inline constexpr EnvelopeField kEnvelopeFields[] = {
    {"object_distance", &ModelEnvelope::object_distance, "m"},
    {"object_azimuth", &ModelEnvelope::object_azimuth, "degrees"},
    {"object_height", &ModelEnvelope::object_height, "m"},
    {"object_size", &ModelEnvelope::object_size, "m"},
    {"betas", &ModelEnvelope::betas, ""},
};

}  // namespace toho
