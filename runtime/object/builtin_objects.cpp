// Built-in objects, made in code so that a request needs no file: closed, outward-oriented
// triangle meshes in metres, origin at the object's centre, y up (sizes in docs/OBJECTS.md).
// Angles go through body::procedural::cos_sin, not libm, so the vertices (and hence the surface
// samples) are the same bits on every machine.
#include <algorithm>
#include <functional>

#include "runtime/body/procedural/vec3.hpp"
#include "runtime/object/object_checks.hpp"
#include "toho/error.hpp"
#include "toho/object.hpp"

namespace toho {
namespace {

using body::procedural::cos_sin;
using body::procedural::kPi;
using body::procedural::Vec2;
using body::procedural::Vec3;

constexpr uint32_t kAroundSegments = 48;  // around a turned profile: 1 mm chords at r = 8 cm

// A surface swept through rings: each ring is one point (a pole, a cap's centre) or `around`
// points; consecutive rings are joined by quads (or fans at a pole). Closed when the sweep
// starts and ends at a pole.
struct MeshBuilder {
  std::vector<double> vertices;
  std::vector<uint32_t> triangles;

  uint32_t add(const Vec3& p) {
    vertices.insert(vertices.end(), {p.x, p.y, p.z});
    return uint32_t(vertices.size() / 3 - 1);
  }

  void sweep(const std::vector<std::vector<Vec3>>& rings) {
    std::vector<uint32_t> previous;
    for (const std::vector<Vec3>& ring : rings) {
      std::vector<uint32_t> current;
      for (const Vec3& p : ring) current.push_back(add(p));
      if (!previous.empty()) join(previous, current);
      previous = std::move(current);
    }
  }

  // Triangles (a_j, a_j+1, b_j+1) and (a_j, b_j+1, b_j): a pole repeats its one index, and the
  // triangle that would collapse is left out. One winding for every band keeps the sweep
  // consistently oriented; part() then turns it outward.
  void join(const std::vector<uint32_t>& a, const std::vector<uint32_t>& b) {
    const size_t n = std::max(a.size(), b.size());
    const auto at = [n](const std::vector<uint32_t>& ring, size_t j) {
      return ring.size() == 1 ? ring[0] : ring[j % n];
    };
    for (size_t j = 0; j < n; ++j) {
      if (a.size() > 1) triangles.insert(triangles.end(), {at(a, j), at(a, j + 1), at(b, j + 1)});
      if (b.size() > 1) triangles.insert(triangles.end(), {at(a, j), at(b, j + 1), at(b, j)});
    }
  }
};

// A ring of `around` points at radius r and height y around the y axis; a pole when r = 0.
std::vector<Vec3> turned_ring(const Vec2& radius_height, uint32_t around) {
  if (radius_height.x == 0) return {Vec3{0, radius_height.y, 0}};
  std::vector<Vec3> ring;
  for (uint32_t j = 0; j < around; ++j) {
    const Vec2 c = cos_sin(2 * kPi * j / around);
    ring.push_back({radius_height.x * c.x, radius_height.y, -radius_height.x * c.y});
  }
  return ring;
}

// A solid of revolution: the profile (radius, height) runs from a point on the axis to another.
MeshBuilder turned(const std::vector<Vec2>& profile) {
  std::vector<std::vector<Vec3>> rings;
  for (const Vec2& point : profile) rings.push_back(turned_ring(point, kAroundSegments));
  MeshBuilder mesh;
  mesh.sweep(rings);
  return mesh;
}

// Appends `curve(t)` for t in (0, 1] in `steps` steps (the start is the previous point).
void append_curve(std::vector<Vec2>& profile, int steps, const std::function<Vec2(double)>& curve) {
  for (int i = 1; i <= steps; ++i) profile.push_back(curve(double(i) / steps));
}

struct ObjectMesh {
  std::vector<float> vertices;
  std::vector<uint32_t> triangles;

