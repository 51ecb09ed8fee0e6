#pragma once
// Limbs, neck, head and fingers are grown as tubes: a face of the cage is extruded ring by ring,
// each ring placed in its own frame with an elliptical (or boxy) cross-section.
#include <cstdint>
#include <functional>
#include <vector>

#include "runtime/body/procedural/polygon_mesh.hpp"
#include "runtime/body/procedural/vec3.hpp"

namespace toho::body::procedural {

// An orthonormal frame: rings lie in the (u, v) plane, the tube runs along `axis`.
struct Frame {
  Vec3 axis, u, v;
};
// `axis` exact, v the part of v_hint across it, u the part of u_hint across both.
Frame make_frame(const Vec3& axis, const Vec3& u_hint, const Vec3& v_hint);

// Half-extents of a ring toward +u, -u, +v, -v. box = 1 gives an ellipse through the regular
// directions; box up to 2 pushes the diagonal corners out toward a rectangle.
struct Section {
  double u_pos = 0, u_neg = 0, v_pos = 0, v_neg = 0;
  double box = 1.0;
};
Section scaled(const Section& s, double factor);
Vec2 section_point(const Section& section, const Vec2& direction);

// Extrudes `face` to a copy of itself scaled by `scale` about its centroid and moved by
// `offset` (a knob or bump, rather than a tube). Returns the new vertices.
std::vector<uint32_t> extrude_scaled(PolygonMesh& mesh, uint32_t face, double scale, const Vec3& offset,
                                     const SkinWeights& skin);

class Tube {
 public:
  // Starts at `face`; ring directions are the face's corners seen from its centroid in `frame`,
  // evened out to equal angles (keeping their order and mean phase) so rings are regular.
  Tube(const PolygonMesh& mesh, uint32_t face, const Frame& frame);

  // The next ring: corner i at center + section_point(direction i) in `frame`. Returns its
  // vertices in the face's corner order.
  std::vector<uint32_t> extrude(PolygonMesh& mesh, const Vec3& center, const Frame& frame, const Section& section,
                                const SkinWeights& skin);
  // Same, with per-corner skin weights from the corner's direction.
  std::vector<uint32_t> extrude(PolygonMesh& mesh, const Vec3& center, const Frame& frame, const Section& section,
                                const std::function<SkinWeights(const Vec2&)>& skin);

  uint32_t face() const { return face_; }
  const std::vector<Vec2>& directions() const { return directions_; }
  // The corner whose direction is closest to `direction`.
  size_t corner_toward(const Vec2& direction) const;

 private:
  uint32_t face_;
  std::vector<Vec2> directions_;
};

}  // namespace toho::body::procedural
