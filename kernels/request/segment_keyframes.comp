#version 450
// Stage 2 -> stage 3 (docs/MODEL.md, "Stage 3"): both segments' keyframes in their own frames,
// one invocation per segment. Mirrored by cpu_segment_keyframes.
#extension GL_GOOGLE_include_directive : require

#include "common/rotation.glsl"

layout(local_size_x = 64) in;

layout(std430, binding = 0) readonly buffer GoalOut { float goal_out[]; };        // [2N][stride]
layout(std430, binding = 1) readonly buffer Start { float start_state[]; };       // [N][6J + 3]
layout(std430, binding = 2) readonly buffer RestJoints { float rest_joints[]; };  // [N][J][3]
layout(std430, binding = 3) writeonly buffer Xh { float x_h[]; };                 // [2N][12J + 3]
layout(std430, binding = 4) writeonly buffer KeyRotations { float key_rotations[]; };  // [2N][2][J][9]
layout(std430, binding = 5) writeonly buffer KeyTranslations { float key_translations[]; };  // [2N][6]
layout(std430, binding = 6) writeonly buffer Frames { float frames[]; };          // [2N][4]

// Mirrored by SegmentKeyframesPushConstants in runtime/ops/request/request_plan.hpp.
layout(push_constant) uniform KeyframesPush {
  uint requests;
  uint joints;
  uint goal_row_stride;
} pc;

// Where keyframe k (0 start, 1 end) of segment s reads its 6D pose and translation.
void locate(uint s, uint k, out bool from_start, out uint offset) {
  const uint r = s % pc.requests;
  const bool approach = s < pc.requests;
  // approach: start state -> touch row r; manipulation: touch row r -> task row N + r.
  from_start = approach && k == 0u;
  if (from_start) {
    offset = r * (6u * pc.joints + 3u);
  } else {
    const uint goal_row = (approach || k == 0u) ? r : pc.requests + r;
    offset = goal_row * pc.goal_row_stride;
  }
}

float load(bool from_start, uint i) { return from_start ? start_state[i] : goal_out[i]; }

mat3 pose_rotation(bool from_start, uint offset, uint j) {
  const uint o = offset + 6u * j;
  return rotation_from_6d(vec3(load(from_start, o), load(from_start, o + 1u), load(from_start, o + 2u)),
                          vec3(load(from_start, o + 3u), load(from_start, o + 4u), load(from_start, o + 5u)));
}

void main() {
  const uint s = gl_GlobalInvocationID.x;
  if (s >= 2u * pc.requests) return;
  const uint r = s % pc.requests;
  const vec3 pelvis = vec3(rest_joints[r * pc.joints * 3u], rest_joints[r * pc.joints * 3u + 1u],
                           rest_joints[r * pc.joints * 3u + 2u]);
  bool start_from_state;
  uint start_offset;
  locate(s, 0u, start_from_state, start_offset);
  const mat3 start_root = pose_rotation(start_from_state, start_offset, 0u);
  const uint st = start_offset + 6u * pc.joints;
  const vec3 start_t = vec3(load(start_from_state, st), load(start_from_state, st + 1u), load(start_from_state, st + 2u));
  // Facing = R · z (the third column of R, whose rows are start_root[i]); Y turns it to +z.
  const vec2 facing = vec2(start_root[0].z, start_root[2].z);
  const float len = length(facing);
  const float c = len > 1e-6 ? facing.y / len : 1.0, sn = len > 1e-6 ? facing.x / len : 0.0;
  const vec3 p = pelvis + start_t;
  const vec2 origin = vec2(p.x, p.z);
  frames[4u * s] = c;
  frames[4u * s + 1u] = sn;
  frames[4u * s + 2u] = origin.x;
  frames[4u * s + 3u] = origin.y;

  const uint pose = 6u * pc.joints;
  const uint xo = s * (2u * pose + 3u);
  vec3 t_key[2];
  for (uint k = 0u; k < 2u; ++k) {
    bool from_start;
    uint offset;
    locate(s, k, from_start, offset);
    for (uint j = 0u; j < pc.joints; ++j) {
      mat3 rot = pose_rotation(from_start, offset, j);
      if (j == 0u) {
        // Y = [[c, 0, -s], [0, 1, 0], [s, 0, c]]: rows of Y · R.
        rot = mat3(c * rot[0] - sn * rot[2], rot[1], sn * rot[0] + c * rot[2]);
      }
      const uint ko = ((s * 2u + k) * pc.joints + j) * 9u;
      for (uint i = 0u; i < 3u; ++i) {
        key_rotations[ko + 3u * i] = rot[i].x;
        key_rotations[ko + 3u * i + 1u] = rot[i].y;
        key_rotations[ko + 3u * i + 2u] = rot[i].z;
      }
      const uint x6 = xo + k * pose + 6u * j;
      x_h[x6] = rot[0].x; x_h[x6 + 1u] = rot[0].y; x_h[x6 + 2u] = rot[0].z;
      x_h[x6 + 3u] = rot[1].x; x_h[x6 + 4u] = rot[1].y; x_h[x6 + 5u] = rot[1].z;
    }
    const uint to = offset + pose;
    const vec3 t = vec3(load(from_start, to), load(from_start, to + 1u), load(from_start, to + 2u));
    const vec3 q = pelvis + t - vec3(origin.x, 0.0, origin.y);
    t_key[k] = vec3(c * q.x - sn * q.z, q.y, sn * q.x + c * q.z) - pelvis;
    key_translations[6u * s + 3u * k] = t_key[k].x;
    key_translations[6u * s + 3u * k + 1u] = t_key[k].y;
    key_translations[6u * s + 3u * k + 2u] = t_key[k].z;
  }
  const vec3 d = t_key[1] - t_key[0];
  x_h[xo + 2u * pose] = d.x;
  x_h[xo + 2u * pose + 1u] = d.y;
  x_h[xo + 2u * pose + 2u] = d.z;
}
