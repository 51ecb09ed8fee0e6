#version 450
// Batched linear layer for CPU-type devices (lavapipe): no shared memory, no barrier.
// Each invocation owns a TILE_M x TILE_N block of Y and keeps it in registers; X and W are
// both K-contiguous, so with VEC4_K every load is one vec4 along K feeding TILE_M*TILE_N dot
// products. On lavapipe every buffer load is a gather and a barrier costs a full pass over the
// workgroup (docs/PERFORMANCE.md, "Lavapipe facts that shaped the kernels"), so register reuse is what pays there.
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
  // A workgroup owns TILE_M rows and gl_WorkGroupSize.x * TILE_N columns; each invocation owns
  // TILE_N of those columns. The row indices depend on the workgroup ID and push constants
  // only, so NIR's divergence analysis proves every X load uniform and lavapipe issues one
  // scalar load for the whole SIMD vector instead of a gather: only W loads are gathers.
  const uint columns_per_group = gl_WorkGroupSize.x * TILE_N;
  const uint col_groups = (pc.out_features + columns_per_group - 1u) / columns_per_group;
  const uint row0 = (gl_WorkGroupID.x / col_groups) * TILE_M;
  const uint col0 = (gl_WorkGroupID.x % col_groups) * columns_per_group + gl_LocalInvocationID.x * TILE_N;
  if (col0 >= pc.out_features) return;

  // Rows and columns past the edge read the last valid one (no branch in the inner loop) and
  // are never stored.
  uint x_row[TILE_M];
  uint w_row[TILE_N];
  [[unroll]] for (uint i = 0u; i < TILE_M; ++i)
    x_row[i] = item * pc.x_item_stride + min(row0 + i, pc.rows - 1u) * pc.x_row_stride;
  [[unroll]] for (uint j = 0u; j < TILE_N; ++j)
    w_row[j] = item * pc.w_item_stride + min(col0 + j, pc.out_features - 1u) * pc.w_row_stride;

  // Every loop over the tile is unrolled: with only constant indices the accumulators stay SSA
  // values. One dynamic index makes lavapipe keep the whole array in memory and access it
  // with gathers and scatters, five times slower (measured).
  float acc[TILE_M][TILE_N];
  [[unroll]] for (uint i = 0u; i < TILE_M; ++i)
    [[unroll]] for (uint j = 0u; j < TILE_N; ++j) acc[i][j] = 0.0;

  uint k_done = 0u;
  if (VEC4_K) {
    const uint k4_count = pc.in_features >> 2;
    [[unroll]] for (uint i = 0u; i < TILE_M; ++i) x_row[i] >>= 2;
    [[unroll]] for (uint j = 0u; j < TILE_N; ++j) w_row[j] >>= 2;
    for (uint k4 = 0u; k4 < k4_count; ++k4) {
      vec4 b[TILE_N];
      [[unroll]] for (uint j = 0u; j < TILE_N; ++j) b[j] = w_data[w_row[j] + k4];
      [[unroll]] for (uint i = 0u; i < TILE_M; ++i) {
        const vec4 a = x_data[x_row[i] + k4];
        // Explicit FMA chains, not dot(): lavapipe turns dot into a multiply, three FMAs and
        // an add; this is one FMA per multiply-add.
        [[unroll]] for (uint j = 0u; j < TILE_N; ++j) {
          acc[i][j] = fma(a.x, b[j].x, acc[i][j]);
          acc[i][j] = fma(a.y, b[j].y, acc[i][j]);
          acc[i][j] = fma(a.z, b[j].z, acc[i][j]);
          acc[i][j] = fma(a.w, b[j].w, acc[i][j]);
        }
      }
    }
    [[unroll]] for (uint i = 0u; i < TILE_M; ++i) x_row[i] <<= 2;
    [[unroll]] for (uint j = 0u; j < TILE_N; ++j) w_row[j] <<= 2;
    k_done = k4_count << 2;
  }
  for (uint k = k_done; k < pc.in_features; ++k) {
    float b[TILE_N];
    [[unroll]] for (uint j = 0u; j < TILE_N; ++j) b[j] = W_AT(w_row[j] + k);
    [[unroll]] for (uint i = 0u; i < TILE_M; ++i) {
      const float a = X_AT(x_row[i] + k);
      [[unroll]] for (uint j = 0u; j < TILE_N; ++j) acc[i][j] = fma(a, b[j], acc[i][j]);
    }
  }

  // The epilogue runs as one rolled loop over a copy of the tile, so that its code (bias,
  // residual, activation) exists once, not TILE_M * TILE_N times: fully unrolled, a 32x32 tile
  // with tanh and a residual takes lavapipe minutes to compile. The copy is written with
  // constant indices, so `acc` itself stays in registers.
  float tile_out[TILE_M * TILE_N];
  [[unroll]] for (uint i = 0u; i < TILE_M; ++i)
    [[unroll]] for (uint j = 0u; j < TILE_N; ++j) tile_out[i * TILE_N + j] = acc[i][j];
  const uint row_count = min(TILE_M, pc.rows - row0);
  const uint col_count = min(TILE_N, pc.out_features - col0);
  [[dont_unroll]] for (uint i = 0u; i < row_count; ++i)
    [[dont_unroll]] for (uint j = 0u; j < col_count; ++j)
      linear_store(item, row0 + i, col0 + j, tile_out[i * TILE_N + j]);
}
