#include "runtime/body/procedural/polygon_mesh.hpp"

#include <algorithm>
#include <map>
#include <string>
#include <utility>

#include "toho/error.hpp"

namespace toho::body::procedural {
namespace {

[[noreturn]] void fail(const std::string& what) { throw Error("procedural body cage: " + what); }

// Position of `v` in `loop`, or loop.size() when absent.
size_t find_corner(const std::vector<uint32_t>& loop, uint32_t v) {
  return static_cast<size_t>(std::find(loop.begin(), loop.end(), v) - loop.begin());
}

}  // namespace

SkinWeights blend(const SkinWeights& a, double wa, const SkinWeights& b, double wb) {
  SkinWeights out;
  auto add = [&](const SkinWeights& from, double scale) {
    for (const JointWeight& jw : from) {
      if (jw.weight * scale == 0) continue;
      auto it = std::find_if(out.begin(), out.end(), [&](const JointWeight& o) { return o.joint == jw.joint; });
      if (it == out.end()) {
        out.push_back({jw.joint, jw.weight * scale});
      } else {
        it->weight += jw.weight * scale;
      }
    }
  };
  add(a, wa);
  add(b, wb);
  std::sort(out.begin(), out.end(), [](const JointWeight& l, const JointWeight& r) { return l.joint < r.joint; });
  return out;
}

uint32_t PolygonMesh::add_vertex(const Vec3& position, SkinWeights skin) {
  positions.push_back(position);
  weights.push_back(std::move(skin));
  return static_cast<uint32_t>(positions.size() - 1);
}

uint32_t PolygonMesh::add_face(std::vector<uint32_t> loop) {
  faces.push_back(std::move(loop));
  return static_cast<uint32_t>(faces.size() - 1);
}

uint32_t PolygonMesh::face_with_edge(uint32_t a, uint32_t b) const {
  for (size_t f = 0; f < faces.size(); ++f) {
    const auto& loop = faces[f];
    for (size_t i = 0; i < loop.size(); ++i) {
      if (loop[i] == a && loop[(i + 1) % loop.size()] == b) return static_cast<uint32_t>(f);
    }
  }
  fail("no face has the edge " + std::to_string(a) + " -> " + std::to_string(b));
}

uint32_t PolygonMesh::face_with_vertices(std::span<const uint32_t> vertices) const {
  for (size_t f = 0; f < faces.size(); ++f) {
    const auto& loop = faces[f];
    if (std::all_of(vertices.begin(), vertices.end(), [&](uint32_t v) { return find_corner(loop, v) < loop.size(); })) {
      return static_cast<uint32_t>(f);
    }
  }
  fail("no face holds the " + std::to_string(vertices.size()) + " vertices asked for");
}

Vec3 PolygonMesh::centroid(uint32_t face) const {
  Vec3 sum;
  for (uint32_t v : faces[face]) sum += positions[v];
  return sum * (1.0 / static_cast<double>(faces[face].size()));
}

uint32_t PolygonMesh::merge(std::span<const uint32_t> ids) {
  // Boundary edges: those whose reverse is not inside the set. Kept in the order met, so the
  // merged loop starts where the first face's boundary does (deterministic).
  std::vector<std::pair<uint32_t, uint32_t>> edges;
  for (uint32_t f : ids) {
    const auto& loop = faces[f];
    for (size_t i = 0; i < loop.size(); ++i) edges.emplace_back(loop[i], loop[(i + 1) % loop.size()]);
  }
  std::map<uint32_t, uint32_t> next;
  std::vector<uint32_t> starts;
  for (const auto& [a, b] : edges) {
    const bool inner = std::find(edges.begin(), edges.end(), std::pair{b, a}) != edges.end();
    if (inner) continue;
    if (!next.emplace(a, b).second) fail("merged faces are not a disk (vertex " + std::to_string(a) + ")");
    starts.push_back(a);
  }
  if (starts.empty()) fail("merged faces have no boundary");
  std::vector<uint32_t> loop{starts.front()};
  while (true) {
    const uint32_t v = next.at(loop.back());
    if (v == loop.front()) break;
    loop.push_back(v);
  }
  if (loop.size() != next.size()) fail("merged faces have more than one boundary");
  for (uint32_t f : ids) faces[f].clear();
  faces[ids.front()] = std::move(loop);
  return ids.front();
}

std::vector<uint32_t> PolygonMesh::extrude(uint32_t face, std::span<const Vec3> ring,
                                           std::span<const SkinWeights> skin) {
  const std::vector<uint32_t> old = faces[face];
  if (ring.size() != old.size() || skin.size() != old.size()) fail("extrusion ring size differs from the face");
  std::vector<uint32_t> fresh;
  for (size_t i = 0; i < old.size(); ++i) fresh.push_back(add_vertex(ring[i], skin[i]));
  const size_t n = old.size();
  // Each side quad walks the old edge in the old face's direction, so it takes the face's
  // place beside the neighbour across that edge and the orientation carries over.
  for (size_t i = 0; i < n; ++i) {
    const size_t j = (i + 1) % n;
    add_face({old[i], old[j], fresh[j], fresh[i]});
  }
  faces[face] = fresh;
  return fresh;
}

uint32_t PolygonMesh::split_edge(uint32_t a, uint32_t b, const Vec3& position, SkinWeights skin) {
  const uint32_t v = add_vertex(position, std::move(skin));
  int touched = 0;
  for (auto& loop : faces) {
    for (size_t i = 0; i < loop.size(); ++i) {
      const uint32_t p = loop[i], q = loop[(i + 1) % loop.size()];
      if ((p == a && q == b) || (p == b && q == a)) {
        loop.insert(loop.begin() + static_cast<std::ptrdiff_t>(i + 1), v);
        ++touched;
        break;
      }
    }
  }
  if (touched != 2)
    fail("edge " + std::to_string(a) + "-" + std::to_string(b) + " is in " + std::to_string(touched) + " faces, not 2");
  return v;
}

uint32_t PolygonMesh::split_face(uint32_t face, uint32_t a, uint32_t b) {
  const std::vector<uint32_t> loop = faces[face];
  const size_t n = loop.size(), ia = find_corner(loop, a), ib = find_corner(loop, b);
  if (ia == n || ib == n) fail("split chord is not inside the face");
  if ((ia + 1) % n == ib || (ib + 1) % n == ia || ia == ib) fail("split chord joins neighbouring corners");
  std::vector<uint32_t> first, second;
  for (size_t i = ia;; i = (i + 1) % n) {
    first.push_back(loop[i]);
    if (i == ib) break;
  }
  for (size_t i = ib;; i = (i + 1) % n) {
    second.push_back(loop[i]);
    if (i == ia) break;
  }
  faces[face] = std::move(first);
  return add_face(std::move(second));
}

void PolygonMesh::compact() {
  std::vector<uint32_t> remap(positions.size(), UINT32_MAX);
  std::vector<std::vector<uint32_t>> kept_faces;
  std::vector<Vec3> kept_positions;
  std::vector<SkinWeights> kept_weights;
  for (auto& loop : faces) {
    if (loop.empty()) continue;
    for (uint32_t& v : loop) {
      if (remap[v] == UINT32_MAX) {
        remap[v] = static_cast<uint32_t>(kept_positions.size());
        kept_positions.push_back(positions[v]);
        kept_weights.push_back(weights[v]);
      }
      v = remap[v];
    }
    kept_faces.push_back(std::move(loop));
  }
  faces = std::move(kept_faces);
  positions = std::move(kept_positions);
  weights = std::move(kept_weights);
}

void PolygonMesh::check_closed_manifold() const {
  std::map<std::pair<uint32_t, uint32_t>, int> directed;
  for (const auto& loop : faces) {
    if (loop.empty()) continue;
    if (loop.size() < 3) fail("a face has " + std::to_string(loop.size()) + " corners");
    for (size_t i = 0; i < loop.size(); ++i) {
      if (++directed[{loop[i], loop[(i + 1) % loop.size()]}] > 1) {
        fail("edge " + std::to_string(loop[i]) + " -> " + std::to_string(loop[(i + 1) % loop.size()]) +
             " is used twice");
      }
    }
  }
  for (const auto& [edge, count] : directed) {
    if (!directed.contains({edge.second, edge.first})) {
      fail("edge " + std::to_string(edge.first) + " -> " + std::to_string(edge.second) + " has no opposite (a hole)");
    }
  }
}

}  // namespace toho::body::procedural
