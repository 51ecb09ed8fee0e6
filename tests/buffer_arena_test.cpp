#include "engine/device.hpp"
#include "runtime/ops/linear/linear_check.hpp"
#include "tests/vulkan_fixture.hpp"

namespace toho::testing {
namespace {

using BufferArenaTest = VulkanTest;

TEST_F(BufferArenaTest, ManyTensorsShareOneBlock) {
  auto backend = make_vulkan_backend(context());
  std::vector<Tensor> tensors;
  for (int i = 0; i < 100; ++i) tensors.push_back(backend->create_tensor(1000 + i));
  const auto stats = engine::device_of(context()).tensor_arena()->stats();
  EXPECT_EQ(stats.blocks, 1u);
  EXPECT_EQ(stats.live_allocations, 100u);
  tensors.clear();
  EXPECT_EQ(engine::device_of(context()).tensor_arena()->stats().live_allocations, 0u);
}

TEST_F(BufferArenaTest, SlicesAreAlignedForStorageBuffers) {
  auto& arena = *engine::device_of(context()).tensor_arena();
  const uint64_t alignment = std::max<uint64_t>(16, context().caps().min_storage_buffer_offset_alignment);
  const auto a = arena.allocate(3);
  const auto b = arena.allocate(5);
  EXPECT_EQ(a.offset % alignment, 0u);
  EXPECT_EQ(b.offset % alignment, 0u);
  EXPECT_GE(b.offset, a.offset + 3);
  arena.release(a);
  arena.release(b);
}

TEST(BufferArena, LargeTensorsGetTheirOwnBlockAndTrimFreesIt) {
  validation_messages().clear();
  ContextOptions options = validated_options();
  options.arena_block_bytes = 1 << 20;
  {
    auto context = Context::create(options);
    auto backend = make_vulkan_backend(*context);
    Tensor small = backend->create_tensor(16);
    {
      Tensor big = backend->create_tensor(1 << 20);  // 4 MiB, over the 1 MiB block size
      EXPECT_EQ(engine::device_of(*context).tensor_arena()->stats().blocks, 2u);
    }
    engine::device_of(*context).tensor_arena()->trim();
    EXPECT_EQ(engine::device_of(*context).tensor_arena()->stats().blocks, 1u);
  }
  EXPECT_TRUE(validation_messages().empty()) << joined_messages();
}

TEST_F(BufferArenaTest, NewTensorsReadAsZero) {
  auto backend = make_vulkan_backend(context());
  Tensor t = backend->create_tensor(37);
  std::vector<float> out(37, 1.0f);
  backend->read(t, out);
  for (float v : out) EXPECT_EQ(v, 0.0f);
}

TEST_F(BufferArenaTest, TensorOutlivingItsContextIsHarmless) {
  Tensor survivor;
  {
    auto backend = make_vulkan_backend(context());
    survivor = backend->create_tensor(8);
  }
  context_.reset();
  survivor = Tensor();  // releases into an arena that is gone: nothing happens
  SUCCEED();
}

// The discrete-GPU path (device-local tensors, staging copies) forced on lavapipe.
TEST(StagingMemory, WriteReadAndLinearGoThroughStaging) {
  validation_messages().clear();
  ContextOptions options = validated_options();
  options.memory = MemoryPolicy::staging;
  {
    auto context = Context::create(options);
    ASSERT_TRUE(engine::device_of(*context).uses_staging());
    auto vulkan = make_vulkan_backend(*context);
    auto cpu = make_cpu_backend();
    Tensor t = vulkan->create_tensor(1000);
    std::vector<float> in(1000), out(1000, 0.0f);
    for (int i = 0; i < 1000; ++i) in[i] = static_cast<float>(i) * 0.5f;
    vulkan->write(t, in);
    vulkan->read(t, out);
    EXPECT_EQ(in, out);
    std::vector<float> zeros(1000, 1.0f);
    vulkan->read(vulkan->create_tensor(1000), zeros);
    EXPECT_EQ(zeros, std::vector<float>(1000, 0.0f));

    LinearParams p;
    p.batch = 3, p.rows = 33, p.in_features = 65, p.out_features = 31, p.per_item_weights = true;
    p.residual = ResidualMode::after_activation, p.activation = Activation::relu;
    const auto inputs = runtime::random_linear_inputs(p, 11);
    EXPECT_LE(runtime::linear_parity_error(p, inputs, runtime::run_linear(*vulkan, p, inputs),
                                           runtime::run_linear(*cpu, p, inputs)),
              1e-5);
    EXPECT_EQ(engine::device_of(*context).staging_arena().stats().live_allocations, 0u);
  }
  EXPECT_TRUE(validation_messages().empty()) << joined_messages();
}

}  // namespace
}  // namespace toho::testing
