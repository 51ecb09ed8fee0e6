#version 450
// Stage 5 (include/toho/refine_ops.hpp, AttachObjectParams): the object rigid in the right
// wrist's frame from the touch frame on, one invocation per frame of a manipulation piece (its
// first row is the touch frame). Mirrored by cpu_attach_object in runtime/ops/refine/cpu_refine_ops.cpp.
#extension GL_GOOGLE_include_directive : require

#include "common/rotation.glsl"

layout(local_size_x = 64) in;

const uint J = 55u;  // kBodyJoints

layout(std430, binding = 0) readonly buffer Joints { float joints[]; };               // [rows][J][3]
layout(std430, binding = 1) readonly buffer Transforms { float transforms[]; };       // [rows][J][12]
layout(std430, binding = 2) readonly buffer TouchObjects { float touch_objects[]; };  // [S][12]
#define PIECE_BINDING 3
#include "common/pieces.glsl"
layout(std430, binding = 4) writeonly buffer Rotations { float rotations[]; };        // [rows][9]
layout(std430, binding = 5) writeonly buffer Translations { float translations[]; };  // [rows][3]

// Mirrored by AttachObjectPushConstants in runtime/ops/refine/refine_plan.hpp.
layout(push_constant) uniform AttachObjectPush {
  uint wrist;
  uint piece_base;
} pc;

vec3 joint(uint row, uint j) {
  const uint o = (row * J + j) * 3u;
  return vec3(joints[o], joints[o + 1u], joints[o + 2u]);
}
mat3 world_rotation(uint row, uint j) {
  const uint o = (row * J + j) * 12u;
  return mat3(vec3(transforms[o], transforms[o + 4u], transforms[o + 8u]),
              vec3(transforms[o + 1u], transforms[o + 5u], transforms[o + 9u]),
              vec3(transforms[o + 2u], transforms[o + 6u], transforms[o + 10u]));
}

void main() {
  const uint piece = gl_WorkGroupID.y + pc.piece_base;
  const uint local_row = gl_GlobalInvocationID.x;
  if (local_row >= piece_rows(piece)) return;
  const uint sequence = piece_sequence(piece);
  const uint touch = piece_first_row(piece);
  const uint row = touch + local_row;
  const uint to = sequence * 12u;
  const mat3 r_1 = mat3(vec3(touch_objects[to], touch_objects[to + 3u], touch_objects[to + 6u]),
                        vec3(touch_objects[to + 1u], touch_objects[to + 4u], touch_objects[to + 7u]),
                        vec3(touch_objects[to + 2u], touch_objects[to + 5u], touch_objects[to + 8u]));
  const vec3 t_1 = vec3(touch_objects[to + 9u], touch_objects[to + 10u], touch_objects[to + 11u]);
  const mat3 carry = world_rotation(row, pc.wrist) * transpose(world_rotation(touch, pc.wrist));
  // Projected back onto the rotations (through its quaternion): the product of two FK chains
  // drifts from orthonormal by ~1e-6, which axis-angle exports would amplify.
  const mat3 r = transpose(rows_from_quaternion(quaternion_from_rows(transpose(carry * r_1))));
  const vec3 t = carry * (t_1 - joint(touch, pc.wrist)) + joint(row, pc.wrist);
  for (uint i = 0u; i < 3u; ++i) {
    rotations[row * 9u + 3u * i] = r[0][i];
    rotations[row * 9u + 3u * i + 1u] = r[1][i];
    rotations[row * 9u + 3u * i + 2u] = r[2][i];
  }
  translations[row * 3u] = t.x;
  translations[row * 3u + 1u] = t.y;
  translations[row * 3u + 2u] = t.z;
}
