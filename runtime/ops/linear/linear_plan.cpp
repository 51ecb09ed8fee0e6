#include "runtime/ops/linear/linear_plan.hpp"

#include <algorithm>

#include "runtime/ops/linear/linear_validation.hpp"
#include "toho/error.hpp"
#include "toho_kernels/shaders.hpp"

namespace toho {

std::string to_string(LinearVariant variant) {
  switch (variant) {
    case LinearVariant::automatic:
      return "automatic";
    case LinearVariant::register_tile:
      return "register_tile";
    case LinearVariant::shared_tile:
      return "shared_tile";
  }
  return "unknown";
}

namespace runtime {
namespace {

// The register tile: 16 x 8 outputs per invocation, on one subgroup (one SIMD vector on
// lavapipe; larger workgroups ran slower). Larger tiles run faster on lavapipe (32 x 32: about
// twice the GFLOP/s, `linear_bench --sweep`) but the driver unrolls the whole tile and its
// compile time grows faster than the tile: cold, 32 x 32 took lavapipe 100-200 s per pipeline,
// 16 x 16 5 s, 16 x 8 2 s (bench/pipeline_compile_bench; docs/PERFORMANCE.md, "Compile
// time"). kMaxRegisterTileOutputs (runtime/backends/vulkan/pipeline_catalog.hpp) bounds it.
constexpr uint32_t kRegisterTileM = 16;
constexpr uint32_t kRegisterTileN = 8;

// The textbook GPU tiling: 64x64 blocks, 16 deep, 4x4 outputs per invocation (256 invocations).
constexpr uint32_t kBlockM = 64, kBlockN = 64, kBlockK = 16, kThreadM = 4, kThreadN = 4;

uint32_t ceil_div(uint64_t a, uint64_t b) { return static_cast<uint32_t>((a + b - 1) / b); }

uint32_t narrow(uint64_t value) { return static_cast<uint32_t>(value); }

}  // namespace

LinearVariant resolve_linear_variant(const DeviceCaps& caps, LinearVariant requested) {
  if (requested != LinearVariant::automatic) return requested;
  return caps.is_cpu() ? LinearVariant::register_tile : LinearVariant::shared_tile;
}

LinearPlan plan_linear(const DeviceCaps& caps, LinearVariant requested, const LinearTiling& tiling,
                       const LinearParams& requested_params) {
  const LinearParams p = fold_shared_weight_batch(requested_params);
  const LinearLayout l = resolve_linear_layout(p);
  LinearPlan plan;
  plan.variant = resolve_linear_variant(caps, requested);
  plan.items = p.batch;
  plan.items_per_dispatch = std::min(p.batch, caps.max_workgroup_count[1]);
  plan.push = {.rows = p.rows,
               .out_features = p.out_features,
               .in_features = p.in_features,
               .item_base = 0,
               .x_row_stride = narrow(l.x_row_stride),
               .w_row_stride = narrow(l.w_row_stride),
               .y_row_stride = narrow(l.y_row_stride),
               .x_item_stride = narrow(l.x_item_stride),
               .w_item_stride = narrow(l.w_item_stride),
               .bias_item_stride = narrow(l.bias_item_stride),
               .y_item_stride = narrow(l.y_item_stride),
               .residual_scale = p.residual_scale,
               // kernels/linear/linear_common.glsl: bits 0-7 activation, 8-9 residual mode, 16 bias.
               .epilogue = static_cast<uint32_t>(p.activation) | static_cast<uint32_t>(p.residual) << 8 |
                           (p.has_bias ? 1u << 16 : 0u)};

  if (plan.variant == LinearVariant::register_tile) {
    const uint32_t tile_m = tiling.register_tile_m ? tiling.register_tile_m : kRegisterTileM;
    const uint32_t tile_n = tiling.register_tile_n ? tiling.register_tile_n : kRegisterTileN;
    const uint32_t subgroup = caps.subgroup_size ? caps.subgroup_size : 8;
    const uint32_t workgroup =
        std::min(tiling.register_workgroup ? tiling.register_workgroup : subgroup, caps.max_workgroup_invocations);
    // vec4 loads along K need every row and item start of X and W on a 16-byte boundary.
    plan.vec4_k =
        l.x_row_stride % 4 == 0 && l.w_row_stride % 4 == 0 && l.x_item_stride % 4 == 0 && l.w_item_stride % 4 == 0;
    plan.shader = &kernels::linear_register_tile;
    plan.constants.push_back({4, plan.vec4_k ? 1u : 0u});
    plan.constants.push_back({0, workgroup});
    plan.constants.push_back({10, tile_m});
    plan.constants.push_back({11, tile_n});
    const uint64_t columns_per_group = uint64_t{workgroup} * tile_n;
    plan.groups_x = ceil_div(p.rows, tile_m) * ceil_div(p.out_features, columns_per_group);
  } else {
    uint32_t block_m = kBlockM, block_n = kBlockN;
    // Devices that allow fewer than 256 invocations get 32x32 blocks (64 invocations).
    if (caps.max_workgroup_invocations < (kBlockM / kThreadM) * (kBlockN / kThreadN)) block_m = block_n = 32;
    const uint32_t invocations = (block_m / kThreadM) * (block_n / kThreadN);
    plan.shader = &kernels::linear_shared_tile;
    plan.constants.push_back({4, 0u});
    plan.constants.push_back({0, invocations});
    plan.constants.push_back({10, block_m});
    plan.constants.push_back({11, block_n});
    plan.constants.push_back({12, kBlockK});
    plan.constants.push_back({13, kThreadM});
    plan.constants.push_back({14, kThreadN});
    plan.groups_x = ceil_div(p.rows, block_m) * ceil_div(p.out_features, block_n);
  }
  if (plan.groups_x > caps.max_workgroup_count[0]) {
    throw Error("linear: " + std::to_string(p.rows) + " rows x " + std::to_string(p.out_features) + " outputs need " +
                std::to_string(plan.groups_x) + " workgroups, over the device limit of " +
                std::to_string(caps.max_workgroup_count[0]) + "; split the rows into several calls");
  }
  return plan;
}

}  // namespace runtime
}  // namespace toho
