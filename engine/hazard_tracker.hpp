#pragma once
// Decides the buffer memory barriers between recorded commands. Each command declares the
// buffer ranges it reads and writes; a barrier is emitted only where a range overlaps an
// earlier write (read-after-write, write-after-write) or an earlier read (write-after-read,
// an execution dependency only), and it covers exactly the earlier write's range. Independent
// dispatches therefore run back to back with no barrier at all. Pure logic, unit-tested alone.
#include <vulkan/vulkan.h>

#include <cstdint>
#include <span>
#include <vector>

namespace toho::engine {

enum class Stage { compute, transfer, host };

struct BufferUse {
  VkBuffer buffer = VK_NULL_HANDLE;
  uint64_t offset = 0;
  uint64_t size = 0;
  bool write = false;
};

struct BarrierBatch {
  VkPipelineStageFlags src_stages = 0;
  VkPipelineStageFlags dst_stages = 0;
  std::vector<VkBufferMemoryBarrier> buffer_barriers;
  bool empty() const { return src_stages == 0; }
};

class HazardTracker {
 public:
  // The barriers a command at `stage` with `uses` needs before it; then records its uses.
  BarrierBatch prepare(Stage stage, std::span<const BufferUse> uses);
  // Barriers that make every write still outstanding visible to the host (end of a submit).
  BarrierBatch finish_for_host();
  // True when a recorded, not yet submitted command uses an overlapping range.
  bool touches(const BufferUse& range) const;
  void reset();

 private:
  struct Entry {
    BufferUse use;
    Stage stage;
  };
  std::vector<Entry> writes_;  // outstanding: not yet made available by a barrier
  std::vector<Entry> reads_;   // not yet ordered before later writes
  std::vector<BufferUse> recorded_;
};

}  // namespace toho::engine
