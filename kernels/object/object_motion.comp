#version 450
// Stage 4 (docs/MODEL.md, "Stage 4"): the object carried by the right hand, one invocation per
// frame of a manipulation piece. The piece's first row is the touch frame n = 1.
// Mirrored by cpu_object_motion in runtime/ops/object/cpu_object_ops.cpp.
#extension GL_GOOGLE_include_directive : require

#include "kabsch.glsl"

layout(local_size_x = 64) in;

layout(std430, binding = 0) readonly buffer Markers { float markers[]; };              // [rows][stride][3]
layout(std430, binding = 1) readonly buffer TouchObjects { float touch_objects[]; };  // [S][12]
#define PIECE_BINDING 2
#include "common/pieces.glsl"
layout(std430, binding = 3) writeonly buffer Rotations { float rotations[]; };        // [rows][9]
layout(std430, binding = 4) writeonly buffer Translations { float translations[]; };  // [rows][3]

// Mirrored by ObjectMotionPushConstants in runtime/ops/object/object_plan.hpp.
layout(push_constant) uniform ObjectMotionPush {
  uint marker_stride;
  uint piece_base;
} pc;

vec3 marker(uint row, uint i) {
  const uint o = (row * pc.marker_stride + i) * 3u;
  return vec3(markers[o], markers[o + 1u], markers[o + 2u]);
}

void main() {
  const uint piece = gl_WorkGroupID.y + pc.piece_base;
  const uint local_row = gl_GlobalInvocationID.x;
  if (local_row >= piece_rows(piece)) return;
  const uint sequence = piece_sequence(piece);
  const uint touch = piece_first_row(piece);
  const uint row = touch + local_row;

  const vec3 palm_1 = marker(touch, 0u), palm_n = marker(row, 0u);
  vec3 c_1 = palm_1, c_n = palm_n;
  mat3 s = mat3(0.0);  // s[r] = row r of S = Σ_i o_n^i (o_1^i)^T
  for (uint i = 1u; i < 6u; ++i) {
    const vec3 v_1 = marker(touch, i), v_n = marker(row, i);
    c_1 += v_1;
    c_n += v_n;
    const vec3 a = v_1 - palm_1, b = v_n - palm_n;
    s[0] += b.x * a;
    s[1] += b.y * a;
    s[2] += b.z * a;
  }
  c_1 /= 6.0;
  c_n /= 6.0;
  const mat3 r = best_rotation(s);  // rows; maps frame n's offsets onto the touch frame's

  const uint to = sequence * 12u;
  const mat3 rot_1 = mat3(vec3(touch_objects[to], touch_objects[to + 1u], touch_objects[to + 2u]),
                          vec3(touch_objects[to + 3u], touch_objects[to + 4u], touch_objects[to + 5u]),
                          vec3(touch_objects[to + 6u], touch_objects[to + 7u], touch_objects[to + 8u]));
  const vec3 t_1 = vec3(touch_objects[to + 9u], touch_objects[to + 10u], touch_objects[to + 11u]);
  // Row i of R^T M is Σ_k R[k][i] M[k]; R^T v is Σ_k v[k] R[k].
  const uint ro = row * 9u;
  for (uint i = 0u; i < 3u; ++i) {
    const vec3 out_row = r[0][i] * rot_1[0] + r[1][i] * rot_1[1] + r[2][i] * rot_1[2];
    rotations[ro + 3u * i] = out_row.x;
    rotations[ro + 3u * i + 1u] = out_row.y;
    rotations[ro + 3u * i + 2u] = out_row.z;
  }
  const vec3 d = t_1 - c_1;
  const vec3 t = c_n + d.x * r[0] + d.y * r[1] + d.z * r[2];
  translations[row * 3u] = t.x;
  translations[row * 3u + 1u] = t.y;
  translations[row * 3u + 2u] = t.z;
}
