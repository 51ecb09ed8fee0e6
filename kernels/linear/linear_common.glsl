// Interface shared by the variants of the batched linear layer:
//   Y[b] = act(X[b] · W[b]^T + bias[b]) (+ residual[b])
// Bindings, push constants (mirrored by LinearPushConstants in runtime/ops/linear/linear_plan.hpp),
// specialization constant 4 and the epilogue. The epilogue's choices (activation, residual,
// bias) are push constants, not specialization constants: a branch on a uniform value per
// output costs nothing beside the tile's K loop, while every specialization is a pipeline
// that lavapipe compiles from a cold cache (1-2 s with 16x8 tiles, 100-200 s with 32x32:
// docs/PERFORMANCE.md, "Compile time"). A variant defines LINEAR_XW_TYPE (float or
// vec4: the element type X and W are read as) before including this file.
#ifndef TOHO_LINEAR_COMMON_GLSL
#define TOHO_LINEAR_COMMON_GLSL

#include "common/activation.glsl"

const uint RESIDUAL_NONE = 0u;
const uint RESIDUAL_AFTER_ACTIVATION = 1u;   // y = r + scale * act(v)
const uint RESIDUAL_BEFORE_ACTIVATION = 2u;  // y = act(v + r)

// X and W are read as vec4 along K: every row and item stride is a multiple of 4.
layout(constant_id = 4) const bool VEC4_K = false;

layout(std430, binding = 0) readonly buffer XBuffer { LINEAR_XW_TYPE x_data[]; };
layout(std430, binding = 1) readonly buffer WBuffer { LINEAR_XW_TYPE w_data[]; };
layout(std430, binding = 2) readonly buffer BiasBuffer { float bias_data[]; };
layout(std430, binding = 3) readonly buffer ResidualBuffer { float residual_data[]; };
layout(std430, binding = 4) writeonly buffer YBuffer { float y_data[]; };

// Strides are in floats. Item strides of 0 share that operand across the batch.
layout(push_constant) uniform LinearPush {
  uint rows;
  uint out_features;
  uint in_features;
  uint item_base;  // first batch item of this dispatch (batches wider than one dispatch)
  uint x_row_stride;
  uint w_row_stride;
  uint y_row_stride;
  uint x_item_stride;
  uint w_item_stride;
  uint bias_item_stride;
  uint y_item_stride;
  float residual_scale;
  uint epilogue;  // bits 0-7 the activation, 8-9 the residual mode, 16 has bias
} pc;

void linear_store(uint item, uint row, uint col, float acc) {
  const uint activation = pc.epilogue & 0xffu;
  const uint residual_mode = (pc.epilogue >> 8) & 3u;
  float v = acc;
  if ((pc.epilogue & 0x10000u) != 0u) v += bias_data[item * pc.bias_item_stride + col];
  uint y_index = item * pc.y_item_stride + row * pc.y_row_stride + col;
  if (residual_mode == RESIDUAL_BEFORE_ACTIVATION) v += residual_data[y_index];
  v = toho_activate(activation, v);
  if (residual_mode == RESIDUAL_AFTER_ACTIVATION) v = residual_data[y_index] + pc.residual_scale * v;
  y_data[y_index] = v;
}

#endif
