// How the Vulkan backend plans a linear op (variant, vec4 loads, dispatch splits) from a
// device's capability record, without a device. The kernels' results against the cpu backend
// are tests/op_parity_test.cpp's linear cases.
#include <gtest/gtest.h>

#include "runtime/ops/linear/linear_plan.hpp"

namespace toho::testing {
namespace {

LinearParams shape(uint32_t batch, uint32_t rows, uint32_t in, uint32_t out) {
  LinearParams p;
  p.batch = batch, p.rows = rows, p.in_features = in, p.out_features = out;
  return p;
}

TEST(LinearPlan, VariantFollowsTheCapabilityRecord) {
  DeviceCaps cpu;
  cpu.type = DeviceType::cpu;
  DeviceCaps gpu;
  gpu.type = DeviceType::discrete_gpu;
  EXPECT_EQ(runtime::resolve_linear_variant(cpu, LinearVariant::automatic), LinearVariant::register_tile);
  EXPECT_EQ(runtime::resolve_linear_variant(gpu, LinearVariant::automatic), LinearVariant::shared_tile);
  EXPECT_EQ(runtime::resolve_linear_variant(gpu, LinearVariant::register_tile), LinearVariant::register_tile);
}

// A lavapipe-like capability record, for planning without a device.
DeviceCaps cpu_device_caps() {
  DeviceCaps caps;
  caps.type = DeviceType::cpu;
  caps.subgroup_size = 8;
  caps.max_workgroup_invocations = 1024;
  caps.max_workgroup_count = {65535, 65535, 65535};
  return caps;
}

TEST(LinearPlan, Vec4PathOnlyForAlignedStrides) {
  const DeviceCaps caps = cpu_device_caps();
  LinearParams p = shape(2, 64, 273, 256);
  p.per_item_weights = true;
  EXPECT_FALSE(runtime::plan_linear(caps, LinearVariant::register_tile, {}, p).vec4_k);
  p.x_row_stride = p.w_row_stride = 276;
  EXPECT_TRUE(runtime::plan_linear(caps, LinearVariant::register_tile, {}, p).vec4_k);
}

TEST(LinearPlan, WideBatchesAreSplitAcrossDispatches) {
  DeviceCaps caps = cpu_device_caps();
  caps.max_workgroup_count[1] = 4;
  LinearParams p = shape(10, 3, 8, 8);
  p.per_item_weights = true;
  const auto plan = runtime::plan_linear(caps, LinearVariant::register_tile, {}, p);
  EXPECT_EQ(plan.items, 10u);
  EXPECT_EQ(plan.items_per_dispatch, 4u);
}

}  // namespace
}  // namespace toho::testing
