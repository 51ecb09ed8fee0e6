#pragma once
// The cpu backend's object ops (the reference of kernels/object/bps_encode.comp and
// object_motion.comp), on raw host arrays already validated.
#include "toho/object_ops.hpp"

namespace toho::runtime {

void cpu_bps_encode(const BpsParams& p, const float* points, const float* rotations, const float* basis, float* out,
                    int threads);
void cpu_object_motion(const ObjectMotionParams& p, const float* markers, const float* touch_objects, float* rotations,
                       float* translations, int threads);

}  // namespace toho::runtime
