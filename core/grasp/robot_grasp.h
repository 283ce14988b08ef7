#pragma once
/// @file
/// Whole-robot grasp planning (thesis 3.2.1, 3.4.2): the free-flying hand
/// planner on a scene object, then for each grasp in candidate order a base
/// placement in the grasp reachable zone with arm IK, a whole-robot collision
/// check in the scene, and the fingers closed onto the object (3.6).

#include <Eigen/Core>
#include <string>
#include <vector>

#include "core/common/stop_token.h"
#include "core/grasp/grasp_planner.h"
#include "core/scene/collision_checker.h"
#include "core/scene/scene_model.h"

namespace imap::grasp {

/// The hand model of a robot's end-effector, from its sidecar parameters.
/// Throws InvalidArgument when the robot has no end-effector.
HandModel MakeHandModel(const robot::RobotModel& robot);

/// Pose of the robot's tool frame T in the grasp frame G for a planned grasp:
/// gripper3: T's Z along the approach, its Y along the closing direction X_G
/// (the double finger on +Y), origin between the tips; multi-finger hands: T
/// is the palm frame H.
Eigen::Isometry3d CalcToolInGrasp(const HandModel& hand, const Grasp& grasp);

/// A grasp with the robot configuration that realises it.
struct RobotGrasp {
  Grasp grasp;                 ///< in the object frame O
  Eigen::VectorXd q;           ///< full configuration (base, arm, hand) in the model's order
  Eigen::Isometry3d X_WT;      ///< tool pose in the world
  /// Largest distance from a planned fingertip centre (grasp.fingertips) to the nearest of the
  /// robot's fingertip centres at q [m] (CalcFingertipGap): <= 1e-4 for gripper3 hands, whose
  /// grasps are rejected otherwise; for multi-finger hands, how far the robot's fingers are from
  /// realising the model hand's contacts.
  double fingertip_gap = 0.0;
  int base_samples = 0;
  int ik_solutions = 0;
};

struct RobotGraspStats {
  int hand_grasps = 0;       ///< free-flying grasps tried on the robot
  int unreachable = 0;       ///< no base placement + IK solution without collision
  int finger_collision = 0;  ///< the fingers could not be placed without collision
  int hand_blocked = 0;      ///< of the unreachable: the hand itself collides at the grasp, open and pre-shaped
  /// Of the unreachable: an arm link that the tool pose alone places (robot::FindToolPlacedLinks:
  /// the wrist housing, the flange) collides at the grasp, so no configuration reaches it.
  int wrist_blocked = 0;
  int preshaped = 0;         ///< grasps tried with the fingers pre-shaped, the open hand colliding (thesis 3.6)
  /// Reached, but a finger stopped short of its planned contact once closed (another of its
  /// parts touched first): the robot's fingertips would not be at the grasp's contacts.
  int fingers_short = 0;
  double ms_hand = 0, ms_robot = 0;
};

struct RobotGraspResult {
  GraspPlanStatus status = GraspPlanStatus::kNoGrasp;
  std::string reason;
  std::vector<RobotGrasp> grasps;  ///< best first
  GraspPlanStats hand_stats;
  RobotGraspStats robot_stats;
  double torque_scale = 0.0;
  bool mass_approximate = false;
};

/// What the hand planner needs of a scene object, built once and shared
/// read-only (the server caches it per scene object while the object stays put):
/// the object in its frame O and the bodies around it, expressed in O.
struct SceneGraspTarget {
  int object = -1;
  Eigen::Isometry3d X_WO = Eigen::Isometry3d::Identity();
  std::shared_ptr<const GraspObject> grasp_object;
  std::unique_ptr<GraspCollisionWorld> world;
  int num_obstacles = 0;
};

/// Builds the target for `object` at its pose in `state`: obstacles are the
/// environment bodies and the other objects within 0.4 m of its bounding box.
std::shared_ptr<const SceneGraspTarget> PrepareSceneGraspTarget(const scene::SceneModel& scene,
                                                                const scene::SceneState& state, int object);

/// As below, with a prepared target (its object pose must be the one in `state`).
RobotGraspResult PlanRobotGrasps(const scene::SceneModel& scene, const scene::SceneState& state, int robot,
                                 const SceneGraspTarget& target, const GraspPlannerOptions& options,
                                 const StopToken& stop = {});

/// The whole-robot stage for one robot (thesis 3.2.1, 3.4.2, 3.6) as a GraspFilter: for a hand
/// grasp of the target, a base placement in the grasp reachable zone with arm IK and a
/// whole-robot collision check (hand open; where the open hand itself collides at the grasp,
/// the fingers pre-shaped: the most open of a few partly closed values at which the hand touches
/// nothing), then fingertip placement from there by bisection. Accepted
/// grasps are recorded with their configuration. At most options.robot_attempts grasps are
/// tried (0 = max(4 * max_grasps, 16)), then it answers kStop. Not thread-safe; one per plan.
class RobotGraspStage {
 public:
  /// Throws InvalidArgument for a bad robot index or a robot without an end-effector. Once
  /// `stop` fires, a grasp's base placement search ends (rejected) and later grasps are
  /// rejected at once; the caller's planner polls the same token and stops.
  RobotGraspStage(const scene::SceneModel& scene, const scene::SceneState& state, int robot,
                  const SceneGraspTarget& target, const GraspPlannerOptions& options,
                  const StopToken& stop = {});
  ~RobotGraspStage();
  RobotGraspStage(const RobotGraspStage&) = delete;
  RobotGraspStage& operator=(const RobotGraspStage&) = delete;

  FilterVerdict operator()(const Grasp& grasp);
  /// A filter calling this stage (valid while the stage lives).
  GraspFilter filter();
  /// The robot's hand model (MakeHandModel).
  const HandModel& hand() const;
  /// Accepted grasps in the order accepted.
  const std::vector<RobotGrasp>& grasps() const;
  const RobotGraspStats& stats() const;
  /// The accepted robot grasp realising `grasp` (same candidate, frame and contacts), or null.
  const RobotGrasp* Find(const Grasp& grasp) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// The free-hand stage of the whole-robot planner: plans hand grasps on the target (frame O,
/// its GraspCollisionWorld) and passes each to `robot_filter`, as PlanGrasps does with a filter.
/// The non-convex planner is one (nonconvex_planner.h). `robot` is the robot's hand model.
using HandStage = std::function<GraspPlanResult(const HandModel& robot_hand, const GraspFilter& robot_filter)>;

/// As above, with the hand grasps coming from `hand_stage` instead of PlanGrasps.
RobotGraspResult PlanRobotGrasps(const scene::SceneModel& scene, const scene::SceneState& state, int robot,
                                 const SceneGraspTarget& target, const GraspPlannerOptions& options,
                                 const StopToken& stop, const HandStage& hand_stage);

/// Plans grasps of scene object `object` for scene robot `robot` in `state`.
/// Candidates come from PlanGrasps on the object in its current pose with the
/// scene's other bodies as obstacles; each is then placed on the robot in
/// candidate order (deterministic). `options.max_grasps` robot grasps at most.
RobotGraspResult PlanRobotGrasps(const scene::SceneModel& scene, const scene::SceneState& state, int robot,
                                 int object, const GraspPlannerOptions& options, const StopToken& stop = {});

}  // namespace imap::grasp
