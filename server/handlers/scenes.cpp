// Scenes: the loaded scenes and their contents by name; LoadScene: load another scene
// (a file of the scenes directory --scenes-dir, or an inline document) and make it the active one.
#include <chrono>
#include <span>
#include <string_view>

#include "core/scene/scene_model.h"
#include "protocol/error_codes.h"
#include "protocol/params.h"
#include "protocol/wire_types.h"
#include "server/request_context.h"
#include "server/rpc_error.h"
#include "server/scene_loading.h"
#include "server/server_state.h"

namespace imap::server::handlers {

namespace {
nlohmann::json Describe(const LoadedScene& s, bool active) {
  return {{"name", s.name},          {"source", s.source},     {"active", active},
          {"robots", s.robots},      {"objects", s.objects},   {"supports", s.supports}};
}
}  // namespace

nlohmann::json HandleScenes(RequestContext& ctx) {
  protocol::CheckMembers(protocol::RequireObject(ctx.params, "params"), "params", std::span<const std::string_view>(),
                         "Scenes");
  const auto active = ctx.server.scene();
  nlohmann::json list = nlohmann::json::array();
  for (const auto& s : ctx.server.scenes()) list.push_back(Describe(*s, s == active));
  return {{"scenes", std::move(list)}, {"active", active ? nlohmann::json(active->name) : nlohmann::json(nullptr)}};
}

nlohmann::json HandleLoadScene(RequestContext& ctx) {
  const auto t0 = std::chrono::steady_clock::now();
  const nlohmann::json& params = protocol::RequireObject(ctx.params, "params");
  protocol::CheckMembers(params, "params", {"file", "scene"}, "LoadScene");
  const nlohmann::json* file = protocol::FindMember(params, "file");
  const nlohmann::json* doc = protocol::FindMember(params, "scene");
  if ((file != nullptr) == (doc != nullptr))
    throw protocol::ParamError(
        "params must have exactly one of \"file\" (relative to the scenes directory) and \"scene\" (a scene document)");
  std::shared_ptr<const LoadedScene> loaded;
  if (file) {
    const std::string rel = protocol::GetString(*file, "params.file");
    if (!protocol::IsSafeRelativePath(rel))
      protocol::ThrowParamError("params.file",
                                "must be a path relative to the scenes directory (no absolute path, no \"..\")", *file);
    const std::filesystem::path path = ctx.server.config().scenes_dir / rel;
    if (!std::filesystem::is_regular_file(path))
      throw RpcError(protocol::kNotFound, "params.file: no scene file \"" + rel + "\" in the scenes directory");
    loaded = LoadSceneFile(path, ctx.server.config());
  } else {
    protocol::RequireObject(*doc, "params.scene");
    loaded = LoadSceneDocument(*doc, "<request>", ctx.server.config());
  }
  ThrowIfStopped(ctx.stop);  // a request cancelled meanwhile does not change the server
  ctx.server.AddScene(loaded);
  nlohmann::json out = Describe(*loaded, true);
  out["stats"] = {{"elapsed_ms", std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count()}};
  return out;
}

}  // namespace imap::server::handlers
