#pragma once
// A closed polygon mesh edited by box-modelling operations (extrude, merge, split), each of
// which keeps the mesh a closed, consistently oriented 2-manifold. Every vertex carries its
// skin weights, so that the operations that add vertices say who moves them.
#include <cstdint>
#include <span>
#include <vector>

#include "runtime/body/procedural/vec3.hpp"

namespace toho::body::procedural {

struct JointWeight {
  uint32_t joint = 0;
  double weight = 0;
};
using SkinWeights = std::vector<JointWeight>;

// Blends of joint weights: a * wa + b * wb, entries merged by joint.
SkinWeights blend(const SkinWeights& a, double wa, const SkinWeights& b, double wb);

class PolygonMesh {
 public:
  // Faces are vertex loops, counter-clockwise seen from outside. Removed faces are left empty
  // until compact(), so face ids stay valid while the mesh is being built.
  std::vector<Vec3> positions;
  std::vector<SkinWeights> weights;
  std::vector<std::vector<uint32_t>> faces;

  uint32_t add_vertex(const Vec3& position, SkinWeights skin);
  uint32_t add_face(std::vector<uint32_t> loop);

  // The face holding the directed edge a -> b; throws when there is none.
  uint32_t face_with_edge(uint32_t a, uint32_t b) const;
  // The face holding all of `vertices`; throws when there is none.
  uint32_t face_with_vertices(std::span<const uint32_t> vertices) const;
  Vec3 centroid(uint32_t face) const;

  // Replaces a disk of faces by one face, its boundary; interior vertices become unused.
  // Returns the merged face (the first id of `ids`).
  uint32_t merge(std::span<const uint32_t> ids);
  // Moves `face` out to a new loop of vertices (one per corner, same order) joined to the old
  // loop by quads; the face becomes the new loop. Returns the new vertices.
  std::vector<uint32_t> extrude(uint32_t face, std::span<const Vec3> ring, std::span<const SkinWeights> skin);
  // Inserts a vertex into the edge a-b (both faces beside it gain a corner).
  uint32_t split_edge(uint32_t a, uint32_t b, const Vec3& position, SkinWeights skin);
  // Cuts a face along the chord a-b (two corners of it, not neighbours); returns the new face,
  // the part from b round to a, while `face` keeps the part from a round to b.
  uint32_t split_face(uint32_t face, uint32_t a, uint32_t b);

  // Drops removed faces and unused vertices.
  void compact();
  // Throws toho::Error unless every directed edge appears once and its reverse once.
  void check_closed_manifold() const;

  uint32_t vertex_count() const { return static_cast<uint32_t>(positions.size()); }
  uint32_t face_count() const { return static_cast<uint32_t>(faces.size()); }
};

}  // namespace toho::body::procedural
