#pragma once
/// @file
/// Members shared by the planning methods (PlanPath, PickPlace, HandOver, GraspPlan): the
/// request's world (`world`, or its alias `object_poses`), and the parts of a task plan
/// (PROTOCOL.md, "PickPlace"): its motions, the grasps held and the FSM trace.

#include <cstdint>
#include <map>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "protocol/types/decompose.h"
#include "protocol/types/world.h"
#include "protocol/wire_types.h"

namespace imap::protocol {

/// `object_poses`: {name: pose X_WO}, the alias of `world.objects`.
using ObjectPoses = std::map<std::string, Pose>;

/// `decomposition` of PickPlace and HandOver, as GraspPlan's: the decomposition options
/// (DecompositionOptions' members) plus the non-convex planner's `strategy` ("iterative" or
/// "complete") and `try_whole_first`. Its presence turns on the non-convex fallback.
struct TaskDecomposition {
  DecompositionOptions options;
  std::optional<std::string> strategy;
  std::optional<bool> try_whole_first;
  bool operator==(const TaskDecomposition&) const = default;
};
/// `params.decomposition` when present (strict: unknown members refused with the closest name,
/// each member type- and range-checked, ParamError naming the field).
std::optional<TaskDecomposition> DecodeTaskDecomposition(const nlohmann::json& params);
/// Sets `params.decomposition` when given.
void EncodeInto(const std::optional<TaskDecomposition>& decomposition, nlohmann::json& params);

/// Reads `params.world` (DecodeWorld) and `params.object_poses` (each a pose; not both: "params.object_poses
/// is an alias of params.world.objects: give one of them, not both") into `world` / `object_poses`.
void DecodeWorldMembers(const nlohmann::json& params, std::optional<World>* world,
                        std::optional<ObjectPoses>* object_poses);
/// Sets `world` and `object_poses` of `params` when given.
void EncodeWorldMembers(nlohmann::json& params, const std::optional<World>& world,
                        const std::optional<ObjectPoses>& object_poses);

/// The motion options of PickPlace and HandOver (PROTOCOL.md, "PickPlace").
struct MotionParams {
  std::optional<std::string> planner;            ///< CheckPlannerName; default "roadmap"
  std::optional<double> resolution;              ///< motion check step [1e-4, 0.5] m
  std::optional<double> approach_distance;       ///< [0, 1] m
  std::optional<double> lift_height;             ///< (0, 0.5] m
  bool operator==(const MotionParams&) const = default;
};
/// Reads the MotionParams members of `params` (ParamError naming "params.<member>").
MotionParams DecodeMotionParams(const nlohmann::json& params);
/// Sets the given MotionParams members of `params`.
void EncodeInto(const MotionParams& motion, nlohmann::json& params);

/// The planner names of PlanPath, PickPlace and HandOver: "roadmap", "rrt_connect", "rrt",
/// "prm", "visibility_prm". Throws ParamError at `field` for another value.
void CheckPlannerName(const std::string& planner, std::string_view field);

/// A configuration of a robot as a full vector, by the order of its `joint_names` [m or rad].
using Waypoint = std::vector<double>;

/// One motion of a task plan, in execution order.
struct Motion {
  /// "transit" (empty hand), "approach" (onto the grasp, the hand closing), "lift" (off the
  /// support), "transfer" (holding the object), "lower" (onto the support), "release" (the
  /// hand opening), "retreat" (core/tasks/task_motions.h, MotionKind).
  std::string type;
  std::string robot;                 ///< the robot that moves
  std::optional<std::string> object; ///< the object it concerns; null for none
  int64_t grasp = -1;                ///< the grasp's id (a Held grasp `id`); -1 for none
  /// Transit and transfer only: the planner that found the path ("roadmap", "rrt_connect", ...).
  std::optional<std::string> solved_by;
  /// Lift and lower: the support the object leaves or reaches.
  std::optional<std::string> support;
  double length = 0.0;               ///< in the configuration metric [m + rad]
  std::vector<Waypoint> waypoints;   ///< full configurations, by the robot's joint order
  bool operator==(const Motion&) const = default;
};

/// A grasp held by a robot: the tool frame T in the object frame O, the approach direction in T
/// and the hand's finger joints {joint: value}.
struct HeldGrasp {
  int64_t id = 0;              ///< the grasp's index in the object's grasp list
  std::string robot;           ///< the robot holding it
  Pose tool_in_object;         ///< X_OT
  Vec3 approach{};             ///< unit direction in T
  Configuration hand;          ///< finger joint values [rad or m]
  bool operator==(const HeldGrasp&) const = default;
};

/// One step of the task FSM: the state, the operator run, its outcome flag, its duration and a
/// reason in words (empty when it succeeded).
struct TraceEntry {
  std::string state;
  std::string operator_;   ///< "operator" on the wire
  std::string flag;
  double duration_ms = 0.0;
  std::string reason;
  bool operator==(const TraceEntry&) const = default;
};

/// Wire forms of the above; the decoders type-check the members they know (ParamError naming
/// the JSON path) and ignore the others.
nlohmann::json Encode(const Motion& motion);
Motion DecodeMotion(const nlohmann::json& j, std::string_view field);
nlohmann::json Encode(const HeldGrasp& grasp);
HeldGrasp DecodeHeldGrasp(const nlohmann::json& j, std::string_view field);
nlohmann::json Encode(const TraceEntry& entry);
TraceEntry DecodeTraceEntry(const nlohmann::json& j, std::string_view field);

/// A pose of a reply, read as sent (type-checked, not normalised).
Pose DecodeResultPose(const nlohmann::json& j, std::string_view field);
/// A World of a reply (`final_world`), read as sent: type-checked, poses not normalised,
/// unknown members ignored (DecodeWorld is the strict request decoder).
World DecodeResultWorld(const nlohmann::json& j, std::string_view field);

/// Arrays of the above.
nlohmann::json Encode(const std::vector<Motion>& motions);
nlohmann::json Encode(const std::vector<TraceEntry>& trace);
nlohmann::json Encode(const std::vector<Warning>& warnings);
std::vector<Warning> DecodeWarnings(const nlohmann::json& j, std::string_view field);
/// The arrays of motions and trace entries a task result carries (`field` names the array).
std::vector<Motion> DecodeMotions(const nlohmann::json& j, std::string_view field);
std::vector<TraceEntry> DecodeTrace(const nlohmann::json& j, std::string_view field);
std::vector<Waypoint> DecodeWaypoints(const nlohmann::json& j, std::string_view field);
nlohmann::json EncodeWaypoints(const std::vector<Waypoint>& waypoints);

}  // namespace imap::protocol