  // Adds a closed part, turned outward: its signed volume must come out positive.
  void add_part(const MeshBuilder& part) {
    std::vector<float> part_vertices(part.vertices.begin(), part.vertices.end());
    std::vector<uint32_t> part_triangles = part.triangles;
    if (object::signed_volume(part_vertices, part_triangles) < 0)
      for (size_t t = 0; t < part_triangles.size(); t += 3) std::swap(part_triangles[t + 1], part_triangles[t + 2]);
    const uint32_t offset = uint32_t(vertices.size() / 3);
    vertices.insert(vertices.end(), part_vertices.begin(), part_vertices.end());
    for (uint32_t index : part_triangles) triangles.push_back(index + offset);
  }
};

// A mug: a cylindrical cup, radius 4 cm, 10 cm tall, 4 mm wall and 6 mm bottom, open at the
// top; a handle on +x (a 5 mm tube bent through a half circle of radius 3 cm) whose capped ends
// sit inside the wall. The origin is the centre of the cup's cylinder.
ObjectMesh make_mug() {
  constexpr double radius = 0.04, half_height = 0.05, wall = 0.004, bottom = 0.006;
  ObjectMesh mug;
  mug.add_part(turned({{0, -half_height},
                       {radius, -half_height},
                       {radius, half_height},
                       {radius - wall, half_height},
                       {radius - wall, -half_height + bottom},
                       {0, -half_height + bottom}}));

  constexpr double bend_radius = 0.03, tube_radius = 0.005, bend_centre_x = radius - wall / 2;
  constexpr uint32_t along = 24, around = 12;
  const auto centre = [&](double phi) {
    const Vec2 c = cos_sin(phi);
    return Vec3{bend_centre_x + bend_radius * c.x, bend_radius * c.y, 0};
  };
  std::vector<std::vector<Vec3>> rings{{centre(kPi / 2)}};
  for (uint32_t i = 0; i <= along; ++i) {
    const double phi = kPi / 2 - kPi * i / along;  // top to bottom through +x
    const Vec2 c = cos_sin(phi);
    const Vec3 outward{c.x, c.y, 0}, side{0, 0, 1};
    std::vector<Vec3> ring;
    for (uint32_t j = 0; j < around; ++j) {
      const Vec2 d = cos_sin(2 * kPi * j / around);
      ring.push_back(centre(phi) + (outward * d.x + side * d.y) * tube_radius);
    }
    rings.push_back(std::move(ring));
  }
  rings.push_back({centre(-kPi / 2)});
  MeshBuilder handle;
  handle.sweep(rings);
  mug.add_part(handle);
  return mug;
}

// A bottle, 7 cm across and 25 cm tall, closed: body to 3 cm above the origin, a shoulder
// narrowing to a 13 mm neck, a 14.5 mm lip. The origin is the middle of its height, on the axis.
ObjectMesh make_bottle() {
  constexpr double radius = 0.035, half_height = 0.125, neck = 0.013, lip = 0.0145;
  constexpr double shoulder_bottom = 0.03, shoulder_top = 0.075, lip_bottom = 0.113;
  std::vector<Vec2> profile{{0, -half_height}, {radius, -half_height}, {radius, shoulder_bottom}};
  append_curve(profile, 10, [&](double t) {
    const double blend = 0.5 - 0.5 * cos_sin(kPi * t).x;  // smooth at both ends
    return Vec2{radius + (neck - radius) * blend, shoulder_bottom + (shoulder_top - shoulder_bottom) * t};
  });
  profile.insert(profile.end(), {{neck, lip_bottom}, {lip, lip_bottom}, {lip, half_height}, {0, half_height}});
  ObjectMesh bottle;
  bottle.add_part(turned(profile));
  return bottle;
}

// A closed box with half extents (hx, hy, hz) along x, y, z, centred on the origin.
ObjectMesh make_box_of(double hx, double hy, double hz) {
  MeshBuilder box;
  for (int i = 0; i < 8; ++i) box.add({i & 1 ? hx : -hx, i & 2 ? hy : -hy, i & 4 ? hz : -hz});
  // Each face counter-clockwise seen from outside (vertex bit 0 = +x, bit 1 = +y, bit 2 = +z).
  box.triangles = {0, 2, 3, 0, 3, 1,   // -z
                   4, 5, 7, 4, 7, 6,   // +z
                   0, 4, 6, 0, 6, 2,   // -x
                   1, 3, 7, 1, 7, 5,   // +x
                   0, 1, 5, 0, 5, 4,   // -y
                   2, 6, 7, 2, 7, 3};  // +y
  ObjectMesh mesh;
  mesh.add_part(box);
  return mesh;
}

// A box 10 x 6 x 4 cm along x, y, z.
ObjectMesh make_box() { return make_box_of(0.05, 0.03, 0.02); }

// A crate 40 x 30 x 30 cm (x, y, z): an object for two hands.
ObjectMesh make_crate() { return make_box_of(0.20, 0.15, 0.15); }

// A ball 6 cm across: 24 rings from pole to pole (2 mm chords at the equator).
ObjectMesh make_ball() {
  constexpr double radius = 0.03;
  constexpr int rings = 24;
  std::vector<Vec2> profile{{0, -radius}};
  append_curve(profile, rings, [&](double t) {
    const Vec2 c = cos_sin(kPi * t);  // from the bottom pole (t = 0) to the top (t = 1)
    return Vec2{t == 1.0 ? 0.0 : radius * c.y, -radius * c.x};
  });
  ObjectMesh ball;
  ball.add_part(turned(profile));
  return ball;
}

// A bowl 16 cm across and 6 cm tall, 5 mm wall, on a flat 7 cm base; the origin is the middle
// of its height, on the axis.
ObjectMesh make_bowl() {
  constexpr double rim = 0.08, half_height = 0.03, base = 0.035, wall = 0.005;
  std::vector<Vec2> profile{{0, -half_height}, {base, -half_height}};
  append_curve(profile, 16, [&](double t) {  // outside: from the base out and up to the rim
    const Vec2 c = cos_sin(kPi / 2 * t);
    return Vec2{base + (rim - base) * c.y, -half_height + 2 * half_height * (1 - c.x)};
  });
  profile.push_back({rim - wall, half_height});
  append_curve(profile, 16, [&](double t) {  // inside: from the rim down to the floor
    const Vec2 c = cos_sin(kPi / 2 * (1 - t));
    const double inner_base = base - wall, inner_depth = 2 * half_height - wall;
    return Vec2{inner_base + (rim - wall - inner_base) * c.y, half_height - inner_depth * c.x};
  });
  profile.push_back({0, -half_height + wall});
  ObjectMesh bowl;
  bowl.add_part(turned(profile));
  return bowl;
}

struct BuiltinObject {
  const char* name;
  ObjectMesh (*make)();
};
constexpr BuiltinObject kBuiltinObjects[] = {{"mug", make_mug},   {"bottle", make_bottle}, {"box", make_box},
                                             {"bowl", make_bowl}, {"ball", make_ball},     {"crate", make_crate}};

}  // namespace

std::vector<std::string> builtin_object_names() {
  std::vector<std::string> names;
  for (const BuiltinObject& object : kBuiltinObjects) names.emplace_back(object.name);
  return names;
}

ObjectShape builtin_object(std::string_view name, const ObjectLoadOptions& options) {
  for (const BuiltinObject& object : kBuiltinObjects)
    if (name == object.name) {
      ObjectMesh mesh = object.make();
      return object_from_mesh(object.name, std::move(mesh.vertices), std::move(mesh.triangles), options);
    }
  std::string names;
  for (const BuiltinObject& object : kBuiltinObjects) names += std::string(names.empty() ? "" : ", ") + object.name;
  throw Error("unknown built-in object '" + std::string(name) + "'; the built-in objects are " + names);
}

}  // namespace toho
