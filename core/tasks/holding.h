#pragma once
/// @file
/// A robot holding an object: the grasp as a closure constraint between the robot's tool
/// frame T and the object frame O (thesis 2.1.8, 2.3.1: the grasped object becomes part of
/// the robot), the collision test of a holding configuration, and the search for one at a
/// given object pose (base placement in the reachable zone + arm IK,
/// robot::FindReachingConfiguration). Used by compatibility, regrasping and the loop generator.

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstdint>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "core/common/stop_token.h"
#include "core/grasp/robot_grasp.h"
#include "core/robot/ik_analytic.h"
#include "core/robot/kinematics.h"
#include "core/robot/reach.h"
#include "core/scene/collision_checker.h"
#include "core/scene/scene_model.h"
#include "core/tasks/operator.h"

namespace imap::tasks {

/// A grasp of one robot on one object as a rigid closure constraint.
struct HeldGrasp {
  Eigen::Isometry3d X_OT = Eigen::Isometry3d::Identity();  ///< tool frame T in the object frame O
  /// Hand configuration entries (index into the robot's configuration, value [rad or m]),
  /// e.g. the fingers closed onto the object.
  std::vector<std::pair<int, double>> hand_q;
  int id = -1;  ///< caller's label (e.g. index in a grasp list)
  /// Direction in T along which the hand moves onto the object (+Z_G of the grasp frame,
  /// thesis 3.3.1), for the straight approach and retreat motions; unit length.
  Eigen::Vector3d approach_T = Eigen::Vector3d::UnitZ();
};

/// The HeldGrasp of a planned robot grasp: X_OT = X_WO^-1 * X_WT and the values of every
/// configuration entry that moves an end-effector link but not the tool link (the fingers).
/// `X_WO` is the object pose the grasp was planned at; approach_T is +Z_G in T.
HeldGrasp MakeHeldGrasp(const robot::RobotModel& model, const Eigen::Isometry3d& X_WO, const grasp::RobotGrasp& grasp,
                        int id = -1);

/// Writes the grasp's hand entries into q.
void ApplyHand(const HeldGrasp& grasp, Eigen::VectorXd& q);

/// Pose of the object held with `grasp` by robot `robot` at configuration q (FK of the tool).
Eigen::Isometry3d CalcHeldObjectPose(const scene::SceneModel& scene, int robot, const HeldGrasp& grasp,
                                     const Eigen::VectorXd& q, robot::RobotData& data);

/// Per-thread scratch for one robot of a scene: FK, collision objects, the arm's analytic IK.
struct HoldingData {
  HoldingData(const scene::SceneModel& scene, int robot);
  int robot;
  robot::RobotData kinematics;
  scene::CollisionData collision;
  std::optional<robot::SphericalWristIk> ik;  ///< when the arm is analytic
  scene::SceneState scratch;                  ///< the state with the object attached
  /// The arm's reach, computed once (robot::CalcArmReach; numeric arms: 2000 FK samples
  /// from a fixed seed) and given to every FindHoldingConfiguration.
  robot::ArmReach reach;
};

/// Attaches `object` to the tool link of `robot` in `state` with the grasp's X_LO = X_LT X_OT^-1.
void AttachHeld(const scene::SceneModel& scene, scene::SceneState& state, int robot, int object,
                const HeldGrasp& grasp);

/// True when robot `robot` at q, holding `object` (already attached to it in `held_state`,
/// e.g. with AttachHeld), collides: the robot's links with the environment, the movable
/// objects, the other robots (at their held_state configurations) and itself; the object with
/// the movable objects, the other robots and the robot's links except the end-effector's
/// (the hand touches it). The object against the environment is NOT tested here (it does not
/// depend on q): see IsHeldObjectClear.
bool IsHoldingInCollision(const scene::SceneModel& scene, const scene::SceneState& held_state, int robot,
                          const Eigen::VectorXd& q, scene::CollisionData& data);

/// True when `object` at X_WO is clear of the environment: touching at most `support_body`
/// (an environment body index, -1 for none) and, lifted by `clearance` [m] (when > 0),
/// touching no environment body at all. Robots and other objects are not tested.
/// Builds its FCL query objects per call (no per-thread scratch needed; called once per pose).
bool IsHeldObjectClear(const scene::SceneModel& scene, int object, const Eigen::Isometry3d& X_WO, int support_body,
                       double clearance);

/// Settings of FindHoldingConfiguration.
struct HoldingOptions {
  robot::ReachOptions reach;  ///< base samples, side-on, numeric IK
  double clearance = 1e-3;    ///< see IsHeldObjectClear [m]
  /// Polled before each base placement (each an IK solve); once it fires the search ends
  /// with flag kStopped. The default never stops.
  StopToken stop;
};

/// Result of FindHoldingConfiguration.
struct HoldingResult {
  OperatorStatus status;
  Eigen::VectorXd q;  ///< full configuration when found
  int base_samples = 0;
  int ik_solutions = 0;
};

/// A collision-free configuration of robot `robot` holding `object` at X_WO with `grasp`:
/// tool at X_WO * X_OT (base placement + arm IK, the hand entries from the grasp; the other
/// entries from state.q[robot]), object clear of the environment (touching only
/// `support_body`, -1: none) and everything as in IsHoldingInCollision. `object` must not be
/// attached in `state`. Flags: kInCollision when the object pose itself collides,
/// kUnreachable when no IK solution exists, kInCollision when all collide.
HoldingResult FindHoldingConfiguration(const scene::SceneModel& scene, const scene::SceneState& state, int object,
                                       const HeldGrasp& grasp, const Eigen::Isometry3d& X_WO, int support_body,
                                       HoldingData& data, Rng& rng, const HoldingOptions& options = {});

/// Environment body index of the support at `support` (scene.supports()), -1 when it has none
/// or support < 0.
int SupportBody(const scene::SceneModel& scene, int support);

}  // namespace imap::tasks
