#version 450
// FMM weight synthesis (INR-GAN's factorized multiplicative modulation) for one INR layer of
// every sequence in one dispatch: W[s] = W_shared ⊙ 2·sigmoid(A[s]·B[s]), b[s] = b_shared + db[s],
// where A (out x r), B (r x in) and db (out) are slices of sequence s's connector output.
// W[s] is written with a row stride padded to a multiple of 4 (zeros in the padding), the
// layout the INR layer kernel reads as vec4.
#extension GL_GOOGLE_include_directive : require

#include "common/activation.glsl"

layout(local_size_x = 64) in;

layout(std430, binding = 0) readonly buffer Connector { float connector[]; };
layout(std430, binding = 1) readonly buffer SharedWeight { float w_shared[]; };
layout(std430, binding = 2) readonly buffer SharedBias { float b_shared[]; };
layout(std430, binding = 3) writeonly buffer Weight { float w_out[]; };
layout(std430, binding = 4) writeonly buffer Bias { float b_out[]; };

// Mirrored by FmmPushConstants in runtime/ops/inr/inr_plan.hpp.
layout(push_constant) uniform FmmPush {
  uint out_features;
  uint in_features;
  uint w_row_stride;     // >= in_features
  uint rank;
  uint connector_stride; // floats per sequence in `connector`
  uint a_offset;         // where A, B and db start inside one sequence's connector output
  uint b_offset;
  uint db_offset;
  uint sequence_base;
} pc;

void main() {
  const uint sequence = gl_WorkGroupID.y + pc.sequence_base;
  const uint element = gl_GlobalInvocationID.x;
  if (element >= pc.out_features * pc.w_row_stride) return;
  const uint o = element / pc.w_row_stride;
  const uint i = element % pc.w_row_stride;
  const uint p = sequence * pc.connector_stride;
  const uint out_index = sequence * pc.out_features * pc.w_row_stride + element;
  if (i >= pc.in_features) {
    w_out[out_index] = 0.0;
    return;
  }
  float modulation = 0.0;
  for (uint k = 0u; k < pc.rank; ++k) {
    modulation = fma(connector[p + pc.a_offset + o * pc.rank + k], connector[p + pc.b_offset + k * pc.in_features + i],
                     modulation);
  }
  w_out[out_index] = w_shared[o * pc.in_features + i] * (2.0 * toho_activate(ACT_SIGMOID, modulation));
  if (i == 0u) b_out[sequence * pc.out_features + o] = b_shared[o] + connector[p + pc.db_offset + o];
}
