#pragma once
/// @file
/// Whole-robot reach (thesis 3.2.1, fig. 3.2): place the mobile base in the grasp reachable
/// zone (GRZ) -- the annulus around the object's centre whose radii come from the arm's
/// minimal and maximal reach -- facing the object or side-on, then solve the arm IK.

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <functional>
#include <string>

#include "core/common/rng.h"
#include "core/robot/ik_analytic.h"
#include "core/robot/ik_numeric.h"
#include "core/robot/kinematics.h"
#include "core/robot/robot_model.h"

namespace imap::robot {

/// Distance from the arm's reach centre C to the tool origin over the arm's joint ranges [m].
struct ArmReach {
  double min = 0.0;
  double max = 0.0;
  /// C in the arm base frame B: the shoulder point (analytic arm) or the first arm joint's origin.
  Eigen::Vector3d p_BC = Eigen::Vector3d::Zero();
};

/// Arm reach: exact wrist-centre shell plus the wrist-to-tool length for an analytic arm;
/// otherwise the extremes over `samples` random arm configurations drawn from `rng`.
ArmReach CalcArmReach(const RobotModel& model, Rng& rng, int samples = 2000);

/// Exact arm reach of an analytic arm from its solver (no sampling, no allocation).
ArmReach CalcArmReach(const SphericalWristIk& ik);

/// Settings of FindReachingConfiguration.
struct ReachOptions {
  int max_base_samples = 300;   ///< base placements tried
  bool allow_side_on = true;    ///< also try the base at +-90 deg to the object direction
  NumericIkOptions numeric;     ///< for arms without an analytic solver
};

/// Returns true when a full configuration is acceptable (e.g. collision-free).
using ConfigurationFilter = std::function<bool(const Eigen::VectorXd& q)>;

/// Result of FindReachingConfiguration.
struct ReachResult {
  bool found = false;
  Eigen::VectorXd q;        ///< full configuration (base + arm + hand) when found
  int base_samples = 0;     ///< placements tried
  int ik_solutions = 0;     ///< arm IK solutions examined
  std::string reason;       ///< why nothing was found
};

/// Finds a full configuration whose tool frame is at X_WT. For a mobile base, samples base
/// poses with the arm base at horizontal distance r from p_WO (object centre, W) with r in
/// the GRZ annulus, within the base bounds; for a fixed base, solves the arm IK only.
/// Entries outside the base and arm keep their values from `q_start`. Among the arm
/// solutions the one closest to q_start that passes `filter` is taken. `ik` may be null
/// (numeric IK is used then). Expected failure is a status (found == false, reason).
ReachResult FindReachingConfiguration(const RobotModel& model, const SphericalWristIk* ik,
                                      const Eigen::Isometry3d& X_WT, const Eigen::Vector3d& p_WO,
                                      const Eigen::VectorXd& q_start, RobotData& data, Rng& rng,
                                      const ReachOptions& options = {}, const ConfigurationFilter& filter = {},
                                      const Eigen::Isometry3d& X_WM = Eigen::Isometry3d::Identity());

}  // namespace imap::robot
