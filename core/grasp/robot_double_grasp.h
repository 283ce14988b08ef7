#pragma once
/// @file
/// Double grasps for two scene robots (thesis 4.6, algorithm 16): the second entity is another
/// robot or the human model (a robot of the scene with a human_hand). Each hand grasp is placed
/// on its robot (RobotGraspStage: base, arm IK, collision, fingertip placement) and the pair is
/// kept only when the two whole robots, at their grasp configurations, do not collide.

#include <optional>
#include <string>

#include "core/grasp/nonconvex_planner.h"
#include "core/grasp/robot_grasp.h"

namespace imap::grasp {

/// Two robot grasps on different components of one scene object.
struct RobotDoubleGrasp {
  RobotGrasp first;
  RobotGrasp second;
  int first_node = -1;   ///< components (decomposition tree nodes)
  int second_node = -1;
  double quality = 0.0;  ///< min of the two totals
};

/// Outcome of PlanRobotDoubleGrasps.
struct RobotDoubleGraspResult {
  GraspPlanStatus status = GraspPlanStatus::kNoGrasp;
  std::string reason;
  std::optional<RobotDoubleGrasp> grasp;
  DoubleGraspResult hands;          ///< the double-grasp search (tries, pairs, components)
  RobotGraspStats first_stats, second_stats;
  int robots_colliding = 0;         ///< pairs rejected because the two robots collide
};

/// Algorithm 16 for robots `first` and `second` of `scene` on `target` (decomposed as
/// `decomposition`, in the object frame). Deterministic. Throws InvalidArgument for bad indices
/// or first == second.
RobotDoubleGraspResult PlanRobotDoubleGrasps(const scene::SceneModel& scene, const scene::SceneState& state,
                                             int first, int second, const SceneGraspTarget& target,
                                             const decomposition::DecompositionResult& decomposition,
                                             const DoubleGraspOptions& options, const StopToken& stop = {});

}  // namespace imap::grasp
