#pragma once
// The cpu backend's glue ops of the runtime (the reference of kernels/object/object_placement.comp,
// segment_keyframes.comp and segment_to_canonical.comp), on raw host arrays already validated.
#include "toho/request_ops.hpp"

namespace toho::runtime {

void cpu_object_placement(const ObjectPlacementParams& p, const float* sampler_out, const float* initial,
                          float* goal_input, float* bps_rotations);
void cpu_segment_keyframes(const SegmentKeyframesParams& p, const float* goal_out, const float* start,
                           const float* rest_joints, float* x_h, float* key_rotations, float* key_translations,
                           float* frames);
void cpu_segment_to_canonical(const SegmentToCanonicalParams& p, const float* frames, const float* rest_joints,
                              float* rotations, float* translations, int threads);

}  // namespace toho::runtime
