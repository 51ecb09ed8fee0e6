#pragma once
// The unit every per-frame op works in (the inbetweener's, the body's, the object's, the
// request's): `rows` consecutive rows of the frame buffers, from `first_row` on, that belong to
// one sequence (one segment's weights, keyframes or object). A batch is a list of pieces, so
// sequences of any lengths share one dispatch; kernels read them through kernels/common/pieces.glsl.
#include <cstdint>

namespace toho {

struct FramePiece {
  uint32_t sequence = 0;
  uint32_t first_row = 0;
  uint32_t rows = 0;
};

}  // namespace toho
