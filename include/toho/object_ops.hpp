#pragma once
// The object ops of stages 2 and 4 (docs/MODEL.md, "Stage 2" and "Stage 4"):
//   bps_encode     the goal net's object feature, min distances from a fixed basis
//   object_motion  the object carried by the right hand: Kabsch per frame, then eqs. 7-8
#include <cstdint>
#include <span>

#include "toho/inr_ops.hpp"
#include "toho/tensor.hpp"

namespace toho {

// out[r][k] = min_j | R_r p_{r,j} - b_k | for every request r and basis point k; the basis is
// not rotated (it moves with the object's translation, which cancels). Results go to column
// `out_column` of rows `out_row_stride` long, so they land inside the goal net's input.
struct BpsParams {
  uint32_t requests = 0;
  uint32_t points = 0;        // object points per request
  uint32_t basis_points = 0;  // 1024
  uint32_t out_row_stride = 0;
  uint32_t out_column = 0;
};
struct BpsOperands {
  const Tensor* points = nullptr;     // requests x points x 3, object-local
  const Tensor* rotations = nullptr;  // requests x 9, row-major R_o
  const Tensor* basis = nullptr;      // basis_points x 3
  Tensor* out = nullptr;              // requests x out_row_stride
};

// Stage 4 for each piece (a request's manipulation segment; its first row is the touch frame
// n = 1): with markers f_0 (palm) .. f_5 (fingertips), o_n^i = v_n^(f_i) - v_n^(f_0),
// R_n = argmin_R Σ_i |o_1^i - R o_n^i|^2 (a proper rotation: Horn's quaternion method with a
// fixed-sweep Jacobi eigensolver, deterministic; degenerate sets give the identity or the
// nearest rotation the solver reaches), then rot_n = R_n^T rot_1 and
// t_n = c_n + R_n^T (t_1 - c_1), c = mean of the six markers.
struct ObjectMotionParams {
  std::span<const FramePiece> pieces;
  uint32_t rows = 0;
  uint32_t sequences = 0;
  uint32_t marker_stride = 0;  // markers per row in `markers` (the first six are used)
};
struct ObjectMotionOperands {
  const Tensor* markers = nullptr;        // rows x marker_stride x 3
  const Tensor* touch_objects = nullptr;  // sequences x 12: rot_1 (9, row-major), t_1 (3)
  Tensor* rotations = nullptr;            // rows x 9
  Tensor* translations = nullptr;         // rows x 3
};

}  // namespace toho
