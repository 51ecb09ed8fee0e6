#pragma once
// Suballocation of tensors from a few large device-memory blocks, so that a pipeline run makes
// no Vulkan allocation per tensor. Each block is one VkDeviceMemory bound to one VkBuffer;
// a slice is (buffer, offset, size) and is bound to shaders with a descriptor offset.
#include <vulkan/vulkan.h>

#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "engine/range_allocator.hpp"

namespace toho::engine {

struct BufferSlice {
  VkBuffer buffer = VK_NULL_HANDLE;
  VkDeviceSize offset = 0;
  VkDeviceSize size = 0;
  std::byte* mapped = nullptr;  // host address of offset 0, or null when not host-visible
  uint32_t block = 0;
};

struct ArenaConfig {
  std::string name;  // for error messages: "tensor arena", "staging arena"
  uint32_t memory_type_index = 0;
  bool host_visible = false;
  VkBufferUsageFlags usage = 0;
  uint64_t block_bytes = 64ull << 20;
  uint64_t alignment = 16;            // a power of two >= minStorageBufferOffsetAlignment
  uint64_t max_allocation_bytes = 0;  // maxMemoryAllocationSize (0: no limit known)
};

class BufferArena {
 public:
  BufferArena(VkDevice device, ArenaConfig config);
  ~BufferArena();
  BufferArena(const BufferArena&) = delete;
  BufferArena& operator=(const BufferArena&) = delete;

  // A slice of at least `bytes` (rounded up to the alignment). A request larger than a block
  // gets a block of its own. Throws toho::Error naming the arena and the size on failure.
  BufferSlice allocate(uint64_t bytes);
  void release(const BufferSlice& slice);
  // Frees the device memory of every empty block.
  void trim();

  struct Stats {
    size_t blocks = 0;
    uint64_t reserved_bytes = 0;
    uint64_t used_bytes = 0;
    size_t live_allocations = 0;
  };
  Stats stats() const;

 private:
  struct Block {
    VkBuffer buffer = VK_NULL_HANDLE;
    VkDeviceMemory memory = VK_NULL_HANDLE;
    std::byte* mapped = nullptr;
    RangeAllocator ranges;
  };
  std::unique_ptr<Block> create_block(uint64_t bytes);
  void destroy_block(Block& block);

  VkDevice device_;
  ArenaConfig config_;
  std::vector<std::unique_ptr<Block>> blocks_;  // null where a block was trimmed
};

}  // namespace toho::engine
