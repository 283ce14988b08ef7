// UpdateScene: edits of the active scene applied atomically (server/scene_edits.h), optionally
// only at a given version; UnloadScene: frees a loaded scene and stops its background work.
#include <fmt/format.h>

#include "protocol/error_codes.h"
#include "protocol/types/update_scene.h"
#include "server/request_context.h"
#include "server/rpc_error.h"
#include "server/scene_edits.h"
#include "server/server_state.h"
#include "server/world_state.h"

namespace imap::server::handlers {

nlohmann::json HandleUpdateScene(RequestContext& ctx) {
  const protocol::UpdateSceneRequest request = protocol::DecodeUpdateSceneRequest(ctx.params);
  std::lock_guard lock(ctx.server.edit_mutex());
  const std::shared_ptr<const LoadedScene> current = ctx.server.scene();
  if (!current || !current->model) throw RpcError(protocol::kNotFound, "no scene is loaded");
  if (request.if_version && *request.if_version != current->version) {
    throw RpcError(protocol::kVersionConflict,
                   fmt::format("scene '{}' is at version {}, not {} (params.if_version): nothing was changed",
                               current->name, current->version, *request.if_version),
                   {{"scene", current->name}, {"version", current->version}});
  }
  bool rebuild = false;
  std::vector<scene::WorldWarning> warnings;
  std::shared_ptr<const LoadedScene> next =
      ApplySceneEdits(current, request.edits, ctx.server, ctx.stop, &rebuild, &warnings);
  ThrowIfStopped(ctx.stop);  // a request cancelled meanwhile changes nothing
  if (!ctx.server.ReplaceScene(current, next, rebuild)) {
    throw RpcError(protocol::kVersionConflict,
                   fmt::format("scene '{}' was replaced or unloaded while the edits were applied: nothing was changed",
                               current->name),
                   {{"scene", current->name}});
  }
  ctx.scene = next;
  protocol::UpdateSceneResult result;
  result.scene = next->name;
  result.version = next->version;
  result.rebuild = rebuild;
  for (const scene::WorldWarning& w : warnings) result.warnings.push_back({w.kind, w.message});
  return protocol::Encode(result);
}

nlohmann::json HandleUnloadScene(RequestContext& ctx) {
  const protocol::UnloadSceneRequest request = protocol::DecodeUnloadSceneRequest(ctx.params);
  const auto active = ctx.server.RemoveScene(request.name);
  if (!active) throw RpcError(protocol::kNotFound, fmt::format("params.name: no scene '{}' is loaded", request.name));
  ctx.scene = *active;
  protocol::UnloadSceneResult result;
  result.unloaded = request.name;
  if (*active) result.active = (*active)->name;
  return protocol::Encode(result);
}

}  // namespace imap::server::handlers
