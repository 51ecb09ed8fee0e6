#include "toho/scene_support.hpp"

#include <algorithm>

#include "runtime/object/posed_bounds.hpp"

namespace toho {

std::optional<SupportBox> support_under(const ObjectShape& object, const Matrix3& rotation,
                                        const std::array<float, 3>& translation) {
  // The geometry an export draws: the mesh, or the point cloud.
  const std::vector<float>& drawn = object.is_point_cloud() ? object.points : object.vertices;
  if (drawn.empty()) return std::nullopt;
  const object::Bounds posed = object::posed_bounds(drawn, rotation, translation);
  const auto lowest = static_cast<float>(posed.min[1]);
  if (!(lowest >= kSupportMinHeight)) return std::nullopt;
  SupportBox box;
  box.min[1] = 0.0f;
  box.max[1] = lowest;
  for (const int axis : {0, 2}) {
    const double centre = 0.5 * (posed.min[axis] + posed.max[axis]);
    const double half = std::max(0.5 * (posed.max[axis] - posed.min[axis]) + kSupportMargin, 0.5 * kSupportMinSide);
    box.min[axis] = static_cast<float>(centre - half);
    box.max[axis] = static_cast<float>(centre + half);
  }
  return box;
}

}  // namespace toho
