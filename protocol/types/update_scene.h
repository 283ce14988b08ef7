#pragma once
/// @file
/// UpdateScene and UnloadScene (PROTOCOL.md, "UpdateScene", "UnloadScene"): edits of the active
/// scene, applied atomically, and freeing a loaded scene.

#include <array>
#include <cstdint>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "protocol/types/world.h"
#include "protocol/wire_types.h"

namespace imap::protocol {

/// One edit, `{"op": NAME, ...}`; the members depend on the op (PROTOCOL.md lists them):
///   add_object {name, object: object spec, pose?, movable?}   a movable object (movable: false
///                                                             makes it static, as add_obstacle)
///   remove_object {name}            move_object {name, pose}
///   set_configuration {robot, configuration}                  a subset of the joints
///   attach {object, robot, link?, X_LO?}                      held where it is unless X_LO
///   detach {object, pose?}                                    left where it is unless pose
///   add_support {name, top_of} | {name, polygon, height, body?} | {name, box, pose?}
///   remove_support {name}
///   add_obstacle {name, object: object spec, pose?}           static geometry
///   remove_obstacle {name}          set_world {world}         a World, as in requests
struct SceneEdit {
  enum class Op {
    kAddObject, kRemoveObject, kMoveObject, kSetConfiguration, kAttach, kDetach,
    kAddSupport, kRemoveSupport, kAddObstacle, kRemoveObstacle, kSetWorld,
  };
  Op op = Op::kMoveObject;
  /// The object, support or obstacle added, removed or moved.
  std::string name;
  /// add_object / add_obstacle: the geometry (its own pose and scale apply unless `pose` is given).
  std::optional<ObjectSpec> object;
  /// add_object, add_obstacle, add_support (box), move_object, detach: X_WB in W.
  std::optional<Pose> pose;
  /// add_object: false makes the object static geometry (an obstacle).
  bool movable = true;
  /// set_configuration, attach: the robot.
  std::string robot;
  /// set_configuration [m or rad].
  Configuration configuration;
  /// attach, detach: the movable object's name.
  std::string object_name;
  /// attach: the link (absent: the tool link) and the held pose X_LO (absent: where it is).
  std::optional<std::string> link;
  std::optional<Pose> X_LO;
  /// add_support: the top of an environment body's highest upright box ...
  std::optional<std::string> top_of;
  /// ... or a horizontal polygon [[x, y], ...] (counter-clockwise, in W) at z = height, on
  /// environment body `body` when given ...
  std::vector<std::array<double, 2>> polygon;
  std::optional<double> height;
  std::optional<std::string> body;
  /// ... or a box [sx, sy, sz] added as static geometry at `pose`, the support its top.
  std::optional<Vec3> box;
  /// set_world.
  World world;
  bool operator==(const SceneEdit&) const = default;
};

/// The op's wire name ("add_object", ...).
const char* ToString(SceneEdit::Op op);

/// UpdateScene params: {"edits": [SceneEdit, ...], "if_version": N?}.
struct UpdateSceneRequest {
  std::vector<SceneEdit> edits;
  /// Applied only when the active scene is at this version (else -32014 version_conflict).
  std::optional<std::uint64_t> if_version;
  bool operator==(const UpdateSceneRequest&) const = default;
};

/// UpdateScene result: {"scene", "version", "warnings", "rebuild"}.
struct UpdateSceneResult {
  std::string scene;
  std::uint64_t version = 0;
  std::vector<Warning> warnings;
  /// True when the static environment changed: the roadmaps are rebuilt in the background.
  bool rebuild = false;
  bool operator==(const UpdateSceneResult&) const = default;
};

/// UnloadScene params: {"name": NAME}.
struct UnloadSceneRequest {
  std::string name;
  bool operator==(const UnloadSceneRequest&) const = default;
};

/// UnloadScene result: {"unloaded": NAME, "active": NAME | null}.
struct UnloadSceneResult {
  std::string unloaded;
  std::optional<std::string> active;
  bool operator==(const UnloadSceneResult&) const = default;
};

/// Strict decoders (unknown members refused with the closest name; `edits` at most
/// kMaxEdits long) and encoders; result decoders ignore unknown members.
inline constexpr std::size_t kMaxEdits = 10000;
UpdateSceneRequest DecodeUpdateSceneRequest(const nlohmann::json& params);
nlohmann::json Encode(const UpdateSceneRequest& request);
SceneEdit DecodeSceneEdit(const nlohmann::json& j, std::string_view field);
nlohmann::json Encode(const SceneEdit& edit);
UpdateSceneResult DecodeUpdateSceneResult(const nlohmann::json& result);
nlohmann::json Encode(const UpdateSceneResult& result);
UnloadSceneRequest DecodeUnloadSceneRequest(const nlohmann::json& params);
nlohmann::json Encode(const UnloadSceneRequest& request);
UnloadSceneResult DecodeUnloadSceneResult(const nlohmann::json& result);
nlohmann::json Encode(const UnloadSceneResult& result);

}  // namespace imap::protocol
