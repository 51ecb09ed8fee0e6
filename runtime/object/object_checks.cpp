#include "runtime/object/object_checks.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <unordered_map>

#include "toho/error.hpp"
#include "toho/object.hpp"

namespace toho::object {
namespace {

std::string format_coordinate(double value) {
  if (std::isnan(value)) return "nan";  // printf may say "-nan"
  char text[32];
  std::snprintf(text, sizeof text, "%.9g", value);
  return text;
}

std::string format_metres(double value) {
  char text[32];
  std::snprintf(text, sizeof text, "%.2f", value);
  return text;
}

std::string vertices_phrase(size_t n) { return std::to_string(n) + (n == 1 ? " vertex" : " vertices"); }

}  // namespace

std::string format_point(double x, double y, double z) {
  return "(" + format_coordinate(x) + ", " + format_coordinate(y) + ", " + format_coordinate(z) + ")";
}

void check_points(const std::string& where, std::span<const float> points, const char* what, const char* what_plural) {
  if (points.size() % 3 != 0)
    throw Error(where + ": " + std::to_string(points.size()) + " coordinates is not a whole number of " + what_plural +
                " (x, y, z each)");
  if (points.empty()) throw Error(where + ": has no " + what_plural + "; an object needs at least 1");
  for (size_t i = 0; i < points.size(); i += 3) {
    if (std::isfinite(points[i]) && std::isfinite(points[i + 1]) && std::isfinite(points[i + 2])) continue;
    throw Error(where + ": " + what + " " + std::to_string(i / 3) + " is " +
                format_point(points[i], points[i + 1], points[i + 2]) + "; every coordinate must be finite");
  }
}

double triangle_area(std::span<const float> vertices, uint32_t a, uint32_t b, uint32_t c) {
  const double ux = double(vertices[3 * size_t(b)]) - vertices[3 * size_t(a)];
  const double uy = double(vertices[3 * size_t(b) + 1]) - vertices[3 * size_t(a) + 1];
  const double uz = double(vertices[3 * size_t(b) + 2]) - vertices[3 * size_t(a) + 2];
  const double vx = double(vertices[3 * size_t(c)]) - vertices[3 * size_t(a)];
  const double vy = double(vertices[3 * size_t(c) + 1]) - vertices[3 * size_t(a) + 1];
  const double vz = double(vertices[3 * size_t(c) + 2]) - vertices[3 * size_t(a) + 2];
  const double nx = uy * vz - uz * vy, ny = uz * vx - ux * vz, nz = ux * vy - uy * vx;
  return 0.5 * std::sqrt(nx * nx + ny * ny + nz * nz);
}

double surface_area(std::span<const float> vertices, std::span<const uint32_t> triangles) {
  double total = 0;
  for (size_t t = 0; t + 2 < triangles.size(); t += 3)
    total += triangle_area(vertices, triangles[t], triangles[t + 1], triangles[t + 2]);
  return total;
}

double signed_volume(std::span<const float> vertices, std::span<const uint32_t> triangles) {
  double six_volume = 0;
  for (size_t t = 0; t + 2 < triangles.size(); t += 3) {
    const float* a = &vertices[3 * size_t(triangles[t])];
    const float* b = &vertices[3 * size_t(triangles[t + 1])];
    const float* c = &vertices[3 * size_t(triangles[t + 2])];
    // a . (b x c): six times the signed volume of the tetrahedron (origin, a, b, c).
    six_volume += double(a[0]) * (double(b[1]) * c[2] - double(b[2]) * c[1]) +
                  double(a[1]) * (double(b[2]) * c[0] - double(b[0]) * c[2]) +
                  double(a[2]) * (double(b[0]) * c[1] - double(b[1]) * c[0]);
  }
  return six_volume / 6.0;
}

void check_mesh(const std::string& where, std::span<const float> vertices, std::span<const uint32_t> triangles) {
  check_points(where, vertices, "vertex", "vertices");
  if (triangles.size() % 3 != 0)
    throw Error(where + ": " + std::to_string(triangles.size()) +
                " triangle indices is not a whole number of triangles");
  if (triangles.empty()) throw Error(where + ": has no triangles");
  const size_t vertex_count = vertices.size() / 3;
  for (size_t i = 0; i < triangles.size(); ++i)
    if (triangles[i] >= vertex_count)
      throw Error(where + ": triangle " + std::to_string(i / 3) + " uses vertex " + std::to_string(triangles[i]) +
                  ", but there " + (vertex_count == 1 ? "is " : "are ") + vertices_phrase(vertex_count));
  const double area = surface_area(vertices, triangles);
  const size_t triangle_count = triangles.size() / 3;
  if (!(area > 0))
    throw Error(where + ": " +
                (triangle_count == 1 ? std::string("its 1 triangle has")
                                     : "its " + std::to_string(triangle_count) + " triangles have") +
                " zero total area (a degenerate mesh: every triangle is a line or a point)");
}

EdgeReport edge_report(std::span<const uint32_t> triangles) {
  std::unordered_map<uint64_t, uint32_t> directed;  // (from << 32 | to) -> uses
  directed.reserve(triangles.size());
  for (size_t t = 0; t + 2 < triangles.size(); t += 3)
    for (int k = 0; k < 3; ++k) {
      const uint64_t from = triangles[t + size_t(k)], to = triangles[t + size_t((k + 1) % 3)];
      ++directed[from << 32 | to];
    }
  EdgeReport report;
  for (const auto& [key, uses] : directed) {
    const uint64_t reverse = (key << 32) | (key >> 32);
    const auto match = directed.find(reverse);
    if (match == directed.end()) {
      ++report.unmatched;
      ++report.edges;
    } else if (key < reverse) {
      ++report.edges;
    }
    if (uses > 1) ++report.repeated;
  }
  return report;
}

float max_distance_from_origin(std::span<const float> points) {
  double farthest = 0;
  for (size_t i = 0; i + 2 < points.size(); i += 3)
    farthest = std::max(farthest, double(points[i]) * points[i] + double(points[i + 1]) * points[i + 1] +
                                      double(points[i + 2]) * points[i + 2]);
  return static_cast<float>(std::sqrt(farthest));
}

std::vector<std::string> placement_warnings(const std::string& name, std::span<const float> points) {
  std::vector<std::string> warnings;
  const float reach = max_distance_from_origin(points);
  if (reach > kObjectReachWarning)
    warnings.push_back("object '" + name + "' reaches " + format_metres(reach) +
                       " m from its origin; the BPS basis covers " + format_metres(kBpsBallRadius) +
                       " m, so its far parts are not seen by the goal net");
  const size_t count = points.size() / 3;
  double sum[3] = {0, 0, 0};
  for (size_t i = 0; i < points.size(); ++i) sum[i % 3] += points[i];
  if (count > 0) {
    const double cx = sum[0] / double(count), cy = sum[1] / double(count), cz = sum[2] / double(count);
    const double offset = std::sqrt(cx * cx + cy * cy + cz * cz);
    if (offset > kObjectCentroidWarning)
      warnings.push_back("object '" + name + "' has its centroid " + format_metres(offset) +
                         " m from its origin; its pose refers to the origin and the BPS ball (" +
                         format_metres(kBpsBallRadius) +
                         " m) is centred there, so the object may sit away from where it is expected (recentre the "
                         "file if this is not intended)");
  }
  return warnings;
}

}  // namespace toho::object
