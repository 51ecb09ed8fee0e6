#version 450
#extension GL_GOOGLE_include_directive : require
// Linear blend skinning, one invocation per (vertex, frame): the vertex's few influences
// blend their joints' 3x4 transforms, which then move the shape-blended (and optionally
// pose-corrected) rest position. Grid: x = vertex groups, y = row within the piece, z = piece.
// Mirrored by cpu_skin in runtime/ops/body/cpu_body_ops.cpp.
layout(local_size_x = 64) in;

layout(std430, binding = 0) readonly buffer Shaped { float shaped[]; };              // [S][V][3]
layout(std430, binding = 1) readonly buffer InfluenceJoints { uint influence_joints[]; };  // [V][K]
layout(std430, binding = 2) readonly buffer InfluenceWeights { float influence_weights[]; };  // [V][K]
layout(std430, binding = 3) readonly buffer PoseOffsets { float pose_offsets[]; };   // [rows][V][3]
layout(std430, binding = 4) readonly buffer Transforms { float transforms[]; };      // [rows][55][12]
#define PIECE_BINDING 5
#include "common/pieces.glsl"
layout(std430, binding = 6) writeonly buffer Posed { float posed[]; };               // [rows][V][3]

const uint kJoints = 55u;

// Mirrored by SkinPushConstants in runtime/ops/body/body_plan.hpp.
layout(push_constant) uniform SkinPush {
  uint vertices;
  uint influences;
  uint has_pose_offsets;
  uint piece_base;
} pc;

void main() {
  const uint v = gl_GlobalInvocationID.x;
  const uint piece = gl_WorkGroupID.z + pc.piece_base;
  const uint local_row = gl_WorkGroupID.y;
  if (v >= pc.vertices || local_row >= piece_rows(piece)) return;
  const uint sequence = piece_sequence(piece);
  const uint row = piece_first_row(piece) + local_row;

  const uint so = (sequence * pc.vertices + v) * 3u;
  vec4 rest = vec4(shaped[so], shaped[so + 1u], shaped[so + 2u], 1.0);
  if (pc.has_pose_offsets != 0u) {
    const uint oo = (row * pc.vertices + v) * 3u;
    rest.xyz += vec3(pose_offsets[oo], pose_offsets[oo + 1u], pose_offsets[oo + 2u]);
  }
  vec4 m0 = vec4(0.0), m1 = vec4(0.0), m2 = vec4(0.0);
  for (uint i = 0u; i < pc.influences; ++i) {
    const float w = influence_weights[v * pc.influences + i];
    // min(): a bad joint id in the tensor reads a wrong joint, never out of bounds.
    const uint joint = min(influence_joints[v * pc.influences + i], kJoints - 1u);
    const uint to = (row * kJoints + joint) * 12u;
    m0 += w * vec4(transforms[to], transforms[to + 1u], transforms[to + 2u], transforms[to + 3u]);
    m1 += w * vec4(transforms[to + 4u], transforms[to + 5u], transforms[to + 6u], transforms[to + 7u]);
    m2 += w * vec4(transforms[to + 8u], transforms[to + 9u], transforms[to + 10u], transforms[to + 11u]);
  }
  const uint po = (row * pc.vertices + v) * 3u;
  posed[po] = dot(m0, rest);
  posed[po + 1u] = dot(m1, rest);
  posed[po + 2u] = dot(m2, rest);
}
