#pragma once
/// @file
/// The progress reporter of one request sent with `"progress": true` (PROTOCOL.md,
/// "Progress"): it turns the core's reports (core/common/progress.h) into JSON-RPC
/// notifications
///   {"jsonrpc":"2.0","method":"Progress","params":{"id":<request id>,"state":"...",
///    "fraction":x,"message":"...","elapsed_ms":t}}
/// handed to a send function (the session's write path). Rules it enforces:
///  - throttle: at most one notification per interval (100 ms) per request; a report made
///    earlier is dropped (never queued, so never a burst). The first report is sent at once;
///  - fraction: clamped to [0, 1] and never below the one sent before (non-decreasing);
///  - after Disable() returns nothing more is sent (the session disables it before the
///    request's response is queued).
/// Cost: a report inside the throttle window is an atomic load and a clock read (no lock,
/// no allocation); only a report that is sent builds JSON, under a mutex.

#include <atomic>
#include <chrono>
#include <functional>
#include <mutex>
#include <nlohmann/json.hpp>
#include <string_view>

#include "core/common/progress.h"

namespace imap::server {

/// Name of the notification method.
inline constexpr std::string_view kProgressMethod = "Progress";
/// Smallest time between two notifications of one request.
inline constexpr std::chrono::milliseconds kProgressInterval{100};

class ProgressReporter final : public ProgressSink {
 public:
  using Clock = std::chrono::steady_clock;
  /// Delivers one notification (a complete JSON-RPC message). Called under the reporter's
  /// lock, at most once per interval; must not call back into the reporter.
  using Send = std::function<void(nlohmann::json notification)>;
  /// The clock (injectable for tests).
  using Now = std::function<Clock::time_point()>;

  /// Reports for the request `id`, which arrived at `start` (elapsed_ms counts from it).
  ProgressReporter(nlohmann::json id, Send send, Clock::time_point start, Clock::duration interval = kProgressInterval,
                   Now now = &Clock::now);

  /// True when a report now would pass the throttle (and the reporter is enabled).
  bool due() const noexcept override;
  /// Sends a notification unless disabled or inside the throttle window (then dropped).
  void Report(std::string_view state, double fraction, std::string_view message) noexcept override;
  /// Stops all sending; when it returns, no send is running and none will start.
  void Disable() noexcept;

  /// Notifications handed to the send function so far.
  int sent() const noexcept { return sent_.load(std::memory_order_relaxed); }
  /// The Progress to put in core options (reports to this reporter).
  Progress progress() { return Progress(this); }

 private:
  nlohmann::json id_;
  Send send_;
  Clock::time_point start_;
  Clock::duration interval_;
  Now now_;
  std::atomic<bool> enabled_{true};
  /// Earliest time of the next send, as Clock ticks since its epoch.
  std::atomic<Clock::rep> next_due_;
  std::atomic<int> sent_{0};
  std::mutex mutex_;            ///< held while a notification is built and sent
  double last_fraction_ = 0.0;  ///< the last fraction sent (under mutex_)
  Clock::time_point last_sent_;  ///< when the last notification was sent (under mutex_)
};

}  // namespace imap::server
