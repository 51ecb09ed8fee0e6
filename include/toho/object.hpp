#pragma once
// The object of a request (docs/MODEL.md, "Stage 2" and "The whole request"): a triangle mesh or a point cloud in
// object-local coordinates (metres; the object's pose refers to its origin), and the surface
// points the goal net's BPS feature is computed from. docs/OBJECTS.md describes the formats,
// the sampling, the built-in objects, the errors and the warnings.
#include <cstdint>
#include <filesystem>
#include <span>
#include <string>
#include <string_view>
#include <vector>

namespace toho {

struct ObjectShape {
  std::string name;                   // file stem or built-in name
  std::vector<float> vertices;        // V x 3, object-local, metres (empty for a point cloud)
  std::vector<uint32_t> triangles;    // T x 3 indices into vertices
  std::vector<float> points;          // N x 3: surface samples of the mesh, or the given point cloud
  float radius = 0;                   // max |p| over the points (from the object-local origin)
  std::vector<std::string> warnings;  // e.g. the object is larger than the BPS ball

  bool is_point_cloud() const { return triangles.empty(); }
  size_t vertex_count() const { return vertices.size() / 3; }
  size_t triangle_count() const { return triangles.size() / 3; }
  size_t point_count() const { return points.size() / 3; }
};

struct ObjectLoadOptions {
  uint32_t sample_count = 2048;  // surface samples of a mesh (a point cloud keeps its own points)
  uint64_t seed = 0;             // the sampling is a pure function of (mesh, sample_count, seed)
  float scale = 1.0f;            // multiplies every coordinate (e.g. 0.001 for a file in mm)
};

// The radius of the goal net's BPS ball (docs/MODEL.md, "Stage 2") and the distances past which an
// object gets a warning: its far parts, or all of it, are not seen by the BPS feature.
inline constexpr float kBpsBallRadius = 0.15f;
inline constexpr float kObjectReachWarning = 0.3f;      // max |p| from the origin
inline constexpr float kObjectCentroidWarning = 0.15f;  // |mean of the points| from the origin
inline constexpr uint32_t kMaxObjectSamples = 1u << 24;

// .obj or .ply (ASCII or binary), read with assimp. A file with vertices and no triangles is a
// point cloud. Throws toho::Error starting with the path and saying what is wrong.
ObjectShape load_object(const std::filesystem::path& path, const ObjectLoadOptions& options = {});

// points: N x 3, N >= 1, finite. Throws toho::Error naming the object.
ObjectShape object_from_points(std::string name, std::vector<float> points);

// vertices: V x 3 finite; triangles: T x 3, T >= 1, indices < V, total area > 0.
ObjectShape object_from_mesh(std::string name, std::vector<float> vertices, std::vector<uint32_t> triangles,
                             const ObjectLoadOptions& options = {});

// Closed, outward-oriented meshes built in code, origin at the object's centre:
// "mug", "bottle", "box", "bowl", "ball", "crate" (sizes in docs/OBJECTS.md). options.scale applies too.
ObjectShape builtin_object(std::string_view name, const ObjectLoadOptions& options = {});
std::vector<std::string> builtin_object_names();

// `count` points uniform over the surface (area-weighted), the same bits on every machine for a
// given seed: a SplitMix64 stream picks a triangle by cumulative area, then a point in it with
// the square-root trick. Zero-area triangles are never picked. Throws if the total area is 0.
std::vector<float> sample_surface_points(std::span<const float> vertices, std::span<const uint32_t> triangles,
                                         uint32_t count, uint64_t seed);

}  // namespace toho
