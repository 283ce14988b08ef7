#pragma once
/// @file
/// Accepts connections, each onto its own strand, and starts a Session for it; refuses
/// connections beyond --max-connections with a one-line error.

#include <boost/asio/io_context.hpp>
#include <boost/asio/ip/tcp.hpp>
#include <memory>
#include <mutex>
#include <vector>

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

  boost::asio::io_context& io_;
  boost::asio::ip::tcp::acceptor acceptor_;
  boost::asio::ip::tcp::endpoint endpoint_;
  SessionServices services_;
  std::mutex mutex_;
  std::vector<std::weak_ptr<Session>> sessions_;
};

}  // namespace imap::server
