#version 450
#extension GL_GOOGLE_include_directive : require
// Forward kinematics of the 55-joint tree, one invocation per frame (the chain is sequential,
// frames are independent). Joints are visited in parent order; each joint's global transform
// is stored to `transforms` and read back by its children: an invocation always sees its own
// writes, and the buffer is the scratch space that a 55-entry local array would spill to anyway.
// Mirrored by cpu_forward_kinematics in runtime/ops/body/cpu_body_ops.cpp.
layout(local_size_x = 64) in;

layout(std430, binding = 0) readonly buffer Rotations { float rotations[]; };        // [rows][55][9]
layout(std430, binding = 1) readonly buffer Translations { float translations[]; };  // [rows][3]
layout(std430, binding = 2) readonly buffer RestJoints { float rest_joints[]; };     // [S][55][3]
#define PIECE_BINDING 3
#include "common/pieces.glsl"
layout(std430, binding = 4) readonly buffer Parents { int parents[]; };             // [55]
layout(std430, binding = 5) writeonly buffer Joints { float joints[]; };             // [rows][55][3]
layout(std430, binding = 6) buffer Transforms { float transforms[]; };               // [rows][55][12]
layout(std430, binding = 7) writeonly buffer PoseFeatures { float pose_features[]; };  // [rows][486]

const uint kJoints = 55u;

// Mirrored by ForwardKinematicsPushConstants in runtime/ops/body/body_plan.hpp.
layout(push_constant) uniform FkPush {
  uint piece_base;
  uint write_pose_features;
} pc;

vec3 rest_joint(uint sequence, uint j) {
  const uint o = (sequence * kJoints + j) * 3u;
  return vec3(rest_joints[o], rest_joints[o + 1u], rest_joints[o + 2u]);
}

void main() {
  const uint piece = gl_WorkGroupID.y + pc.piece_base;
  const uint sequence = piece_sequence(piece);
  const uint local_row = gl_GlobalInvocationID.x;
  if (local_row >= piece_rows(piece)) return;
  const uint row = piece_first_row(piece) + local_row;
  const vec3 t = vec3(translations[3u * row], translations[3u * row + 1u], translations[3u * row + 2u]);

  // Pass 1: global transforms [G.R | G.t], rows of G.R as r0..r2.
  for (uint j = 0u; j < kJoints; ++j) {
    const uint ro = (row * kJoints + j) * 9u;
    const vec3 l0 = vec3(rotations[ro], rotations[ro + 1u], rotations[ro + 2u]);
    const vec3 l1 = vec3(rotations[ro + 3u], rotations[ro + 4u], rotations[ro + 5u]);
    const vec3 l2 = vec3(rotations[ro + 6u], rotations[ro + 7u], rotations[ro + 8u]);
    const int p = min(parents[j], int(j) - 1);  // validated on the host; never reads ahead
    vec3 r0 = l0, r1 = l1, r2 = l2;
    vec3 g = rest_joint(sequence, j);
    if (p >= 0) {
      const uint po = (row * kJoints + uint(p)) * 12u;
      const vec4 p0 = vec4(transforms[po], transforms[po + 1u], transforms[po + 2u], transforms[po + 3u]);
      const vec4 p1 = vec4(transforms[po + 4u], transforms[po + 5u], transforms[po + 6u], transforms[po + 7u]);
      const vec4 p2 = vec4(transforms[po + 8u], transforms[po + 9u], transforms[po + 10u], transforms[po + 11u]);
      const vec3 rel = g - rest_joint(sequence, uint(p));
      // Row i of P.R · L is Σ_k P.R[i][k] · L[k].
      r0 = p0.x * l0 + p0.y * l1 + p0.z * l2;
      r1 = p1.x * l0 + p1.y * l1 + p1.z * l2;
      r2 = p2.x * l0 + p2.y * l1 + p2.z * l2;
      g = vec3(dot(p0.xyz, rel), dot(p1.xyz, rel), dot(p2.xyz, rel)) + vec3(p0.w, p1.w, p2.w);
    }
    const uint go = (row * kJoints + j) * 12u;
    transforms[go] = r0.x; transforms[go + 1u] = r0.y; transforms[go + 2u] = r0.z; transforms[go + 3u] = g.x;
    transforms[go + 4u] = r1.x; transforms[go + 5u] = r1.y; transforms[go + 6u] = r1.z; transforms[go + 7u] = g.y;
    transforms[go + 8u] = r2.x; transforms[go + 9u] = r2.y; transforms[go + 10u] = r2.z; transforms[go + 11u] = g.z;
    const uint jo = (row * kJoints + j) * 3u;
    joints[jo] = g.x + t.x;
    joints[jo + 1u] = g.y + t.y;
    joints[jo + 2u] = g.z + t.z;
    if (pc.write_pose_features != 0u && j > 0u) {
      const uint fo = row * 486u + (j - 1u) * 9u;
      pose_features[fo] = l0.x - 1.0; pose_features[fo + 1u] = l0.y; pose_features[fo + 2u] = l0.z;
      pose_features[fo + 3u] = l1.x; pose_features[fo + 4u] = l1.y - 1.0; pose_features[fo + 5u] = l1.z;
      pose_features[fo + 6u] = l2.x; pose_features[fo + 7u] = l2.y; pose_features[fo + 8u] = l2.z - 1.0;
    }
  }
  // Pass 2: remove the rest joint (skin in the rest pose's frame) and add the translation.
  for (uint j = 0u; j < kJoints; ++j) {
    const uint go = (row * kJoints + j) * 12u;
    const vec3 rest = rest_joint(sequence, j);
    for (uint i = 0u; i < 3u; ++i) {
      const uint o = go + 4u * i;
      const vec3 r = vec3(transforms[o], transforms[o + 1u], transforms[o + 2u]);
      transforms[o + 3u] = transforms[o + 3u] - dot(r, rest) + t[i];
    }
  }
}
