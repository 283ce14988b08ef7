#pragma once
/// @file
/// imap::Client — a client for imapd (JSON-RPC 2.0, one message per line over TCP): one typed
/// call per method, synchronous (throwing), non-throwing (`try_*`, returning imap::Expected) and
/// asynchronous (`async_*`, a std::future or a callback), all pipelined over one connection.
///
/// Threading rules:
/// - A Client is one connection, shared by any number of threads: every public member function
///   may be called concurrently from any thread (except construction, destruction and move).
/// - Requests are written whole, one at a time, in the order the calling threads get the write
///   lock; their replies come in completion order and are dispatched by id by a reader thread
///   that the Client owns (one per connection).
/// - Callbacks (completion and progress) run on that reader thread, one at a time: they must
///   return quickly and must not wait for a reply of the same Client: a synchronous call, try_*,
///   receive() or read_line() from a callback throws std::logic_error instead of deadlocking
///   (Pending::get there would deadlock). Starting async_* calls (async_cancel included) from a
///   callback is allowed.
/// - cancel(id) may be called from any thread while another thread waits for request `id`; the
///   waiting call then fails with RpcError code -32005 (cancelled), when the server stopped it.
/// - Reconnect on demand: after the connection broke (server closed it, network error, invalid
///   reply), every request in flight fails with ConnectionError and the next call connects
///   again (new ids continue; nothing is resent). A callback cannot reconnect: a call started
///   from a callback on a broken connection fails with ConnectionError.
/// - Timeouts: connecting waits at most ClientOptions::connect_timeout; each request waits at
///   most its reply timeout (CallOptions::reply_timeout, else ClientOptions::reply_timeout;
///   0 = forever), after which it fails with TimeoutError, the Client sends Cancel for it and the
///   connection stays usable. `timeout_ms` is the server-side deadline (-32004 when it passes).
///
/// Errors (every one derives from imap::ClientError, a std::runtime_error):
/// - RpcError: the server answered with a JSON-RPC error (code, message, data;
///   protocol/error_codes.h).
/// - ConnectionError: cannot resolve or connect, the connection broke, the server sent a line
///   that is not JSON or not a JSON-RPC response. The next call reconnects.
/// - TimeoutError (a ConnectionError): no reply within the reply timeout, or no connection
///   within the connect timeout.
/// - ReplyError: a result whose members do not have the documented types (the message names
///   the member as a JSON path, e.g. "result.stats.elapsed_ms"); the connection stays usable.
/// - std::logic_error: waiting for a reply on the Client's own reader thread (see above).
/// No other exception (in particular no nlohmann::json exception) leaves a Client member
/// function, except std::bad_alloc. ObjectFromLocalFile throws std::runtime_error.

#include <chrono>
#include <cstdint>
#include <exception>
#include <functional>
#include <future>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>
#include <utility>
#include <variant>
#include <vector>

#include "protocol/message.h"
#include "protocol/types/cancel.h"
#include "protocol/types/decompose.h"
#include "protocol/types/grasp_plan.h"
#include "protocol/types/hand_over.h"
#include "protocol/types/inspect.h"
#include "protocol/types/load_scene.h"
#include "protocol/types/pick_place.h"
#include "protocol/types/plan_path.h"
#include "protocol/types/scenes.h"
#include "protocol/types/status.h"
#include "protocol/types/update_scene.h"
#include "protocol/wire_types.h"

namespace imap {

using Json = nlohmann::json;

/// Base of every error a Client reports.
class ClientError : public std::runtime_error {
 public:
  explicit ClientError(const std::string& what) : std::runtime_error(what) {}
};

/// The server answered with a JSON-RPC error (codes: protocol/error_codes.h).
class RpcError : public ClientError {
 public:
  RpcError(int code, const std::string& message, Json data = nullptr)
      : ClientError(message), code_(code), data_(std::move(data)) {}
  /// The JSON-RPC error code, e.g. -32005 (cancelled).
  int code() const { return code_; }
  /// Optional extra information (null when absent).
  const Json& data() const { return data_; }

