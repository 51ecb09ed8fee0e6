#pragma once
// The axis-aligned box of an object's points at a pose: what the envelope's height and size
// figures and the exported scene's support are measured from.
#include <array>
#include <span>

#include "toho/rotation.hpp"

namespace toho::object {

struct Bounds {
  std::array<double, 3> min{}, max{};
};

// `points` (N x 3, N >= 1, object-local) rotated by `rotation` (row-major) and moved by
// `translation`, in double. The identity pose gives the object-local box.
Bounds posed_bounds(std::span<const float> points, const Matrix3& rotation = {1, 0, 0, 0, 1, 0, 0, 0, 1},
                    const std::array<float, 3>& translation = {});

}  // namespace toho::object
