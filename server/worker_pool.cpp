#include "server/worker_pool.h"

#include <stdexcept>
#include <string>

namespace imap::server {

WorkerPool::WorkerPool(int threads, std::size_t queue_limit)
    : thread_count_(threads), queue_limit_(queue_limit) {
  if (threads < 1) throw std::invalid_argument("worker threads must be >= 1, got " + std::to_string(threads));
  if (queue_limit < 1) throw std::invalid_argument("queue_limit must be >= 1, got 0");
  threads_.reserve(threads);
  for (int i = 0; i < threads; ++i) threads_.emplace_back([this] { Run(); });
}

WorkerPool::~WorkerPool() { Shutdown(); }

bool WorkerPool::TrySubmit(Job job, Owner owner) {
  {
    std::lock_guard lock(mutex_);
    if (stopping_ || queued_ >= queue_limit_) return false;
    queues_[owner].push_back(std::move(job));
    ++queued_;
  }
  cv_.notify_one();
  return true;
}

void WorkerPool::Shutdown() {
  {
    std::lock_guard lock(mutex_);
    if (stopping_ && threads_.empty()) return;
    stopping_ = true;
  }
  cv_.notify_all();
  for (std::thread& t : threads_)
    if (t.joinable()) t.join();
  threads_.clear();
}

std::size_t WorkerPool::queued() const {
  std::lock_guard lock(mutex_);
  return queued_;
}

int WorkerPool::active() const {
  std::lock_guard lock(mutex_);
  return active_;
}

WorkerPool::Job WorkerPool::PopNext() {
  auto it = served_any_ ? queues_.upper_bound(last_served_) : queues_.begin();
  if (it == queues_.end()) it = queues_.begin();
  last_served_ = it->first;
  served_any_ = true;
  Job job = std::move(it->second.front());
  it->second.pop_front();
  if (it->second.empty()) queues_.erase(it);
  --queued_;
  return job;
}

void WorkerPool::Run() {
  for (;;) {
    Job job;
    {
      std::unique_lock lock(mutex_);
      cv_.wait(lock, [this] { return stopping_ || queued_ > 0; });
      if (queued_ == 0) return;  // stopping and drained
      job = PopNext();
      ++active_;
    }
    job();
    job = nullptr;  // release what the job holds before it counts as done
    std::lock_guard lock(mutex_);
    --active_;
  }
}

}  // namespace imap::server
