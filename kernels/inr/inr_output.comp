#version 450
// Output assembly of the inbetweener, one invocation per frame (docs/MODEL.md, "Stage 3"):
// 6D -> rotation per joint; trajectory t(τ) = (1-τ) t_1 + τ t_T + t_off(τ); the τ-domain
// endpoint blend: within blend_tau of either end, s = smoothstep(distance / blend_tau), the pose
// is slerped per joint from the keyframe's and the translation lerped, so that τ = 0 and τ = 1
// return the keyframes exactly (s = 0 copies them). Contact logits are copied through.
#extension GL_GOOGLE_include_directive : require

#include "common/rotation.glsl"

layout(local_size_x = 64) in;

layout(std430, binding = 0) readonly buffer YBuffer { float y_data[]; };
layout(std430, binding = 1) readonly buffer TauBuffer { float tau_data[]; };
#define PIECE_BINDING 2
#include "common/pieces.glsl"
layout(std430, binding = 3) readonly buffer KeyRotations { float key_rotations[]; };  // [S][2][joints][9], rows
layout(std430, binding = 4) readonly buffer KeyTranslations { float key_translations[]; };  // [S][2][3]
layout(std430, binding = 5) writeonly buffer Rotations { float rotations[]; };  // [rows][joints][9]
layout(std430, binding = 6) writeonly buffer Translations { float translations[]; };  // [rows][3]
layout(std430, binding = 7) writeonly buffer Contacts { float contacts[]; };  // [rows][contact_count]

// Mirrored by InrOutputPushConstants in runtime/ops/inr/inr_plan.hpp.
layout(push_constant) uniform OutputPush {
  uint joints;
  uint y_row_stride;
  uint contact_count;
  uint piece_base;
  float blend_tau;
} pc;

float smoothstep01(float x) { return x * x * (3.0 - 2.0 * x); }

void main() {
  const uint piece = gl_WorkGroupID.y + pc.piece_base;
  const uint sequence = piece_sequence(piece);
  const uint local_row = gl_GlobalInvocationID.x;
  if (local_row >= piece_rows(piece)) return;
  const uint row = piece_first_row(piece) + local_row;
  const float tau = tau_data[row];
  const uint y = row * pc.y_row_stride;

  // Which keyframe blends in, and how much of the network's output is kept (s).
  float s = 1.0;
  uint key = 0u;
  if (tau < pc.blend_tau) {
    s = smoothstep01(tau / pc.blend_tau);
  } else if (tau > 1.0 - pc.blend_tau) {
    s = smoothstep01((1.0 - tau) / pc.blend_tau);
    key = 1u;
  }
  const uint key_base = (sequence * 2u + key) * pc.joints * 9u;
  for (uint j = 0u; j < pc.joints; ++j) {
    const uint o = y + 6u * j;
    mat3 r = rotation_from_6d(vec3(y_data[o], y_data[o + 1u], y_data[o + 2u]),
                              vec3(y_data[o + 3u], y_data[o + 4u], y_data[o + 5u]));
    const uint k = key_base + 9u * j;
    const mat3 key_r = mat3(vec3(key_rotations[k], key_rotations[k + 1u], key_rotations[k + 2u]),
                            vec3(key_rotations[k + 3u], key_rotations[k + 4u], key_rotations[k + 5u]),
                            vec3(key_rotations[k + 6u], key_rotations[k + 7u], key_rotations[k + 8u]));
    if (s == 0.0) {
      r = key_r;
    } else if (s < 1.0) {
      r = rows_from_quaternion(slerp(quaternion_from_rows(key_r), quaternion_from_rows(r), s));
    }
    const uint dst = (row * pc.joints + j) * 9u;
    for (uint c = 0u; c < 3u; ++c) {
      rotations[dst + 3u * c] = r[c].x;
      rotations[dst + 3u * c + 1u] = r[c].y;
      rotations[dst + 3u * c + 2u] = r[c].z;
    }
  }
  const uint t_off = y + 6u * pc.joints;
  const uint t1 = sequence * 6u, tT = sequence * 6u + 3u;
  for (uint c = 0u; c < 3u; ++c) {
    const float start = key_translations[t1 + c], end = key_translations[tT + c];
    float t = (1.0 - tau) * start + tau * end + y_data[t_off + c];
    const float keyed = key == 0u ? start : end;
    if (s < 1.0) t = keyed + s * (t - keyed);
    translations[row * 3u + c] = t;
  }
  for (uint c = 0u; c < pc.contact_count; ++c) contacts[row * pc.contact_count + c] = y_data[t_off + 3u + c];
}
