#include "engine/hazard_tracker.hpp"

#include <algorithm>

namespace toho::engine {
namespace {

bool overlaps(const BufferUse& a, const BufferUse& b) {
  return a.buffer == b.buffer && a.offset < b.offset + b.size && b.offset < a.offset + a.size;
}

VkPipelineStageFlags stage_bit(Stage stage) {
  switch (stage) {
    case Stage::compute:
      return VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT;
    case Stage::transfer:
      return VK_PIPELINE_STAGE_TRANSFER_BIT;
    case Stage::host:
      return VK_PIPELINE_STAGE_HOST_BIT;
  }
  return VK_PIPELINE_STAGE_ALL_COMMANDS_BIT;
}

VkAccessFlags access_bit(Stage stage, bool write) {
  switch (stage) {
    case Stage::compute:
      return write ? VK_ACCESS_SHADER_WRITE_BIT : VK_ACCESS_SHADER_READ_BIT;
    case Stage::transfer:
      return write ? VK_ACCESS_TRANSFER_WRITE_BIT : VK_ACCESS_TRANSFER_READ_BIT;
    case Stage::host:
      return write ? VK_ACCESS_HOST_WRITE_BIT : VK_ACCESS_HOST_READ_BIT;
  }
  return 0;
}

VkBufferMemoryBarrier buffer_barrier(const BufferUse& range, VkAccessFlags src, VkAccessFlags dst) {
  VkBufferMemoryBarrier barrier{VK_STRUCTURE_TYPE_BUFFER_MEMORY_BARRIER};
  barrier.srcAccessMask = src;
  barrier.dstAccessMask = dst;
  barrier.srcQueueFamilyIndex = VK_QUEUE_FAMILY_IGNORED;
  barrier.dstQueueFamilyIndex = VK_QUEUE_FAMILY_IGNORED;
  barrier.buffer = range.buffer;
  barrier.offset = range.offset;
  barrier.size = range.size;
  return barrier;
}

}  // namespace

BarrierBatch HazardTracker::prepare(Stage stage, std::span<const BufferUse> uses) {
  BarrierBatch batch;
  std::vector<bool> resolved_writes(writes_.size(), false);
  for (const BufferUse& use : uses) {
    const VkAccessFlags dst_access = access_bit(stage, use.write);
    for (size_t w = 0; w < writes_.size(); ++w) {
      if (!overlaps(writes_[w].use, use)) continue;
      batch.src_stages |= stage_bit(writes_[w].stage);
      if (!resolved_writes[w]) {
        resolved_writes[w] = true;
        batch.buffer_barriers.push_back(buffer_barrier(writes_[w].use, access_bit(writes_[w].stage, true), dst_access));
      } else {
        for (auto& barrier : batch.buffer_barriers) {
          if (barrier.buffer == writes_[w].use.buffer && barrier.offset == writes_[w].use.offset) {
            barrier.dstAccessMask |= dst_access;
          }
        }
      }
    }
    if (use.write) {
      // Write after read: the earlier reads only have to finish first (no memory to flush).
      for (const Entry& read : reads_) {
        if (overlaps(read.use, use)) batch.src_stages |= stage_bit(read.stage);
      }
    }
  }
  if (!batch.empty()) {
    batch.dst_stages = stage_bit(stage);
    // The execution dependency orders every earlier command of the source stages, so their
    // reads are settled; writes stay outstanding unless this batch made them available.
    std::erase_if(reads_, [&](const Entry& e) { return (stage_bit(e.stage) & batch.src_stages) != 0; });
    std::vector<Entry> still_outstanding;
    for (size_t w = 0; w < writes_.size(); ++w) {
      if (!resolved_writes[w]) still_outstanding.push_back(writes_[w]);
    }
    writes_ = std::move(still_outstanding);
  }
  for (const BufferUse& use : uses) {
    (use.write ? writes_ : reads_).push_back({use, stage});
    recorded_.push_back(use);
  }
  return batch;
}

BarrierBatch HazardTracker::finish_for_host() {
  BarrierBatch batch;
  for (const Entry& write : writes_) {
    batch.src_stages |= stage_bit(write.stage);
    batch.buffer_barriers.push_back(buffer_barrier(write.use, access_bit(write.stage, true), VK_ACCESS_HOST_READ_BIT));
  }
  if (!batch.empty()) batch.dst_stages = VK_PIPELINE_STAGE_HOST_BIT;
  writes_.clear();
  return batch;
}

bool HazardTracker::touches(const BufferUse& range) const {
  return std::any_of(recorded_.begin(), recorded_.end(), [&](const BufferUse& use) { return overlaps(use, range); });
}

void HazardTracker::reset() {
  writes_.clear();
  reads_.clear();
  recorded_.clear();
}

}  // namespace toho::engine
