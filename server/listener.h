#pragma once
/// @file
/// Accepts connections, each onto its own strand, and starts a Session for it. A connection
/// the PeerRegistry refuses (--max-connections, --max-connections-per-ip, the reserve for
/// new addresses) gets a one-line `busy` error and is closed. When accepting fails (e.g. no
/// file descriptor is left) the listener backs off (50 ms doubling up to 1 s) instead of
/// retrying at once, and logs the failure once per 10 s with the count of failures since.

#include <boost/asio/io_context.hpp>
#include <boost/asio/ip/tcp.hpp>
#include <boost/asio/steady_timer.hpp>
#include <chrono>
#include <memory>
#include <mutex>
#include <vector>

#include "server/peer_registry.h"
#include "server/session.h"

namespace imap::server {

class Listener : public std::enable_shared_from_this<Listener> {
 public:
  /// Binds and listens on `endpoint` (throws boost::system::system_error on failure).
  Listener(boost::asio::io_context& io, const boost::asio::ip::tcp::endpoint& endpoint, SessionServices services);

  /// Starts accepting.
  void Start();
  /// Stops accepting (thread-safe).
  void Stop();
  /// The bound endpoint (the real port when 0 was asked).
  boost::asio::ip::tcp::endpoint local_endpoint() const { return endpoint_; }
  /// Live sessions (for drain: cancel, close).
  std::vector<std::shared_ptr<Session>> sessions();

 private:
  void DoAccept();
  void OnAcceptError(const boost::system::error_code& ec);
  void Refuse(boost::asio::ip::tcp::socket& socket, const std::string& why);

  boost::asio::io_context& io_;
  boost::asio::ip::tcp::acceptor acceptor_;
  boost::asio::ip::tcp::endpoint endpoint_;
  SessionServices services_;
  std::shared_ptr<PeerRegistry> peers_;
  boost::asio::steady_timer backoff_timer_;
  std::chrono::milliseconds backoff_{0};
  std::chrono::steady_clock::time_point last_error_log_{};
  long errors_since_log_ = 0;
  std::chrono::steady_clock::time_point last_refusal_log_{};
  long refusals_since_log_ = 0;
  std::mutex mutex_;
  std::vector<std::weak_ptr<Session>> sessions_;
};

}  // namespace imap::server
