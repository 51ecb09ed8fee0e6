// Area-weighted surface sampling (docs/MODEL.md, "Stage 2": the BPS feature of a mesh is computed
// from points sampled on its surface). Everything is IEEE double + - * / sqrt in a fixed order
// (and the build turns FMA contraction off), so the samples are bit-identical everywhere.
#include "runtime/object/surface_sampling.hpp"

#include <algorithm>
#include <cmath>
#include <vector>

#include "runtime/object/object_checks.hpp"
#include "toho/object.hpp"

namespace toho {

std::vector<float> sample_surface_points(std::span<const float> vertices, std::span<const uint32_t> triangles,
                                         uint32_t count, uint64_t seed) {
  object::check_mesh("sample_surface_points", vertices, triangles);
  const size_t triangle_count = triangles.size() / 3;
  std::vector<double> cumulative_area(triangle_count);
  double total = 0;
  size_t last_with_area = 0;
  for (size_t t = 0; t < triangle_count; ++t) {
    const double area = object::triangle_area(vertices, triangles[3 * t], triangles[3 * t + 1], triangles[3 * t + 2]);
    if (area > 0) last_with_area = t;
    total += area;
    cumulative_area[t] = total;
  }

  object::SplitMix64 random(seed);
  std::vector<float> points(size_t(count) * 3);
  for (size_t i = 0; i < count; ++i) {
    // The first triangle whose cumulative area passes the target: a zero-area triangle adds
    // nothing to the sum, so it is never the first to pass.
    const double target = random.uniform() * total;
    size_t t =
        size_t(std::upper_bound(cumulative_area.begin(), cumulative_area.end(), target) - cumulative_area.begin());
    if (t >= triangle_count) t = last_with_area;  // u * total rounded up to total
    // Uniform in the triangle: barycentric (1 - s, s (1 - r2), s r2) with s = sqrt(r1).
    const double s = std::sqrt(random.uniform());
    const double r2 = random.uniform();
    const double wa = 1.0 - s, wb = s * (1.0 - r2), wc = s * r2;
    const float* a = &vertices[3 * size_t(triangles[3 * t])];
    const float* b = &vertices[3 * size_t(triangles[3 * t + 1])];
    const float* c = &vertices[3 * size_t(triangles[3 * t + 2])];
    for (size_t k = 0; k < 3; ++k) points[3 * i + k] = static_cast<float>(wa * a[k] + wb * b[k] + wc * c[k]);
  }
  return points;
}

}  // namespace toho
