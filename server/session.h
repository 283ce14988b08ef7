#pragma once
/// @file
/// One client connection (Boost.Beast style): it lives exactly as long as its pending
/// operations (shared_from_this), all its handlers run on one strand, it reads lines with a
/// size limit and an idle timeout, keeps several requests in flight (bounded: reading
/// pauses at the limit — the per-connection backpressure) and writes replies in completion
/// order (each carries its id). End of input or a broken connection cancels what is in
/// flight (StopReason::kDisconnected).

#include <boost/asio/ip/tcp.hpp>
#include <boost/asio/steady_timer.hpp>
#include <deque>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "core/common/stop_token.h"
#include "protocol/framing.h"
#include "protocol/message.h"

namespace imap::server {

class Dispatcher;
class ServerState;
class WorkerPool;

/// What every session shares: owned by the Server, outlive all sessions.
struct SessionServices {
  const Dispatcher& dispatcher;
  ServerState& state;
  WorkerPool& pool;
  const std::atomic<bool>& draining;  ///< true once shutdown began: new requests are refused
};

class Session : public std::enable_shared_from_this<Session> {
 public:
  /// `socket` must have a strand as its executor (the listener accepts onto one).
  Session(boost::asio::ip::tcp::socket socket, SessionServices services);
  ~Session();
  Session(const Session&) = delete;
  Session& operator=(const Session&) = delete;

  /// Starts reading. Call once, right after construction through make_shared.
  void Start();
  /// Thread-safe: cancels every in-flight request of this connection with `reason`.
  void CancelAll(StopReason reason);
  /// Thread-safe: closes the connection now (pending replies are dropped).
  void Close();

  const std::string& peer() const { return peer_; }

 private:
  using Json = nlohmann::json;
  using Completion = std::function<void(Json response)>;  // null response: notification

  void DoRead();
  void OnRead(const boost::system::error_code& ec, std::size_t bytes);
  void HandleLine(const std::string& line);
  void StartRequest(protocol::Request request, Completion done);
  void Finish(const std::string& method, const Json& id, bool notification, const std::string& key,
              std::chrono::steady_clock::time_point t0, Json response, const Completion& done);
  void WriteLine(const Json& message);
  void DoWrite();
  void ArmIdleTimer();
  void MaybeClose();
  void CloseNow();
  void CancelInflight(StopReason reason);
  bool CancelById(const Json& id);
  void LogRequest(const std::string& method, const Json& id, double ms, const Json& response) const;

  boost::asio::ip::tcp::socket socket_;
  SessionServices services_;
  std::string peer_;
  std::vector<char> read_buffer_;
  protocol::LineFramer framer_;
  std::vector<protocol::LineFramer::Event> events_;
  std::deque<std::string> write_queue_;
  std::map<std::string, StopSource> inflight_;  ///< by id.dump(), requests with an id
  boost::asio::steady_timer idle_timer_;
  std::chrono::steady_clock::time_point last_input_;
  int requests_ = 0;  ///< requests in flight on this connection (batch elements each count)
  bool reading_ = false;
  bool writing_ = false;
  bool input_done_ = false;  ///< EOF or read error: no more requests will come
  bool closed_ = false;
};

}  // namespace imap::server
