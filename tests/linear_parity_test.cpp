// Both Vulkan variants of the linear kernel against the cpu backend, on lavapipe with
// validation on: odd shapes, every activation, shared and per-item weights and biases,
// both residual modes (also in place), padded rows (the vec4 path) and padded outputs.
#include <ostream>

#include "runtime/ops/linear/linear_check.hpp"
#include "runtime/backends/vulkan/vulkan_backend.hpp"
#include "tests/vulkan_fixture.hpp"

namespace toho::testing {
namespace {

constexpr double kTolerance = 1e-5;

struct LinearCase {
  std::string name;
  LinearParams params;
  bool residual_in_y = false;
};

LinearParams shape(uint32_t batch, uint32_t rows, uint32_t in, uint32_t out) {
  LinearParams p;
  p.batch = batch, p.rows = rows, p.in_features = in, p.out_features = out;
  return p;
}

std::vector<LinearCase> cases() {
  std::vector<LinearCase> all;
  // Odd shapes, shared weights (folded into one GEMM over batch * rows).
  all.push_back({"1x1x1", shape(1, 1, 1, 1)});
  all.push_back({"7x7x7", shape(1, 7, 7, 7)});
  all.push_back({"63x513x7", shape(1, 63, 513, 7)});
  all.push_back({"333x63x513", shape(1, 333, 63, 513)});
  all.push_back({"3x7rows_shared_1x333", shape(3, 7, 1, 333)});
  all.push_back({"513x33x63_no_bias", shape(1, 513, 33, 63)});
  all.back().params.has_bias = false;
  // Per-item weights (the INR) and per-item bias.
  for (auto [batch, rows, in, out] : {std::array<uint32_t, 4>{5, 7, 63, 33}, {3, 33, 1, 7}, {2, 1, 333, 65}}) {
    LinearParams p = shape(batch, rows, in, out);
    p.per_item_weights = p.per_item_bias = true;
    all.push_back({"per_item_" + std::to_string(batch) + "x" + std::to_string(rows) + "x" + std::to_string(in) +
                       "x" + std::to_string(out),
                   p});
  }
  {
    LinearParams p = shape(4, 9, 20, 12);
    p.per_item_weights = true;  // shared bias
    all.push_back({"per_item_weights_shared_bias", p});
  }
  // Every activation on a shape with ragged edges in both tile directions.
  for (auto act : {Activation::none, Activation::relu, Activation::leaky_relu, Activation::sigmoid, Activation::tanh,
                   Activation::softplus}) {
    LinearParams p = shape(2, 37, 45, 41);
    p.per_item_weights = true;
    p.activation = act;
    all.push_back({"activation_" + to_string(act), p});
  }
  // Residuals, with scale, and in place (residual is y).
  for (auto mode : {ResidualMode::after_activation, ResidualMode::before_activation}) {
    LinearParams p = shape(3, 17, 29, 35);
    p.per_item_weights = true;
    p.activation = Activation::leaky_relu;
    p.residual = mode;
    p.residual_scale = mode == ResidualMode::after_activation ? 0.1f : 1.0f;
    all.push_back({"residual_" + to_string(mode), p});
    all.push_back({"residual_in_place_" + to_string(mode), p, true});
  }
  // Padded rows: X and W strides multiples of 4 (the vec4 path) with K % 4 != 0, and a padded
  // y whose padding must stay untouched.
  {
    LinearParams p = shape(3, 64, 273, 256);
    p.per_item_weights = p.per_item_bias = true;
    p.activation = Activation::relu;
    p.x_row_stride = p.w_row_stride = 276;
    all.push_back({"inr_like_padded_vec4", p});
  }
  {
    LinearParams p = shape(2, 13, 8, 9);
    p.x_row_stride = 12, p.w_row_stride = 8, p.y_row_stride = 11;
    p.per_item_weights = true;
    all.push_back({"padded_y_and_x", p});
  }
  {
    LinearParams p = shape(1, 5, 6, 3);
    p.x_row_stride = 7, p.w_row_stride = 9;  // strides that are not multiples of 4: scalar path
    all.push_back({"odd_strides_scalar_path", p});
  }
  return all;
}

struct ParityParam {
  LinearVariant variant;
  LinearCase test_case;
};

std::ostream& operator<<(std::ostream& os, const ParityParam& p) {
  return os << to_string(p.variant) << "/" << p.test_case.name;
}

class LinearParity : public VulkanTest, public ::testing::WithParamInterface<ParityParam> {};

TEST_P(LinearParity, MatchesCpuBackend) {
  const auto& [variant, c] = GetParam();
  runtime::VulkanBackend vulkan(context(), {variant});
  ASSERT_EQ(vulkan.plan(c.params).variant, variant);
  auto cpu = make_cpu_backend();
  const auto inputs = runtime::random_linear_inputs(c.params, 42);
  const auto got = runtime::run_linear(vulkan, c.params, inputs, c.residual_in_y);
  const auto want = runtime::run_linear(*cpu, c.params, inputs, c.residual_in_y);
  EXPECT_LE(runtime::linear_parity_error(c.params, inputs, got, want), kTolerance);
}

std::vector<ParityParam> all_params() {
  std::vector<ParityParam> params;
  for (auto variant : {LinearVariant::register_tile, LinearVariant::shared_tile}) {
    for (const auto& c : cases()) params.push_back({variant, c});
  }
  return params;
}

INSTANTIATE_TEST_SUITE_P(BothVariants, LinearParity, ::testing::ValuesIn(all_params()),
                         [](const auto& test_info) { return to_string(test_info.param.variant) + "_" + test_info.param.test_case.name; });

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
