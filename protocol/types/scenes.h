#pragma once
/// @file
/// Scenes (PROTOCOL.md, "Scenes"): the loaded scenes and their contents by name. Request
/// decoding is strict (unknown members refused); result decoding checks the type of every
/// member it knows and ignores the others, which a newer server may add.

#include <cstdint>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

namespace imap::protocol {

/// Scenes takes no params.
struct ScenesRequest {
  bool operator==(const ScenesRequest&) const = default;
};

/// The reply of Scenes.
struct ScenesResult {
  /// One loaded scene.
  struct Scene {
    std::string name;                   ///< unique among the loaded scenes
    std::string source;                 ///< the file it came from, or "<request>" for an inline one
    bool active = false;                ///< the one scene_object specs and Status refer to
    std::vector<std::string> robots;    ///< robot names, scene order
    std::vector<std::string> objects;   ///< movable object names, scene order
    std::vector<std::string> supports;  ///< support names, scene order
    int64_t version = 1;                ///< its version (1 when loaded, +1 per UpdateScene)
    bool operator==(const Scene&) const = default;
  };
  std::vector<Scene> scenes;          ///< every loaded scene, oldest first
  std::optional<std::string> active;  ///< the active scene's name; null when none is loaded
  /// The version of the active scene the request used (PROTOCOL.md, "Scene versions"); the
  /// dispatcher adds it to every reply, null when no scene is loaded.
  std::optional<int64_t> scene_version;
  bool operator==(const ScenesResult&) const = default;
};

/// Strict: `params` must be absent, null or {} (every member is refused, -32602 via ParamError).
ScenesRequest DecodeScenesRequest(const nlohmann::json& params);
/// {} (what a client sends as params).
nlohmann::json Encode(const ScenesRequest& request);
/// The reply's `result`; throws ParamError naming the path ("result.scenes[0].name") of a
/// missing member or one of the wrong type; members it does not know are ignored.
ScenesResult DecodeScenesResult(const nlohmann::json& result);
/// The reply's `result` as the server sends it (`active` null when absent).
nlohmann::json Encode(const ScenesResult& result);

}  // namespace imap::protocol
