// Small rotation and IK helpers of stage 5 (kernels/refine/refine_pose.comp), mirrored by
// runtime/ops/refine/refine_math.hpp. Matrices here are the mathematical ones (M * v rotates v); the
// buffers hold them row-major.
#ifndef TOHO_REFINE_MATH_GLSL
#define TOHO_REFINE_MATH_GLSL

#include "common/rotation.glsl"

// K with K * x = v x x.
mat3 skew(vec3 v) { return mat3(vec3(0.0, v.z, -v.y), vec3(-v.z, 0.0, v.x), vec3(v.y, -v.x, 0.0)); }

// The smallest rotation taking unit a onto unit b (a half turn about an axis normal to a when
// they are opposite).
mat3 rotation_between(vec3 a, vec3 b) {
  const float c = dot(a, b);
  if (c < -0.99999) {
    const vec3 axis = normalize(abs(a.x) < 0.9 ? cross(a, vec3(1.0, 0.0, 0.0)) : cross(a, vec3(0.0, 1.0, 0.0)));
    return 2.0 * outerProduct(axis, axis) - mat3(1.0);
  }
  const mat3 k = skew(cross(a, b));
  return mat3(1.0) + k + (k * k) * (1.0 / (1.0 + c));
}

// The rotation s of the way from the identity to r (shortest path).
mat3 partial_rotation(mat3 r, float s) {
  const vec4 q = quaternion_from_rows(transpose(r));
  return transpose(rows_from_quaternion(slerp(vec4(0.0, 0.0, 0.0, 1.0), q, s)));
}

float rotation_angle_degrees(mat3 r) {
  return degrees(acos(clamp(0.5 * (r[0].x + r[1].y + r[2].z - 1.0), -1.0, 1.0)));
}

// Two-bone IK: root a, middle b, end c (world positions) and the end's target t. Gives the world
// rotations to apply to the root's bone (root_turn) and then to the middle's (mid_turn) so that
// the end reaches t, or points at it from as far as the bones allow. The bend stays in the
// plane of a, b and the target; a straight chain bends towards `pole`.
void two_bone_ik(vec3 a, vec3 b, vec3 c, vec3 t, vec3 pole, out mat3 root_turn, out mat3 mid_turn) {
  const float l1 = length(b - a), l2 = length(c - b);
  const vec3 to_target = t - a;
  const float reach = length(to_target);
  const vec3 u = reach > 1e-6 ? to_target / reach : normalize(c - a);
  const float d = clamp(reach, abs(l1 - l2) + 1e-4, l1 + l2 - 1e-4);
  vec3 bend = (b - a) - dot(b - a, u) * u;
  if (length(bend) < 0.005 * l1) bend = pole - dot(pole, u) * u;
  const vec3 v = normalize(bend);
  const float cos_a = clamp((l1 * l1 + d * d - l2 * l2) / (2.0 * l1 * d), -1.0, 1.0);
  const float sin_a = sqrt(max(0.0, 1.0 - cos_a * cos_a));
  const vec3 b_new = a + l1 * (cos_a * u + sin_a * v);
  const vec3 c_new = a + d * u;
  root_turn = rotation_between(normalize(b - a), normalize(b_new - a));
  mid_turn = rotation_between(normalize(root_turn * (c - b)), normalize(c_new - b_new));
}

#endif