 private:
  int code_;
  Json data_;
};

/// Connecting failed, the connection broke, or the server sent something that is not a
/// response. Every request in flight fails with it; the next call reconnects.
class ConnectionError : public ClientError {
 public:
  explicit ConnectionError(const std::string& what) : ClientError(what) {}
};

/// No reply within the reply timeout (the Client sent Cancel for the request; the connection
/// stays usable), or no connection within the connect timeout.
class TimeoutError : public ConnectionError {
 public:
  explicit TimeoutError(const std::string& what) : ConnectionError(what) {}
};

/// A reply's result does not have the documented member types; the message names the member
/// (e.g. "result.grasps[0].quality.epsilon ..."). The connection stays usable.
class ReplyError : public ClientError {
 public:
  explicit ReplyError(const std::string& what) : ClientError(what) {}
};

/// A failed call as a value (imap::Expected's error): which of the errors above, and its details.
struct CallError {
  /// Which exception type the error corresponds to.
  enum class Kind {
    kRpc,         ///< RpcError: the server's error reply
    kConnection,  ///< ConnectionError
    kTimeout,     ///< TimeoutError
    kReply,       ///< ReplyError
  };
  Kind kind = Kind::kConnection;
  int code = 0;         ///< the JSON-RPC error code (kRpc), else 0
  std::string message;  ///< the server's message, or what went wrong
  Json data;            ///< the server's error data (kRpc; null when absent)

  /// The corresponding exception (RpcError, ConnectionError, TimeoutError or ReplyError).
  std::exception_ptr ToException() const;
  /// Throws ToException().
  [[noreturn]] void Throw() const;
};

/// A result or the CallError that replaced it, for callers that do not use exceptions.
template <class T>
class Expected {
 public:
  Expected(T value) : v_(std::in_place_index<0>, std::move(value)) {}          // NOLINT: implicit by design
  Expected(CallError error) : v_(std::in_place_index<1>, std::move(error)) {}  // NOLINT: implicit by design

  /// True when the call succeeded.
  bool ok() const { return v_.index() == 0; }
  explicit operator bool() const { return ok(); }
  /// The result; throws the error's exception (CallError::Throw) when the call failed.
  T& value() & {
    if (!ok()) std::get<1>(v_).Throw();
    return std::get<0>(v_);
  }
  const T& value() const& {
    if (!ok()) std::get<1>(v_).Throw();
    return std::get<0>(v_);
  }
  T&& value() && { return std::move(value()); }
  /// The result. Precondition: ok().
  T& operator*() { return std::get<0>(v_); }
  const T& operator*() const { return std::get<0>(v_); }
  T* operator->() { return &std::get<0>(v_); }
  const T* operator->() const { return &std::get<0>(v_); }
  /// The error. Precondition: !ok().
  const CallError& error() const { return std::get<1>(v_); }

