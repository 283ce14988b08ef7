#pragma once
/// @file
/// PlanPath (PROTOCOL.md, "PlanPath"): a collision-free path of one scene robot — transit,
/// transfer (an object attached at the start) or approach to a grasp configuration — on the
/// scene's warm roadmap or with a single-query planner. Request decoding is strict; result
/// decoding type-checks the members it knows and ignores the others.

#include <cstdint>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "protocol/types/task.h"
#include "protocol/types/world.h"
#include "protocol/wire_types.h"

namespace imap::protocol {

/// Params of PlanPath.
struct PlanPathRequest {
  /// Transfer: `object` is attached to `link` (absent: the tool link) where it is at the start.
  struct Attach {
    std::string object;
    std::optional<std::string> link;
    bool operator==(const Attach&) const = default;
  };
  /// Approach: the goal is a grasp configuration; the path ends with a straight tool motion of
  /// `distance` [m] in [0, 1] along `direction` (in the tool frame T; length in (1e-9, 1e4]),
  /// checked against `object` with the fingers open.
  struct Approach {
    std::optional<double> distance;
    std::optional<Vec3> direction;
    std::optional<std::string> object;
    bool operator==(const Approach&) const = default;
  };
  std::string robot;                      ///< a scene robot
  Configuration goal;                     ///< over the start [m or rad]
  std::optional<Configuration> start;     ///< over the world's configuration; alias of world.robots
  std::optional<std::string> planner;     ///< CheckPlannerName; default "roadmap"
  std::optional<double> time_limit;       ///< (0, 600] s
  std::optional<double> resolution;       ///< motion check step [1e-4, 0.5] m
  std::optional<int64_t> seed;            ///< [0, 2^53]
  std::optional<bool> simplify;           ///< shortcut the path
  std::optional<ObjectPoses> object_poses;  ///< alias of world.objects
  std::optional<Attach> attach;
  std::optional<Approach> approach;
  std::optional<World> world;
  bool operator==(const PlanPathRequest&) const = default;
};

/// The reply of PlanPath.
struct PlanPathResult {
  /// The warm roadmap the query used.
  struct Roadmap {
    std::string state;       ///< "ready" (used), "not_ready" (cold RRT-Connect instead), "none" (other planner)
    int64_t nodes = 0;       ///< of the roadmap graph
    int64_t edges = 0;
    int64_t components = 0;
    int64_t guards = 0;      ///< Visibility-PRM guards
    bool operator==(const Roadmap&) const = default;
  };
  struct Stats {
    double planning_time_ms = 0.0;  ///< the planner's time [ms]
    int64_t collision_checks = 0;
    int64_t revalidated_edges = 0;  ///< roadmap edges re-checked by this query (lazy validation)
    Roadmap roadmap;
    double elapsed_ms = 0.0;        ///< the whole request [ms]
    bool operator==(const Stats&) const = default;
  };
  std::string robot;
  std::string planner;                  ///< the planner asked for (rrt_connect when the roadmap was not ready)
  std::string solved_by;                ///< the planner that found the path (the fallback when the roadmap failed)
  std::vector<std::string> joint_names; ///< the order of the waypoints' entries
  std::vector<Waypoint> waypoints;      ///< full configurations, start to goal
  double length = 0.0;                  ///< in the configuration metric [m + rad]
  std::optional<std::string> attached;  ///< the object the robot carries (null: none)
  World final_world;                    ///< the complete world at the goal (DescribeWorld)
  std::vector<Warning> warnings;        ///< about the world the request gave (empty when it gave none)
  Stats stats;
  /// The version of the active scene (PROTOCOL.md, "Scene versions"); set by the dispatcher.
  std::optional<int64_t> scene_version;
  bool operator==(const PlanPathResult&) const = default;
};

PlanPathRequest DecodePlanPathRequest(const nlohmann::json& params);
nlohmann::json Encode(const PlanPathRequest& request);
PlanPathResult DecodePlanPathResult(const nlohmann::json& result);
nlohmann::json Encode(const PlanPathResult& result);
/// `stats` alone (also the `data.stats` of a failed PlanPath).
nlohmann::json Encode(const PlanPathResult::Stats& stats);

}  // namespace imap::protocol
