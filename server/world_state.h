#pragma once
/// @file
/// The caller's world on the server side (PROTOCOL.md, "World"): applying a wire World to a
/// scene's state, describing a state as a complete World (`final_world`), the warnings of a
/// world, and the start-in-collision check of the planning methods.

#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "core/scene/collision_checker.h"
#include "core/scene/scene_model.h"
#include "core/scene/world_checks.h"
#include "protocol/types/world.h"

namespace imap::server {

/// Applies `world` (decoded at `field`) to `state` of `scene`, in order: configurations (a
/// subset of each robot's joints over its current values), object poses (an attached object
/// given a pose and not re-attached is detached there), attachments (a null entry detaches the
/// object where it is; an entry attaches it to the link — default the robot's tool link — with
/// X_LO, or where it is now). Throws RpcError kNotFound naming the field for an unknown robot
/// or object, ParamError for an unknown joint or link (the closest name suggested) or a value
/// that is not finite. Values outside the joint limits are kept (CheckWorld warns of them).
void ApplyWorld(const scene::SceneModel& scene, scene::SceneState& state, const protocol::World& world,
                const std::string& field);

/// Sets the given joints of robot `robot` (RpcError kNotFound at `robot_field` for an unknown
/// robot, ParamError at `field` for an unknown joint, the closest name suggested).
void ApplyConfiguration(const scene::SceneModel& scene, scene::SceneState& state, const std::string& robot,
                        const protocol::Configuration& configuration, const std::string& robot_field,
                        const std::string& field);

/// Attaches `object` as `attachment` says (null: detaches it), where it is now — at its pose
/// in `state` when `posed`, else where its current holder has it (RpcError kNotFound at
/// `object_field` / `field`.robot, ParamError at `field`.link for an unknown link).
void ApplyAttachment(const scene::SceneModel& scene, scene::SceneState& state, const std::string& object,
                     const std::optional<protocol::WorldAttachment>& attachment, bool posed,
                     const std::string& object_field, const std::string& field);

/// `state` as a complete World: every robot's full configuration, every movable object's pose
/// (attached ones included, where their link holds them), every attachment with its link and
/// X_LO. Passed back as `world`, it reproduces `state`.
protocol::World DescribeWorld(const scene::SceneModel& scene, const scene::SceneState& state);

/// [{"kind", "message"}, ...].
nlohmann::json WarningsJson(const std::vector<scene::WorldWarning>& warnings);

/// Throws RpcError kStartInCollision ("the start configuration of robot 'jido' is in collision:
/// jido/arm_link_3 - environment/table, depth 3.0 mm; ...", data {"robot", "pairs"}) when robot
/// `robot` collides at its `state` configuration; a configuration outside the joint limits
/// answers kInvalidParams naming the joint. `field` names where the start came from.
void CheckStartFree(const scene::SceneModel& scene, const scene::SceneState& state, int robot,
                    const std::string& field);

}  // namespace imap::server
