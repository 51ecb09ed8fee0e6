#include "runtime/backends/cpu/host_buffer_pool.hpp"

#include <algorithm>

namespace toho::runtime {

std::unique_ptr<float[]> HostBufferPool::take(size_t elements) {
  {
    std::lock_guard lock(mutex_);
    if (auto it = free_.find(elements); it != free_.end()) {
      auto buffer = std::move(it->second);
      free_.erase(it);
      cached_bytes_ -= elements * sizeof(float);
      std::fill_n(buffer.get(), elements, 0.0f);
      return buffer;
    }
  }
  return std::unique_ptr<float[]>(new float[elements]());
}

void HostBufferPool::give(std::unique_ptr<float[]> buffer, size_t elements) {
  std::lock_guard lock(mutex_);
  if (cached_bytes_ + elements * sizeof(float) > max_cached_bytes_) return;  // freed here
  cached_bytes_ += elements * sizeof(float);
  free_.emplace(elements, std::move(buffer));
}

size_t HostBufferPool::cached_bytes() const {
  std::lock_guard lock(mutex_);
  return cached_bytes_;
}

}  // namespace toho::runtime
