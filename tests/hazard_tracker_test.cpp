#include <gtest/gtest.h>

#include "engine/hazard_tracker.hpp"

namespace toho::engine {
namespace {

VkBuffer fake_buffer(uintptr_t id) { return reinterpret_cast<VkBuffer>(id); }

TEST(HazardTracker, IndependentDispatchesNeedNoBarrier) {
  HazardTracker hazards;
  const VkBuffer buf = fake_buffer(1);
  const BufferUse first[] = {{buf, 0, 64, false}, {buf, 64, 64, true}};
  const BufferUse second[] = {{buf, 0, 64, false}, {buf, 128, 64, true}};
  EXPECT_TRUE(hazards.prepare(Stage::compute, first).empty());
  EXPECT_TRUE(hazards.prepare(Stage::compute, second).empty());
}

TEST(HazardTracker, ReadAfterWriteGetsABarrierOnExactlyTheWrittenRange) {
  HazardTracker hazards;
  const VkBuffer buf = fake_buffer(1);
  const BufferUse producer[] = {{buf, 256, 128, true}};
  const BufferUse consumer[] = {{buf, 300, 8, false}, {buf, 1024, 64, true}};
  hazards.prepare(Stage::compute, producer);
  const auto batch = hazards.prepare(Stage::compute, consumer);
  ASSERT_EQ(batch.buffer_barriers.size(), 1u);
  EXPECT_EQ(batch.buffer_barriers[0].offset, 256u);
  EXPECT_EQ(batch.buffer_barriers[0].size, 128u);
  EXPECT_EQ(batch.buffer_barriers[0].srcAccessMask, VK_ACCESS_SHADER_WRITE_BIT);
  EXPECT_EQ(batch.buffer_barriers[0].dstAccessMask, VK_ACCESS_SHADER_READ_BIT);
  EXPECT_EQ(batch.src_stages, VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT);
}

TEST(HazardTracker, WriteAfterReadIsAnExecutionDependencyOnly) {
  HazardTracker hazards;
  const VkBuffer buf = fake_buffer(1);
  const BufferUse reader[] = {{buf, 0, 64, false}};
  const BufferUse writer[] = {{buf, 0, 64, true}};
  hazards.prepare(Stage::compute, reader);
  const auto batch = hazards.prepare(Stage::compute, writer);
  EXPECT_FALSE(batch.empty());
  EXPECT_TRUE(batch.buffer_barriers.empty());
}

TEST(HazardTracker, OtherBuffersDoNotConflict) {
  HazardTracker hazards;
  const BufferUse write_a[] = {{fake_buffer(1), 0, 64, true}};
  const BufferUse read_b[] = {{fake_buffer(2), 0, 64, false}};
  hazards.prepare(Stage::compute, write_a);
  EXPECT_TRUE(hazards.prepare(Stage::compute, read_b).empty());
}

TEST(HazardTracker, AWriteIsMadeAvailableOnlyOnce) {
  HazardTracker hazards;
  const VkBuffer buf = fake_buffer(1);
  const BufferUse producer[] = {{buf, 0, 64, true}};
  const BufferUse consumer[] = {{buf, 0, 64, false}};
  hazards.prepare(Stage::compute, producer);
  EXPECT_FALSE(hazards.prepare(Stage::compute, consumer).empty());
  EXPECT_TRUE(hazards.prepare(Stage::compute, consumer).empty());
}

TEST(HazardTracker, TransferWriteThenComputeRead) {
  HazardTracker hazards;
  const VkBuffer buf = fake_buffer(1);
  const BufferUse copy[] = {{fake_buffer(9), 0, 64, false}, {buf, 0, 64, true}};
  const BufferUse dispatch[] = {{buf, 0, 64, false}};
  hazards.prepare(Stage::transfer, copy);
  const auto batch = hazards.prepare(Stage::compute, dispatch);
  ASSERT_EQ(batch.buffer_barriers.size(), 1u);
  EXPECT_EQ(batch.src_stages, VK_PIPELINE_STAGE_TRANSFER_BIT);
  EXPECT_EQ(batch.buffer_barriers[0].srcAccessMask, VK_ACCESS_TRANSFER_WRITE_BIT);
}

TEST(HazardTracker, OutstandingWritesAreFlushedToTheHost) {
  HazardTracker hazards;
  const VkBuffer buf = fake_buffer(1);
  const BufferUse writes[] = {{buf, 0, 64, true}, {buf, 128, 64, true}};
  hazards.prepare(Stage::compute, writes);
  const auto batch = hazards.finish_for_host();
  EXPECT_EQ(batch.buffer_barriers.size(), 2u);
  EXPECT_EQ(batch.dst_stages, VK_PIPELINE_STAGE_HOST_BIT);
  EXPECT_TRUE(hazards.finish_for_host().empty());
}

TEST(HazardTracker, TouchesReportsRecordedRanges) {
  HazardTracker hazards;
  const VkBuffer buf = fake_buffer(1);
  const BufferUse use[] = {{buf, 64, 64, false}};
  hazards.prepare(Stage::compute, use);
  EXPECT_TRUE(hazards.touches({buf, 100, 4, false}));
  EXPECT_FALSE(hazards.touches({buf, 0, 64, false}));
  hazards.reset();
  EXPECT_FALSE(hazards.touches({buf, 100, 4, false}));
}

}  // namespace
}  // namespace toho::engine
