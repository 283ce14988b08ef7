#pragma once
/// @file
/// The JSON scene format (documented in deploy/scenes/README.md) and its loader: robots
/// (model sidecar, base pose, start configuration), environment bodies and movable objects
/// (primitive, mesh file under the models root, or a named procedural shape from
/// core/geometry/shapes.h), supports and named places.

#include <filesystem>
#include <memory>
#include <nlohmann/json_fwd.hpp>
#include <string>

#include "core/scene/scene_model.h"
#include "core/scene/self_collision.h"

namespace imap::scene {

/// The default folder of the self-collision cache: $IMAP_CACHE_DIR, else
/// $XDG_CACHE_HOME/imap, else $HOME/.cache/imap, else <tmp>/imap-cache.
std::filesystem::path DefaultCacheDir();

/// AcmOptions with 10 000 samples, seed 1 and DefaultCacheDir().
AcmOptions DefaultAcmOptions();

/// Loader settings.
struct SceneLoadOptions {
  /// Self-collision matrix computation and cache (AcmOptions::cache_dir empty: no cache).
  AcmOptions acm = DefaultAcmOptions();
};

/// Loads the scene file `file`; model paths ("robots/jido.json", "objects/mug.obj") are relative
/// to `models_root`, which is also the package root for the robots' URDFs. Every file a scene
/// names -- meshes, robot sidecars, the URDFs and URDF meshes they reference -- is confined to
/// `models_root` (core/common/confined_file.h): a path that is absolute, has "..", resolves
/// outside through a link, or is not a regular file is refused with imap::InvalidArgument
/// naming the field, before it is opened. Throws imap::IoError for an unreadable or malformed
/// file, mesh or robot (messages never quote a file's content), and imap::InvalidArgument
/// naming the field for bad content ("default.json: objects[3].on: no support named 'tabel'"),
/// including an object placed "on" a support outside its polygon.
std::shared_ptr<const SceneModel> LoadScene(const std::filesystem::path& file,
                                            const std::filesystem::path& models_root,
                                            const SceneLoadOptions& options = {});

/// As LoadScene from a parsed document; `source` names it in messages.
std::shared_ptr<const SceneModel> LoadSceneFromJson(const nlohmann::json& doc, const std::string& source,
                                                    const std::filesystem::path& models_root,
                                                    const SceneLoadOptions& options = {});

}  // namespace imap::scene
