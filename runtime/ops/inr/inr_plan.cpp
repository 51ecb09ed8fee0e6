#include "runtime/ops/inr/inr_plan.hpp"

#include <algorithm>

namespace toho::runtime {

InrLayerTiling inr_layer_tiling(const DeviceCaps& caps) {
  if (caps.is_cpu())
    return {16, 8, std::min(caps.subgroup_size ? caps.subgroup_size : 8u, caps.max_workgroup_invocations)};
  return {4, 4, 64};
}

std::vector<engine::SpecConstant> inr_layer_constants(const InrLayerTiling& tiling, bool vec4_k) {
  return {{0, tiling.workgroup}, {4, vec4_k ? 1u : 0u}, {10, tiling.tile_m}, {11, tiling.tile_n}};
}

}  // namespace toho::runtime
