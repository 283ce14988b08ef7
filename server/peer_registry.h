#pragma once
/// @file
/// What the server tracks per peer address (IP, without port): open connections, for the
/// per-address cap and the reserve of connections kept for new addresses; and failed
/// authentications, for the per-address rate limit. Thread-safe; shared by the listener and
/// every session.

#include <atomic>
#include <chrono>
#include <cstddef>
#include <deque>
#include <map>
#include <memory>
#include <mutex>
#include <string>

#include "core/common/check.h"
#include "server/config.h"

namespace imap::server {

class PeerRegistry : public std::enable_shared_from_this<PeerRegistry> {
 public:
  using Clock = std::chrono::steady_clock;
  /// Held by a connection for its lifetime; destroying it frees the connection's place.
  using Slot = std::shared_ptr<const void>;

  /// Limits from `config`: max_connections, max_connections_per_ip,
  /// ReservedConnections(config), auth_failures_per_minute (each >= 1 but the reserve,
  /// InvalidArgument otherwise). Create through make_shared.
  explicit PeerRegistry(const ServerConfig& config);

  /// Admits one more connection from `address`, or returns null and sets `why` (for the
  /// log) when it is refused: all max_connections places are taken; `address` already holds
  /// max_connections_per_ip; or only reserved places are left and `address` already holds
  /// a connection.
  Slot TryAdmit(const std::string& address, std::string* why);

  /// Open connections from `address`.
  int connections(const std::string& address) const;
  /// Open connections, all addresses.
  int connections() const;

  /// Records one wrong or missing token from `address` at `now`.
  void RecordAuthFailure(const std::string& address, Clock::time_point now = Clock::now());
  /// When `address` has used up its auth failures for the last minute: the seconds until
  /// the oldest of them leaves the window (> 0). Otherwise 0.
  double AuthBlockedFor(const std::string& address, Clock::time_point now = Clock::now());

 private:
  void Release(const std::string& address);

  const int max_connections_;
  const int max_per_address_;
  const int reserved_;
  const std::size_t auth_failures_per_minute_;
  mutable std::mutex mutex_;
  int total_ = 0;
  std::map<std::string, int> per_address_;
  std::map<std::string, std::deque<Clock::time_point>> auth_failures_;  ///< within the last minute
};

}  // namespace imap::server

namespace imap::server {

/// Bytes the server holds for its clients across all connections (--max-buffered-bytes):
/// incomplete lines, lines of requests not yet answered, replies not yet written.
/// Thread-safe.
class ByteBudget {
 public:
  /// `limit` [bytes] >= 1 (InvalidArgument otherwise).
  explicit ByteBudget(std::size_t limit) : limit_(limit) {
    IMAP_CHECK_ARG(limit >= 1, "ByteBudget limit must be >= 1 byte, got 0");
  }

  /// Takes `n` bytes when they fit under the limit; false (nothing taken) otherwise.
  bool TryTake(std::size_t n) {
    std::size_t used = used_.load(std::memory_order_relaxed);
    do {
      if (n > limit_ || used > limit_ - n) return false;
    } while (!used_.compare_exchange_weak(used, used + n, std::memory_order_relaxed));
    return true;
  }
  /// Takes `n` bytes even past the limit (replies already computed must still be sent).
  void Take(std::size_t n) { used_.fetch_add(n, std::memory_order_relaxed); }
  /// Returns `n` bytes taken before.
  void Give(std::size_t n) { used_.fetch_sub(n, std::memory_order_relaxed); }

  std::size_t used() const { return used_.load(std::memory_order_relaxed); }
  std::size_t limit() const { return limit_; }

 private:
  const std::size_t limit_;
  std::atomic<std::size_t> used_{0};
};

}  // namespace imap::server
