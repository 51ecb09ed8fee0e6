#pragma once
// Best-fit rotation between two small point sets on the host: the same algorithm and
// arithmetic order as kernels/object/kabsch.glsl (Horn's quaternion, eight Jacobi sweeps, fp32).
#include <array>
#include <cmath>

#include "toho/rotation.hpp"  // toho::Matrix3, the one 3x3 type (row-major)

namespace toho::runtime {

using Matrix4f = std::array<float, 16>;  // row-major

inline void jacobi_rotate(Matrix4f& a, Matrix4f& v, int p, int q) {
  const float apq = a[4 * p + q];
  if (std::fabs(apq) < 1e-30f) return;
  const float theta = (a[4 * q + q] - a[4 * p + p]) / (2.0f * apq);
  const float sign = theta > 0.0f ? 1.0f : (theta < 0.0f ? -1.0f : 0.0f);
  const float t = sign / (std::fabs(theta) + std::sqrt(theta * theta + 1.0f)) + (theta == 0.0f ? 1.0f : 0.0f);
  const float c = 1.0f / std::sqrt(t * t + 1.0f);
  const float s = t * c;
  for (int k = 0; k < 4; ++k) {
    const float akp = a[4 * k + p], akq = a[4 * k + q];
    a[4 * k + p] = c * akp - s * akq;
    a[4 * k + q] = s * akp + c * akq;
  }
  for (int k = 0; k < 4; ++k) {
    const float apk = a[4 * p + k], aqk = a[4 * q + k];
    a[4 * p + k] = c * apk - s * aqk;
    a[4 * q + k] = s * apk + c * aqk;
  }
  for (int k = 0; k < 4; ++k) {
    const float vkp = v[4 * k + p], vkq = v[4 * k + q];
    v[4 * k + p] = c * vkp - s * vkq;
    v[4 * k + q] = s * vkp + c * vkq;
  }
}

// The rotation R minimizing Σ |a_i - R b_i|^2, given S = Σ b_i a_i^T (row-major).
inline Matrix3 best_rotation(const Matrix3& s) {
  const float sxx = s[0], sxy = s[1], sxz = s[2], syx = s[3], syy = s[4], syz = s[5], szx = s[6], szy = s[7],
              szz = s[8];
  Matrix4f a = {sxx + syy + szz, syz - szy,       szx - sxz,        sxy - syx,  //
                syz - szy,       sxx - syy - szz, sxy + syx,        szx + sxz,  //
                szx - sxz,       sxy + syx,       -sxx + syy - szz, syz + szy,  //
                sxy - syx,       szx + sxz,       syz + szy,        -sxx - syy + szz};
  Matrix4f v = {1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1};
  for (int sweep = 0; sweep < 8; ++sweep) {
    jacobi_rotate(a, v, 0, 1);
    jacobi_rotate(a, v, 0, 2);
    jacobi_rotate(a, v, 0, 3);
    jacobi_rotate(a, v, 1, 2);
    jacobi_rotate(a, v, 1, 3);
    jacobi_rotate(a, v, 2, 3);
  }
  int best = 0;
  for (int k = 1; k < 4; ++k) {
    if (a[5 * k] > a[5 * best]) best = k;
  }
  float q[4] = {v[best], v[4 + best], v[8 + best], v[12 + best]};
  const float n = std::sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
  for (float& x : q) x /= n;
  const float w = q[0], x = q[1], y = q[2], z = q[3];
  return {1.0f - 2.0f * (y * y + z * z), 2.0f * (x * y - z * w),        2.0f * (x * z + y * w),
          2.0f * (x * y + z * w),        1.0f - 2.0f * (x * x + z * z), 2.0f * (y * z - x * w),
          2.0f * (x * z - y * w),        2.0f * (y * z + x * w),        1.0f - 2.0f * (x * x + y * y)};
}

}  // namespace toho::runtime
