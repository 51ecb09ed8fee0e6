#pragma once
// The rotation and IK helpers of stage 5, the same formulas as kernels/refine/refine_math.glsl, on GLM
// (column-major like GLSL, so the cpu twin reads like the shader). Matrices are the
// mathematical ones (M * v rotates v); tensors hold them row-major.
#include <glm/glm.hpp>

#include "runtime/math/motion_math.hpp"

namespace toho::runtime {

inline glm::mat3 skew(glm::vec3 v) {
  return glm::mat3(glm::vec3(0.0f, v.z, -v.y), glm::vec3(-v.z, 0.0f, v.x), glm::vec3(v.y, -v.x, 0.0f));
}

inline glm::mat3 rotation_between(glm::vec3 a, glm::vec3 b) {
  const float c = glm::dot(a, b);
  if (c < -0.99999f) {
    const glm::vec3 axis = glm::normalize(std::abs(a.x) < 0.9f ? glm::cross(a, glm::vec3(1.0f, 0.0f, 0.0f))
                                                               : glm::cross(a, glm::vec3(0.0f, 1.0f, 0.0f)));
    return 2.0f * glm::outerProduct(axis, axis) - glm::mat3(1.0f);
  }
  const glm::mat3 k = skew(glm::cross(a, b));
  return glm::mat3(1.0f) + k + (k * k) * (1.0f / (1.0f + c));
}

// Row-major storage <-> the matrix.
inline glm::mat3 from_rows(const float* r) {
  return glm::mat3(glm::vec3(r[0], r[3], r[6]), glm::vec3(r[1], r[4], r[7]), glm::vec3(r[2], r[5], r[8]));
}
inline void to_rows(const glm::mat3& m, float* r) {
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) r[3 * i + j] = m[j][i];
}

inline glm::mat3 partial_rotation(const glm::mat3& r, float s) {
  Matrix3 rows;
  to_rows(r, rows.data());
  const Quaternion q = slerp({0.0f, 0.0f, 0.0f, 1.0f}, quaternion_from_rotation(rows), s);
  return from_rows(rotation_from_quaternion(q).data());
}

inline float rotation_angle_degrees(const glm::mat3& r) {
  return glm::degrees(std::acos(glm::clamp(0.5f * (r[0].x + r[1].y + r[2].z - 1.0f), -1.0f, 1.0f)));
}

inline void two_bone_ik(glm::vec3 a, glm::vec3 b, glm::vec3 c, glm::vec3 t, glm::vec3 pole, glm::mat3& root_turn,
                        glm::mat3& mid_turn) {
  const float l1 = glm::length(b - a), l2 = glm::length(c - b);
  const glm::vec3 to_target = t - a;
  const float reach = glm::length(to_target);
  const glm::vec3 u = reach > 1e-6f ? to_target / reach : glm::normalize(c - a);
  const float d = glm::clamp(reach, std::abs(l1 - l2) + 1e-4f, l1 + l2 - 1e-4f);
  glm::vec3 bend = (b - a) - glm::dot(b - a, u) * u;
  if (glm::length(bend) < 0.005f * l1) bend = pole - glm::dot(pole, u) * u;
  const glm::vec3 v = glm::normalize(bend);
  const float cos_a = glm::clamp((l1 * l1 + d * d - l2 * l2) / (2.0f * l1 * d), -1.0f, 1.0f);
  const float sin_a = std::sqrt(std::max(0.0f, 1.0f - cos_a * cos_a));
  const glm::vec3 b_new = a + l1 * (cos_a * u + sin_a * v);
  const glm::vec3 c_new = a + d * u;
  root_turn = rotation_between(glm::normalize(b - a), glm::normalize(b_new - a));
  mid_turn = rotation_between(glm::normalize(root_turn * (c - b)), glm::normalize(c_new - b_new));
}

}  // namespace toho::runtime
