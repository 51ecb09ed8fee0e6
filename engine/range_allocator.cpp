#include "engine/range_allocator.hpp"

#include <string>

#include "toho/error.hpp"

namespace toho::engine {

RangeAllocator::RangeAllocator(uint64_t capacity) : capacity_(capacity) {
  if (capacity > 0) free_.emplace(0, capacity);
}

std::optional<uint64_t> RangeAllocator::allocate(uint64_t size, uint64_t alignment) {
  if (size == 0 || alignment == 0 || (alignment & (alignment - 1)) != 0) {
    throw Error("RangeAllocator::allocate: size must be > 0 and alignment a power of two (size " +
                std::to_string(size) + ", alignment " + std::to_string(alignment) + ")");
  }
  for (auto it = free_.begin(); it != free_.end(); ++it) {
    const uint64_t start = it->first;
    const uint64_t end = start + it->second;
    const uint64_t aligned = (start + alignment - 1) & ~(alignment - 1);
    if (aligned >= end || end - aligned < size) continue;
    free_.erase(it);
    if (aligned > start) free_.emplace(start, aligned - start);
    if (aligned + size < end) free_.emplace(aligned + size, end - aligned - size);
    used_.emplace(aligned, size);
    bytes_in_use_ += size;
    return aligned;
  }
  return std::nullopt;
}

void RangeAllocator::release(uint64_t offset) {
  const auto used = used_.find(offset);
  if (used == used_.end()) {
    throw Error("RangeAllocator::release: no allocation starts at offset " + std::to_string(offset));
  }
  uint64_t start = offset;
  uint64_t size = used->second;
  bytes_in_use_ -= size;
  used_.erase(used);
  // Merge with the free neighbours on both sides.
  auto next = free_.lower_bound(start);
  if (next != free_.end() && next->first == start + size) {
    size += next->second;
    next = free_.erase(next);
  }
  if (next != free_.begin()) {
    auto prev = std::prev(next);
    if (prev->first + prev->second == start) {
      start = prev->first;
      size += prev->second;
      free_.erase(prev);
    }
  }
  free_.emplace(start, size);
}

}  // namespace toho::engine
