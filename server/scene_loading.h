#pragma once
/// @file
/// Loading scenes (core/scene LoadScene) into the server: at start-up (--scene, else the
/// bundled default scene) and through the LoadScene method.

#include <filesystem>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>

#include "server/roadmaps.h"
#include "server/server_state.h"

namespace imap::server {

/// Loads a scene file with state.config(); asset paths relative to the models root, every file
/// confined to it. Throws imap::IoError / imap::InvalidArgument from the loader. Logs an
/// untrusted self-collision cache and records a failed cache write in state.cache_health().
/// Not added to `state`.
std::shared_ptr<const LoadedScene> LoadSceneFile(const std::filesystem::path& file, const ServerState& state);
/// Loads a scene from a JSON document (the scene file format); `source` names it in messages.
std::shared_ptr<const LoadedScene> LoadSceneDocument(const nlohmann::json& doc, const std::string& source,
                                                     const ServerState& state);

/// The warm-roadmap settings of the server's configuration (kind, cache folder, health, the
/// build counter).
RoadmapConfig MakeRoadmapConfig(const ServerState& state);

/// Probes the cache folders in use (self-collision, and roadmaps unless --roadmap none): an
/// unwritable one is logged once and shown by Status; stale temporaries are removed.
void CheckCacheFolders(ServerState& state);

/// Start-up: CheckCacheFolders, then loads --scene, else the bundled default scene when it
/// exists (unless --empty-scene), into `state`, pinned (never evicted). A scene that fails to
/// load stops the start-up (throws).
void LoadStartupScene(ServerState& state);

}  // namespace imap::server
