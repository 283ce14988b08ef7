#pragma once
/// @file
/// UpdateScene's edits (protocol/types/update_scene.h) applied to a loaded scene: the next
/// version of the scene, built beside the current one (which requests in flight keep using),
/// all edits or none.

#include <memory>
#include <vector>

#include "core/common/stop_token.h"
#include "core/scene/world_checks.h"
#include "protocol/types/update_scene.h"
#include "server/server_state.h"

namespace imap::server {

/// The next version of `current` after `edits`, in order, each seeing the ones before it.
/// Movable objects, supports, configurations and attachments change the scene's world (and,
/// for objects and supports, its model) while its roadmaps follow without rebuilding; adding or
/// removing static geometry (add_obstacle, remove_obstacle, add_object with movable: false,
/// add_support with a box) starts new roadmaps in the background (*rebuild set). Throws —
/// having changed nothing — RpcError kNotFound for an unknown name, ParamError for a name
/// clash, an unknown joint or link, a move of an attached object or bad geometry (each naming
/// params.edits[i]), IoError for an unreadable mesh, the stop error when `stop` fires while a
/// mesh is read. `warnings` receives CheckWorld's findings for what the edits touched in the
/// new world (the robots and objects they name; every object after a support or object
/// removal; everything after a static edit).
std::shared_ptr<const LoadedScene> ApplySceneEdits(const std::shared_ptr<const LoadedScene>& current,
                                                   const std::vector<protocol::SceneEdit>& edits,
                                                   const ServerState& server, const StopToken& stop, bool* rebuild,
                                                   std::vector<scene::WorldWarning>* warnings);

}  // namespace imap::server
