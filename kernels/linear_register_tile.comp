#version 450
// Batched linear layer for CPU-type devices (lavapipe): no shared memory, no barrier.
// Each invocation owns a TILE_M x TILE_N block of Y and keeps it in registers; X and W are
// both K-contiguous, so with VEC4_K every load is one vec4 along K feeding TILE_M*TILE_N dot
// products. On lavapipe every buffer load is a gather and a barrier costs a full pass over the
// workgroup (../shared/LAVAPIPE-NOTES.md), so register reuse is what pays there.
#extension GL_EXT_control_flow_attributes : require
#extension GL_GOOGLE_include_directive : require

#define LINEAR_XW_TYPE vec4
#include "linear_common.glsl"

layout(local_size_x_id = 0) in;
layout(constant_id = 10) const uint TILE_M = 4;
layout(constant_id = 11) const uint TILE_N = 8;

// Scalar element i of a vec4-typed buffer (the path for strides that are not multiples of 4).
#define X_AT(i) x_data[(i) >> 2][(i) & 3u]
#define W_AT(i) w_data[(i) >> 2][(i) & 3u]

void main() {
  const uint item = gl_WorkGroupID.y + pc.item_base;
  const uint col_tiles = (pc.out_features + TILE_N - 1u) / TILE_N;
  const uint row_tiles = (pc.rows + TILE_M - 1u) / TILE_M;
  const uint tile = gl_GlobalInvocationID.x;
  if (tile >= col_tiles * row_tiles) return;
  // Neighbouring invocations (one SIMD vector on lavapipe) walk along N and share X rows.
  const uint row0 = (tile / col_tiles) * TILE_M;
  const uint col0 = (tile % col_tiles) * TILE_N;

  // Rows and columns past the edge read the last valid one (no branch in the inner loop) and
  // are never stored.
  uint x_row[TILE_M];
  uint w_row[TILE_N];
  [[unroll]] for (uint i = 0u; i < TILE_M; ++i)
    x_row[i] = item * pc.x_item_stride + min(row0 + i, pc.rows - 1u) * pc.x_row_stride;
  [[unroll]] for (uint j = 0u; j < TILE_N; ++j)
    w_row[j] = item * pc.w_item_stride + min(col0 + j, pc.out_features - 1u) * pc.w_row_stride;

  float acc[TILE_M][TILE_N];
  [[unroll]] for (uint i = 0u; i < TILE_M; ++i)
    [[unroll]] for (uint j = 0u; j < TILE_N; ++j) acc[i][j] = 0.0;

  uint k_done = 0u;
  if (VEC4_K) {
    const uint k4_count = pc.in_features >> 2;
    [[unroll]] for (uint i = 0u; i < TILE_M; ++i) x_row[i] >>= 2;
    [[unroll]] for (uint j = 0u; j < TILE_N; ++j) w_row[j] >>= 2;
    for (uint k4 = 0u; k4 < k4_count; ++k4) {
      vec4 a[TILE_M];
      vec4 b[TILE_N];
      [[unroll]] for (uint i = 0u; i < TILE_M; ++i) a[i] = x_data[x_row[i] + k4];
      [[unroll]] for (uint j = 0u; j < TILE_N; ++j) b[j] = w_data[w_row[j] + k4];
      [[unroll]] for (uint i = 0u; i < TILE_M; ++i)
        [[unroll]] for (uint j = 0u; j < TILE_N; ++j) acc[i][j] += dot(a[i], b[j]);
    }
    [[unroll]] for (uint i = 0u; i < TILE_M; ++i) x_row[i] <<= 2;
    [[unroll]] for (uint j = 0u; j < TILE_N; ++j) w_row[j] <<= 2;
    k_done = k4_count << 2;
  }
  for (uint k = k_done; k < pc.in_features; ++k) {
    float a[TILE_M];
    float b[TILE_N];
    [[unroll]] for (uint i = 0u; i < TILE_M; ++i) a[i] = X_AT(x_row[i] + k);
    [[unroll]] for (uint j = 0u; j < TILE_N; ++j) b[j] = W_AT(w_row[j] + k);
    [[unroll]] for (uint i = 0u; i < TILE_M; ++i)
      [[unroll]] for (uint j = 0u; j < TILE_N; ++j) acc[i][j] = fma(a[i], b[j], acc[i][j]);
  }

  [[unroll]] for (uint i = 0u; i < TILE_M; ++i) {
    if (row0 + i >= pc.rows) break;
    [[unroll]] for (uint j = 0u; j < TILE_N; ++j) {
      if (col0 + j < pc.out_features) linear_store(item, row0 + i, col0 + j, acc[i][j]);
    }
  }
}
