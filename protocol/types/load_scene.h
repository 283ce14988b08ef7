#pragma once
/// @file
/// LoadScene (PROTOCOL.md, "LoadScene"): load a scene (a file of the scenes directory, or an
/// inline document in the scene file format of deploy/scenes/README.md) and make it the active
/// one. Request decoding is strict; result decoding type-checks the members it knows and
/// ignores the others.

#include <cstdint>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "protocol/types/world.h"

namespace imap::protocol {

/// Params of LoadScene: exactly one of `file` and `scene`.
struct LoadSceneRequest {
  /// Relative to the scenes directory (IsSafeRelativePath).
  std::optional<std::string> file;
  /// The scene document inline, an object; its content is checked by the scene loader.
  std::optional<nlohmann::json> scene;
  /// An inline scene replaces a loaded one of the same name only when true.
  std::optional<bool> replace;
  bool operator==(const LoadSceneRequest&) const = default;
};

/// The reply of LoadScene: the scene loaded (now active) by name and its contents.
struct LoadSceneResult {
  std::string name;
  std::string source;                  ///< the file loaded, or "<request>" for an inline scene
  bool active = true;                  ///< always true: the loaded scene becomes the active one
  std::vector<std::string> robots;     ///< names, in the scene's order
  std::vector<std::string> objects;    ///< movable objects
  std::vector<std::string> supports;
  int64_t version = 1;                 ///< the scene's version (PROTOCOL.md, "Scene versions")
  std::vector<Warning> warnings;       ///< of the scene's world as loaded
  double elapsed_ms = 0.0;             ///< stats.elapsed_ms: the whole request [ms]
  /// The version of the active scene (the one loaded); set by the dispatcher.
  std::optional<int64_t> scene_version;
  bool operator==(const LoadSceneResult&) const = default;
};

/// Strict: "params must have exactly one of \"file\" ... and \"scene\" ...", `file` a safe
/// relative path, `scene` an object, `replace` a boolean.
LoadSceneRequest DecodeLoadSceneRequest(const nlohmann::json& params);
nlohmann::json Encode(const LoadSceneRequest& request);
LoadSceneResult DecodeLoadSceneResult(const nlohmann::json& result);
nlohmann::json Encode(const LoadSceneResult& result);

}  // namespace imap::protocol
