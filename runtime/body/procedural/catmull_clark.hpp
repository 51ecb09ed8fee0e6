#pragma once
// Catmull-Clark subdivision of a closed polygon mesh, kept as a sparse linear operator from the
// coarse vertices to the fine ones. Positions, skin weights and shape displacements are all
// subdivided by the same operator, so the shape directions stay linear and the weights keep
// summing to 1 (every row is an affine combination with non-negative coefficients).
#include <array>
#include <cstdint>
#include <span>
#include <vector>

namespace toho::body::procedural {

// Row-major sparse matrix: row r holds (columns[k], values[k]) for k in [offsets[r], offsets[r+1]).
struct SparseRows {
  uint32_t column_count = 0;
  std::vector<uint32_t> offsets{0};
  std::vector<uint32_t> columns;
  std::vector<double> values;

  uint32_t row_count() const { return static_cast<uint32_t>(offsets.size() - 1); }
};

struct Subdivision {
  std::vector<std::array<uint32_t, 4>> quads;  // fine faces, orientation kept
  SparseRows op;                               // fine vertices x coarse vertices
};

// One Catmull-Clark step. Fine vertices are the coarse vertices' new positions, then one per
// edge, then one per face. Throws toho::Error if the mesh is not a closed 2-manifold.
Subdivision catmull_clark(const std::vector<std::vector<uint32_t>>& faces, uint32_t vertex_count);

// outer * inner: the operator of applying inner, then outer.
SparseRows compose(const SparseRows& outer, const SparseRows& inner);

// op * values, values being column_count rows of `width` numbers each.
std::vector<double> apply(const SparseRows& op, std::span<const double> values, size_t width);

}  // namespace toho::body::procedural
