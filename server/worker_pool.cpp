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

bool WorkerPool::TrySubmit(Job job) {
  {
    std::lock_guard lock(mutex_);
    if (stopping_ || queue_.size() >= queue_limit_) return false;
    queue_.push_back(std::move(job));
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
  return queue_.size();
}

int WorkerPool::active() const {
  std::lock_guard lock(mutex_);
  return active_;
}

void WorkerPool::Run() {
  for (;;) {
    Job job;
    {
      std::unique_lock lock(mutex_);
      cv_.wait(lock, [this] { return stopping_ || !queue_.empty(); });
      if (queue_.empty()) return;  // stopping and drained
      job = std::move(queue_.front());
      queue_.pop_front();
      ++active_;
    }
    job();
    std::lock_guard lock(mutex_);
    --active_;
  }
}

}  // namespace imap::server
