#pragma once
/// @file
/// Loading scenes (core/scene LoadScene) into the server: at start-up (--scene, else the
/// bundled default scene) and through the LoadScene method.

#include <filesystem>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>

#include "server/server_state.h"

namespace imap::server {

/// Loads a scene file; asset paths relative to the models root. Throws imap::IoError /
/// imap::InvalidArgument from the loader.
std::shared_ptr<const LoadedScene> LoadSceneFile(const std::filesystem::path& file, const ServerConfig& config);
/// Loads a scene from a JSON document (the scene file format); `source` names it in messages.
std::shared_ptr<const LoadedScene> LoadSceneDocument(const nlohmann::json& doc, const std::string& source,
                                                     const ServerConfig& config);

/// Start-up: loads --scene, else the bundled default scene when it exists (unless
/// --empty-scene), into `state`. A scene that fails to load stops the start-up (throws).
void LoadStartupScene(ServerState& state);

}  // namespace imap::server
