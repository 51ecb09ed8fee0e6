#pragma once
// The per-request figures of stage 5 (GeneratedMotion::refinement), measured on the host from
// what the chunk reads back: the markers before and after, the contact probabilities, the
// object's final pose and stage 1's target.
#include <cstdint>
#include <span>

#include "toho/generator.hpp"

namespace toho::runtime {

struct RefineMeasureInput {
  const float* markers_before = nullptr;  // rows x marker_stride x 3, the request's rows
  const float* markers_after = nullptr;
  uint32_t marker_stride = 0;
  uint32_t rows = 0;
  uint32_t touch_row = 0;                 // within the request's rows
  const float* plan = nullptr;            // rows x kRefinePlan, refine_pose's: weight 1 where a foot is planted
  const float* summary = nullptr;         // kRefineSummary floats (refine_pose's)
  std::span<const float> object_points;   // object-local, x y z; empty: no palm gap after
  const float* object_initial = nullptr;  // rotation (9, row-major), translation (3), canonical
  const float* object_final = nullptr;    // the same, the last row after stage 5
  const float* object_target = nullptr;   // the same, stage 1's
  RefineRig rig;
  RefineSettings settings;
};

RefinementFigures measure_refinement(const RefineMeasureInput& in);

}  // namespace toho::runtime
