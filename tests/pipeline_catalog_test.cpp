// runtime::vulkan_backend_pipelines, the list bench/pipeline_compile_bench compiles cold: it
// names every kernel, has no duplicates, and keeps what a cold shader cache pays bounded. No
// device: the caps are written here (a lavapipe-like CPU device and a GPU). That the backend
// creates only listed pipelines is checked after every Vulkan test (tests/vulkan_fixture.hpp).
#include <gtest/gtest.h>

#include <set>
#include <string>

#include "runtime/backends/vulkan/pipeline_catalog.hpp"
#include "toho_kernels/shaders.hpp"

namespace toho::testing {
namespace {

DeviceCaps cpu_caps() {
  DeviceCaps caps;
  caps.name = "llvmpipe-like";
  caps.type = DeviceType::cpu;
  caps.subgroup_size = 8;
  caps.max_workgroup_invocations = 1024;
  caps.max_workgroup_count = {65535, 65535, 65535};
  return caps;
}

DeviceCaps gpu_caps() {
  DeviceCaps caps = cpu_caps();
  caps.type = DeviceType::discrete_gpu;
  caps.subgroup_size = 32;
  return caps;
}

uint32_t constant(const runtime::PipelineEntry& entry, uint32_t id) {
  for (const auto& c : entry.constants) {
    if (c.id == id) return c.value;
  }
  return 0;
}

TEST(PipelineCatalog, ListsEveryKernelOnceAndNoKeyTwice) {
  for (const DeviceCaps& caps : {cpu_caps(), gpu_caps()}) {
    const auto entries = runtime::vulkan_backend_pipelines(caps);
    std::set<std::string> keys, kernels;
    for (const auto& entry : entries) {
      EXPECT_TRUE(keys.insert(entry.key()).second) << entry.key();
      kernels.insert(entry.shader->name);
    }
    for (const kernels::ShaderCode* shader : kernels::all_shaders) {
      if (std::string(shader->name) == "fma_peak_probe") continue;  // bench/fma_peak.cpp only
      EXPECT_TRUE(kernels.count(shader->name)) << shader->name << " is missing from vulkan_backend_pipelines";
    }
  }
}

// What a cold cache pays is the number of pipelines times what each costs, and a register
// tile's cost grows with its outputs per invocation (the driver unrolls every loop over the
// tile): cold, 32x32 took lavapipe 100-200 s per pipeline, 16x8 2 s. Speed is measured in bench/, never here;
// these are the structural bounds that keep the measured compile times where
// docs/PERFORMANCE.md ("Compile time") says.
TEST(PipelineCatalog, RegisterTilesAndPipelineCountStayBounded) {
  for (const DeviceCaps& caps : {cpu_caps(), gpu_caps()}) {
    const auto entries = runtime::vulkan_backend_pipelines(caps);
    EXPECT_LE(entries.size(), runtime::kMaxBackendPipelines) << to_string(caps.type);
    for (const auto& entry : entries) {
      const std::string name = entry.shader->name;
      if (name != "linear_register_tile" && name != "inr_layer") continue;
      EXPECT_LE(constant(entry, 10) * constant(entry, 11), runtime::kMaxRegisterTileOutputs) << entry.key();
    }
  }
}

}  // namespace
}  // namespace toho::testing
