#include "runtime/body/procedural/cage_tube.hpp"

#include <algorithm>

#include "toho/error.hpp"

namespace toho::body::procedural {

Frame make_frame(const Vec3& axis, const Vec3& u_hint, const Vec3& v_hint) {
  Frame f;
  f.axis = normalized(axis);
  f.v = normalized(v_hint - f.axis * dot(v_hint, f.axis));
  f.u = normalized(u_hint - f.axis * dot(u_hint, f.axis) - f.v * dot(u_hint, f.v));
  return f;
}

Section scaled(const Section& s, double factor) {
  return {s.u_pos * factor, s.u_neg * factor, s.v_pos * factor, s.v_neg * factor, s.box};
}

Vec2 section_point(const Section& s, const Vec2& d) {
  const double qx = std::clamp(d.x * s.box, -1.0, 1.0), qy = std::clamp(d.y * s.box, -1.0, 1.0);
  return {qx * (qx >= 0 ? s.u_pos : s.u_neg), qy * (qy >= 0 ? s.v_pos : s.v_neg)};
}

std::vector<uint32_t> extrude_scaled(PolygonMesh& mesh, uint32_t face, double scale, const Vec3& offset,
                                     const SkinWeights& skin) {
  const Vec3 c = mesh.centroid(face);
  std::vector<Vec3> ring;
  for (uint32_t v : mesh.faces[face]) ring.push_back(c + (mesh.positions[v] - c) * scale + offset);
  const std::vector<SkinWeights> weights(ring.size(), skin);
  return mesh.extrude(face, ring, weights);
}

Tube::Tube(const PolygonMesh& mesh, uint32_t face, const Frame& frame) : face_(face) {
  const auto& loop = mesh.faces[face];
  const Vec3 c = mesh.centroid(face);
  std::vector<Vec2> raw;
  for (uint32_t v : loop) {
    const Vec3 d = mesh.positions[v] - c;
    const Vec2 p{dot(d, frame.u), dot(d, frame.v)};
    const double n = norm(p);
    if (n == 0) throw Error("procedural body cage: a tube's first face has a corner at its centroid");
    raw.push_back({p.x / n, p.y / n});
  }
  const size_t n = raw.size();
  double turning = 0;
  for (size_t i = 0; i < n; ++i) turning += cross(raw[i], raw[(i + 1) % n]);
  const double sense = turning >= 0 ? 1.0 : -1.0;
  // Mean phase: each corner turned back by its place in an even ring, then averaged.
  Vec2 mean;
  for (size_t i = 0; i < n; ++i) {
    const Vec2 back = cos_sin(-sense * 2 * kPi * static_cast<double>(i) / static_cast<double>(n));
    mean = mean + Vec2{raw[i].x * back.x - raw[i].y * back.y, raw[i].x * back.y + raw[i].y * back.x};
  }
  const double length = norm(mean);
  mean = {mean.x / length, mean.y / length};
  for (size_t i = 0; i < n; ++i) {
    const Vec2 turn = cos_sin(sense * 2 * kPi * static_cast<double>(i) / static_cast<double>(n));
    directions_.push_back({mean.x * turn.x - mean.y * turn.y, mean.x * turn.y + mean.y * turn.x});
  }
}

std::vector<uint32_t> Tube::extrude(PolygonMesh& mesh, const Vec3& center, const Frame& frame, const Section& section,
                                    const SkinWeights& skin) {
  return extrude(mesh, center, frame, section, [&](const Vec2&) { return skin; });
}

std::vector<uint32_t> Tube::extrude(PolygonMesh& mesh, const Vec3& center, const Frame& frame, const Section& section,
                                    const std::function<SkinWeights(const Vec2&)>& skin) {
  std::vector<Vec3> ring;
  std::vector<SkinWeights> weights;
  for (const Vec2& d : directions_) {
    const Vec2 p = section_point(section, d);
    ring.push_back(center + frame.u * p.x + frame.v * p.y);
    weights.push_back(skin(d));
  }
  return mesh.extrude(face_, ring, weights);
}

size_t Tube::corner_toward(const Vec2& direction) const {
  size_t best = 0;
  for (size_t i = 1; i < directions_.size(); ++i) {
    const auto score = [&](size_t k) { return directions_[k].x * direction.x + directions_[k].y * direction.y; };
    if (score(i) > score(best)) best = i;
  }
  return best;
}

}  // namespace toho::body::procedural
