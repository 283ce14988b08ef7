#pragma once
/// @file
/// Cooperative cancellation for long computations: a request's deadline and cancel flag
/// (house style, "Ownership and threads"). The server owns a StopSource per request; core
/// algorithms receive a `const StopToken&` and poll `stop_requested()` at coarse points
/// (once per candidate, per planner iteration) and return a status when it fires — they
/// never throw for it. Like OMPL's PlannerTerminationCondition, but a value type.

#include <atomic>
#include <chrono>
#include <memory>
#include <string_view>

namespace imap {

/// Why a computation was asked to stop.
enum class StopReason : int {
  kNone = 0,          ///< not stopped
  kDeadline = 1,      ///< the deadline passed
  kCancelled = 2,     ///< explicitly cancelled (e.g. a `Cancel` request)
  kDisconnected = 3,  ///< the client that asked went away
  kShutdown = 4,      ///< the process is shutting down
};

/// Human-readable name of a reason ("deadline", "cancelled", ...).
std::string_view ToString(StopReason reason);

namespace internal {
/// Shared state between a StopSource and its tokens.
struct StopState {
  using Clock = std::chrono::steady_clock;
  std::atomic<int> reason{static_cast<int>(StopReason::kNone)};
  Clock::time_point deadline = Clock::time_point::max();
};
}  // namespace internal

/// Read side: cheap to copy, thread-safe to poll. A default-constructed token never stops.
class StopToken {
 public:
  using Clock = internal::StopState::Clock;

  StopToken() = default;

  /// True once the source requested a stop or the deadline passed. Cost: one atomic load
  /// and, while not stopped and a deadline is set, one steady_clock read.
  bool stop_requested() const {
    if (!state_) return false;
    if (state_->reason.load(std::memory_order_acquire) != static_cast<int>(StopReason::kNone))
      return true;
    return state_->deadline != Clock::time_point::max() && Clock::now() >= state_->deadline;
  }

  /// The reason of the stop; kDeadline if only the deadline passed; kNone if not stopped.
  StopReason reason() const {
    if (!state_) return StopReason::kNone;
    const int r = state_->reason.load(std::memory_order_acquire);
    if (r != static_cast<int>(StopReason::kNone)) return static_cast<StopReason>(r);
    if (state_->deadline != Clock::time_point::max() && Clock::now() >= state_->deadline)
      return StopReason::kDeadline;
    return StopReason::kNone;
  }

  /// The deadline (time_point::max() when none).
  Clock::time_point deadline() const {
    return state_ ? state_->deadline : Clock::time_point::max();
  }

 private:
  friend class StopSource;
  explicit StopToken(std::shared_ptr<const internal::StopState> state) : state_(std::move(state)) {}
  std::shared_ptr<const internal::StopState> state_;
};

/// Write side, owned by whoever may stop the computation (the server's request record).
class StopSource {
 public:
  using Clock = internal::StopState::Clock;

  /// A source with no deadline.
  StopSource() : state_(std::make_shared<internal::StopState>()) {}
  /// A source whose tokens stop at `deadline`.
  explicit StopSource(Clock::time_point deadline) : StopSource() { state_->deadline = deadline; }

  /// Requests a stop for `reason` (not kNone). The first reason wins; returns true if this
  /// call was the one that stopped it.
  bool RequestStop(StopReason reason) {
    int expected = static_cast<int>(StopReason::kNone);
    return state_->reason.compare_exchange_strong(expected, static_cast<int>(reason),
                                                  std::memory_order_acq_rel);
  }

  /// A token observing this source.
  StopToken token() const { return StopToken(state_); }

 private:
  std::shared_ptr<internal::StopState> state_;
};

}  // namespace imap
