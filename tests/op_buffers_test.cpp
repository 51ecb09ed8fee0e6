// OpBuffers: one list of a Vulkan op's operands gives its bindings, and a list that does not
// match the pipeline is an error naming the op.
#include "runtime/backends/vulkan/op_buffers.hpp"
#include "runtime/backends/vulkan/vulkan_backend.hpp"
#include "runtime/backends/vulkan/vulkan_tensor_storage.hpp"
#include "tests/expect_error.hpp"
#include "tests/vulkan_fixture.hpp"

namespace toho::testing {
namespace {

using VulkanOpBuffers = VulkanTest;

bool same_buffer(const engine::BufferBinding& a, const engine::BufferBinding& b) {
  return a.slice.buffer == b.slice.buffer && a.slice.offset == b.slice.offset && a.slice.size == b.slice.size;
}

TEST_F(VulkanOpBuffers, AbsentOperandsBindTheStandInWithTheirOwnAccess) {
  runtime::VulkanBackend vulkan(context(), {});
  Tensor a = vulkan.create_tensor(4), b = vulkan.create_tensor(8), c = vulkan.create_tensor(16);
  runtime::OpBuffers buffers("some_op");
  buffers.write_if(false, &a).read(&b).stand_in_for_absent().read_write(&c).read_if(false, nullptr);
  const auto bindings = buffers.bindings();
  ASSERT_EQ(bindings.size(), 4u);
  EXPECT_TRUE(same_buffer(bindings[0], bindings[1]));  // absent before the stand-in
  EXPECT_TRUE(same_buffer(bindings[3], bindings[1]));  // and after it
  EXPECT_FALSE(same_buffer(bindings[2], bindings[1]));
  EXPECT_TRUE(same_buffer(bindings[1], {runtime::slice_of(&b), false}));
  EXPECT_TRUE(bindings[0].write);
  EXPECT_FALSE(bindings[1].write);
  EXPECT_TRUE(bindings[2].write);
  EXPECT_FALSE(bindings[3].write);
  EXPECT_EQ(buffers.interface<uint32_t>().storage_buffers, 4u);
  EXPECT_EQ(buffers.interface<uint32_t>().push_constant_bytes, 4u);
}

TEST_F(VulkanOpBuffers, AListThatDoesNotMatchThePipelineNamesTheOp) {
  runtime::VulkanBackend vulkan(context(), {});
  Tensor a = vulkan.create_tensor(4), b = vulkan.create_tensor(4);
  engine::ComputePipeline pipeline;
  pipeline.name = "some_kernel";
  pipeline.interface = {3, 8};
  runtime::OpBuffers buffers("some_op");
  buffers.read(&a).write(&b);
  expect_error_containing([&] { buffers.check(pipeline, 8); },
                          "vulkan some_op: kernel some_kernel takes 3 buffers, the op lists 2");
  pipeline.interface = {2, 8};
  expect_error_containing([&] { buffers.check(pipeline, 4); },
                          "vulkan some_op: kernel some_kernel takes 8 bytes of push constants, the op gives 4");
  buffers.check(pipeline, 8);
}

TEST_F(VulkanOpBuffers, AnAbsentOperandNeedsAStandIn) {
  runtime::VulkanBackend vulkan(context(), {});
  Tensor a = vulkan.create_tensor(4);
  engine::ComputePipeline pipeline;
  pipeline.interface = {2, 4};
  runtime::OpBuffers buffers("some_op");
  buffers.read(&a).read_if(false, nullptr);
  expect_error_containing([&] { buffers.check(pipeline, 4); }, "vulkan some_op: an absent operand has no stand-in");
}

}  // namespace
}  // namespace toho::testing
