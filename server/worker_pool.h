#pragma once
/// @file
/// The planning worker pool: N threads and a bounded FIFO queue. Submission never blocks:
/// a full queue is refused at once (the caller answers `busy`), which is the server's
/// backpressure. I/O threads never run planning work.

#include <condition_variable>
#include <cstddef>
#include <deque>
#include <functional>
#include <mutex>
#include <thread>
#include <vector>

namespace imap::server {

/// Fixed-size pool; jobs must not throw (the dispatcher catches everything first).
class WorkerPool {
 public:
  using Job = std::function<void()>;

  /// `threads` >= 1 workers; at most `queue_limit` >= 1 jobs waiting (running jobs excluded).
  WorkerPool(int threads, std::size_t queue_limit);
  /// Shutdown(): runs what is queued, then joins.
  ~WorkerPool();
  WorkerPool(const WorkerPool&) = delete;
  WorkerPool& operator=(const WorkerPool&) = delete;

  /// Queues `job`; false (job dropped) when the queue is full or the pool is shut down.
  bool TrySubmit(Job job);
  /// Stops accepting, lets the workers finish every queued job, joins them. Idempotent.
  void Shutdown();

  int threads() const { return thread_count_; }
  std::size_t queue_limit() const { return queue_limit_; }
  /// Jobs waiting (not yet started).
  std::size_t queued() const;
  /// Jobs running now.
  int active() const;

 private:
  void Run();

  const int thread_count_;
  const std::size_t queue_limit_;
  mutable std::mutex mutex_;
  std::condition_variable cv_;
  std::deque<Job> queue_;
  int active_ = 0;
  bool stopping_ = false;
  std::vector<std::thread> threads_;
};

}  // namespace imap::server
