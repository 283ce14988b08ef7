// Scenes: the loaded scenes and their contents by name; LoadScene: load another scene
// (a file of the scenes directory --scenes-dir, or an inline document) and make it the active
// one. An inline scene never replaces a loaded one of the same name unless "replace": true;
// at most --max-scenes are kept (server_state.h).
#include <chrono>
#include <span>
#include <string_view>

#include "core/common/confined_file.h"
#include "core/scene/collision_checker.h"
#include "core/scene/scene_model.h"
#include "core/scene/world_checks.h"
#include "protocol/error_codes.h"
#include "protocol/params.h"
#include "protocol/types/load_scene.h"
#include "protocol/types/scenes.h"
#include "protocol/wire_types.h"
#include "server/request_context.h"
#include "server/rpc_error.h"
#include "server/scene_loading.h"
#include "server/server_state.h"
#include "server/world_state.h"

namespace imap::server::handlers {

nlohmann::json HandleScenes(RequestContext& ctx) {
  protocol::DecodeScenesRequest(ctx.params);
  const auto active = ctx.server.scene();
  protocol::ScenesResult out;
  for (const auto& s : ctx.server.scenes())
    out.scenes.push_back({s->name, s->source, s == active, s->robots, s->objects, s->supports,
                          static_cast<int64_t>(s->version)});
  if (active) out.active = active->name;
  return protocol::Encode(out);
}

nlohmann::json HandleLoadScene(RequestContext& ctx) {
  const auto t0 = std::chrono::steady_clock::now();
  const protocol::LoadSceneRequest request = protocol::DecodeLoadSceneRequest(ctx.params);
  const bool replace = request.replace.value_or(false);
  std::shared_ptr<const LoadedScene> loaded;
  ServerState::OnClash on_clash = ServerState::OnClash::kReplace;
  if (request.file) {
    const std::string& rel = *request.file;
    const std::filesystem::path path = ctx.server.config().scenes_dir / rel;
    if (!std::filesystem::is_regular_file(path))
      throw RpcError(protocol::kNotFound, "params.file: no scene file \"" + rel + "\" in the scenes directory");
    // A link in the scenes directory may not lead out of it.
    loaded = LoadSceneFile(ResolveConfinedFile(ctx.server.config().scenes_dir, rel, "params.file", kMaxDocumentBytes),
                           ctx.server);
  } else {
    const nlohmann::json& doc = *request.scene;
    if (!replace) {
      on_clash = ServerState::OnClash::kRefuse;
      // Refused before the (costly) load; AddScene checks again under its lock.
      const nlohmann::json* name = protocol::FindMember(doc, "name");
      if (name != nullptr && name->is_string() && ctx.server.HasScene(name->get<std::string>()))
        throw protocol::ParamError("params.scene.name: a scene named \"" + name->get<std::string>() +
                                   "\" is already loaded; send \"replace\": true to replace it");
    }
    loaded = LoadSceneDocument(doc, "<request>", ctx.server);
  }
  ThrowIfStopped(ctx.stop);  // a request cancelled meanwhile does not change the server
  const std::vector<scene::WorldWarning> warnings = scene::CheckWorld(*loaded->model, *loaded->world);
  ctx.server.AddScene(loaded, on_clash, "params.scene.name");
  ctx.scene = loaded;
  protocol::LoadSceneResult out;
  out.name = loaded->name;
  out.source = loaded->source;
  out.active = true;
  out.robots = loaded->robots;
  out.objects = loaded->objects;
  out.supports = loaded->supports;
  out.version = static_cast<int64_t>(loaded->version);
  for (const scene::WorldWarning& w : warnings) out.warnings.push_back({w.kind, w.message});
  out.elapsed_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  return protocol::Encode(out);
}

}  // namespace imap::server::handlers
