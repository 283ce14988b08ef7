#pragma once
/// @file
/// The pick-and-place task planner (thesis 2.3, figure 2.3): the controller's finite-state
/// machine over the operators of table 2.1 --
///   grasp set (SG_op) -> placements at the destination (SP_op) -> compatibility (CT_op)
///   -> [regrasp through the manipulation graph (RG_op) when no grasp is compatible]
///   -> for each grasp of the sequence: transit + approach (PP_op), lift, transfer with the
///      object attached, lower (PP_op), release + retreat (RELEASE).
/// Every state is recorded in the plan's trace (operator, flag, time, reason).
///
/// The grasp set is the whole-robot grasp planner's (grasp::PlanRobotGrasps) at the pick pose,
/// extended with its grasps at the candidate place poses (a grasp is a pose of the tool in the
/// object frame, valid at any object pose), so that the manipulation graph can switch from a
/// grasp only reachable at the pick to one only reachable at the place.

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <chrono>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "core/common/stop_token.h"
#include "core/decomposition/decomposition.h"
#include "core/grasp/grasp_planner.h"
#include "core/grasp/nonconvex_planner.h"
#include "core/grasp/robot_grasp.h"
#include "core/scene/scene_model.h"
#include "core/tasks/compatibility.h"
#include "core/tasks/holding.h"
#include "core/tasks/operator.h"
#include "core/tasks/regrasp.h"
#include "core/tasks/stable_placements.h"
#include "core/tasks/task_motions.h"

namespace imap::tasks {

/// Where a pick-and-place must put the object.
struct PlaceTarget {
  enum class Kind {
    kPose,     ///< exactly at X_WO, resting on a support (found from the pose when support < 0)
    kSupport,  ///< anywhere stable on `support` (within region_W when given)
  };
  Kind kind = Kind::kSupport;
  Eigen::Isometry3d X_WO = Eigen::Isometry3d::Identity();
  int support = -1;
  /// kSupport: the object's origin within this polygon (x, y in W, counter-clockwise).
  std::vector<Eigen::Vector2d> region_W;
};

/// The non-convex grasp planner (thesis 4.5.1, algorithm 15) as the fallback of a task's
/// whole-robot grasps: used when the plain planner finds no grasp, on this decomposition of the
/// object (computed once per task).
struct NonConvexFallback {
  decomposition::DecompositionOptions decomposition;
  grasp::DecompositionStrategy strategy = grasp::DecompositionStrategy::kIterative;
  bool try_whole_first = false;  ///< the whole object (tree node 0) before its components
  /// When set, this decomposition of the object (in O) is used instead of computing one.
  std::shared_ptr<const decomposition::DecompositionResult> precomputed;
};

/// Whole-robot grasps of a task (TaskGrasps).
struct TaskGraspResult {
  grasp::RobotGraspResult grasps;
  bool non_convex = false;  ///< they came from the non-convex planner (the plain one found none)
  int plain_found = 0;      ///< robot grasps the plain planner found
  /// "plain planner" or "non-convex planner (<strategy>; <k> components of a <n>-part
  /// decomposition tried): the plain planner found no grasp (<its reason>)".
  std::string planner;
};

/// Whole-robot grasps of scene object `object` in `state` for `robot` (grasp::PlanRobotGrasps),
/// and when there are none and `fallback` is set, the non-convex planner's on the object's
/// decomposition, computed into `*decomposition` when that is empty (then reused: the object's
/// shape in O does not change between poses). Deterministic for options.seed.
TaskGraspResult TaskGrasps(const scene::SceneModel& scene, const scene::SceneState& state, int robot, int object,
                           const grasp::GraspPlannerOptions& options, const std::optional<NonConvexFallback>& fallback,
                           std::optional<decomposition::DecompositionResult>* decomposition, const StopToken& stop);

/// Settings of PlanPickPlace.
struct PickPlaceOptions {
  grasp::GraspPlannerOptions grasp;  ///< the grasp set (max_grasps, friction, ...)
  MotionOptions motion;              ///< planner, roadmap, resolution, approach, lift
  HoldingOptions holding;            ///< base placements + IK of compatibility / regrasp
  double time_limit = 20.0;          ///< for the whole task [s]
  std::uint64_t seed = 1;            ///< every random choice derives from it
  int place_candidates = 4;          ///< kSupport: stable placements tried at the destination
  bool allow_regrasp = true;         ///< false: fail when no grasp is compatible
  int intermediate_per_support = 2;  ///< regrasp: intermediate placements sampled per support
  /// When set, the grasp set falls back to the non-convex planner when the plain planner finds
  /// no grasp at the pick pose (and then uses it at the place poses too); the grasp_set trace
  /// entry's reason names the planner used.
  std::optional<NonConvexFallback> non_convex;
  /// Progress reports: the controller's state names as it enters them (grasp_set,
  /// placements, compatibility, regrasp, transit_to_grasp, transfer, release), the grasp
  /// planner's reports inside grasp_set; fraction by state (StateMachine::StateProgress).
  Progress progress;
};

/// Object pose of a plan step.
struct PlanPlacement {
  Eigen::Isometry3d X_WO = Eigen::Isometry3d::Identity();
  int support = -1;
  enum class Role { kPick, kIntermediate, kPlace } role = Role::kPick;
};

/// Result of PlanPickPlace.
struct PickPlacePlan {
  OperatorStatus status;  ///< kSuccess, or the flag and reason of the operator that failed
  Trace trace;
  std::vector<Motion> motions;       ///< in execution order
  std::vector<HeldGrasp> grasps;     ///< the grasp set (HeldGrasp::id = index here)
  std::vector<RegraspStep> steps;    ///< the (placement, grasp) sequence carried out
  std::vector<PlanPlacement> placements;  ///< per step: where the object is then
  Eigen::Isometry3d X_WO_final = Eigen::Isometry3d::Identity();  ///< where it ends
  int final_support = -1;
  int intermediate_placements = 0;  ///< regrasps made
  double planning_time = 0.0;       ///< [s]
  bool ok() const { return status.ok(); }
};

/// Plans robot `robot` moving scene object `object` from its pose in `state` to `place`.
/// Deterministic for options.seed when nothing is cut short by the time limit (and the motion
/// planner is deterministic, motion_planner.h). Throws imap::InvalidArgument for bad indices,
/// an attached object, a robot without end-effector or bad options; every planning failure is a
/// status with the failing operator in the trace.
PickPlacePlan PlanPickPlace(std::shared_ptr<const scene::SceneModel> scene, const scene::SceneState& state, int robot,
                            int object, const PlaceTarget& place, const PickPlaceOptions& options = {},
                            const StopToken& stop = {});

/// The support `X_WO` of `object` rests on: its lowest point within `tolerance` [m] of the
/// support's height and its position inside the polygon; -1 when none.
int FindRestingSupport(const scene::SceneModel& scene, int object, const Eigen::Isometry3d& X_WO,
                       double tolerance = 2e-3);

}  // namespace imap::tasks
