#pragma once
/// @file
/// The planning worker pool: N threads and a bounded queue shared fairly between owners
/// (connections). Submission never blocks: a full queue is refused at once (the caller
/// answers `busy`), which is the server's backpressure. Jobs of one owner run in submission
/// order; owners with queued jobs take turns (round robin), so one connection's long batch
/// delays another connection's request by at most one job per owner ahead of it. I/O
/// threads never run planning work.

#include <condition_variable>
#include <cstddef>
#include <cstdint>
#include <deque>
#include <functional>
#include <map>
#include <mutex>
#include <thread>
#include <vector>

namespace imap::server {

/// Fixed-size pool; jobs must not throw (the dispatcher catches everything first).
class WorkerPool {
 public:
  using Job = std::function<void()>;
  /// Who submitted a job (a connection's serial number); jobs are scheduled per owner.
  using Owner = std::uint64_t;

  /// `threads` >= 1 workers; at most `queue_limit` >= 1 jobs waiting (running jobs excluded).
  WorkerPool(int threads, std::size_t queue_limit);
  /// Shutdown(): runs what is queued, then joins.
  ~WorkerPool();
  WorkerPool(const WorkerPool&) = delete;
  WorkerPool& operator=(const WorkerPool&) = delete;

  /// Queues `job` for `owner`; false (job dropped) when the queue is full or the pool is
  /// shut down. The next job a worker takes belongs to the owner after the last one served.
  bool TrySubmit(Job job, Owner owner = 0);
  /// Stops accepting, lets the workers finish every queued job, joins them. Idempotent.
  void Shutdown();

  int threads() const { return thread_count_; }
  std::size_t queue_limit() const { return queue_limit_; }
  /// Jobs waiting (not yet started), all owners.
  std::size_t queued() const;
  /// Jobs running now.
  int active() const;

 private:
  void Run();
  // Takes the next job round robin; the queue must not be empty (mutex_ held).
  Job PopNext();

  const int thread_count_;
  const std::size_t queue_limit_;
  mutable std::mutex mutex_;
  std::condition_variable cv_;
  std::map<Owner, std::deque<Job>> queues_;  ///< non-empty queues only
  std::size_t queued_ = 0;
  Owner last_served_ = 0;
  bool served_any_ = false;
  int active_ = 0;
  bool stopping_ = false;
  std::vector<std::thread> threads_;
};

}  // namespace imap::server
