#pragma once
/// @file
/// HandOver (PROTOCOL.md, "HandOver"): the hand-over task planner of thesis 2.4 — a double
/// grasp, exchange configurations of the closed chain, the giver's and the receiver's motions —
/// or, when the object is too small for two hands, a pick-and-place next to the receiver
/// (`fallback`). Request decoding is strict; result decoding type-checks the members it knows
/// and ignores the others.

#include <array>
#include <cstdint>
#include <map>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "protocol/types/task.h"
#include "protocol/types/world.h"
#include "protocol/wire_types.h"

namespace imap::protocol {

/// Params of HandOver.
struct HandOverRequest {
  /// The (x, y) box in W the exchange pose is searched in [m]; min below max, corners within
  /// kMaxCoordinate.
  struct Region {
    std::array<double, 2> min{};
    std::array<double, 2> max{};
    bool operator==(const Region&) const = default;
  };
  std::string giver;                          ///< a scene robot
  std::string receiver;                       ///< another scene robot (or the human model)
  std::string object;                         ///< a free movable object
  MotionParams motion;                        ///< for both robots
  std::optional<double> time_limit;           ///< (0, 600] s
  std::optional<int64_t> seed;                ///< [0, 2^53]
  std::optional<ObjectPoses> object_poses;    ///< alias of world.objects
  std::optional<Region> exchange_region;      ///< default: the bases' box grown by 1 m
  std::optional<bool> allow_fallback;
  /// The non-convex planner (thesis 4.5.1, alg. 15) as the grasp planner's fallback, on this
  /// decomposition of the object.
  std::optional<TaskDecomposition> decomposition;
  std::optional<World> world;
  bool operator==(const HandOverRequest&) const = default;
};

/// The reply of HandOver. `fallback_reason`, `receiver_configuration` and `final_support` are
/// on the wire only for a fallback (final_support null there when the object is on none).
struct HandOverResult {
  /// The exchange: the object's pose and the two robots' full configurations there.
  struct Exchange {
    Pose object_pose;                   ///< X_WO
    Configuration giver_configuration;
    Configuration receiver_configuration;
    bool operator==(const Exchange&) const = default;
  };
  struct Stats {
    double planning_time_ms = 0.0;   ///< the task planner's time [ms]
    std::string giver_roadmap;       ///< stats.roadmaps.giver: "ready", "not_ready" or "none"
    std::string receiver_roadmap;    ///< stats.roadmaps.receiver
    double elapsed_ms = 0.0;         ///< the whole request [ms]
    bool operator==(const Stats&) const = default;
  };
  std::string giver;
  std::string receiver;
  std::string object;
  std::map<std::string, std::vector<std::string>> joint_names;  ///< per robot, the order of its waypoints
  bool fallback = false;                     ///< a pick-and-place next to the receiver instead
  std::vector<Motion> motions;               ///< both robots', in execution order
  HeldGrasp giver_grasp;
  HeldGrasp receiver_grasp;
  std::optional<Exchange> exchange;          ///< null for the fallback
  std::optional<std::string> exchange_source;  ///< "learnt" or "cache"; null for the fallback
  Pose final_object_pose;                    ///< X_WO where the object ends
  std::vector<TraceEntry> trace;
  World final_world;                         ///< both robots where they end; the object held by the receiver (placed, for the fallback)
  std::vector<Warning> warnings;             ///< about the world the request gave
  Stats stats;
  std::optional<std::string> fallback_reason;           ///< fallback only: why
  std::optional<Configuration> receiver_configuration;  ///< fallback only: the receiver's grasp of the placed object
  std::optional<std::string> final_support;             ///< fallback only: the support it is placed on
  /// The version of the active scene (PROTOCOL.md, "Scene versions"); set by the dispatcher.
  std::optional<int64_t> scene_version;
  bool operator==(const HandOverResult&) const = default;
};

/// Strict ("params.giver and params.receiver must be different robots", ...).
HandOverRequest DecodeHandOverRequest(const nlohmann::json& params);
nlohmann::json Encode(const HandOverRequest& request);
HandOverResult DecodeHandOverResult(const nlohmann::json& result);
nlohmann::json Encode(const HandOverResult& result);
/// `stats` alone (also the `data.stats` of a failed HandOver).
nlohmann::json Encode(const HandOverResult::Stats& stats);

}  // namespace imap::protocol
