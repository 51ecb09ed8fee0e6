#include "runtime/backends/cpu/host_buffer_pool.hpp"

#include <algorithm>

namespace toho::runtime {

void HostBufferPool::forget(std::list<Released>::iterator released) {
  const auto [first, last] = by_elements_.equal_range(released->elements);
  for (auto it = first; it != last; ++it) {
    if (it->second == released) {
      by_elements_.erase(it);
      break;
    }
  }
  cached_bytes_ -= released->elements * sizeof(float);
  released_.erase(released);
}

std::unique_ptr<float[]> HostBufferPool::take(size_t elements) {
  const size_t bytes = elements * sizeof(float);
  {
    std::lock_guard lock(mutex_);
    live_bytes_ += bytes;
    peak_live_bytes_ = std::max(peak_live_bytes_, live_bytes_);
    if (auto it = by_elements_.find(elements); it != by_elements_.end()) {
      auto buffer = std::move(it->second->buffer);
      forget(it->second);
      std::fill_n(buffer.get(), elements, 0.0f);
      return buffer;
    }
  }
  return std::unique_ptr<float[]>(new float[elements]());
}

void HostBufferPool::give(std::unique_ptr<float[]> buffer, size_t elements) {
  const size_t bytes = elements * sizeof(float);
  std::lock_guard lock(mutex_);
  live_bytes_ -= std::min(live_bytes_, bytes);
  const size_t cap = std::min(max_cached_bytes_, peak_live_bytes_);
  if (bytes > cap) return;  // freed here
  while (cached_bytes_ + bytes > cap) forget(released_.begin());
  released_.push_back({elements, std::move(buffer)});
  by_elements_.emplace(elements, std::prev(released_.end()));
  cached_bytes_ += bytes;
}

size_t HostBufferPool::cached_bytes() const {
  std::lock_guard lock(mutex_);
  return cached_bytes_;
}

}  // namespace toho::runtime
