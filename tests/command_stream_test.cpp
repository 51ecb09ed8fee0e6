// Recording: many dispatches, exact barriers, one submit.
#include <cmath>

#include "runtime/backends/vulkan/vulkan_backend.hpp"
#include "runtime/ops/linear/linear_check.hpp"
#include "tests/vulkan_fixture.hpp"

namespace toho::testing {
namespace {

using CommandStreamTest = VulkanTest;

TEST_F(CommandStreamTest, AChainOfLayersIsOneSubmitWithABarrierPerDependency) {
  runtime::VulkanBackend vulkan(context(), {});
  LinearParams p;
  p.rows = 16, p.in_features = 32, p.out_features = 32, p.activation = Activation::relu;
  const auto inputs = runtime::random_linear_inputs(p, 5);
  Tensor x = vulkan.create_tensor(16 * 32), w = vulkan.create_tensor(32 * 32), b = vulkan.create_tensor(32);
  Tensor h1 = vulkan.create_tensor(16 * 32), h2 = vulkan.create_tensor(16 * 32), side = vulkan.create_tensor(16 * 32);
  vulkan.write(x, inputs.x);
  vulkan.write(w, inputs.weight);
  vulkan.write(b, inputs.bias);
  const uint64_t submits_before = context().submit_count();
  const uint64_t barriers_before = vulkan.stream().barriers_recorded();
  vulkan.linear(p, {&x, &w, &b, nullptr, &h1});
  vulkan.linear(p, {&x, &w, &b, nullptr, &side});  // independent of h1: no barrier
  vulkan.linear(p, {&h1, &w, &b, nullptr, &h2});   // reads h1: one barrier
  EXPECT_EQ(vulkan.stream().barriers_recorded() - barriers_before, 1u);
  EXPECT_EQ(context().submit_count(), submits_before);  // nothing submitted while recording
  std::vector<float> out(16 * 32);
  vulkan.read(h2, out);
  EXPECT_EQ(context().submit_count(), submits_before + 1);

  // The same chain on the cpu backend.
  auto cpu = make_cpu_backend();
  Tensor cx = cpu->create_tensor(16 * 32), cw = cpu->create_tensor(32 * 32), cb = cpu->create_tensor(32);
  Tensor c1 = cpu->create_tensor(16 * 32), c2 = cpu->create_tensor(16 * 32);
  cpu->write(cx, inputs.x);
  cpu->write(cw, inputs.weight);
  cpu->write(cb, inputs.bias);
  cpu->linear(p, {&cx, &cw, &cb, nullptr, &c1});
  cpu->linear(p, {&c1, &cw, &cb, nullptr, &c2});
  std::vector<float> want(16 * 32);
  cpu->read(c2, want);
  for (size_t i = 0; i < want.size(); ++i) EXPECT_NEAR(out[i], want[i], 1e-4f * (1.0f + std::fabs(want[i])));
}

TEST_F(CommandStreamTest, WritingATensorThatPendingWorkReadsKeepsTheOldContentsForThatWork) {
  auto vulkan = make_vulkan_backend(context());
  LinearParams p;
  p.rows = 2, p.in_features = 4, p.out_features = 1, p.has_bias = false;
  Tensor x = vulkan->create_tensor(8), w = vulkan->create_tensor(4), y = vulkan->create_tensor(2);
  vulkan->write(x, std::vector<float>{1, 2, 3, 4, 5, 6, 7, 8});
  vulkan->write(w, std::vector<float>{1, 1, 1, 1});
  vulkan->linear(p, {&x, &w, nullptr, nullptr, &y});
  vulkan->write(x, std::vector<float>(8, 0.0f));  // after the op was recorded
  std::vector<float> out(2);
  vulkan->read(y, out);
  EXPECT_EQ(out, (std::vector<float>{10, 26}));
}

TEST_F(CommandStreamTest, FinishWithNothingRecordedSubmitsNothing) {
  auto vulkan = make_vulkan_backend(context());
  const uint64_t before = context().submit_count();
  vulkan->finish();
  vulkan->finish();
  EXPECT_EQ(context().submit_count(), before);
}

TEST_F(CommandStreamTest, PipelinesAreCreatedOnceAndReused) {
  runtime::VulkanBackend vulkan(context(), {});
  LinearParams p;
  p.rows = 3, p.in_features = 8, p.out_features = 8;
  const auto inputs = runtime::random_linear_inputs(p, 1);
  runtime::run_linear(vulkan, p, inputs);
  const size_t after_first = engine::device_of(context()).pipelines().pipeline_count();
  runtime::run_linear(vulkan, p, inputs);
  EXPECT_EQ(engine::device_of(context()).pipelines().pipeline_count(), after_first);
  // The epilogue (activation, residual, bias) is a push constant: no new pipeline.
  p.activation = Activation::tanh;
  p.residual = ResidualMode::before_activation;
  p.has_bias = false;
  runtime::run_linear(vulkan, p, runtime::random_linear_inputs(p, 2));
  EXPECT_EQ(engine::device_of(context()).pipelines().pipeline_count(), after_first);
  p.in_features = 7;  // scalar loads along K: a new specialization
  runtime::run_linear(vulkan, p, runtime::random_linear_inputs(p, 3));
  EXPECT_EQ(engine::device_of(context()).pipelines().pipeline_count(), after_first + 1);
}

}  // namespace
}  // namespace toho::testing
