#pragma once
// Picks the marker vertices of the procedural body from its finished mesh: the right palm and
// fingertips for stage 4, the eight sole points for the contact head.
#include <span>
#include <vector>

#include "runtime/body/procedural/body_skeleton.hpp"
#include "runtime/body/procedural/vec3.hpp"
#include "toho/body.hpp"

namespace toho::body::procedural {

struct SkinnedSurface {
  std::span<const Vec3> positions;
  std::span<const Vec3> normals;    // unit, outward
  std::span<const double> weights;  // vertices x kBodyJoints
};

MarkerTable find_markers(const SkinnedSurface& surface, const Skeleton& skeleton);

}  // namespace toho::body::procedural
