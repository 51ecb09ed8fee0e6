#pragma once
// A request's figures that the model's envelope bounds (include/toho/model_envelope.hpp,
// docs/WEIGHTS.md), and the warnings for those outside it.
#include <array>
#include <span>
#include <string>
#include <vector>

#include "toho/model_envelope.hpp"
#include "toho/object.hpp"
#include "toho/rotation.hpp"

namespace toho::runtime {

struct RequestFigures {
  double object_distance = 0;  // m, horizontal, from the canonical origin
  double object_azimuth = 0;   // degrees, atan2(x, z): positive toward the person's left
  double object_height = 0;    // m, the lowest posed point above the floor y = 0
  double object_size = 0;      // m, the longest side of the object-local points' box
};

// rotation and translation: the object's initial pose in the request's canonical frame.
RequestFigures request_figures(const ObjectShape& object, const Matrix3& rotation,
                               const std::array<float, 3>& translation);

// One line per figure outside its range, and one per shape component outside `betas`, e.g.
// "object_distance 10.00 m is outside the model's envelope [0.40, 4.00] m".
std::vector<std::string> envelope_warnings(const ModelEnvelope& envelope, const RequestFigures& figures,
                                           std::span<const float> betas);

}  // namespace toho::runtime
