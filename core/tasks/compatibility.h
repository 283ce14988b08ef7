#pragma once
/// @file
/// Compatibility (thesis 2.1.8, operator CT_op of table 2.1): a grasp is compatible with a
/// pick pose and a place pose of an object when a collision-free configuration of the robot
/// holding the object with that grasp exists at both -- the grasp used as a closure
/// constraint for base placement + arm IK (holding.h).

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstdint>
#include <string>

#include "core/tasks/holding.h"
#include "core/tasks/operator.h"

namespace imap::tasks {

/// One object pose of a compatibility query.
struct ObjectPose {
  Eigen::Isometry3d X_WO = Eigen::Isometry3d::Identity();
  int support = -1;  ///< scene support the object rests on there (-1: none, e.g. held in the air)
};

/// Settings of CheckCompatibility.
struct CompatibilityOptions {
  HoldingOptions holding;
  std::uint64_t seed = 1;  ///< pick and place use derived streams of it
};

/// Which pose of the query failed.
enum class FailedPose { kNone, kPick, kPlace };

/// Result of CheckCompatibility.
struct CompatibilityResult {
  OperatorStatus status;  ///< kSuccess: compatible
  FailedPose failed = FailedPose::kNone;
  Eigen::VectorXd q_pick;   ///< holding configuration at the pick pose (when found)
  Eigen::VectorXd q_place;  ///< holding configuration at the place pose (when found)
  bool compatible() const { return status.ok(); }
};

/// Compatibility of `grasp` (robot data.robot on `object`) with `pick` and `place`: a
/// holding configuration at each (FindHoldingConfiguration in `state`, where `object` must not
/// be attached). The pick is tried first; a failure there skips the place. Deterministic for
/// options.seed.
CompatibilityResult CheckCompatibility(const scene::SceneModel& scene, const scene::SceneState& state, int object,
                                       const HeldGrasp& grasp, const ObjectPose& pick, const ObjectPose& place,
                                       HoldingData& data, const CompatibilityOptions& options = {});

}  // namespace imap::tasks
