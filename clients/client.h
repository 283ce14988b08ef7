#pragma once
/// @file
/// imap::Client — a small synchronous client for imapd (JSON-RPC 2.0, one message per
/// line over TCP). One Client is one connection and is not thread-safe: use one per
/// thread. Many requests can be pipelined on one connection (send/receive, call_many).

#include <chrono>
#include <cstdint>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>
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

/// The server answered with a JSON-RPC error (codes: protocol/error_codes.h).
class RpcError : public std::runtime_error {
 public:
  RpcError(int code, const std::string& message, Json data = nullptr)
      : std::runtime_error(message), code_(code), data_(std::move(data)) {}
  int code() const { return code_; }
  /// Optional extra information (null when absent).
  const Json& data() const { return data_; }

 private:
  int code_;
  Json data_;
};

/// Connecting failed, the connection broke, or the server sent something that is not a
/// response; the Client is unusable afterwards.
class ConnectionError : public std::runtime_error {
 public:
  explicit ConnectionError(const std::string& what) : std::runtime_error(what) {}
};

/// Where and how to connect.
struct ClientOptions {
  std::string host = "127.0.0.1";
  uint16_t port = 7070;
  std::string token;  ///< sent as "auth" on every request when non-empty
  std::chrono::milliseconds connect_timeout{5000};
  /// Longest wait for a reply; 0 = wait forever (the server's deadline still applies).
  std::chrono::milliseconds reply_timeout{0};
  std::size_t max_line_bytes = 64u << 20;  ///< longest accepted reply line
};

/// One call of a pipelined batch.
struct Call {
  std::string method;
  Json params = Json::object();
  std::optional<double> timeout_ms;  ///< the request's deadline [ms]; the server default when absent
};

/// The outcome of one call: exactly one of result / error.
struct Outcome {
  std::optional<Json> result;
  std::optional<protocol::ErrorObject> error;
  bool ok() const { return result.has_value(); }
};

/// An object spec for a local mesh file, sent inline as {"data": base64, "format": ext}.
/// Throws std::runtime_error when the file cannot be read or has no supported extension.
protocol::ObjectSpec ObjectFromLocalFile(const std::string& path);

class Client {
 public:
  /// Connects; throws ConnectionError after `options.connect_timeout`.
  explicit Client(ClientOptions options);
  ~Client();
  Client(Client&&) noexcept;
  Client& operator=(Client&&) noexcept;

  /// Sends one request and waits for its reply. Returns the result; throws RpcError.
  Json call(std::string_view method, Json params = Json::object(), std::optional<double> timeout_ms = {});

  /// Pipelining: sends a request without waiting; returns its id.
  int64_t send(std::string_view method, Json params = Json::object(), std::optional<double> timeout_ms = {});
  /// The next reply, whatever its id (replies come in completion order).
  /// The next reply. Server notifications (Progress, sent for a request whose params or
  /// envelope ask "progress": true) are skipped here and in every call.
  protocol::Response receive();
  /// Runs `calls` pipelined with at most `window` in flight; outcomes in input order.
  std::vector<Outcome> call_many(const std::vector<Call>& calls, std::size_t window = 32);

  /// Typed calls (protocol/types): each sends the request's Encode and returns the decoded
  /// result. Throw RpcError for an error reply, and protocol::ParamError (naming the member, e.g.
  /// "result.stats.elapsed_ms") for a reply whose members do not have the documented types.
  protocol::StatusResult status(std::optional<double> timeout_ms = {});
  protocol::ScenesResult scenes(std::optional<double> timeout_ms = {});
  protocol::InspectResult inspect(const protocol::InspectRequest& request, std::optional<double> timeout_ms = {});
  /// Inspect of `object` at `density` [kg/m^3].
  protocol::InspectResult inspect(const protocol::ObjectSpec& object, double density = 1.0,
                                  std::optional<double> timeout_ms = {});
  protocol::DecomposeResult decompose(const protocol::DecomposeRequest& request, std::optional<double> timeout_ms = {});
  protocol::GraspPlanResult grasp_plan(const protocol::GraspPlanRequest& request, std::optional<double> timeout_ms = {});
  protocol::PlanPathResult plan_path(const protocol::PlanPathRequest& request, std::optional<double> timeout_ms = {});
  protocol::PickPlaceResult pick_place(const protocol::PickPlaceRequest& request, std::optional<double> timeout_ms = {});
  protocol::HandOverResult hand_over(const protocol::HandOverRequest& request, std::optional<double> timeout_ms = {});
  protocol::LoadSceneResult load_scene(const protocol::LoadSceneRequest& request, std::optional<double> timeout_ms = {});
  protocol::UpdateSceneResult update_scene(const protocol::UpdateSceneRequest& request,
                                           std::optional<double> timeout_ms = {});
  protocol::UnloadSceneResult unload_scene(const protocol::UnloadSceneRequest& request,
                                           std::optional<double> timeout_ms = {});
  /// Cancels a request of this connection; throws RpcError(kNotFound) when it is not in flight.
  protocol::CancelResult cancel(const protocol::CancelRequest& request);
  /// Cancels request `id` (an id send() returned) of this connection.
  protocol::CancelResult cancel(int64_t id);

  /// Low level, for tools and tests: writes `line` (a newline is added) / reads one line.
  void send_line(std::string_view line);
  std::string read_line();

  const ClientOptions& options() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace imap
