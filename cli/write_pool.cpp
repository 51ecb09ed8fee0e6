#include "cli/write_pool.hpp"

#include <algorithm>
#include <chrono>

namespace toho::cli {

WritePool::WritePool(unsigned threads, size_t max_queued) : max_queued_(std::max<size_t>(1, max_queued)) {
  for (unsigned t = 0; t < std::max(1u, threads); ++t) threads_.emplace_back([this] { work(); });
}

WritePool::~WritePool() {
  {
    std::unique_lock lock(mutex_);
    idle_.wait(lock, [&] { return queue_.empty() && running_ == 0; });
    stopping_ = true;
  }
  has_job_.notify_all();
  for (auto& t : threads_) t.join();
}

unsigned WritePool::default_threads() { return std::clamp(2 * std::thread::hardware_concurrency(), 2u, 8u); }

void WritePool::rethrow_failure() {
  if (failure_) std::rethrow_exception(failure_);
}

void WritePool::submit(std::function<void()> job) {
  const auto start = std::chrono::steady_clock::now();
  {
    std::unique_lock lock(mutex_);
    has_room_.wait(lock, [&] { return queue_.size() < max_queued_ || failure_; });
    rethrow_failure();
    queue_.push_back(std::move(job));
  }
  has_job_.notify_one();
  waited_seconds_ += std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

void WritePool::finish() {
  const auto start = std::chrono::steady_clock::now();
  std::unique_lock lock(mutex_);
  idle_.wait(lock, [&] { return (queue_.empty() && running_ == 0) || failure_; });
  waited_seconds_ += std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  rethrow_failure();
}

void WritePool::work() {
  for (;;) {
    std::function<void()> job;
    bool skip = false;  // after a failure the rest of the queue is dropped
    {
      std::unique_lock lock(mutex_);
      has_job_.wait(lock, [&] { return stopping_ || !queue_.empty(); });
      if (queue_.empty()) return;  // stopping, and nothing left
      job = std::move(queue_.front());
      queue_.pop_front();
      ++running_;
      skip = static_cast<bool>(failure_);
    }
    has_room_.notify_one();
    std::exception_ptr failed;
    if (!skip) {
      try {
        job();
      } catch (...) {
        failed = std::current_exception();
      }
    }
    {
      std::lock_guard lock(mutex_);
      --running_;
      if (failed && !failure_) failure_ = failed;
    }
    if (failed) has_room_.notify_all();
    idle_.notify_all();
  }
}

}  // namespace toho::cli
