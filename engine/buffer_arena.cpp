#include "engine/buffer_arena.hpp"

#include <algorithm>

#include "engine/vk_result.hpp"
#include "toho/error.hpp"

namespace toho::engine {
namespace {

uint64_t round_up(uint64_t value, uint64_t alignment) { return (value + alignment - 1) & ~(alignment - 1); }

}  // namespace

BufferArena::BufferArena(VkDevice device, ArenaConfig config) : device_(device), config_(std::move(config)) {
  if (config_.alignment == 0 || (config_.alignment & (config_.alignment - 1)) != 0) {
    throw Error(config_.name + ": alignment " + std::to_string(config_.alignment) + " is not a power of two");
  }
}

BufferArena::~BufferArena() {
  for (auto& block : blocks_) {
    if (block) destroy_block(*block);
  }
}

std::unique_ptr<BufferArena::Block> BufferArena::create_block(uint64_t bytes) {
  if (config_.max_allocation_bytes != 0 && bytes > config_.max_allocation_bytes) {
    throw Error(config_.name + ": " + std::to_string(bytes) + " bytes exceed the device's maxMemoryAllocationSize of " +
                std::to_string(config_.max_allocation_bytes));
  }
  auto block = std::make_unique<Block>(Block{VK_NULL_HANDLE, VK_NULL_HANDLE, nullptr, RangeAllocator(bytes)});
  VkBufferCreateInfo buffer_info{VK_STRUCTURE_TYPE_BUFFER_CREATE_INFO};
  buffer_info.size = bytes;
  buffer_info.usage = config_.usage;
  buffer_info.sharingMode = VK_SHARING_MODE_EXCLUSIVE;
  TOHO_VK_CHECK(vkCreateBuffer(device_, &buffer_info, nullptr, &block->buffer));
  try {
    VkMemoryRequirements requirements{};
    vkGetBufferMemoryRequirements(device_, block->buffer, &requirements);
    if ((requirements.memoryTypeBits & (1u << config_.memory_type_index)) == 0) {
      throw Error(config_.name + ": memory type " + std::to_string(config_.memory_type_index) +
                  " cannot back a storage buffer on this device");
    }
    VkMemoryAllocateInfo allocate{VK_STRUCTURE_TYPE_MEMORY_ALLOCATE_INFO};
    allocate.allocationSize = requirements.size;
    allocate.memoryTypeIndex = config_.memory_type_index;
    const VkResult result = vkAllocateMemory(device_, &allocate, nullptr, &block->memory);
    if (result != VK_SUCCESS) {
      throw Error(config_.name + ": vkAllocateMemory of " + std::to_string(requirements.size) +
                  " bytes failed: " + vk_result_name(result));
    }
    TOHO_VK_CHECK(vkBindBufferMemory(device_, block->buffer, block->memory, 0));
    if (config_.host_visible) {
      void* mapped = nullptr;
      TOHO_VK_CHECK(vkMapMemory(device_, block->memory, 0, VK_WHOLE_SIZE, 0, &mapped));
      block->mapped = static_cast<std::byte*>(mapped);
    }
  } catch (...) {
    destroy_block(*block);
    throw;
  }
  return block;
}

void BufferArena::destroy_block(Block& block) {
  if (block.buffer != VK_NULL_HANDLE) vkDestroyBuffer(device_, block.buffer, nullptr);
  if (block.memory != VK_NULL_HANDLE) vkFreeMemory(device_, block.memory, nullptr);  // unmaps too
  block.buffer = VK_NULL_HANDLE;
  block.memory = VK_NULL_HANDLE;
}

BufferSlice BufferArena::allocate(uint64_t bytes) {
  if (bytes == 0) throw Error(config_.name + ": cannot allocate 0 bytes");
  const uint64_t size = round_up(bytes, config_.alignment);
  auto slice_of = [&](uint32_t index, uint64_t offset) {
    Block& block = *blocks_[index];
    return BufferSlice{block.buffer, offset, size, block.mapped, index};
  };
  for (uint32_t i = 0; i < blocks_.size(); ++i) {
    if (!blocks_[i]) continue;
    if (auto offset = blocks_[i]->ranges.allocate(size, config_.alignment)) return slice_of(i, *offset);
  }
  auto block = create_block(std::max(size, config_.block_bytes));
  const auto offset = block->ranges.allocate(size, config_.alignment);
  uint32_t index = 0;
  while (index < blocks_.size() && blocks_[index]) ++index;
  if (index == blocks_.size()) blocks_.push_back(nullptr);
  blocks_[index] = std::move(block);
  return slice_of(index, *offset);
}

void BufferArena::release(const BufferSlice& slice) {
  if (slice.block >= blocks_.size() || !blocks_[slice.block] || blocks_[slice.block]->buffer != slice.buffer) {
    throw Error(config_.name + ": released a slice that this arena did not allocate");
  }
  blocks_[slice.block]->ranges.release(slice.offset);
}

void BufferArena::trim() {
  for (auto& block : blocks_) {
    if (block && block->ranges.empty()) {
      destroy_block(*block);
      block.reset();
    }
  }
}

BufferArena::Stats BufferArena::stats() const {
  Stats stats;
  for (const auto& block : blocks_) {
    if (!block) continue;
    ++stats.blocks;
    stats.reserved_bytes += block->ranges.capacity();
    stats.used_bytes += block->ranges.bytes_in_use();
    stats.live_allocations += block->ranges.allocation_count();
  }
  return stats;
}

}  // namespace toho::engine
