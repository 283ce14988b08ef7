#pragma once
/// @file
/// GraspPlan (PROTOCOL.md, "GraspPlan"): the random grasp planner of thesis chapter 3 for a
/// free-flying hand on any object, or for a scene robot on a scene object (base placement, arm
/// IK, whole-robot collision). Everything on the wire is in the world frame W. Request decoding
/// is strict; result decoding type-checks the members it knows and ignores the others.

#include <cstdint>
#include <map>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "protocol/types/decompose.h"
#include "protocol/types/world.h"
#include "protocol/wire_types.h"

namespace imap::protocol {

/// Params of GraspPlan. With `robot` the object is a scene object as the scene (and `world`)
/// has it, and `hand`, `obstacles`, `density` are refused; without it `world` is refused.
struct GraspPlanRequest {
  /// "frames": the grasp frames sampled per candidate.
  struct Frames {
    std::optional<int64_t> tilt_steps;          ///< [0, 10]
    std::optional<double> tilt_angle;           ///< [0, pi/2] rad
    std::optional<int64_t> roll_steps;          ///< [1, 64]
    std::optional<int64_t> displacement_steps;  ///< [0, 64]
    bool operator==(const Frames&) const = default;
  };
  /// "stability": the weights of the stability penalty, each in [0, 1].
  struct Stability {
    std::optional<double> inner, middle, outer;
    bool operator==(const Stability&) const = default;
  };
  /// "decomposition": the non-convex planner (thesis 4.5.1) on the parts of a decomposition.
  struct Decompose {
    DecompositionOptions options;
    std::optional<std::string> strategy;   ///< "iterative" (default) or "complete"
    std::optional<bool> try_whole_first;
    bool operator==(const Decompose&) const = default;
  };
  ObjectSpec object;
  std::optional<std::string> end_effector;      ///< "gripper3" (default), "barrett", "human_hand"
  std::optional<std::string> robot;             ///< a scene robot (its own hand)
  /// Free hand only: dimension overrides of the end effector's type (gripper3: tip_radius,
  /// tip_spacing, max_opening, min_opening, finger_length; barrett: inner_link_length,
  /// outer_link_length, coupling, inner_max, spread_max, tip_radius; human_hand: coupling)
  /// [m, rad]; lengths (0, 1], angles (0, 2 pi], couplings (0, 10], min_opening [0, 1] below
  /// max_opening.
  std::optional<std::map<std::string, double>> hand;
  std::optional<std::vector<ObjectSpec>> obstacles;  ///< free hand only
  std::optional<int64_t> max_grasps;        ///< [1, 1000]
  std::optional<double> friction;           ///< (0, 10]
  std::optional<int64_t> cone_edges;        ///< [3, 64]
  std::optional<int64_t> seed;              ///< [0, 2^53]
  std::optional<int64_t> threads;           ///< [1, 16]
  std::optional<Frames> frames;
  std::optional<int64_t> spread_steps;      ///< [1, 64]
  std::optional<int64_t> standoff_steps;    ///< [1, 16]
  std::optional<Stability> stability;
  std::optional<double> clearance_weight;   ///< [0, 1000]
  std::optional<double> density;            ///< free hand only, (0, kMaxDensity] kg/m^3
  std::optional<std::string> quality_metric;  ///< "l1" or "linf"
  std::optional<int64_t> robot_attempts;    ///< [0, 10000]
  std::optional<Decompose> decomposition;
  std::optional<World> world;               ///< with robot only
  bool operator==(const GraspPlanRequest&) const = default;
};

/// The reply of GraspPlan; the members marked "robot" are there only with params.robot, those
/// marked "free hand" only without it.
struct GraspPlanResult {
  struct Contact {
    Vec3 point{};      ///< in W [m]
    Vec3 normal{};     ///< inward surface normal, unit, in W
    Vec3 tangent{};    ///< a unit tangent, in W
    int64_t face = 0;  ///< the mesh triangle touched
    bool operator==(const Contact&) const = default;
  };
  struct Quality {
    double epsilon = 0.0;            ///< Ferrari-Canny epsilon of the grasp wrench space
    double stability_penalty = 0.0;  ///< weighted distance of the contacts from the stable region
    double clearance_term = 0.0;     ///< clearance_weight times the clearance score
    double total = 0.0;              ///< the score the grasps are sorted by
    std::optional<double> clearance; ///< distance from the hand to the obstacles [m], when finite
    bool operator==(const Quality&) const = default;
  };
  struct Grasp {
    Quality quality;
    std::vector<Contact> contacts;
    std::vector<Vec3> fingertips;               ///< in W [m]
    Pose frame;                                 ///< the grasp frame G in W
    Pose hand_pose;                             ///< the hand frame H in W
    std::map<std::string, double> hand_joints;  ///< the hand's joint values [rad or m]
    int64_t candidate = 0;                      ///< the candidate it came from
    std::optional<int64_t> component;           ///< with decomposition: the tree node of its part
    std::optional<Configuration> robot_configuration;  ///< robot: the whole robot at the grasp
    std::optional<Pose> tool_pose;                     ///< robot: the tool frame T in W
    std::optional<double> fingertip_gap;               ///< robot: the fingertips' distance to the surface [m]
    bool operator==(const Grasp&) const = default;
  };
  struct Object {
    std::optional<std::string> name;  ///< robot: the scene object
    Pose pose;                        ///< X_WO
    Vec3 center_of_mass{};            ///< in W [m]
    double torque_scale = 0.0;        ///< the length that makes torques comparable to forces [m]
    bool mass_approximate = false;    ///< the mesh is not a closed solid
    std::optional<std::string> source;  ///< free hand: where the mesh came from
    bool operator==(const Object&) const = default;
  };
  /// One decomposition part the non-convex planner tried.
  struct ComponentTried {
    int64_t node = 0;
    int64_t triangles = 0;
    double volume = 0.0;   ///< [m^3]
    int64_t grasps = 0;    ///< found on it
    int64_t evaluated = 0; ///< candidates evaluated
    double ms = 0.0;
    bool operator==(const ComponentTried&) const = default;
  };
  struct RobotStats {
    int64_t hand_grasps = 0, unreachable = 0, finger_collision = 0, fingers_short = 0, wrist_blocked = 0,
            hand_blocked = 0, preshaped = 0;
    double hand_ms = 0.0, robot_ms = 0.0;
    bool operator==(const RobotStats&) const = default;
  };
  struct Stats {
    int64_t candidates = 0, evaluated = 0, contacts_found = 0, force_closure = 0, collision_free = 0;
    std::map<std::string, int64_t> rejected;  ///< candidates rejected, by reason
    double frames_ms = 0.0, generate_ms = 0.0, force_closure_ms = 0.0, collision_ms = 0.0, quality_ms = 0.0,
           planner_ms = 0.0, elapsed_ms = 0.0;
    std::optional<RobotStats> robot;                           ///< robot
    std::optional<std::vector<ComponentTried>> components_tried;  ///< free hand with decomposition
    bool operator==(const Stats&) const = default;
  };
  /// With decomposition: the decomposition (no meshes), its strategy and (robot) the parts tried.
  struct DecompositionSummary {
    Decomposition decomposition;
    std::string strategy;
    std::optional<std::vector<ComponentTried>> components_tried;
    bool operator==(const DecompositionSummary&) const = default;
  };
  double friction = 0.0;
  int64_t cone_edges = 0;
  std::string quality_metric;
  std::vector<Grasp> grasps;      ///< best first
  std::optional<std::string> robot;
  std::string end_effector;
  Object object;
  std::optional<DecompositionSummary> decomposition;
  std::vector<Warning> warnings;
  Stats stats;
  /// The version of the active scene (PROTOCOL.md, "Scene versions"); set by the dispatcher.
  std::optional<int64_t> scene_version;
  bool operator==(const GraspPlanResult&) const = default;
};

/// Strict, in today's order of checks; ParamError naming the field.
GraspPlanRequest DecodeGraspPlanRequest(const nlohmann::json& params);
nlohmann::json Encode(const GraspPlanRequest& request);
GraspPlanResult DecodeGraspPlanResult(const nlohmann::json& result);
nlohmann::json Encode(const GraspPlanResult& result);
/// `stats` alone (also the `data.stats` of a failed GraspPlan).
nlohmann::json Encode(const GraspPlanResult::Stats& stats);

}  // namespace imap::protocol
