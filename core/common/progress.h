#pragma once
/// @file
/// Progress reports of long computations (a task's controller states, grasp candidates
/// evaluated, decomposition cuts, motion planning phases). Core algorithms take a `Progress`
/// in their options and report what they are doing; the server forwards the reports to the
/// client that asked for them (server/progress.h), throttled. Nothing in core depends on
/// whether anybody listens: a default `Progress` drops everything at the cost of one null test.
///
/// Cost contract for callers in hot loops: `due()` is an atomic load and a clock read, so a
/// loop may test it per candidate and build a message only when it is true; `Report` with
/// fixed strings never allocates in the caller.

#include <algorithm>
#include <cmath>
#include <string_view>

namespace imap {

/// Receiver of progress reports (implemented by the server's reporter). Thread-safe: a
/// computation may report from any of its threads.
class ProgressSink {
 public:
  virtual ~ProgressSink() = default;
  /// True when a report made now would be sent rather than dropped by the throttle.
  virtual bool due() const noexcept = 0;
  /// A report: `state` names the phase, `fraction` the share of the whole work done, in
  /// [0, 1], `message` says more (may be empty). The sink may drop it (throttle, queue full).
  virtual void Report(std::string_view state, double fraction, std::string_view message) noexcept = 0;
};

/// What core options carry: a non-owning sink (null: nobody listens) and the range
/// [lo, hi] of the listener's fraction that this computation covers. A nested computation
/// gets `Sub(lo, hi, state)`: its fraction 0..1 maps into [lo, hi] of the caller's, and a
/// fixed `state` (e.g. the controller state running it) replaces its own state name, which
/// then becomes the message when it has none. Cheap to copy; the sink must outlive every copy.
class Progress {
 public:
  /// Reports nothing.
  Progress() = default;
  /// Reports to `sink` (null: nothing), fractions as given.
  explicit Progress(ProgressSink* sink) : sink_(sink) {}

  /// True when somebody listens: the computation may then spend a little on reporting.
  bool enabled() const { return sink_ != nullptr; }
  /// True when a report made now would be sent (see ProgressSink::due); false when disabled.
  bool due() const { return sink_ != nullptr && sink_->due(); }

  /// Reports `state` with `fraction` of this computation done (clamped to [0, 1]; NaN counts
  /// as 0) and an optional message.
  void Report(std::string_view state, double fraction, std::string_view message = {}) const {
    if (sink_ == nullptr) return;
    const double f = std::isnan(fraction) ? 0.0 : std::clamp(fraction, 0.0, 1.0);
    if (state_.empty()) {
      sink_->Report(state, lo_ + (hi_ - lo_) * f, message);
    } else {
      sink_->Report(state_, lo_ + (hi_ - lo_) * f, message.empty() ? state : message);
    }
  }

  /// The progress of a part of this computation covering its fractions [lo, hi] (each
  /// clamped to [0, 1], hi at least lo). A non-empty `state` replaces the part's state names;
  /// it must outlive the returned Progress (a string literal, or a name owned by the caller).
  Progress Sub(double lo, double hi, std::string_view state = {}) const {
    Progress p = *this;
    const double a = std::clamp(std::isnan(lo) ? 0.0 : lo, 0.0, 1.0);
    const double b = std::max(a, std::clamp(std::isnan(hi) ? 0.0 : hi, 0.0, 1.0));
    p.lo_ = lo_ + (hi_ - lo_) * a;
    p.hi_ = lo_ + (hi_ - lo_) * b;
    if (!state.empty() && state_.empty()) p.state_ = state;
    return p;
  }

 private:
  ProgressSink* sink_ = nullptr;
  double lo_ = 0.0;
  double hi_ = 1.0;
  std::string_view state_;
};

}  // namespace imap
