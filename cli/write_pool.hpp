#pragma once
// Writes requests' files on worker threads while the generator runs the next chunk. At most
// `max_queued` jobs wait: a full queue makes submit() wait, which bounds the motions held in
// memory however many requests a run has. The time the caller waits, in submit() and finish(),
// is the writing the run could not hide behind generation (the --json summary's
// write_wait_seconds).
#include <condition_variable>
#include <deque>
#include <exception>
#include <functional>
#include <mutex>
#include <thread>
#include <vector>

namespace toho::cli {

class WritePool {
 public:
  WritePool(unsigned threads, size_t max_queued);
  ~WritePool();  // finishes the queue; an error left then is dropped (finish() reports it)
  WritePool(const WritePool&) = delete;
  WritePool& operator=(const WritePool&) = delete;

  // Queues `job`; waits while the queue is full. A job should handle its own errors: one that
  // escapes (a manifest that cannot be appended to) stops the pool, and submit() and finish()
  // rethrow it.
  void submit(std::function<void()> job);
  // Waits until every queued job has run; rethrows the first job's escaped error.
  void finish();
  double waited_seconds() const { return waited_seconds_; }

  // Worker threads for a machine: twice its hardware threads, 2 to 8. A writer spends about
  // half its time waiting for fsync, so more writers than cores hide more of the writing.
  static unsigned default_threads();

 private:
  void work();
  void rethrow_failure();

  std::mutex mutex_;
  std::condition_variable has_job_, has_room_, idle_;
  std::deque<std::function<void()>> queue_;
  size_t max_queued_, running_ = 0;
  bool stopping_ = false;
  std::exception_ptr failure_;
  double waited_seconds_ = 0;  // only the submitting thread touches it
  std::vector<std::thread> threads_;
};

}  // namespace toho::cli
