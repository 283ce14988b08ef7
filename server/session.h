#pragma once
/// @file
/// One client connection (Boost.Beast style): it lives exactly as long as its pending
/// operations (shared_from_this), all its handlers run on one strand. It frames lines
/// (--max-request-bytes), parses each, and keeps several requests in flight, replies written
/// in completion order (each carries its id). Limits it enforces:
///  - in flight: at most --max-inflight requests and notifications (a batch counts each
///    element; a batch larger than the limit is refused); further lines wait, up to
///    --max-inflight of them, then input stays unread in the socket (backpressure). Cheap
///    inline methods (Status, Cancel) among the waiting lines are answered at once;
///  - unsent replies: past --max-write-queue-bytes (or --max-inflight lines) nothing more is
///    read or started until the client reads;
///  - memory: partial lines, lines in flight and unsent replies are charged to the
///    server-wide ByteBudget (--max-buffered-bytes): a line that does not fit is answered
///    `busy`; a partial line that does not fit gets `busy` and the connection is closed;
///  - time: a line must end within --line-timeout-ms of its first byte; a connection with
///    nothing in flight and no complete line for --idle-timeout-ms is closed;
///  - HTTP: a line that looks like HTTP (protocol/framing.h LooksLikeHttp) is answered with
///    one error (an HTTP 400 response when it is the first line) and the connection is
///    closed; nothing after it is executed;
///  - auth (with --token): tokens compared in constant time; a wrong or missing one is
///    counted for the peer address (PeerRegistry); after --max-auth-failures on this
///    connection it is closed; while the address is over --auth-failures-per-minute its
///    requests are refused unchecked;
///  - progress: a request (not a notification) sent with "progress": true gets a
///    ProgressReporter (progress.h); its notifications are written on this strand, only while
///    the request is in flight, and dropped when the unsent replies would exceed a quarter
///    of --max-write-queue-bytes.
/// End of input, a broken connection or a close cancels everything in flight (requests and
/// notifications alike, StopReason::kDisconnected) and drops the lines not yet started.

#include <boost/asio/ip/tcp.hpp>
#include <boost/asio/steady_timer.hpp>
#include <cstdint>
#include <atomic>
#include <deque>
#include <functional>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "core/common/stop_token.h"
#include "protocol/framing.h"
#include "protocol/message.h"
#include "server/peer_registry.h"

namespace imap::server {

/// The peer's IP address as the per-address limits key it (an IPv4-mapped IPv6 address as
/// IPv4), or "unknown" when the socket has no peer.
std::string PeerAddressOf(const boost::asio::ip::tcp::socket& socket);

class Dispatcher;
class ServerState;
class WorkerPool;

/// What every session shares: owned by the Server, outlive all sessions.
struct SessionServices {
  const Dispatcher& dispatcher;
  ServerState& state;
  WorkerPool& pool;
  const std::atomic<bool>& draining;  ///< true once shutdown began: new requests are refused
  /// Per-address connection and auth-failure accounting (set by the Listener); null: none.
  std::shared_ptr<PeerRegistry> peers = nullptr;
  /// The server-wide buffered-bytes budget (set by the Listener); null: unlimited.
  std::shared_ptr<ByteBudget> budget = nullptr;
};

class Session : public std::enable_shared_from_this<Session> {
 public:
  /// `socket` must have a strand as its executor (the listener accepts onto one). `slot`
  /// is the connection's place in the PeerRegistry (held until destruction; may be null).
  Session(boost::asio::ip::tcp::socket socket, SessionServices services, PeerRegistry::Slot slot = nullptr);
  ~Session();
  Session(const Session&) = delete;
  Session& operator=(const Session&) = delete;

  /// Starts reading. Call once, right after construction through make_shared.
  void Start();
  /// Thread-safe: cancels every in-flight request and notification of this connection.
  void CancelAll(StopReason reason);
  /// Thread-safe: closes the connection now (pending replies are dropped).
  void Close();

  const std::string& peer() const { return peer_; }

