#pragma once
// Every compute pipeline the Vulkan backend can create on a device: each kernel with every
// specialization its plans can pick (linear variants and tiles, INR tiles, vec4 loads). A cold
// shader cache compiles each of these once; bench/pipeline_compile_bench times them and
// tests/pipeline_catalog_test.cpp checks that what the backend creates is listed here, so a new
// variant cannot be left out of either.
#include <string>
#include <vector>

#include "engine/pipeline_cache.hpp"
#include "kernels/shader_code.hpp"
#include "runtime/ops/linear/linear_plan.hpp"
#include "toho/device_caps.hpp"

namespace toho::runtime {

struct PipelineEntry {
  const kernels::ShaderCode* shader = nullptr;
  engine::KernelInterface interface;
  std::vector<engine::SpecConstant> constants;
  std::string variant;  // what the constants mean, for people: "register_tile vec4 (0=8 4=1 10=16 11=8)"
  std::string key() const { return engine::PipelineCache::key_of(*shader, interface, constants); }
};

// Bounds tests/pipeline_catalog_test.cpp holds the list to (structural, not timed): a cold
// shader cache compiles every pipeline once, and a register tile's compile time grows with its
// outputs per invocation (TILE_M x TILE_N, all unrolled). Figures in docs/PERFORMANCE.md,
// "Compile time".
constexpr size_t kMaxBackendPipelines = 17;
constexpr uint32_t kMaxRegisterTileOutputs = 16 * 8;

// Sorted by kernel name, no two with the same key. `tiling` as VulkanBackend takes it.
std::vector<PipelineEntry> vulkan_backend_pipelines(const DeviceCaps& caps, const LinearTiling& tiling = {});

}  // namespace toho::runtime
