#pragma once
/// @file
/// The caller's world (PROTOCOL.md, "World"): where the robots are, where the movable objects
/// are and what is attached to what. Accepted identically by GraspPlan, PlanPath, PickPlace and
/// HandOver (`params.world`); returned by PlanPath, PickPlace and HandOver as `final_world`, in
/// the same shape, so that a supervisor can pass it back as the next request's `world` or apply
/// it with UpdateScene (edit `set_world`). Any subset may be given: what is not given is the
/// scene's current state.

#include <map>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <string_view>

#include "protocol/wire_types.h"

namespace imap::protocol {

/// One robot of the world: its configuration keyed by joint name (a subset: the other entries
/// keep the scene's current values) [m or rad].
struct WorldRobot {
  Configuration configuration;
  bool operator==(const WorldRobot&) const = default;
};

/// One movable object of the world: its pose X_WO in the world frame W.
struct WorldObject {
  Pose pose;
  bool operator==(const WorldObject&) const = default;
};

/// An object rigidly attached to a robot link (held): it keeps its pose relative to the link,
/// X_LO, and moves with the robot in every check.
struct WorldAttachment {
  std::string robot;
  /// The link; absent: the robot's tool link.
  std::optional<std::string> link;
  /// The object frame O in the link frame L; absent: taken from the link's pose at the
  /// world's configuration and the object's world pose (it is held where it is).
  std::optional<Pose> X_LO;
  bool operator==(const WorldAttachment&) const = default;
};

/// {"robots": {name: WorldRobot}, "objects": {name: WorldObject}, "attached": {object:
/// WorldAttachment | null}}. In `attached` a null value detaches the object (it stays at its
/// world pose, or at `objects[name].pose` when given); an object given a pose in `objects` and
/// not in `attached` is detached too.
struct World {
  std::map<std::string, WorldRobot> robots;
  std::map<std::string, WorldObject> objects;
  std::map<std::string, std::optional<WorldAttachment>> attached;
  bool operator==(const World&) const = default;
  bool empty() const { return robots.empty() && objects.empty() && attached.empty(); }
};

/// Strict decoder: unknown members refused with the closest name, every configuration value
/// finite within kMaxJointValue, poses as ParsePose. `field` is the JSON path ("params.world").
/// Names are checked against the scene by the server, not here.
World DecodeWorld(const nlohmann::json& j, std::string_view field);
/// The wire form; members with nothing in them are omitted, a detach is `null`.
nlohmann::json Encode(const World& world);

/// A warning about the world (PROTOCOL.md, "Warnings"): `kind` is one of
/// "robot_in_collision", "joint_outside_limits", "object_floating", "object_penetrating",
/// "object_in_collision", "object_off_support", "attached_not_touching"; `message` says it in
/// words, naming the bodies ("ur5/base_link - environment/table, depth 3.0 mm").
struct Warning {
  std::string kind;
  std::string message;
  bool operator==(const Warning&) const = default;
};
Warning DecodeWarning(const nlohmann::json& j, std::string_view field);
nlohmann::json Encode(const Warning& warning);

}  // namespace imap::protocol
