#pragma once
// Scalar math of the inbetweener's host side and of the cpu backend, the same formulas as
// kernels/inr/time_embedding.glsl and kernels/common/rotation.glsl.
#include <array>
#include <cmath>

#include "toho/rotation.hpp"  // toho::Matrix3, the one 3x3 type (row-major)

namespace toho::runtime {

using Quaternion = std::array<float, 4>;  // x, y, z, w

// A · B, row-major, each entry summed over k = 0, 1, 2 in that order.
inline Matrix3 multiply(const Matrix3& a, const Matrix3& b) {
  Matrix3 c{};
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j)
      for (int k = 0; k < 3; ++k) c[3 * i + j] += a[3 * i + k] * b[3 * k + j];
  return c;
}

// Feature `feature` of γ(τ), with the phase reduced exactly to [-π, π] first.
inline float time_feature(uint32_t feature, float tau) {
  if (feature == 0) return tau;
  const uint32_t k = (feature - 1) >> 1;
  float u = tau * std::exp2(static_cast<float>(k) - 1.0f);
  u -= std::nearbyint(u);  // GLSL round() may go either way on .5; sin/cos agree at ±π anyway
  const float angle = 6.283185307179586f * u;
  return (feature & 1u) ? std::sin(angle) : std::cos(angle);
}

// docs/MODEL.md's 6D "rows" convention.
inline Matrix3 rotation_from_6d(const float* r6) {
  float b1[3] = {r6[0], r6[1], r6[2]};
  const float n1 = std::sqrt(b1[0] * b1[0] + b1[1] * b1[1] + b1[2] * b1[2]);
  for (float& v : b1) v /= n1;
  const float d = b1[0] * r6[3] + b1[1] * r6[4] + b1[2] * r6[5];
  float b2[3] = {r6[3] - d * b1[0], r6[4] - d * b1[1], r6[5] - d * b1[2]};
  const float n2 = std::sqrt(b2[0] * b2[0] + b2[1] * b2[1] + b2[2] * b2[2]);
  for (float& v : b2) v /= n2;
  return {b1[0],
          b1[1],
          b1[2],
          b2[0],
          b2[1],
          b2[2],
          b1[1] * b2[2] - b1[2] * b2[1],
          b1[2] * b2[0] - b1[0] * b2[2],
          b1[0] * b2[1] - b1[1] * b2[0]};
}

inline Quaternion normalized(Quaternion q) {
  const float n = std::sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
  return {q[0] / n, q[1] / n, q[2] / n, q[3] / n};
}

// Shepperd's method, as kernels/common/rotation.glsl.
inline Quaternion quaternion_from_rotation(const Matrix3& m) {
  const float trace = m[0] + m[4] + m[8];
  if (trace > 0.0f) {
    const float s = 2.0f * std::sqrt(trace + 1.0f);
    return normalized({(m[7] - m[5]) / s, (m[2] - m[6]) / s, (m[3] - m[1]) / s, 0.25f * s});
  }
  if (m[0] > m[4] && m[0] > m[8]) {
    const float s = 2.0f * std::sqrt(1.0f + m[0] - m[4] - m[8]);
    return normalized({0.25f * s, (m[1] + m[3]) / s, (m[2] + m[6]) / s, (m[7] - m[5]) / s});
  }
  if (m[4] > m[8]) {
    const float s = 2.0f * std::sqrt(1.0f + m[4] - m[0] - m[8]);
    return normalized({(m[1] + m[3]) / s, 0.25f * s, (m[5] + m[7]) / s, (m[2] - m[6]) / s});
  }
  const float s = 2.0f * std::sqrt(1.0f + m[8] - m[0] - m[4]);
  return normalized({(m[2] + m[6]) / s, (m[5] + m[7]) / s, 0.25f * s, (m[3] - m[1]) / s});
}

inline Matrix3 rotation_from_quaternion(const Quaternion& q) {
  const float x = q[0], y = q[1], z = q[2], w = q[3];
  return {1 - 2 * (y * y + z * z), 2 * (x * y - z * w),     2 * (x * z + y * w),
          2 * (x * y + z * w),     1 - 2 * (x * x + z * z), 2 * (y * z - x * w),
          2 * (x * z - y * w),     2 * (y * z + x * w),     1 - 2 * (x * x + y * y)};
}

inline Quaternion slerp(const Quaternion& q0, Quaternion q1, float s) {
  float d = q0[0] * q1[0] + q0[1] * q1[1] + q0[2] * q1[2] + q0[3] * q1[3];
  if (d < 0.0f) {
    for (float& v : q1) v = -v;
    d = -d;
  }
  Quaternion q;
  if (d > 0.9995f) {
    for (int i = 0; i < 4; ++i) q[i] = q0[i] + s * (q1[i] - q0[i]);
    return normalized(q);
  }
  const float theta = std::acos(d);
  const float a = std::sin((1.0f - s) * theta) / std::sin(theta), b = std::sin(s * theta) / std::sin(theta);
  for (int i = 0; i < 4; ++i) q[i] = a * q0[i] + b * q1[i];
  return normalized(q);
}

inline float smoothstep01(float x) { return x * x * (3.0f - 2.0f * x); }

}  // namespace toho::runtime
