#pragma once
// First-fit allocation of aligned ranges inside one block, with coalescing on release. Pure
// bookkeeping (no Vulkan), so it is unit-tested on its own.
#include <cstdint>
#include <map>
#include <optional>

namespace toho::engine {

class RangeAllocator {
 public:
  explicit RangeAllocator(uint64_t capacity);

  // Offset of a free range of `size` bytes aligned to `alignment` (a power of two), or nullopt.
  std::optional<uint64_t> allocate(uint64_t size, uint64_t alignment);
  // Frees the range that allocate() returned at `offset`; throws toho::Error for any other offset.
  void release(uint64_t offset);

  uint64_t capacity() const { return capacity_; }
  uint64_t bytes_in_use() const { return bytes_in_use_; }
  size_t allocation_count() const { return used_.size(); }
  bool empty() const { return used_.empty(); }

 private:
  uint64_t capacity_;
  uint64_t bytes_in_use_ = 0;
  std::map<uint64_t, uint64_t> free_;  // offset -> size, never adjacent (always coalesced)
  std::map<uint64_t, uint64_t> used_;  // offset -> size
};

}  // namespace toho::engine
