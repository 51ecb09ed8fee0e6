#version 450
// Stage 1 -> stage 2 (docs/MODEL.md, "Stage 1"): the sampled final object pose into the goal
// net's task rows, one invocation per request. Mirrored by cpu_object_placement.
#extension GL_GOOGLE_include_directive : require

#include "common/rotation.glsl"

layout(local_size_x = 64) in;

layout(std430, binding = 0) readonly buffer SamplerOut { float sampler_out[]; };
layout(std430, binding = 1) readonly buffer Initial { float initial[]; };   // [N][12]
layout(std430, binding = 2) buffer GoalInput { float goal_input[]; };       // [2N][goal stride]
layout(std430, binding = 3) buffer BpsRotations { float bps_rotations[]; };  // [2N][9]

// Mirrored by ObjectPlacementPushConstants in runtime/ops/request/request_plan.hpp.
layout(push_constant) uniform PlacementPush {
  uint requests;
  uint sampler_row_stride;
  uint goal_row_stride;
  uint goal_t_column;
} pc;

void main() {
  const uint r = gl_GlobalInvocationID.x;
  if (r >= pc.requests) return;
  const uint so = r * pc.sampler_row_stride, io = r * 12u;
  const mat3 off = rotation_from_6d(vec3(sampler_out[so + 3u], sampler_out[so + 4u], sampler_out[so + 5u]),
                                    vec3(sampler_out[so + 6u], sampler_out[so + 7u], sampler_out[so + 8u]));
  const vec3 i0 = vec3(initial[io], initial[io + 1u], initial[io + 2u]);
  const vec3 i1 = vec3(initial[io + 3u], initial[io + 4u], initial[io + 5u]);
  const vec3 i2 = vec3(initial[io + 6u], initial[io + 7u], initial[io + 8u]);
  const uint task = pc.requests + r;
  for (uint i = 0u; i < 3u; ++i) {
    // Row i of R(r_off) · R_init.
    const vec3 row = off[i].x * i0 + off[i].y * i1 + off[i].z * i2;
    bps_rotations[task * 9u + 3u * i] = row.x;
    bps_rotations[task * 9u + 3u * i + 1u] = row.y;
    bps_rotations[task * 9u + 3u * i + 2u] = row.z;
    goal_input[task * pc.goal_row_stride + pc.goal_t_column + i] = initial[io + 9u + i] + sampler_out[so + i];
  }
}
