#pragma once
// What the object starts on, for the exported scene (docs/EXPORTS.md, "The support"): the
// engine knows only the object's initial pose, not the table under it, so an export can stand
// a box there instead of leaving the object in the air until it is taken.
#include <array>
#include <optional>

#include "toho/object.hpp"
#include "toho/rotation.hpp"

namespace toho {

// An axis-aligned box in the world frame (y up, metres).
struct SupportBox {
  std::array<float, 3> min{}, max{};
};

inline constexpr float kSupportMinHeight = 0.02f;  // an object lower than this above y = 0 is on the floor
inline constexpr float kSupportMargin = 0.15f;     // the top's overhang around the object, each side
inline constexpr float kSupportMinSide = 0.4f;     // the top's smallest side along x and z

// The box under `object` at its initial pose (world rotation, row-major, and translation): from
// the floor y = 0 up to the object's lowest point, its footprint the object's xz bounding box
// grown by kSupportMargin on each side and at least kSupportMinSide, centred under the object.
// Measured on the mesh's vertices (a point cloud's points). None when the lowest point is less
// than kSupportMinHeight above the floor.
std::optional<SupportBox> support_under(const ObjectShape& object, const Matrix3& rotation,
                                        const std::array<float, 3>& translation);

}  // namespace toho
