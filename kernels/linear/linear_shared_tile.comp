#version 450
// Batched linear layer for GPUs: the textbook shared-memory tiling. A workgroup of
// (BLOCK_M/THREAD_M) x (BLOCK_N/THREAD_N) invocations computes a BLOCK_M x BLOCK_N block of Y;
// per step of BLOCK_K it stages X and W tiles in shared memory (coalesced loads along K), then
// each invocation accumulates THREAD_M x THREAD_N outputs from shared memory. Invocations own
// strided rows and columns, so shared-memory reads and global stores stay conflict-free and
// coalesced.
#extension GL_EXT_control_flow_attributes : require
#extension GL_GOOGLE_include_directive : require

#define LINEAR_XW_TYPE float
#include "linear_common.glsl"

layout(local_size_x_id = 0) in;  // = (BLOCK_M / THREAD_M) * (BLOCK_N / THREAD_N)
layout(constant_id = 10) const uint BLOCK_M = 64;
layout(constant_id = 11) const uint BLOCK_N = 64;
layout(constant_id = 12) const uint BLOCK_K = 16;
layout(constant_id = 13) const uint THREAD_M = 4;
layout(constant_id = 14) const uint THREAD_N = 4;

const uint THREADS_N = BLOCK_N / THREAD_N;
const uint THREADS = (BLOCK_M / THREAD_M) * THREADS_N;

// K-major tiles: x_tile[k * BLOCK_M + m], w_tile[k * BLOCK_N + n].
shared float x_tile[BLOCK_K * BLOCK_M];
shared float w_tile[BLOCK_K * BLOCK_N];

void main() {
  const uint item = gl_WorkGroupID.y + pc.item_base;
  const uint col_blocks = (pc.out_features + BLOCK_N - 1u) / BLOCK_N;
  const uint row0 = (gl_WorkGroupID.x / col_blocks) * BLOCK_M;
  const uint col0 = (gl_WorkGroupID.x % col_blocks) * BLOCK_N;
  const uint tid = gl_LocalInvocationID.x;
  const uint tn = tid % THREADS_N;
  const uint tm = tid / THREADS_N;
  const uint x_base = item * pc.x_item_stride;
  const uint w_base = item * pc.w_item_stride;

  float acc[THREAD_M][THREAD_N];
  [[unroll]] for (uint i = 0u; i < THREAD_M; ++i)
    [[unroll]] for (uint j = 0u; j < THREAD_N; ++j) acc[i][j] = 0.0;

  for (uint k0 = 0u; k0 < pc.in_features; k0 += BLOCK_K) {
    for (uint e = tid; e < BLOCK_M * BLOCK_K; e += THREADS) {
      uint m = e / BLOCK_K, k = e % BLOCK_K;
      uint row = row0 + m, kk = k0 + k;
      x_tile[k * BLOCK_M + m] =
          (row < pc.rows && kk < pc.in_features) ? x_data[x_base + row * pc.x_row_stride + kk] : 0.0;
    }
    for (uint e = tid; e < BLOCK_N * BLOCK_K; e += THREADS) {
      uint n = e / BLOCK_K, k = e % BLOCK_K;
      uint col = col0 + n, kk = k0 + k;
      w_tile[k * BLOCK_N + n] =
          (col < pc.out_features && kk < pc.in_features) ? w_data[w_base + col * pc.w_row_stride + kk] : 0.0;
    }
    barrier();
    for (uint k = 0u; k < BLOCK_K; ++k) {
      float a[THREAD_M];
      float b[THREAD_N];
      [[unroll]] for (uint i = 0u; i < THREAD_M; ++i) a[i] = x_tile[k * BLOCK_M + tm + i * (BLOCK_M / THREAD_M)];
      [[unroll]] for (uint j = 0u; j < THREAD_N; ++j) b[j] = w_tile[k * BLOCK_N + tn + j * THREADS_N];
      [[unroll]] for (uint i = 0u; i < THREAD_M; ++i)
        [[unroll]] for (uint j = 0u; j < THREAD_N; ++j) acc[i][j] = fma(a[i], b[j], acc[i][j]);
    }
    barrier();
  }

  [[unroll]] for (uint i = 0u; i < THREAD_M; ++i) {
    uint row = row0 + tm + i * (BLOCK_M / THREAD_M);
    if (row >= pc.rows) break;
    [[unroll]] for (uint j = 0u; j < THREAD_N; ++j) {
      uint col = col0 + tn + j * THREADS_N;
      if (col < pc.out_features) linear_store(item, row, col, acc[i][j]);
    }
  }
}
