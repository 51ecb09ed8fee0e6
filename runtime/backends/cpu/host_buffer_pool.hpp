#pragma once
// Released cpu-backend buffers, kept for reuse. Fresh memory costs more to fault in than the
// work that fills it: zeroing a new 290 MB buffer took 0.65 s on this VM, against 0.025 s for
// the FMM synthesis that then writes it. A Motion of 1024 paper-size sequences holds 1.3 GB of
// synthesized weights, so a batch job that synthesizes again and again reuses warm pages.
//
// The pool never holds more than its users ever held at once (nor more than max_cached_bytes):
// a long run whose chunks vary in size would otherwise fill it with buffers of sizes that do
// not come back. When full, the oldest released buffers go first.
#include <cstddef>
#include <list>
#include <map>
#include <memory>
#include <mutex>

namespace toho::runtime {

class HostBufferPool {
 public:
  explicit HostBufferPool(size_t max_cached_bytes) : max_cached_bytes_(max_cached_bytes) {}
  // A zeroed buffer of exactly `elements` floats, reused when one of that size is free.
  std::unique_ptr<float[]> take(size_t elements);
  // Keeps the buffer for reuse, freeing the oldest kept ones (or this one) past the cap.
  void give(std::unique_ptr<float[]> buffer, size_t elements);
  size_t cached_bytes() const;

 private:
  struct Released {
    size_t elements;
    std::unique_ptr<float[]> buffer;
  };
  void forget(std::list<Released>::iterator released);

  mutable std::mutex mutex_;
  std::list<Released> released_;                                      // oldest first
  std::multimap<size_t, std::list<Released>::iterator> by_elements_;  // into released_
  size_t cached_bytes_ = 0;
  size_t live_bytes_ = 0, peak_live_bytes_ = 0;  // taken and not given back, and its most
  size_t max_cached_bytes_;
};

}  // namespace toho::runtime