 private:
  using Json = nlohmann::json;
  using Completion = std::function<void(Json response)>;  // null response: notification
  /// Bytes charged to the ByteBudget, given back on destruction.
  struct Charge {
    std::shared_ptr<ByteBudget> budget;
    std::size_t bytes = 0;
    ~Charge() {
      if (budget) budget->Give(bytes);
    }
  };
  /// A complete line waiting for a place in flight.
  struct PendingLine {
    protocol::ParsedLine parsed;
    std::shared_ptr<Charge> charge;
    int worker_items = 0;  ///< elements that would run on the pool (requests and notifications)
  };

  void DoRead();
  void OnRead(const boost::system::error_code& ec, std::size_t bytes);
  void AcceptLine(std::string line);
  void ProcessPending();
  bool Writable() const;
  void HandleParsed(PendingLine line);
  void StartRequest(protocol::Request request, std::shared_ptr<Charge> charge, Completion done);
  void Finish(const std::string& method, const Json& id, std::uint64_t serial, bool notification,
              std::chrono::steady_clock::time_point t0, protocol::Response response, const Completion& done);
  bool CheckAuth(const protocol::Request& request, std::string* why);
  void RefuseHttp();
  void WriteLine(const Json& message);
  /// Queues a Progress notification of request `serial` unless its response is already
  /// queued or the unsent replies exceed a share of --max-write-queue-bytes (then dropped).
  void WriteProgress(std::uint64_t serial, const Json& notification);
  void WriteRaw(std::string bytes);
  void DoWrite();
  void ArmIdleTimer();
  void UpdateLineDeadline(bool line_ended);
  void WatchForDisconnect();
  void BeginClose(const std::string& why);
  void MaybeClose();
  void CloseNow();
  void DropInput(StopReason reason);
  void CancelInflight(StopReason reason);
  bool CancelById(const Json& id);
  // One log line per answered request; `error` null for a result.
  void LogRequest(const std::string& method, const Json& id, double ms, const protocol::ErrorObject* error) const;
  // The same for an error reply the framing layer built (JSON; no re-parse of anything else).
  void LogRequest(const std::string& method, const Json& id, double ms, const Json& response) const;

  boost::asio::ip::tcp::socket socket_;
  SessionServices services_;
  PeerRegistry::Slot slot_;
  std::uint64_t serial_;  ///< this connection's owner key in the WorkerPool
  std::string peer_;      ///< "HOST:PORT"
  std::string address_;   ///< HOST, the key of the per-address limits
  std::vector<char> read_buffer_;
  protocol::LineFramer framer_;
  std::vector<protocol::LineFramer::Event> events_;
  std::deque<PendingLine> pending_;
  std::deque<std::string> write_queue_;
  std::size_t write_queue_bytes_ = 0;
  std::size_t partial_charged_ = 0;  ///< bytes of the incomplete line charged to the budget
  /// Every request and notification in flight, by serial number, with its stop source.
  std::map<std::uint64_t, StopSource> running_;
  std::map<std::string, std::uint64_t> by_id_;  ///< id.dump() -> serial, requests with an id
  std::uint64_t next_serial_ = 0;
  boost::asio::steady_timer idle_timer_;
  boost::asio::steady_timer line_timer_;
  boost::asio::steady_timer close_timer_;
  std::chrono::steady_clock::time_point last_input_;
  std::optional<std::chrono::steady_clock::time_point> line_started_;
  long lines_seen_ = 0;
  int auth_failures_ = 0;
  int requests_ = 0;  ///< requests and notifications in flight (batch elements each count)
  bool reading_ = false;
  bool watching_ = false;  ///< waiting for readability while reading is paused
  bool writing_ = false;
  bool processing_ = false;
  bool process_again_ = false;
  bool input_done_ = false;  ///< EOF, read error or closing: no more requests will be taken
  bool closing_ = false;     ///< closing once the queued replies are written
  bool closed_ = false;
};

}  // namespace imap::server
