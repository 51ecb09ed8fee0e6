#version 450
#extension GL_GOOGLE_include_directive : require
// Stage 3's frames from their segment's frame back to the request's canonical frame, one
// invocation per frame, in place. Mirrored by cpu_segment_to_canonical.
layout(local_size_x = 64) in;

layout(std430, binding = 0) readonly buffer Frames { float frames[]; };            // [2N][4]
layout(std430, binding = 1) readonly buffer RestJoints { float rest_joints[]; };   // [N][J][3]
#define PIECE_BINDING 2
#include "common/pieces.glsl"
layout(std430, binding = 3) buffer Rotations { float rotations[]; };               // [rows][J][9]
layout(std430, binding = 4) buffer Translations { float translations[]; };         // [rows][3]

// Mirrored by SegmentToCanonicalPushConstants in runtime/ops/request/request_plan.hpp.
layout(push_constant) uniform ToCanonicalPush {
  uint requests;
  uint joints;
  uint piece_base;
} pc;

void main() {
  const uint piece = gl_WorkGroupID.y + pc.piece_base;
  const uint local_row = gl_GlobalInvocationID.x;
  if (local_row >= piece_rows(piece)) return;
  const uint s = piece_sequence(piece);
  const uint row = piece_first_row(piece) + local_row;
  const uint r = s % pc.requests;
  const float c = frames[4u * s], sn = frames[4u * s + 1u];
  const vec3 origin = vec3(frames[4u * s + 2u], 0.0, frames[4u * s + 3u]);
  const vec3 pelvis = vec3(rest_joints[r * pc.joints * 3u], rest_joints[r * pc.joints * 3u + 1u],
                           rest_joints[r * pc.joints * 3u + 2u]);
  // Y^T = [[c, 0, s], [0, 1, 0], [-s, 0, c]]: rows of Y^T · R.
  const uint ro = row * pc.joints * 9u;
  const vec3 r0 = vec3(rotations[ro], rotations[ro + 1u], rotations[ro + 2u]);
  const vec3 r2 = vec3(rotations[ro + 6u], rotations[ro + 7u], rotations[ro + 8u]);
  const vec3 n0 = c * r0 + sn * r2, n2 = -sn * r0 + c * r2;
  rotations[ro] = n0.x; rotations[ro + 1u] = n0.y; rotations[ro + 2u] = n0.z;
  rotations[ro + 6u] = n2.x; rotations[ro + 7u] = n2.y; rotations[ro + 8u] = n2.z;
  const vec3 q = vec3(translations[3u * row], translations[3u * row + 1u], translations[3u * row + 2u]) + pelvis;
  const vec3 t = vec3(c * q.x + sn * q.z, q.y, -sn * q.x + c * q.z) + origin - pelvis;
  translations[3u * row] = t.x;
  translations[3u * row + 1u] = t.y;
  translations[3u * row + 2u] = t.z;
}
