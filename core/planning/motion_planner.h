#pragma once
/// @file
/// The motion planning facade (thesis 2.1.6 transit and transfer paths, 2.3.1 the grasped
/// object as part of the robot, 5.3.4 the approach to a grasp): PlanPath(request) -> result.
///
/// Transit: the robot alone. Transfer: the same call with the object attached in the request's
/// SceneState (scene::Attach) — it is then collision-checked as part of the robot against the
/// environment, the other objects and the other robots. Approach: PlanApproach plans to a
/// pre-grasp configuration `distance` back along the approach axis, then moves the hand
/// straight along that axis onto the grasp.
///
/// Determinism: for a given seed, RRT-Connect, Visibility-PRM and roadmap queries give
/// bit-identical paths (all samples come from imap::Rng through SeededStateSampler, our
/// shortcutting draws from imap::Rng) provided the time limit does not cut them short.
/// OMPL's RRT (goal-bias coin) and PRM (roadmap grown in a timed helper thread) draw from
/// OMPL's process-wide RNG: valid but not reproducible.

#include <Eigen/Core>
#include <memory>
#include <string>
#include <vector>

#include "core/common/progress.h"
#include "core/common/stop_token.h"
#include "core/planning/roadmap.h"
#include "core/planning/roadmap_graph.h"
#include "core/planning/robot_space.h"
#include "core/scene/collision_checker.h"
#include "core/scene/scene_model.h"

