#include "server/progress.h"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>
#include <limits>

#include "protocol/message.h"

namespace imap::server {

ProgressReporter::ProgressReporter(nlohmann::json id, Send send, Clock::time_point start, Clock::duration interval,
                                   Now now)
    : id_(std::move(id)),
      send_(std::move(send)),
      start_(start),
      interval_(interval),
      now_(std::move(now)),
      next_due_(std::numeric_limits<Clock::rep>::min()) {}

bool ProgressReporter::due() const noexcept {
  if (!enabled_.load(std::memory_order_relaxed)) return false;
  return now_().time_since_epoch().count() >= next_due_.load(std::memory_order_relaxed);
}

void ProgressReporter::Report(std::string_view state, double fraction, std::string_view message) noexcept {
  if (!enabled_.load(std::memory_order_relaxed)) return;
  const Clock::time_point now = now_();
  Clock::rep due_at = next_due_.load(std::memory_order_relaxed);
  if (now.time_since_epoch().count() < due_at) return;  // throttled: dropped
  // Claim this window; a concurrent report that lost the race is dropped.
  if (!next_due_.compare_exchange_strong(due_at, (now + interval_).time_since_epoch().count(),
                                         std::memory_order_acq_rel))
    return;
  std::lock_guard<std::mutex> lock(mutex_);
  // Windows claimed by two threads may take the lock in either order: the later one wins.
  if (!enabled_.load(std::memory_order_acquire) || (sent_.load(std::memory_order_relaxed) > 0 && now < last_sent_ + interval_))
    return;
  last_sent_ = now;
  const double f = std::isnan(fraction) ? 0.0 : std::clamp(fraction, 0.0, 1.0);
  last_fraction_ = std::max(last_fraction_, f);
  try {
    nlohmann::json params{{"id", id_},
                          {"state", state},
                          {"fraction", last_fraction_},
                          {"message", message},
                          {"elapsed_ms", std::chrono::duration<double, std::milli>(now - start_).count()}};
    send_(protocol::MakeNotification(kProgressMethod, std::move(params)));
    sent_.fetch_add(1, std::memory_order_relaxed);
  } catch (const std::exception& e) {
    // A report must never fail the computation that makes it.
    spdlog::warn("progress notification for id={} not sent: {}", id_.dump(), e.what());
  }
}

void ProgressReporter::Disable() noexcept {
  enabled_.store(false, std::memory_order_release);
  std::lock_guard<std::mutex> lock(mutex_);  // waits for a send in progress
}

}  // namespace imap::server
