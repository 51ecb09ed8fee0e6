#pragma once
// The cpu backend's stage 5 ops (the reference of kernels/refine/refine_pose.comp and
// attach_object.comp), on raw host arrays already validated.
#include "toho/refine_ops.hpp"

namespace toho::runtime {

struct RefinePoseArrays {
  const float* joints;
  const float* transforms;
  const float* markers;
  const float* contacts;
  const float* time;
  const float* touch_objects;
  const float* sampler_out;
  const float* object_points;  // null when params.object_points == 0
  float* rotations;
  float* translations;
  float* plan;
  float* summary;
};
void cpu_refine_pose(const RefinePoseParams& p, const RefinePoseArrays& a, int threads);

void cpu_attach_object(const AttachObjectParams& p, const float* joints, const float* transforms,
                       const float* touch_objects, float* rotations, float* translations, int threads);

}  // namespace toho::runtime
