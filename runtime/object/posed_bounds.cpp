#include "runtime/object/posed_bounds.hpp"

#include <algorithm>
#include <limits>

namespace toho::object {

Bounds posed_bounds(std::span<const float> points, const Matrix3& rotation, const std::array<float, 3>& translation) {
  Bounds b;
  b.min.fill(std::numeric_limits<double>::infinity());
  b.max.fill(-std::numeric_limits<double>::infinity());
  for (size_t i = 0; i + 2 < points.size(); i += 3) {
    for (int row = 0; row < 3; ++row) {
      const double x = double{rotation[3 * row]} * points[i] + double{rotation[3 * row + 1]} * points[i + 1] +
                       double{rotation[3 * row + 2]} * points[i + 2] + translation[row];
      b.min[row] = std::min(b.min[row], x);
      b.max[row] = std::max(b.max[row], x);
    }
  }
  return b;
}

}  // namespace toho::object
