#version 450
// One INR layer for a ragged batch of frames: Y[row] = act(W[s] · concat[X[row], γ(τ[row])] + b[s])
// where s is the sequence the row belongs to. The batch is a list of pieces (sequence, first
// row, row count); every sequence has its own synthesized weights. γ(τ) and the concatenation
// are never materialized: the K loop runs over X, then the γ features are computed from τ.
//
// The tiling is lavapipe's register tile (as kernels/linear/linear_register_tile.comp, see there and
// docs/ARCHITECTURE.md): a TILE_M x TILE_N output tile per invocation, one subgroup per
// workgroup, X loads uniform across the workgroup. On a GPU the same kernel runs with small
// tiles (runtime/ops/inr/inr_plan.cpp); a shared-memory variant for GPUs is not written yet.
#extension GL_EXT_control_flow_attributes : require
#extension GL_GOOGLE_include_directive : require

#include "common/activation.glsl"
#include "time_embedding.glsl"

layout(local_size_x_id = 0) in;
layout(constant_id = 4) const bool VEC4_K = false;  // x_features, x_row_stride, w_row_stride all multiples of 4
layout(constant_id = 10) const uint TILE_M = 16;
layout(constant_id = 11) const uint TILE_N = 8;

layout(std430, binding = 0) readonly buffer XBuffer { vec4 x_data[]; };
layout(std430, binding = 1) readonly buffer TauBuffer { float tau_data[]; };
#define PIECE_BINDING 2
#include "common/pieces.glsl"
layout(std430, binding = 3) readonly buffer WBuffer { vec4 w_data[]; };
layout(std430, binding = 4) readonly buffer BiasBuffer { float bias_data[]; };
layout(std430, binding = 5) writeonly buffer YBuffer { float y_data[]; };

// Mirrored by InrLayerPushConstants in runtime/ops/inr/inr_plan.hpp.
layout(push_constant) uniform InrPush {
  uint out_features;
  uint x_features;        // 0 for the first layer, whose input is γ(τ) alone
  uint time_features;     // 1 + 2K
  uint x_row_stride;
  uint w_row_stride;      // >= x_features + time_features
  uint y_row_stride;
  uint piece_base;
  uint activation;  // a push constant, not a specialization: one pipeline fewer per activation
} pc;

#define X_AT(i) x_data[(i) >> 2][(i) & 3u]
#define W_AT(i) w_data[(i) >> 2][(i) & 3u]

void main() {
  const uint piece = gl_WorkGroupID.y + pc.piece_base;
  const uint sequence = piece_sequence(piece);
  const uint first_row = piece_first_row(piece);
  const uint row_count = piece_rows(piece);
  const uint columns_per_group = gl_WorkGroupSize.x * TILE_N;
  const uint col_groups = (pc.out_features + columns_per_group - 1u) / columns_per_group;
  const uint row0 = (gl_WorkGroupID.x / col_groups) * TILE_M;
  const uint col0 = (gl_WorkGroupID.x % col_groups) * columns_per_group + gl_LocalInvocationID.x * TILE_N;
  if (row0 >= row_count || col0 >= pc.out_features) return;

  uint row[TILE_M];
  uint w_row[TILE_N];
  [[unroll]] for (uint i = 0u; i < TILE_M; ++i) row[i] = first_row + min(row0 + i, row_count - 1u);
  const uint w_base = sequence * pc.out_features * pc.w_row_stride;
  [[unroll]] for (uint j = 0u; j < TILE_N; ++j) w_row[j] = w_base + min(col0 + j, pc.out_features - 1u) * pc.w_row_stride;

  float acc[TILE_M][TILE_N];
  [[unroll]] for (uint i = 0u; i < TILE_M; ++i)
    [[unroll]] for (uint j = 0u; j < TILE_N; ++j) acc[i][j] = 0.0;

  uint k_done = 0u;
  if (VEC4_K) {
    const uint k4_count = pc.x_features >> 2;
    const uint x_stride4 = pc.x_row_stride >> 2;
    for (uint k4 = 0u; k4 < k4_count; ++k4) {
      vec4 b[TILE_N];
      [[unroll]] for (uint j = 0u; j < TILE_N; ++j) b[j] = w_data[(w_row[j] >> 2) + k4];
      [[unroll]] for (uint i = 0u; i < TILE_M; ++i) {
        const vec4 a = x_data[row[i] * x_stride4 + k4];
        [[unroll]] for (uint j = 0u; j < TILE_N; ++j) {
          acc[i][j] = fma(a.x, b[j].x, acc[i][j]);
          acc[i][j] = fma(a.y, b[j].y, acc[i][j]);
          acc[i][j] = fma(a.z, b[j].z, acc[i][j]);
          acc[i][j] = fma(a.w, b[j].w, acc[i][j]);
        }
      }
    }
    k_done = k4_count << 2;
  }
  for (uint k = k_done; k < pc.x_features; ++k) {
    float b[TILE_N];
    [[unroll]] for (uint j = 0u; j < TILE_N; ++j) b[j] = W_AT(w_row[j] + k);
    [[unroll]] for (uint i = 0u; i < TILE_M; ++i) {
      const float a = X_AT(row[i] * pc.x_row_stride + k);
      [[unroll]] for (uint j = 0u; j < TILE_N; ++j) acc[i][j] = fma(a, b[j], acc[i][j]);
    }
  }
  // The γ(τ) columns, computed here instead of read: uniform per row, so once per workgroup.
  for (uint f = 0u; f < pc.time_features; ++f) {
    float b[TILE_N];
    [[unroll]] for (uint j = 0u; j < TILE_N; ++j) b[j] = W_AT(w_row[j] + pc.x_features + f);
    [[unroll]] for (uint i = 0u; i < TILE_M; ++i) {
      const float a = time_feature(f, tau_data[row[i]]);
      [[unroll]] for (uint j = 0u; j < TILE_N; ++j) acc[i][j] = fma(a, b[j], acc[i][j]);
    }
  }

  // Rolled epilogue over a copy of the tile (see linear_register_tile.comp for why).
  float tile_out[TILE_M * TILE_N];
  [[unroll]] for (uint i = 0u; i < TILE_M; ++i)
    [[unroll]] for (uint j = 0u; j < TILE_N; ++j) tile_out[i * TILE_N + j] = acc[i][j];
  const uint rows_here = min(TILE_M, row_count - row0);
  const uint cols_here = min(TILE_N, pc.out_features - col0);
  [[dont_unroll]] for (uint i = 0u; i < rows_here; ++i) {
    [[dont_unroll]] for (uint j = 0u; j < cols_here; ++j) {
      const float v = tile_out[i * TILE_N + j] + bias_data[sequence * pc.out_features + col0 + j];
      y_data[(first_row + row0 + i) * pc.y_row_stride + col0 + j] = toho_activate(pc.activation, v);
    }
  }
}
