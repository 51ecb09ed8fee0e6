#pragma once
// How the Vulkan backend runs one linear op: which kernel variant, its specialization
// constants, its push constants and its workgroup grid.
#include <cstdint>
#include <vector>

#include "engine/pipeline_cache.hpp"
#include "kernels/shader_code.hpp"
#include "toho/backend.hpp"
#include "toho/device_caps.hpp"

namespace toho::runtime {

// Mirrors `LinearPush` in kernels/linear/linear_common.glsl.
struct LinearPushConstants {
  uint32_t rows, out_features, in_features, item_base;
  uint32_t x_row_stride, w_row_stride, y_row_stride;
  uint32_t x_item_stride, w_item_stride, bias_item_stride, y_item_stride;
  float residual_scale;
  uint32_t epilogue;  // set by plan_linear: bits 0-7 the activation, 8-9 the residual mode, 16 has bias
};
static_assert(sizeof(LinearPushConstants) == 52);

// Tile sizes of the two variants; zeros take the defaults (measured in bench/, see
// docs/ARCHITECTURE.md). Benchmarks sweep them.
struct LinearTiling {
  uint32_t register_tile_m = 0;
  uint32_t register_tile_n = 0;
  uint32_t register_workgroup = 0;
};

struct LinearPlan {
  LinearVariant variant = LinearVariant::register_tile;
  const kernels::ShaderCode* shader = nullptr;
  engine::KernelInterface interface {
    5, sizeof(LinearPushConstants)
  };  // the backend checks its operand list against it
  std::vector<engine::SpecConstant> constants;
  LinearPushConstants push{};
  uint32_t groups_x = 0;
  uint32_t items = 0;               // batch items after folding a shared-weight batch
  uint32_t items_per_dispatch = 0;  // bounded by maxComputeWorkGroupCount[1]
  bool vec4_k = false;
};

// `automatic` resolves to register tiles on CPU-type devices and shared tiles elsewhere.
LinearVariant resolve_linear_variant(const DeviceCaps& caps, LinearVariant requested);

LinearPlan plan_linear(const DeviceCaps& caps, LinearVariant requested, const LinearTiling& tiling,
                       const LinearParams& params);

}  // namespace toho::runtime
