#pragma once
// The cpu backend's inbetweener ops (the reference of kernels/inr/fmm_synthesize.comp,
// inr_layer.comp and inr_output.comp), on raw host arrays already validated.
#include "toho/inr_ops.hpp"

namespace toho::runtime {

void cpu_fmm_synthesize(const FmmParams& p, const float* connector, const float* w_shared, const float* b_shared,
                        float* weight, float* bias, int threads);
void cpu_inr_layer(const InrLayerParams& p, const float* x, const float* tau, const float* weight, const float* bias,
                   float* y, int threads);
void cpu_inr_output(const InrOutputParams& p, const float* y, const float* tau, const float* key_rotations,
                    const float* key_translations, float* rotations, float* translations, float* contacts, int threads);

}  // namespace toho::runtime
