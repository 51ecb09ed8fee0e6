#include "runtime/body/procedural/catmull_clark.hpp"

#include <algorithm>
#include <map>
#include <string>
#include <utility>

#include "toho/error.hpp"

namespace toho::body::procedural {
namespace {

[[noreturn]] void fail(const std::string& what) { throw Error("catmull-clark: " + what); }

// Accumulates one sparse row; columns merged, then emitted in increasing order.
class RowBuilder {
 public:
  void add(uint32_t column, double value) {
    for (auto& [c, v] : entries_) {
      if (c == column) {
        v += value;
        return;
      }
    }
    entries_.emplace_back(column, value);
  }
  void emit(SparseRows& rows) {
    std::sort(entries_.begin(), entries_.end());
    for (const auto& [c, v] : entries_) {
      rows.columns.push_back(c);
      rows.values.push_back(v);
    }
    rows.offsets.push_back(static_cast<uint32_t>(rows.columns.size()));
    entries_.clear();
  }

 private:
  std::vector<std::pair<uint32_t, double>> entries_;
};

struct Edge {
  uint32_t a = 0, b = 0;
  std::vector<uint32_t> faces;
};

}  // namespace

Subdivision catmull_clark(const std::vector<std::vector<uint32_t>>& faces, uint32_t vertex_count) {
  // Edge ids in the order the faces meet them, so the fine numbering is deterministic.
  std::map<std::pair<uint32_t, uint32_t>, uint32_t> edge_ids;
  std::vector<Edge> edges;
  std::vector<std::vector<uint32_t>> face_edges(faces.size());
  std::vector<std::vector<uint32_t>> vertex_faces(vertex_count), vertex_edges(vertex_count);
  for (size_t f = 0; f < faces.size(); ++f) {
    const auto& loop = faces[f];
    if (loop.size() < 3) fail("face " + std::to_string(f) + " has " + std::to_string(loop.size()) + " corners");
    for (size_t i = 0; i < loop.size(); ++i) {
      const uint32_t a = loop[i], b = loop[(i + 1) % loop.size()];
      if (a >= vertex_count || b >= vertex_count) fail("face " + std::to_string(f) + " names a missing vertex");
      const auto key = std::minmax(a, b);
      auto [it, fresh] = edge_ids.emplace(key, static_cast<uint32_t>(edges.size()));
      if (fresh) {
        edges.push_back({key.first, key.second, {}});
        vertex_edges[a].push_back(it->second);
        vertex_edges[b].push_back(it->second);
      }
      edges[it->second].faces.push_back(static_cast<uint32_t>(f));
      face_edges[f].push_back(it->second);
      vertex_faces[a].push_back(static_cast<uint32_t>(f));
    }
  }
  for (const Edge& e : edges) {
    if (e.faces.size() != 2) {
      fail("edge " + std::to_string(e.a) + "-" + std::to_string(e.b) + " is in " + std::to_string(e.faces.size()) +
           " faces; the mesh must be a closed 2-manifold");
    }
  }

  const uint32_t edge_base = vertex_count;
  const uint32_t face_base = vertex_count + static_cast<uint32_t>(edges.size());
  Subdivision out;
  out.op.column_count = vertex_count;
  RowBuilder row;
  auto add_face_point = [&](uint32_t f, double scale) {
    const double share = scale / static_cast<double>(faces[f].size());
    for (uint32_t v : faces[f]) row.add(v, share);
  };
  // New vertex point: ((n - 2) v + mean of neighbours + mean of face points) / n.
  for (uint32_t v = 0; v < vertex_count; ++v) {
    const size_t n = vertex_edges[v].size();
    if (n < 3 || vertex_faces[v].size() != n) {
      fail("vertex " + std::to_string(v) + " has " + std::to_string(n) + " edges and " +
           std::to_string(vertex_faces[v].size()) + " faces");
    }
    const double inv_n = 1.0 / static_cast<double>(n);
    const double inv_n2 = inv_n * inv_n;
    row.add(v, static_cast<double>(n - 2) * inv_n);
    for (uint32_t e : vertex_edges[v]) row.add(edges[e].a == v ? edges[e].b : edges[e].a, inv_n2);
    for (uint32_t f : vertex_faces[v]) add_face_point(f, inv_n2);
    row.emit(out.op);
  }
  // Edge point: the mean of the two ends and the two face points.
  for (const Edge& e : edges) {
    row.add(e.a, 0.25);
    row.add(e.b, 0.25);
    add_face_point(e.faces[0], 0.25);
    add_face_point(e.faces[1], 0.25);
    row.emit(out.op);
  }
  for (uint32_t f = 0; f < faces.size(); ++f) {
    add_face_point(f, 1.0);
    row.emit(out.op);
  }
  // Corner i of face f becomes the quad (corner, next edge, face point, previous edge).
  for (uint32_t f = 0; f < faces.size(); ++f) {
    const size_t k = faces[f].size();
    for (size_t i = 0; i < k; ++i) {
      out.quads.push_back(
          {faces[f][i], edge_base + face_edges[f][i], face_base + f, edge_base + face_edges[f][(i + k - 1) % k]});
    }
  }
  return out;
}

SparseRows compose(const SparseRows& outer, const SparseRows& inner) {
  if (outer.column_count != inner.row_count()) fail("operator sizes do not chain");
  SparseRows out;
  out.column_count = inner.column_count;
  std::vector<double> accumulator(inner.column_count, 0.0);
  std::vector<char> used(inner.column_count, 0);
  std::vector<uint32_t> touched;
  for (uint32_t r = 0; r < outer.row_count(); ++r) {
    for (uint32_t k = outer.offsets[r]; k < outer.offsets[r + 1]; ++k) {
      const uint32_t middle = outer.columns[k];
      const double w = outer.values[k];
      for (uint32_t m = inner.offsets[middle]; m < inner.offsets[middle + 1]; ++m) {
        const uint32_t c = inner.columns[m];
        if (!used[c]) used[c] = 1, touched.push_back(c);
        accumulator[c] += w * inner.values[m];
      }
    }
    std::sort(touched.begin(), touched.end());
    for (uint32_t c : touched) {
      out.columns.push_back(c);
      out.values.push_back(accumulator[c]);
      accumulator[c] = 0.0;
      used[c] = 0;
    }
    touched.clear();
    out.offsets.push_back(static_cast<uint32_t>(out.columns.size()));
  }
  return out;
}

std::vector<double> apply(const SparseRows& op, std::span<const double> values, size_t width) {
  if (values.size() != size_t{op.column_count} * width) fail("operand size does not match the operator");
  std::vector<double> out(size_t{op.row_count()} * width, 0.0);
  for (uint32_t r = 0; r < op.row_count(); ++r) {
    double* target = &out[size_t{r} * width];
    for (uint32_t k = op.offsets[r]; k < op.offsets[r + 1]; ++k) {
      const double w = op.values[k];
      const double* source = &values[size_t{op.columns[k]} * width];
      for (size_t c = 0; c < width; ++c) target[c] += w * source[c];
    }
  }
  return out;
}

}  // namespace toho::body::procedural
