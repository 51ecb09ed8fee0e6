// The procedural default body: the body cage subdivided twice (Catmull-Clark) into a smooth
// closed surface, with skin weights and shape directions carried through the same linear
// subdivision operator. Built once, in code, the same bits on every machine.
#include "runtime/body/procedural/procedural_body.hpp"

#include <array>
#include <string>
#include <vector>

#include "runtime/body/procedural/body_cage.hpp"
#include "runtime/body/procedural/body_markers.hpp"
#include "runtime/body/procedural/catmull_clark.hpp"
#include "toho/body.hpp"
#include "toho/error.hpp"

namespace toho {
namespace body::procedural {
namespace {

constexpr int kSubdivisionLevels = 2;

struct Subdivided {
  SparseRows op;  // fine vertices x cage vertices
  std::vector<std::array<uint32_t, 4>> quads;
};

Subdivided subdivide(const PolygonMesh& cage) {
  Subdivided out;
  std::vector<std::vector<uint32_t>> faces = cage.faces;
  uint32_t vertex_count = cage.vertex_count();
  for (int level = 0; level < kSubdivisionLevels; ++level) {
    Subdivision step = catmull_clark(faces, vertex_count);
    out.op = level == 0 ? std::move(step.op) : compose(step.op, out.op);
    vertex_count = out.op.row_count();
    faces.clear();
    for (const auto& q : step.quads) faces.emplace_back(q.begin(), q.end());
    if (level + 1 == kSubdivisionLevels) out.quads = std::move(step.quads);
  }
  return out;
}

// Cage vertices as rows of 3 numbers.
std::vector<double> flatten(const std::vector<Vec3>& points) {
  std::vector<double> out;
  out.reserve(points.size() * 3);
  for (const Vec3& p : points) out.insert(out.end(), {p.x, p.y, p.z});
  return out;
}

double length_squared(const Vec3& v) { return dot(v, v); }

}  // namespace

BodyModel build_procedural_body() {
  const BodyCage cage = build_body_cage(BodyParams{});
  const uint32_t cage_vertices = cage.mesh.vertex_count();
  const Subdivided sub = subdivide(cage.mesh);
  const uint32_t n = sub.op.row_count();

  const std::vector<double> fine_xyz = apply(sub.op, flatten(cage.mesh.positions), 3);
  std::vector<Vec3> positions(n);
  for (uint32_t v = 0; v < n; ++v) positions[v] = {fine_xyz[3 * v], fine_xyz[3 * v + 1], fine_xyz[3 * v + 2]};

  std::vector<double> cage_weights(size_t{cage_vertices} * kBodyJoints, 0.0);
  for (uint32_t v = 0; v < cage_vertices; ++v) {
    for (const JointWeight& jw : cage.mesh.weights[v]) cage_weights[size_t{v} * kBodyJoints + jw.joint] += jw.weight;
  }
  const std::vector<double> weights = apply(sub.op, cage_weights, kBodyJoints);

  // Shape direction k: the cage one standard deviation along knob k, minus the template cage.
  std::vector<double> cage_shapes(size_t{cage_vertices} * 3 * kBodyShapes);
  BodyModel body;
  body.joint_shapedirs.resize(size_t{kBodyJoints} * 3 * kBodyShapes);
  for (uint32_t k = 0; k < kBodyShapes; ++k) {
    const BodyCage shaped = build_body_cage(shape_step(k));
    if (shaped.mesh.faces != cage.mesh.faces) {
      throw Error("procedural body: shape direction " + std::to_string(k) + " changed the cage topology");
    }
    for (uint32_t v = 0; v < cage_vertices; ++v) {
      const Vec3 d = shaped.mesh.positions[v] - cage.mesh.positions[v];
      const double xyz[3] = {d.x, d.y, d.z};
      for (int c = 0; c < 3; ++c) cage_shapes[(size_t{v} * 3 + c) * kBodyShapes + k] = xyz[c];
    }
    for (uint32_t j = 0; j < kBodyJoints; ++j) {
      const Vec3 d = shaped.skeleton.joints[j] - cage.skeleton.joints[j];
      const double xyz[3] = {d.x, d.y, d.z};
      for (int c = 0; c < 3; ++c)
        body.joint_shapedirs[(size_t{j} * 3 + c) * kBodyShapes + k] = static_cast<float>(xyz[c]);
    }
  }
  const std::vector<double> shapes = apply(sub.op, cage_shapes, 3 * kBodyShapes);

  // Each quad splits along its shorter diagonal (the better-shaped pair of triangles).
  body.faces.reserve(sub.quads.size() * 6);
  for (const auto& q : sub.quads) {
    if (length_squared(positions[q[0]] - positions[q[2]]) <= length_squared(positions[q[1]] - positions[q[3]])) {
      body.faces.insert(body.faces.end(), {q[0], q[1], q[2], q[0], q[2], q[3]});
    } else {
      body.faces.insert(body.faces.end(), {q[0], q[1], q[3], q[1], q[2], q[3]});
    }
  }
  std::vector<Vec3> normals(n);
  for (size_t t = 0; t < body.faces.size(); t += 3) {
    const uint32_t a = body.faces[t], b = body.faces[t + 1], c = body.faces[t + 2];
    const Vec3 area = cross(positions[b] - positions[a], positions[c] - positions[a]);
    normals[a] += area, normals[b] += area, normals[c] += area;
  }
  for (Vec3& normal : normals) normal = normalized(normal);

  body.name = "procedural";
  body.gender = "neutral";
  body.vertex_count = n;
  body.shape_count = kBodyShapes;
  body.v_template.assign(fine_xyz.begin(), fine_xyz.end());
  body.shapedirs.assign(shapes.begin(), shapes.end());
  body.skin_weights.assign(weights.begin(), weights.end());
  for (const Vec3& j : cage.skeleton.joints)
    body.joint_template.insert(body.joint_template.end(),
                               {static_cast<float>(j.x), static_cast<float>(j.y), static_cast<float>(j.z)});
  body.parents.assign(kSmplxParents.begin(), kSmplxParents.end());
  body.markers = find_markers({positions, normals, weights}, cage.skeleton);
  return body;
}

}  // namespace body::procedural

const BodyModel& procedural_body() {
  static const BodyModel body = body::procedural::build_procedural_body();
  return body;
}

}  // namespace toho
