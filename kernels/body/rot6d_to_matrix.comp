#version 450
// 6D ("rows" convention, docs/MODEL.md, "Conventions") -> row-major 3x3, one invocation per rotation.
#extension GL_GOOGLE_include_directive : require

#include "common/rotation.glsl"

layout(local_size_x = 64) in;

layout(std430, binding = 0) readonly buffer Rot6d { float rot6d[]; };        // [count][6]
layout(std430, binding = 1) writeonly buffer Matrices { float matrices[]; };  // [count][9]

// Mirrored by Rot6dPushConstants in runtime/ops/body/body_plan.hpp.
layout(push_constant) uniform Rot6dPush {
  uint count;
  uint base;  // first rotation of this dispatch (dispatches are split at maxComputeWorkGroupCount)
} pc;

void main() {
  const uint i = pc.base + gl_GlobalInvocationID.x;
  if (i >= pc.count) return;
  const uint src = 6u * i;
  const mat3 r = rotation_from_6d(vec3(rot6d[src], rot6d[src + 1u], rot6d[src + 2u]),
                                  vec3(rot6d[src + 3u], rot6d[src + 4u], rot6d[src + 5u]));
  const uint dst = 9u * i;
  for (uint c = 0u; c < 3u; ++c) {
    matrices[dst + 3u * c] = r[c].x;
    matrices[dst + 3u * c + 1u] = r[c].y;
    matrices[dst + 3u * c + 2u] = r[c].z;
  }
}
