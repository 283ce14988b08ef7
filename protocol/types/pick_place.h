#pragma once
/// @file
/// PickPlace (PROTOCOL.md, "PickPlace"): the pick-and-place task planner of thesis 2.3 — grasp
/// set, placements, compatibility, regrasping, then the motions. Request decoding is strict;
/// result decoding type-checks the members it knows and ignores the others.

#include <array>
#include <cstdint>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "protocol/types/task.h"
#include "protocol/types/world.h"
#include "protocol/wire_types.h"

namespace imap::protocol {

/// Params of PickPlace.
struct PickPlaceRequest {
  /// Where the object goes, exactly one kind: `pose` (with an optional `support`), `support`
  /// alone (with an optional `region`, a polygon [[x, y], ...] of at least 3 points in W [m]),
  /// or `place` (a named place of the scene, within `radius` (0, 5] m of it).
  struct Place {
    std::optional<Pose> pose;
    std::optional<std::string> support;
    std::optional<std::vector<std::array<double, 2>>> region;
    std::optional<std::string> place;
    std::optional<double> radius;
    bool operator==(const Place&) const = default;
  };
  std::string robot;                         ///< a scene robot
  std::string object;                        ///< a free movable object of the scene
  Place place;
  MotionParams motion;                       ///< planner, resolution, approach_distance, lift_height
  std::optional<double> time_limit;          ///< (0, 600] s, the whole task
  std::optional<int64_t> seed;               ///< [0, 2^53]
  std::optional<int64_t> max_grasps;         ///< [1, 100]
  std::optional<int64_t> place_candidates;   ///< [1, 64]
  std::optional<bool> allow_regrasp;
  /// The non-convex planner (thesis 4.5.1, alg. 15) as the grasp planner's fallback, on this
  /// decomposition of the object.
  std::optional<TaskDecomposition> decomposition;
  std::optional<ObjectPoses> object_poses;   ///< alias of world.objects
  std::optional<World> world;
  bool operator==(const PickPlaceRequest&) const = default;
};

/// The reply of PickPlace.
struct PickPlaceResult {
  /// A stable placement of the plan: "pick" (where the object starts), "intermediate" (a
  /// regrasp placement) or "place" (where it ends).
  struct Placement {
    std::string role;
    Pose pose;                            ///< X_WO
    std::optional<std::string> support;   ///< null when on none
    bool operator==(const Placement&) const = default;
  };
  struct Stats {
    double planning_time_ms = 0.0;   ///< the task planner's time [ms]
    std::string roadmap;             ///< "ready", "not_ready" or "none" (PlanPath's stats.roadmap.state)
    int64_t grasps = 0;              ///< grasps of the grasp set
    double elapsed_ms = 0.0;         ///< the whole request [ms]
    bool operator==(const Stats&) const = default;
  };
  std::string robot;
  std::string object;
  std::vector<std::string> joint_names;   ///< the order of every waypoint's entries
  std::vector<Motion> motions;            ///< in execution order
  std::vector<HeldGrasp> grasps;          ///< the grasps the motions use
  std::vector<Placement> placements;
  int64_t intermediate_placements = 0;    ///< regrasp placements
  Pose final_object_pose;                 ///< X_WO where the object ends
  std::optional<std::string> final_support;
  std::vector<TraceEntry> trace;          ///< the FSM's states
  World final_world;                      ///< the robot where its last motion ends, the object placed
  std::vector<Warning> warnings;          ///< about the world the request gave
  Stats stats;
  /// The version of the active scene (PROTOCOL.md, "Scene versions"); set by the dispatcher.
  std::optional<int64_t> scene_version;
  bool operator==(const PickPlaceResult&) const = default;
};

/// Strict (messages as PROTOCOL.md, e.g. "params.place must have exactly one of ...").
PickPlaceRequest DecodePickPlaceRequest(const nlohmann::json& params);
nlohmann::json Encode(const PickPlaceRequest& request);
PickPlaceResult DecodePickPlaceResult(const nlohmann::json& result);
nlohmann::json Encode(const PickPlaceResult& result);
/// `stats` alone (also the `data.stats` of a failed PickPlace).
nlohmann::json Encode(const PickPlaceResult::Stats& stats);

}  // namespace imap::protocol