namespace imap::planning {

/// Which planner solves a query.
enum class PlannerType {
  kRrt = 0,            ///< OMPL RRT (LaValle 98, thesis alg. 3)
  kRrtConnect = 1,     ///< OMPL RRT-Connect (bidirectional RRT, Kuffner & LaValle 2000)
  kPrm = 2,            ///< OMPL PRM (Kavraki 96, thesis alg. 1), single query
  kVisibilityPrm = 3,  ///< our Visibility-PRM (thesis alg. 2), single query
  kRoadmap = 4,        ///< the warm roadmap of PathRequest::roadmap, RRT-Connect fallback
};

/// Name ("rrt", "rrt_connect", "prm", "visibility_prm", "roadmap").
const char* PlannerTypeName(PlannerType type);

/// Outcome of a planning request.
enum class PlanStatus {
  kSuccess = 0,
  kInvalidStart = 1,  ///< the start configuration is in collision (reason names the pair)
  kInvalidGoal = 2,   ///< the goal configuration is in collision
  kNoPath = 3,        ///< the planner gave up (roadmap exhausted, approach blocked, ...)
  kTimeout = 4,       ///< the time limit passed without a path
  kCancelled = 5,     ///< the stop token fired
};

/// Name ("success", "invalid_start", ...).
const char* PlanStatusName(PlanStatus status);

/// A path planning problem for one scene robot.
struct PathRequest {
  std::shared_ptr<const scene::SceneModel> scene;
  /// The world of the query: object poses, other robots' configurations, attachments (the
  /// grasped object for a transfer). Null: the scene's start state.
  std::shared_ptr<const scene::SceneState> state;
  int robot = 0;
  Eigen::VectorXd start;  ///< full configuration (size num_q)
  Eigen::VectorXd goal;   ///< full configuration; non-planned entries must equal start's
  PlannerType planner = PlannerType::kRrtConnect;
  SpaceOptions space;         ///< base region defaults to the environment's bounding box
  double time_limit = 5.0;    ///< [s] for the whole request
  double resolution = 0.02;   ///< motion check resolution [m] (validity.h)
  std::uint64_t seed = 1;
  bool simplify = true;       ///< shortcut the path (path_tools.h)
  int shortcut_attempts = 40;
  VisPrmParams vis_prm;       ///< for kVisibilityPrm
  /// For kRoadmap: the warm roadmap of this robot (same scene; its space options win).
  std::shared_ptr<Roadmap> roadmap;
  /// kRoadmap: keep the query's start, goal, connections and shortcuts and a fallback
  /// RRT-Connect solution in the roadmap (only when the robot's fixed entries are the
  /// roadmap's and nothing is attached).
  bool feed_back = true;
  /// Every path is re-checked from scratch at the resolution before it is returned, except a
  /// roadmap answer, which consists of motions verified in this world by the query (roadmap.h);
  /// true re-checks those too.
  bool recheck_roadmap_paths = false;
  StopToken stop;
  /// Progress reports: "checking" (start and goal), "connecting" (kRoadmap: the warm roadmap
  /// query), "searching" (a planner within the time limit; fraction by the time used;
  /// kVisibilityPrm: its roadmap's nodes and components), "shortcutting", "validating".
  /// Results do not depend on it.
  Progress progress;
};

/// The result; waypoints are full configurations, start and goal bit-exact.
struct PathResult {
  PlanStatus status = PlanStatus::kNoPath;
  std::string reason;
  std::vector<Eigen::VectorXd> waypoints;
  std::vector<std::string> joint_names;  ///< q entry names (RobotModel::q_names)
  double length = 0.0;                   ///< in the state space metric (SE2 + joints: m + rad)
  double planning_time = 0.0;            ///< [s]
  PlannerType solved_by = PlannerType::kRrtConnect;  ///< kRoadmap or the fallback kRrtConnect
  RoadmapStats roadmap;                  ///< kRoadmap / kVisibilityPrm: graph size
  int revalidated_edges = 0;             ///< kRoadmap: edges re-checked by this query
  long collision_checks = 0;
  bool ok() const { return status == PlanStatus::kSuccess; }
};

/// Plans a collision-free path from request.start to request.goal. Throws imap::InvalidArgument
/// for malformed requests (null scene, bad robot index, wrong sizes, out of limits, a goal that
/// differs from the start in a non-planned entry, a non-positive time limit or resolution);
/// everything else is a status with a reason.
PathResult PlanPath(const PathRequest& request);

/// An approach to a grasp (thesis 5.3.4): request.goal is the grasp configuration (e.g.
/// grasp::RobotGrasp::q); the last `distance` metres are a straight motion of the tool frame
/// along `approach_T` (a direction in the tool frame T at the grasp, pointing towards the
/// object; +Z for gripper3, see grasp::CalcToolInGrasp). Hand entries that are not planned
/// keep the start's values until the last waypoint, which closes them to the goal's.
/// `object` (a movable object index or -1) is the grasped one: ignored by collision checks
/// during the straight approach and the closing, where the hand touches it.
struct ApproachRequest {
  PathRequest path;
  Eigen::Vector3d approach_T = Eigen::Vector3d::UnitZ();
  double distance = 0.1;  ///< [m]
  int steps = 10;         ///< IK waypoints along the straight approach
  int object = -1;
};

/// Plans the approach. Throws imap::InvalidArgument as PlanPath and for a zero approach
/// direction, distance < 0 or steps < 1; an unreachable pre-grasp is a status.
PathResult PlanApproach(const ApproachRequest& request);

/// What PrevalidateRoadmap did.
struct PrevalidationResult {
  int revalidated_edges = 0;  ///< roadmap edges checked against the world's movable parts
  int invalidated_edges = 0;  ///< of those, found blocked
  long collision_checks = 0;
  double seconds = 0.0;
};

/// Verifies every node and edge of `roadmap` against what it did not see — the movable
/// objects and the other robots — in world `state` (null: the scene's start state), for its
/// robot with the scene's start values of the entries it does not plan, and memoises the
/// verdicts (RoadmapQueryOptions::validate_all): the first queries in that world then check
/// only their own connections and shortcuts. The daemon runs it in the background after a
/// roadmap is built or loaded. Stops early when `stop` fires.
PrevalidationResult PrevalidateRoadmap(Roadmap& roadmap, std::shared_ptr<const scene::SceneState> state = nullptr,
                                       const StopToken& stop = {});

}  // namespace imap::planning
