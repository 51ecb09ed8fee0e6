#pragma once
// How the Vulkan backend dispatches the inbetweener ops: push constants (mirroring the
// kernels' blocks) and tile choices.
#include <cstdint>
#include <vector>

#include "engine/pipeline_cache.hpp"
#include "toho/device_caps.hpp"
#include "toho/inr_ops.hpp"

namespace toho::runtime {

struct FmmPushConstants {  // kernels/inr/fmm_synthesize.comp
  uint32_t out_features, in_features, w_row_stride, rank, connector_stride, a_offset, b_offset, db_offset,
      sequence_base;
};
static_assert(sizeof(FmmPushConstants) == 36);

struct InrLayerPushConstants {  // kernels/inr/inr_layer.comp
  uint32_t out_features, x_features, time_features, x_row_stride, w_row_stride, y_row_stride, piece_base;
  uint32_t activation;  // toho::Activation
};
static_assert(sizeof(InrLayerPushConstants) == 32);

struct InrOutputPushConstants {  // kernels/inr/inr_output.comp
  uint32_t joints, y_row_stride, contact_count, piece_base;
  float blend_tau;
};
static_assert(sizeof(InrOutputPushConstants) == 20);

constexpr uint32_t kFmmWorkgroup = 64;     // local_size_x of fmm_synthesize.comp
constexpr uint32_t kOutputWorkgroup = 64;  // local_size_x of inr_output.comp

struct InrLayerTiling {
  uint32_t tile_m, tile_n, workgroup;
};

// CPU-type devices: lavapipe's register tile (16 x 8 on one subgroup, as the linear kernel and
// for the same reason: runtime/ops/linear/linear_plan.cpp);
// GPUs: 4 x 4 per invocation on 64-wide workgroups, untuned (no GPU measured yet).
InrLayerTiling inr_layer_tiling(const DeviceCaps& caps);

// The activation is a push constant (InrLayerPushConstants), not one of these: every
// specialization is a pipeline a cold shader cache compiles.
std::vector<engine::SpecConstant> inr_layer_constants(const InrLayerTiling& tiling, bool vec4_k);

}  // namespace toho::runtime
