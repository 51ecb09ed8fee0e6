#pragma once
// The glue ops of the four-stage runtime: each moves one stage's outputs into the next
// stage's inputs on the device, so that a chunk of requests needs no host round trip.
// Requests are laid out in blocks: goal-net rows [0, N) are the touch rows and [N, 2N) the
// task rows; inbetweener sequences [0, N) are the approach segments and [N, 2N) the
// manipulation segments of requests 0..N-1 (docs/MODEL.md, "Stage 1" to "The whole request").
#include <cstdint>
#include <span>

#include "toho/inr_ops.hpp"
#include "toho/tensor.hpp"

namespace toho {

// Stage 1 -> stage 2: t_final = t_init + t_off, R_final = R(r_off) · R_init; t_final goes to
// column goal_t_column of task row N + r of the goal net's input, R_final to row N + r of the
// BPS rotations.
struct ObjectPlacementParams {
  uint32_t requests = 0;
  uint32_t sampler_row_stride = 0;  // stage-1 output: t_off at column 0, r_off (6D) at 3
  uint32_t goal_row_stride = 0;
  uint32_t goal_t_column = 0;
};
struct ObjectPlacementOperands {
  const Tensor* sampler_out = nullptr;  // requests x sampler_row_stride
  const Tensor* initial = nullptr;      // requests x 12: R_init (9, row-major), t_init (3)
  Tensor* goal_input = nullptr;         // 2 requests x goal_row_stride
  Tensor* bps_rotations = nullptr;      // 2 requests x 9
};

// Stage 2 -> stage 3: the keyframes of both segments of each request, in each segment's own
// frame (docs/MODEL.md, "Stage 3": the start keyframe's pelvis J_0 + t projected onto the ground
// at the origin, its facing R·z projected onto the ground along +z). The approach runs from
// the start state to the touch keyframe, the manipulation from touch to task. 6D inputs are
// decoded and re-encoded, so the hypernetwork sees proper rotations.
struct SegmentKeyframesParams {
  uint32_t requests = 0;
  uint32_t joints = 0;
  uint32_t goal_row_stride = 0;  // goal-net output: pose (6 joints) at column 0, transl at 6 joints
};
struct SegmentKeyframesOperands {
  const Tensor* goal_out = nullptr;     // 2 requests x goal_row_stride
  const Tensor* start = nullptr;        // requests x (6 joints + 3): θ_0 (6D), t_0
  const Tensor* rest_joints = nullptr;  // requests x joints x 3 (only joint 0, the pelvis, is read)
  Tensor* x_h = nullptr;                // 2 requests x (12 joints + 3): [θ_1, θ_T, t_T - t_1]
  Tensor* key_rotations = nullptr;      // 2 requests x 2 x joints x 9
  Tensor* key_translations = nullptr;   // 2 requests x 6
  Tensor* frames = nullptr;             // 2 requests x 4: cos ψ, sin ψ, origin x, origin z
};

// Stage 3's frames back from their segment's frame: R_root <- Y^T R_root and
// t <- Y^T (t + J_0) + o - J_0, with Y the yaw of `frames` and J_0 the request's pelvis.
struct SegmentToCanonicalParams {
  std::span<const FramePiece> pieces;  // sequence = segment index in [0, 2 requests)
  uint32_t rows = 0;
  uint32_t requests = 0;
  uint32_t joints = 0;
};
struct SegmentToCanonicalOperands {
  const Tensor* frames = nullptr;       // 2 requests x 4
  const Tensor* rest_joints = nullptr;  // requests x joints x 3
  Tensor* rotations = nullptr;          // rows x joints x 9, in place (joint 0 changes)
  Tensor* translations = nullptr;       // rows x 3, in place
};

}  // namespace toho
