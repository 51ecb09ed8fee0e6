#pragma once
// Released cpu-backend buffers, kept for reuse. Fresh memory costs more to fault in than the
// work that fills it: zeroing a new 290 MB buffer took 0.65 s on this VM, against 0.025 s for
// the FMM synthesis that then writes it. A Motion of 1024 paper-size sequences holds 1.3 GB of
// synthesized weights, so a batch job that synthesizes again and again reuses warm pages.
#include <cstddef>
#include <map>
#include <memory>
#include <mutex>

namespace toho::runtime {

class HostBufferPool {
 public:
  explicit HostBufferPool(size_t max_cached_bytes) : max_cached_bytes_(max_cached_bytes) {}
  // A zeroed buffer of exactly `elements` floats, reused when one of that size is free.
  std::unique_ptr<float[]> take(size_t elements);
  // Keeps the buffer for reuse, or frees it when the pool already holds max_cached_bytes.
  void give(std::unique_ptr<float[]> buffer, size_t elements);
  size_t cached_bytes() const;

 private:
  mutable std::mutex mutex_;
  std::multimap<size_t, std::unique_ptr<float[]>> free_;
  size_t cached_bytes_ = 0;
  size_t max_cached_bytes_;
};

}  // namespace toho::runtime
