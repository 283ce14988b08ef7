#pragma once
/// @file
/// What a handler gets: the params, the request's stop token, and the server services.
/// Handlers are functions `Json Handle<Method>(RequestContext&)` (server/handlers/).

#include <functional>
#include <memory>
#include <nlohmann/json.hpp>
#include <string_view>

#include "core/common/progress.h"
#include "core/common/stop_token.h"

namespace imap::server {

class ServerState;
struct LoadedScene;

/// One request as a handler sees it. Valid only during the call.
struct RequestContext {
  const nlohmann::json& id;      ///< the request id (null for a notification)
  std::string_view method;
  const nlohmann::json& params;  ///< an object or an array, as sent
  std::string_view peer;         ///< "HOST:PORT" of the client
  StopToken stop;                ///< deadline + cancel flag; poll it, or ThrowIfStopped()
  ServerState& server;           ///< shared services (config, scene, pool statistics)
  /// Cancels the in-flight request `id` of the same connection; false when there is none.
  std::function<bool(const nlohmann::json& id)> cancel_request;
  /// The active scene when the request started (set by the dispatcher; null when none is
  /// loaded): handlers plan in it, and the reply's scene_version is its version. LoadScene,
  /// UpdateScene and UnloadScene set it to the scene they leave active.
  std::shared_ptr<const LoadedScene> scene = nullptr;
  /// Where the request's progress goes (server/progress.h): a no-op unless it was sent with
  /// "progress": true. Handlers put it in the core options of long computations.
  Progress progress = {};
};

}  // namespace imap::server