 private:
  std::variant<T, CallError> v_;
};

/// One Progress notification of a request (PROTOCOL.md "Progress notifications").
struct Progress {
  int64_t id = 0;            ///< the request it reports on
  std::string state;         ///< the phase, per method (e.g. "cutting")
  double fraction = 0.0;     ///< share of the work done, in [0, 1], never decreasing
  std::string message;       ///< free text for a human; may be empty
  double elapsed_ms = 0.0;   ///< server time since the request arrived [ms]
};

/// Called on the reader thread for each Progress notification of a request.
using ProgressCallback = std::function<void(const Progress&)>;

/// Per-call options.
struct CallOptions {
  /// The request's server-side deadline [ms] ("timeout_ms"); the server default when absent.
  std::optional<double> timeout_ms;
  /// Longest wait for the reply; ClientOptions::reply_timeout when absent; 0 = forever.
  std::optional<std::chrono::milliseconds> reply_timeout;
  /// When set, the request asks "progress": true and each notification is passed here.
  ProgressCallback on_progress;
};

/// Where and how to connect.
struct ClientOptions {
  std::string host = "127.0.0.1";  ///< a name or an address (IPv4 or IPv6)
  uint16_t port = 7070;            ///< imapd's TCP port
  std::string token;  ///< sent as "auth" on every request when non-empty
  /// Longest wait for a connection (TimeoutError after it); each reconnect waits as long.
  std::chrono::milliseconds connect_timeout{5000};
  /// Longest wait for a reply; 0 = wait forever (the server's deadline still applies).
  std::chrono::milliseconds reply_timeout{0};
  std::size_t max_line_bytes = 64u << 20;  ///< longest accepted reply line [bytes]
};

/// One call of a pipelined batch.
struct Call {
  std::string method;            ///< e.g. "Inspect"
  Json params = Json::object();  ///< the method's params
  std::optional<double> timeout_ms;  ///< the request's deadline [ms]; the server default when absent
};

/// The outcome of one call: exactly one of result / error. A connection failure is reported
/// as error code -32603 with the message "connection: ...".
struct Outcome {
  std::optional<Json> result;
  std::optional<protocol::ErrorObject> error;
  bool ok() const { return result.has_value(); }
};

/// An asynchronous call in flight: its request id (for Client::cancel; 0 when the request
/// could not be sent, the future then holds the ConnectionError) and its result.
template <class T>
struct Pending {
  int64_t id = 0;
  /// The result, or the call's exception (RpcError, ConnectionError, TimeoutError, ReplyError).
  std::future<T> future;
  /// Waits for the result and returns it or throws the call's exception.
  T get() { return future.get(); }
};

/// Called once, on the reader thread (or on the calling thread when the request could not be
/// sent), with the outcome of an async_* call.
template <class T>
using Callback = std::function<void(Expected<T>)>;

/// An object spec for a local mesh file, sent inline as {"data": base64, "format": ext}.
/// Throws std::runtime_error when the file cannot be read or has no supported extension.
protocol::ObjectSpec ObjectFromLocalFile(const std::string& path);

/// A connection to imapd shared by threads (the threading rules and errors: top of this file).
class Client {
 public:
  /// Connects; throws ConnectionError (TimeoutError after `options.connect_timeout`).
  explicit Client(ClientOptions options);
  /// Closes the connection; requests still in flight fail with ConnectionError.
  ~Client();
  /// A moved-from Client may only be destroyed or assigned to.
  Client(Client&&) noexcept;
  Client& operator=(Client&&) noexcept;

  /// Sends one request and waits for its reply. Returns the result; throws RpcError,
  /// ConnectionError, TimeoutError.
  Json call(std::string_view method, Json params = Json::object(), std::optional<double> timeout_ms = {});
  Json call(std::string_view method, Json params, const CallOptions& options);
  /// call() without exceptions.
  Expected<Json> try_call(std::string_view method, Json params = Json::object(), const CallOptions& options = {});
  /// call() asynchronously.
  Pending<Json> async_call(std::string_view method, Json params = Json::object(), const CallOptions& options = {});
  /// call() asynchronously; returns the request id (0 when it could not be sent).
  int64_t async_call(std::string_view method, Json params, Callback<Json> done, const CallOptions& options = {});

  /// Low-level pipelining: sends a request without waiting and returns its id; its reply (and
  /// any Progress notification for it) is left for receive() / read_line(). Throws
  /// ConnectionError.
  int64_t send(std::string_view method, Json params = Json::object(), std::optional<double> timeout_ms = {});
  /// The next reply not claimed by another call (replies come in completion order). Server
  /// notifications are skipped. Waits at most ClientOptions::reply_timeout (TimeoutError);
  /// ConnectionError when the connection broke and no reply is left.
  protocol::Response receive();
  /// Runs `calls` pipelined with at most `window` in flight; outcomes in input order.
  std::vector<Outcome> call_many(const std::vector<Call>& calls, std::size_t window = 32);

