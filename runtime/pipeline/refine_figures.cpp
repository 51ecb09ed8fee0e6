#include "runtime/pipeline/refine_figures.hpp"

#include <algorithm>
#include <cmath>

#include "runtime/ops/refine/refine_math.hpp"

namespace toho::runtime {
namespace {

glm::vec3 marker(const float* markers, uint32_t stride, uint32_t row, uint32_t i) {
  const float* v = markers + (uint64_t{row} * stride + i) * 3;
  return {v[0], v[1], v[2]};
}

// The foot's four markers' mean and lowest height.
glm::vec3 foot_centre(const RefineMeasureInput& in, const float* markers, uint32_t row, uint32_t foot) {
  glm::vec3 sum(0.0f);
  for (uint32_t k = 0; k < 4; ++k)
    sum += marker(markers, in.marker_stride, row, in.rig.foot_marker_first + 2 * k + foot);
  return sum * 0.25f;
}

float lowest_foot(const RefineMeasureInput& in, const float* markers) {
  float y = 1e30f;
  for (uint32_t row = 0; row < in.rows; ++row) {
    for (uint32_t k = 0; k < 8; ++k)
      y = std::min(y, marker(markers, in.marker_stride, row, in.rig.foot_marker_first + k).y);
  }
  return y;
}

// Mean over planted frames (refine_pose's intervals) of the foot's horizontal distance from
// where its interval began.
float planted_slide(const RefineMeasureInput& in, const float* markers) {
  double sum = 0.0;
  uint64_t count = 0;
  for (uint32_t foot = 0; foot < 2; ++foot) {
    bool planted = false;
    glm::vec2 anchor(0.0f);
    for (uint32_t row = 0; row < in.rows; ++row) {
      const glm::vec3 c = foot_centre(in, markers, row, foot);
      const bool now = in.plan[uint64_t{row} * kRefinePlan + 4 * foot + 2] == 1.0f;
      if (now && !planted) anchor = {c.x, c.z};
      planted = now;
      if (planted) {
        sum += glm::length(glm::vec2(c.x, c.z) - anchor);
        ++count;
      }
    }
  }
  return count > 0 ? static_cast<float>(sum / static_cast<double>(count)) : 0.0f;
}

float palm_gap(const RefineMeasureInput& in, const float* markers) {
  const glm::vec3 palm = marker(markers, in.marker_stride, in.touch_row, in.rig.palm_marker);
  const glm::mat3 r = from_rows(in.object_initial);
  const glm::vec3 t(in.object_initial[9], in.object_initial[10], in.object_initial[11]);
  float best = 1e30f;
  for (size_t k = 0; k + 2 < in.object_points.size(); k += 3) {
    const glm::vec3 q = r * glm::vec3(in.object_points[k], in.object_points[k + 1], in.object_points[k + 2]) + t;
    best = std::min(best, glm::length(q - palm));
  }
  return best;
}

}  // namespace

RefinementFigures measure_refinement(const RefineMeasureInput& in) {
  RefinementFigures f;
  f.planted_intervals[0] = static_cast<uint32_t>(in.summary[6]);
  f.planted_intervals[1] = static_cast<uint32_t>(in.summary[7]);
  f.foot_slide_cm[0] = 100.0f * planted_slide(in, in.markers_before);
  f.foot_slide_cm[1] = 100.0f * planted_slide(in, in.markers_after);
  f.lowest_foot_cm[0] = 100.0f * lowest_foot(in, in.markers_before);
  f.lowest_foot_cm[1] = 100.0f * lowest_foot(in, in.markers_after);
  if (!in.object_points.empty()) {
    f.palm_gap_cm[0] = 100.0f * palm_gap(in, in.markers_before);
    f.palm_gap_cm[1] = 100.0f * palm_gap(in, in.markers_after);
  }
  f.object_error_cm[0] = 100.0f * in.summary[5];
  f.object_error_degrees[0] = in.summary[4];
  const glm::vec3 t_final(in.object_final[9], in.object_final[10], in.object_final[11]);
  const glm::vec3 t_target(in.object_target[9], in.object_target[10], in.object_target[11]);
  f.object_error_cm[1] = 100.0f * glm::length(t_target - t_final);
  f.object_error_degrees[1] =
      rotation_angle_degrees(from_rows(in.object_target) * glm::transpose(from_rows(in.object_final)));
  return f;
}

}  // namespace toho::runtime
