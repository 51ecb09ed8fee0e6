#pragma once
// Host-side rotation conversions for inputs and exports: axis-angle (SMPL-X's and AMASS's
// pose format), row-major 3x3 matrices and docs/MODEL.md's 6D rows convention.
#include <array>

namespace toho {

using Matrix3 = std::array<float, 9>;    // row-major
using AxisAngle = std::array<float, 3>;  // unit axis times the angle in radians

Matrix3 rotation_from_axis_angle(const AxisAngle& axis_angle);
// The angle is in [0, π]; near π the axis comes from the matrix's symmetric part.
AxisAngle axis_angle_from_rotation(const Matrix3& rotation);
// The first two rows (docs/MODEL.md, "Conventions").
std::array<float, 6> rot6d_from_rotation(const Matrix3& rotation);

}  // namespace toho
