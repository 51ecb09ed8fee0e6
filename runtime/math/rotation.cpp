#include "toho/rotation.hpp"

#include <algorithm>
#include <cmath>

namespace toho {

Matrix3 rotation_from_axis_angle(const AxisAngle& r) {
  const double angle = std::sqrt(double{r[0]} * r[0] + double{r[1]} * r[1] + double{r[2]} * r[2]);
  if (angle < 1e-12) return {1, 0, 0, 0, 1, 0, 0, 0, 1};
  const double x = r[0] / angle, y = r[1] / angle, z = r[2] / angle;
  const double c = std::cos(angle), s = std::sin(angle), t = 1 - c;
  const double m[9] = {t * x * x + c,     t * x * y - s * z, t * x * z + s * y, t * x * y + s * z, t * y * y + c,
                       t * y * z - s * x, t * x * z - s * y, t * y * z + s * x, t * z * z + c};
  Matrix3 out;
  std::transform(m, m + 9, out.begin(), [](double v) { return static_cast<float>(v); });
  return out;
}

AxisAngle axis_angle_from_rotation(const Matrix3& m) {
  const double cos_angle = std::clamp((double{m[0]} + m[4] + m[8] - 1.0) / 2.0, -1.0, 1.0);
  double axis[3] = {double{m[7]} - m[5], double{m[2]} - m[6], double{m[3]} - m[1]};  // 2 sin(angle) · axis
  const double sin2 = std::sqrt(axis[0] * axis[0] + axis[1] * axis[1] + axis[2] * axis[2]);
  // atan2 keeps the angle accurate at both ends, where acos of the trace loses digits.
  const double angle = std::atan2(sin2 / 2.0, cos_angle);
  if (angle < 1e-6) return {0, 0, 0};
  if (angle > 3.0 || sin2 < 1e-6) {
    // Near π the antisymmetric part vanishes. The symmetric part less cos(angle)·I is
    // (1 - cos) a aᵀ: its column with the largest diagonal, normalized, is ±a; the
    // antisymmetric part, small but still signed, fixes the sign.
    auto s = [&](int i, int k) { return 0.5 * (double{m[3 * i + k]} + m[3 * k + i]) - (i == k ? cos_angle : 0.0); };
    const int k = s(0, 0) >= s(1, 1) && s(0, 0) >= s(2, 2) ? 0 : (s(1, 1) >= s(2, 2) ? 1 : 2);
    double col[3] = {s(0, k), s(1, k), s(2, k)};
    const double n = std::sqrt(col[0] * col[0] + col[1] * col[1] + col[2] * col[2]);
    for (double& c : col) c /= n;
    if (col[0] * axis[0] + col[1] * axis[1] + col[2] * axis[2] < 0) {
      for (double& c : col) c = -c;
    }
    return {static_cast<float>(col[0] * angle), static_cast<float>(col[1] * angle), static_cast<float>(col[2] * angle)};
  }
  const double scale = angle / sin2;
  return {static_cast<float>(axis[0] * scale), static_cast<float>(axis[1] * scale),
          static_cast<float>(axis[2] * scale)};
}

std::array<float, 6> rot6d_from_rotation(const Matrix3& m) { return {m[0], m[1], m[2], m[3], m[4], m[5]}; }

}  // namespace toho
