#pragma once
// The three ops of the motion inbetweener beyond the linear layer (docs/MODEL.md, "Stage 3"):
// FMM weight synthesis, one INR layer over a ragged batch of frames, and output assembly.
// Frames are addressed by pieces: each piece is a run of consecutive rows of the frame
// buffers (τ, activations, outputs) that belong to one sequence, whose weights it uses.
#include <cstdint>
#include <span>

#include "toho/frame_piece.hpp"
#include "toho/linear.hpp"
#include "toho/tensor.hpp"

namespace toho {

// W[s] = W_shared ⊙ 2·sigmoid(A[s]·B[s]) and b[s] = b_shared + db[s] for s in [0, sequences),
// with A (out x rank), B (rank x in) and db (out) read from sequence s's row of the connector
// output at the given offsets. W[s] rows are padded to w_row_stride with zeros.
struct FmmParams {
  uint32_t sequences = 0;
  uint32_t out_features = 0;
  uint32_t in_features = 0;
  uint32_t w_row_stride = 0;
  uint32_t rank = 0;
  uint32_t connector_stride = 0;  // floats per sequence in the connector output
  uint32_t a_offset = 0, b_offset = 0, db_offset = 0;
};
struct FmmOperands {
  const Tensor* connector = nullptr;  // sequences x connector_stride
  const Tensor* w_shared = nullptr;   // out x in
  const Tensor* b_shared = nullptr;   // out
  Tensor* weight = nullptr;           // sequences x out x w_row_stride
  Tensor* bias = nullptr;             // sequences x out
};

// Y[row] = act(W[s] · concat[X[row], γ(τ[row])] + b[s]) for every row of every piece.
// x_features == 0 is the first layer (input γ(τ) alone; x may be null).
struct InrLayerParams {
  std::span<const FramePiece> pieces;
  uint32_t rows = 0;       // rows of the frame buffers
  uint32_t sequences = 0;  // weight sets in `weight`
  uint32_t out_features = 0;
  uint32_t x_features = 0;
  uint32_t time_frequencies = 0;  // K: γ has 1 + 2K features
  uint32_t x_row_stride = 0;
  uint32_t w_row_stride = 0;  // >= x_features + 1 + 2K
  uint32_t y_row_stride = 0;
  Activation activation = Activation::relu;
};
struct InrLayerOperands {
  const Tensor* x = nullptr;       // rows x x_row_stride
  const Tensor* tau = nullptr;     // rows
  const Tensor* weight = nullptr;  // sequences x out x w_row_stride
  const Tensor* bias = nullptr;    // sequences x out
  Tensor* y = nullptr;             // rows x y_row_stride
};

// Per frame: rotations from the 6D pose, trajectory (1-τ) t_1 + τ t_T + t_off, the τ-domain
// endpoint blend with the keyframes (slerp per joint, lerp of translation), contact logits.
struct InrOutputParams {
  std::span<const FramePiece> pieces;
  uint32_t rows = 0;
  uint32_t sequences = 0;
  uint32_t joints = 0;
  uint32_t y_row_stride = 0;  // >= 6 * joints + 3 + contact_count
  uint32_t contact_count = 0;
  float blend_tau = 0.0f;
};
struct InrOutputOperands {
  const Tensor* y = nullptr;                 // rows x y_row_stride (the INR output layer)
  const Tensor* tau = nullptr;               // rows
  const Tensor* key_rotations = nullptr;     // sequences x 2 (start, end) x joints x 9, row-major
  const Tensor* key_translations = nullptr;  // sequences x 2 x 3
  Tensor* rotations = nullptr;               // rows x joints x 9
  Tensor* translations = nullptr;            // rows x 3
  Tensor* contacts = nullptr;                // rows x contact_count (null when 0)
};

}  // namespace toho
