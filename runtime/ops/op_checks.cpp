#include "runtime/ops/op_checks.hpp"

#include <algorithm>
#include <limits>

#include "toho/error.hpp"

namespace toho::runtime {

void fail(std::string_view op, const std::string& what) { throw Error(std::string(op) + ": " + what); }

void check_32bit(std::string_view op, uint64_t elements, const char* name) {
  if (elements > std::numeric_limits<uint32_t>::max()) {
    fail(op, std::string(name) + " needs " + std::to_string(elements) + " elements, over the 2^32-1 limit");
  }
}

uint32_t check_pieces(std::string_view op, std::span<const FramePiece> pieces, uint32_t rows, uint32_t sequences) {
  if (pieces.empty()) fail(op, "no pieces");
  uint32_t largest = 0;
  for (size_t i = 0; i < pieces.size(); ++i) {
    const auto& p = pieces[i];
    if (p.rows == 0) fail(op, "piece " + std::to_string(i) + " has no rows");
    if (p.sequence >= sequences) {
      fail(op, "piece " + std::to_string(i) + " uses sequence " + std::to_string(p.sequence) + " of " +
                   std::to_string(sequences));
    }
    if (uint64_t{p.first_row} + p.rows > rows) {
      fail(op, "piece " + std::to_string(i) + " (rows " + std::to_string(p.first_row) + ".." +
                   std::to_string(uint64_t{p.first_row} + p.rows) + ") runs past the " + std::to_string(rows) +
                   " rows of the frame buffers");
    }
    largest = std::max(largest, p.rows);
  }
  return largest;
}

}  // namespace toho::runtime
