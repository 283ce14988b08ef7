// Fuzz target: every method's params, through the server's own dispatcher and handlers, on
// the bundled default scene. The first byte picks the method (index into the registered
// methods, sorted by name); the rest is the params value, read as on the wire
// (protocol::ParseLine). Each call runs under a 50 ms deadline, so the target exercises param
// checking and the start of planning, not whole plans. Scene edits, loads and unloads are
// undone after each input.
//
// A finding is a crash, a sanitizer report, a reply that is not a JSON-RPC response, or an
// "internal error" (-32603): the dispatcher maps every documented refusal to its own code, so
// -32603 means an exception the code under test did not expect to throw.
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <string>
#include <vector>

#include "fuzz_support.h"
#include "protocol/error_codes.h"
#include "server/dispatcher.h"
#include "server/request_context.h"
#include "server/scene_loading.h"
#include "server/server.h"
#include "server/server_state.h"
#include "server/worker_pool.h"

namespace {
namespace s = imap::server;
using nlohmann::json;

/// One server's services, built once per process: registry, one-thread pool, default scene
/// with no background roadmap work.
struct Services {
  s::Dispatcher dispatcher;
  std::unique_ptr<s::WorkerPool> pool;
  std::unique_ptr<s::ServerState> state;
  std::vector<std::string> methods;

  Services() {
    s::RegisterMethods(dispatcher);
    pool = std::make_unique<s::WorkerPool>(1, 4);
    s::ServerConfig config;
    config.models_root = imap::fuzz::SourceDir() / "deploy" / "models";
    config.scenes_dir = imap::fuzz::SourceDir() / "deploy" / "scenes";
    config.roadmap = "none";
    config.workers = 1;
    state = std::make_unique<s::ServerState>(config, *pool, dispatcher);
    s::LoadStartupScene(*state);
    startup = state->scene();
    methods = dispatcher.methods();
  }
  /// The default scene as loaded: put back after an input that edited, replaced or unloaded
  /// it, so that every input starts from the same server.
  std::shared_ptr<const s::LoadedScene> startup;
};

Services& GetServices() {
  static Services services;
  return services;
}

[[noreturn]] void Finding(const std::string& what, const json& response) {
  std::fprintf(stderr, "fuzz_methods: %s: %s\n", what.c_str(), response.dump().c_str());
  std::abort();
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size == 0) return 0;
  Services& services = GetServices();
  const std::string& method = services.methods[data[0] % services.methods.size()];
  const std::optional<json> params = imap::fuzz::AsWireValue(data + 1, size - 1);
  if (!params || !(params->is_object() || params->is_array())) return 0;

  const s::MethodEntry* entry = services.dispatcher.Find(method);
  const json id = 1;
  imap::StopSource stop(imap::StopSource::Clock::now() + std::chrono::milliseconds(50));
  s::RequestContext ctx{id, method, *params, "fuzz:0", stop.token(), *services.state,
                        [](const json&) { return false; }};
  const json response = imap::protocol::ToJson(services.dispatcher.Handle(*entry, ctx));
  if (!response.is_object() || response.value("jsonrpc", "") != "2.0" || response.value("id", json()) != id)
    Finding(method + " gave no JSON-RPC response", response);
  if (response.contains("error")) {
    const json& error = response["error"];
    if (!error.is_object() || !error.contains("code") || !error["code"].is_number_integer() ||
        !error.contains("message") || !error["message"].is_string())
      Finding(method + " gave a malformed error", response);
    if (error["code"] == imap::protocol::kInternalError) Finding(method + " hit an internal error", response);
  } else if (!response.contains("result")) {
    Finding(method + " gave neither result nor error", response);
  }
  if (services.state->scene() != services.startup) services.state->AddScene(services.startup);
  return 0;
}
