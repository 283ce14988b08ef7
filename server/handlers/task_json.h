#pragma once
/// @file
/// Core <-> wire helpers shared by the planning methods (GraspPlan, PlanPath, PickPlace,
/// HandOver): the world of a request (the scene's current world with the request's applied),
/// the planner choice with the scene's warm roadmaps, and task plans (motions, grasps, trace)
/// as the wire types of protocol/types/task.h.

#include <Eigen/Geometry>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "core/planning/motion_planner.h"
#include "core/scene/collision_checker.h"
#include "core/scene/scene_model.h"
#include "core/scene/world_checks.h"
#include "core/tasks/holding.h"
#include "core/tasks/operator.h"
#include "core/tasks/pick_place.h"
#include "core/tasks/task_motions.h"
#include "protocol/types/task.h"
#include "protocol/types/world.h"

namespace imap::server {
struct LoadedScene;
}

namespace imap::server::handlers {

/// "roadmap", "rrt_connect", "rrt", "prm", "visibility_prm" -> planner; ParamError otherwise.
planning::PlannerType ParsePlanner(const std::string& s);

/// A task's `decomposition` as the core's non-convex fallback; the options members absent keep
/// `defaults` (the task's own decomposition defaults).
tasks::NonConvexFallback ToNonConvexFallback(const protocol::TaskDecomposition& decomposition,
                                             const decomposition::DecompositionOptions& defaults = {});

/// The world of a request: the scene's current world (its edits applied) with the request's
/// `world` (protocol/types/world.h) applied, or its alias `object_poses` (the decoder refused
/// both). `warnings` (when not null) receives CheckWorld's findings when the request gave a
/// world, nothing otherwise. RpcError kNotFound for an unknown robot or object, ParamError for
/// bad values (server/world_state.h).
scene::SceneState ParseWorld(const LoadedScene& loaded, const std::optional<protocol::World>& world,
                             const std::optional<protocol::ObjectPoses>& object_poses,
                             std::vector<protocol::Warning>* warnings);

/// The wire form of CheckWorld's findings.
std::vector<protocol::Warning> ToWire(const std::vector<scene::WorldWarning>& warnings);

/// The robot's configuration at the end of the last of `motions` it makes, or `fallback`.
Eigen::VectorXd FinalConfiguration(const std::vector<tasks::Motion>& motions, int robot, const Eigen::VectorXd& fallback);

/// A robot or object index by name (given at `field`, "params.robot"); RpcError kNotFound
/// naming the scene otherwise.
int RobotIndex(const scene::SceneModel& scene, const std::string& name, const std::string& field);
int ObjectIndex(const scene::SceneModel& scene, const std::string& name, const std::string& field);

/// The motion options of a request (planner, resolution, approach_distance, lift_height) for
/// `robot`, its warm roadmap when planner == "roadmap" and it is ready (else RRT-Connect and
/// *roadmap_state = "not_ready"; "ready" or "none" otherwise).
tasks::MotionOptions ToMotionOptions(const LoadedScene& loaded, int robot, const protocol::MotionParams& params,
                                     std::string* roadmap_state);

/// X as a wire pose {"position", "orientation"}.
protocol::Pose ToWirePose(const Eigen::Isometry3d& X);

/// The motions by name (protocol/types/task.h).
std::vector<protocol::Motion> ToWire(const scene::SceneModel& scene, const std::vector<tasks::Motion>& motions);
/// A grasp of `robot`: its id, X_OT, approach (in T) and hand {joint: value}.
protocol::HeldGrasp ToWire(const scene::SceneModel& scene, int robot, const tasks::HeldGrasp& grasp);
/// The FSM trace.
std::vector<protocol::TraceEntry> ToWire(const tasks::Trace& trace);
/// A robot's configuration by joint name, every joint.
protocol::Configuration ToWireConfiguration(const robot::RobotModel& model, const Eigen::VectorXd& q);

/// Throws the RpcError of a failed task: kCancelled (StoppedError) when the request was
/// cancelled, kTimedOut when the time limit stopped it, kInvalidParams for invalid input,
/// kPlanningFailed otherwise; data carries the flag, the failed state and the trace.
[[noreturn]] void ThrowTaskFailure(const tasks::OperatorStatus& status, const tasks::Trace& trace,
                                   const StopToken& stop, nlohmann::json data);

}  // namespace imap::server::handlers