  /// Typed calls (protocol/types), four forms each:
  ///   T  name(request[, timeout_ms | options])  — waits; throws as documented at the top
  ///   Expected<T> try_name(request, options)    — waits; never throws (but std::logic_error)
  ///   Pending<T> async_name(request, options)   — returns at once; the future holds the result
  ///   int64_t async_name(request, done, options)— returns at once; `done` gets the outcome
#define IMAP_CLIENT_TYPED_CALL(name, Request, Result)                                                   \
  protocol::Result name(const protocol::Request& request, std::optional<double> timeout_ms = {});     \
  protocol::Result name(const protocol::Request& request, const CallOptions& options);                \
  Expected<protocol::Result> try_##name(const protocol::Request& request, const CallOptions& options = {}); \
  Pending<protocol::Result> async_##name(const protocol::Request& request, const CallOptions& options = {}); \
  int64_t async_##name(const protocol::Request& request, Callback<protocol::Result> done,             \
                       const CallOptions& options = {});
  /// Inspect: mesh report.
  IMAP_CLIENT_TYPED_CALL(inspect, InspectRequest, InspectResult)
  /// Decompose: convex decomposition (progress: "analysing", "cutting", ...).
  IMAP_CLIENT_TYPED_CALL(decompose, DecomposeRequest, DecomposeResult)
  /// GraspPlan: grasps on an object, optionally for a scene robot.
  IMAP_CLIENT_TYPED_CALL(grasp_plan, GraspPlanRequest, GraspPlanResult)
  /// PlanPath: a collision-free motion of a scene robot.
  IMAP_CLIENT_TYPED_CALL(plan_path, PlanPathRequest, PlanPathResult)
  /// PickPlace: a pick-and-place task; the result's final_world is the world after it.
  IMAP_CLIENT_TYPED_CALL(pick_place, PickPlaceRequest, PickPlaceResult)
  /// HandOver: an object passed between two robots.
  IMAP_CLIENT_TYPED_CALL(hand_over, HandOverRequest, HandOverResult)
  /// LoadScene: makes a scene (a file of the server's scenes root or inline) the active one.
  IMAP_CLIENT_TYPED_CALL(load_scene, LoadSceneRequest, LoadSceneResult)
  /// UpdateScene: edits the active scene (e.g. applies a task's final_world).
  IMAP_CLIENT_TYPED_CALL(update_scene, UpdateSceneRequest, UpdateSceneResult)
  /// UnloadScene: drops a loaded scene.
  IMAP_CLIENT_TYPED_CALL(unload_scene, UnloadSceneRequest, UnloadSceneResult)
#undef IMAP_CLIENT_TYPED_CALL

  /// Status: server state (answered at once).
  protocol::StatusResult status(std::optional<double> timeout_ms = {});
  protocol::StatusResult status(const CallOptions& options);
  Expected<protocol::StatusResult> try_status(const CallOptions& options = {});
  Pending<protocol::StatusResult> async_status(const CallOptions& options = {});
  int64_t async_status(Callback<protocol::StatusResult> done, const CallOptions& options = {});
  /// Scenes: the loaded scenes (answered at once).
  protocol::ScenesResult scenes(std::optional<double> timeout_ms = {});
  protocol::ScenesResult scenes(const CallOptions& options);
  Expected<protocol::ScenesResult> try_scenes(const CallOptions& options = {});
  Pending<protocol::ScenesResult> async_scenes(const CallOptions& options = {});
  int64_t async_scenes(Callback<protocol::ScenesResult> done, const CallOptions& options = {});
  /// Inspect of `object` at `density` [kg/m^3].
  protocol::InspectResult inspect(const protocol::ObjectSpec& object, double density = 1.0,
                                  std::optional<double> timeout_ms = {});

  /// Cancels request `request.id` of this connection (any thread, while another waits for it);
  /// throws RpcError(-32007 not_found) when it is not in flight. The cancelled request fails
  /// with RpcError(-32005 cancelled).
  protocol::CancelResult cancel(const protocol::CancelRequest& request);
  /// Cancels request `id` (an id send() or async_* returned) of this connection.
  protocol::CancelResult cancel(int64_t id);
  Expected<protocol::CancelResult> try_cancel(int64_t id);
  Pending<protocol::CancelResult> async_cancel(int64_t id);

  /// Low level, for tools and tests: writes `line` (a newline is added) / reads the next line
  /// not claimed by another call, notifications included (same waits and errors as receive()).
  void send_line(std::string_view line);
  std::string read_line();

  /// The options the Client was made with.
  const ClientOptions& options() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace imap
