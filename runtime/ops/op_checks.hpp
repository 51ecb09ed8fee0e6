#pragma once
// The checks every op family's validation shares: the one error shape "<op>: <what>", 32-bit
// indexing limits, and frame pieces (toho/frame_piece.hpp) inside the frame buffers.
#include <cstdint>
#include <span>
#include <string>
#include <string_view>

#include "toho/frame_piece.hpp"

namespace toho::runtime {

// Throws toho::Error "<op>: <what>".
[[noreturn]] void fail(std::string_view op, const std::string& what);

// Throws unless `elements` fits the kernels' 32-bit indexing.
void check_32bit(std::string_view op, uint64_t elements, const char* name);

// Throws unless every piece is non-empty, inside `rows` and names one of `sequences`.
// Returns the largest piece (rows), which sizes a frame op's dispatch grid.
uint32_t check_pieces(std::string_view op, std::span<const FramePiece> pieces, uint32_t rows, uint32_t sequences);

}  // namespace toho::runtime
