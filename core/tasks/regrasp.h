#pragma once
/// @file
/// Regrasping through a manipulation graph (thesis 2.1.7 and 1.2; Alami, Siméon, Laumond
/// 1989/1994; operator RG_op of table 2.1). Nodes are (object placement, grasp) pairs for
/// which a collision-free robot configuration holding the object exists -- the discrete
/// GRASP ∩ PLACEMENT of the thesis. Transfer edges join two placements with the same grasp
/// (the robot carries the object); transit edges join two grasps at the same placement (the
/// object rests while the robot lets go and grasps again). A breadth-first search from the
/// pick placement (any grasp) to the place pose gives the sequence with fewest motions.
/// Path planning between the configurations is not done here: the caller plans the transit
/// and transfer paths between consecutive steps.

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstdint>
#include <vector>

#include "core/common/stop_token.h"
#include "core/tasks/compatibility.h"
#include "core/tasks/holding.h"
#include "core/tasks/operator.h"
#include "core/tasks/stable_placements.h"

namespace imap::tasks {

/// Input of PlanRegrasp.
struct RegraspProblem {
  int object = -1;
  std::vector<HeldGrasp> grasps;        ///< candidate grasps of data.robot, e.g. from PlanRobotGrasps
  ObjectPose pick;                      ///< where the object is now
  ObjectPose place;                     ///< where it must end
  std::vector<Placement> intermediate;  ///< candidate intermediate placements (SamplePlacements)
};

/// Settings of PlanRegrasp.
struct RegraspOptions {
  HoldingOptions holding;
  std::uint64_t seed = 1;  ///< node (p, g) draws from stream Derive(seed, p * grasps + g)
};

/// How the robot arrived at a step from the previous one.
enum class RegraspMove {
  kStart,     ///< first step: grasp the object at the pick pose
  kTransfer,  ///< carried the object to a new placement with the same grasp
  kTransit,   ///< released the object and grasped it again differently
};

/// One node of the found sequence.
struct RegraspStep {
  RegraspMove move = RegraspMove::kStart;
  /// Placement index: 0 the pick pose, 1 the place pose, 2 + i problem.intermediate[i].
  int placement = 0;
  Eigen::Isometry3d X_WO = Eigen::Isometry3d::Identity();  ///< object pose at this step
  int support = -1;                                        ///< support it rests on there
  int grasp = -1;                                          ///< index into problem.grasps
  Eigen::VectorXd q;  ///< robot configuration holding the object at X_WO with that grasp
};

/// Result of PlanRegrasp.
struct RegraspResult {
  OperatorStatus status;
  std::vector<RegraspStep> steps;  ///< from the pick to the place pose
  int nodes_tested = 0;            ///< (placement, grasp) pairs evaluated
  int nodes_valid = 0;             ///< of which had a holding configuration
  /// Intermediate placements used by the sequence (0: a grasp compatible with both poses).
  int intermediate_placements() const;
};

/// Searches the manipulation graph lazily (nodes evaluated with FindHoldingConfiguration as
/// the breadth-first search reaches them, memoised). Flags: kSuccess; kUnreachable when no
/// grasp can hold the object at the pick pose or none at the place pose; kNoSolution when
/// both have grasps but no sequence joins them; kStopped. Throws imap::InvalidArgument for
/// an empty grasp list or a bad object index.
RegraspResult PlanRegrasp(const scene::SceneModel& scene, const scene::SceneState& state, const RegraspProblem& problem,
                          HoldingData& data, const RegraspOptions& options = {}, const StopToken& stop = {});

}  // namespace imap::tasks
