#pragma once
// The body ops (FK and linear blend skinning, SMPL-X style) beyond the linear layer, which
// already does the two matrix products of the body: the shape blend (β · shapedirs +
// v_template, once per sequence) and the pose correctives (pose features · posedirs).
// Frames are addressed by pieces, as the inbetweener's: a run of consecutive rows of the
// frame buffers that belong to one sequence (whose shape-blended rest joints and vertices
// they use). Rows no piece covers are left untouched.
#include <cstdint>
#include <span>

#include "toho/body.hpp"
#include "toho/inr_ops.hpp"
#include "toho/tensor.hpp"

namespace toho {

// 6D rotations (docs/MODEL.md, "Conventions", "rows" convention) -> row-major 3x3, `count` of them.
struct Rot6dParams {
  uint32_t count = 0;
};
struct Rot6dOperands {
  const Tensor* rot6d = nullptr;  // count x 6
  Tensor* matrices = nullptr;     // count x 9
};

// Per frame, in parent order: G_j = G_parent · [R_j | J_j - J_parent], then
//   joints[j]     = G_j.t + t                           (world joint positions)
//   transforms[j] = [G_j.R | G_j.t - G_j.R · J_j + t]    (rest pose -> posed, for LBS)
//   pose_features = (R_j - I) for j = 1..54, row-major   (the posedirs input; optional)
// with J the sequence's shape-blended rest joints and t the frame's translation.
struct ForwardKinematicsParams {
  std::span<const FramePiece> pieces;
  uint32_t rows = 0;
  uint32_t sequences = 0;
  std::span<const int32_t> parents;  // kBodyJoints entries, parents[0] = -1, parents[j] < j
  bool pose_features = false;
};
struct ForwardKinematicsOperands {
  const Tensor* rotations = nullptr;     // rows x 55 x 9, local (parent-relative)
  const Tensor* translations = nullptr;  // rows x 3
  const Tensor* rest_joints = nullptr;   // sequences x 55 x 3
  Tensor* joints = nullptr;              // rows x 55 x 3
  Tensor* transforms = nullptr;          // rows x 55 x 12, row-major 3x4
  Tensor* pose_features = nullptr;       // rows x 486, when params.pose_features
};

// posed[row][v] = Σ_i w[v][i] · transforms[row][joint[v][i]] · [shaped[s][v] + offset[row][v]; 1]
// for the `vertices` vertices of a subset (the markers) or of the whole mesh. Influences are
// a fixed count per vertex (zero weights pad); joint ids travel as uint32 words, bit for bit.
struct SkinParams {
  std::span<const FramePiece> pieces;
  uint32_t rows = 0;
  uint32_t sequences = 0;
  uint32_t vertices = 0;
  uint32_t influences = 0;
  bool pose_offsets = false;
};
struct SkinOperands {
  const Tensor* shaped = nullptr;             // sequences x vertices x 3 (after the shape blend)
  const Tensor* influence_joints = nullptr;   // vertices x influences, uint32 words
  const Tensor* influence_weights = nullptr;  // vertices x influences
  const Tensor* pose_offsets = nullptr;       // rows x vertices x 3, when params.pose_offsets
  const Tensor* transforms = nullptr;         // rows x 55 x 12
  Tensor* posed = nullptr;                    // rows x vertices x 3
};

}  // namespace toho
