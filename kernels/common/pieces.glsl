// The frame pieces of a per-frame op, three words each (toho::FramePiece in
// include/toho/frame_piece.hpp): the sequence, its first row in the frame buffers, its rows.
// The including kernel defines PIECE_BINDING, the binding its piece buffer takes.
#ifndef PIECE_BINDING
#error "define PIECE_BINDING before including common/pieces.glsl"
#endif

layout(std430, binding = PIECE_BINDING) readonly buffer PieceBuffer { uint pieces[]; };

uint piece_sequence(uint piece) { return pieces[3u * piece]; }
uint piece_first_row(uint piece) { return pieces[3u * piece + 1u]; }
uint piece_rows(uint piece) { return pieces[3u * piece + 2u]; }
