#pragma once
/// @file
/// Closed-form inverse kinematics of a 6R arm with a spherical wrist (PA10-like), returning
/// every solution within the joint limits. Product-of-exponentials form and Paden-Kahan
/// subproblems 1-3 (Murray, Li, Sastry, "A Mathematical Introduction to Robotic
/// Manipulation", 1994, sec. 3.3). Needed by the random loop generator of thesis ch. 2,
/// which samples the passive part of a closed chain and needs all its IK solutions.
///
/// Requirements on the arm chain (checked at construction): exactly six revolute or
/// continuous joints between arm.base_link and arm.tip_link (fixed joints allowed, no mimic),
/// joint axes 1 and 2 intersect, axes 4, 5 and 6 meet in one point (the wrist centre),
/// and the tool link is the tip link or rigidly attached to it.
///
/// Per pose: at most 2 (elbow, subproblem 3) x 2 (shoulder, subproblem 2) x 2 (wrist,
/// subproblem 2) = 8 distinct solutions modulo 2 pi; a joint whose range exceeds 2 pi adds
/// its aliases q +- 2 pi that are within limits.

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <array>

#include "core/robot/robot_model.h"

namespace imap::robot {

/// A 6-vector of arm joint values [rad].
using Vector6d = Eigen::Matrix<double, 6, 1>;

/// Fixed-capacity list of IK solutions (no allocation per query).
struct IkSolutions {
  static constexpr int kMaxSolutions = 64;
  std::array<Vector6d, kMaxSolutions> q;
  int count = 0;
};

/// The arm's geometry in the arm base frame B at zero joint values, extracted once.
class SphericalWristIk {
 public:
  /// Throws imap::InvalidArgument naming the robot and the failed requirement.
  explicit SphericalWristIk(const RobotModel& model);

  /// Configuration indices of the six arm joints, shoulder first.
  const std::array<int, 6>& q_indices() const { return q_indices_; }
  /// Index of arm.base_link (frame B).
  int base_link() const { return base_link_; }
  /// Tool pose in B at zero joint values.
  const Eigen::Isometry3d& X_BT0() const { return X_BT0_; }
  /// Distance from the shoulder point (axes 1 and 2) to the wrist centre: min and max over
  /// the elbow joint's range [m] (the wrist-centre workspace is the shell between them).
  double min_wrist_reach() const { return min_reach_; }
  double max_wrist_reach() const { return max_reach_; }
  /// Distance from the wrist centre to the tool origin [m].
  double wrist_to_tool() const { return wrist_to_tool_; }
  /// Shoulder point (intersection of axes 1 and 2) in B [m].
  const Eigen::Vector3d& p_BS() const { return p_S_; }

  /// Every solution q (6 arm joints) with FK(q) = X_BT (tool T in B) within the joint limits,
  /// written to `out`; returns out.count. Zero when the pose is out of reach.
  int Solve(const Eigen::Isometry3d& X_BT, IkSolutions& out) const;

  /// Tool pose in B for arm joint values q (product of exponentials).
  Eigen::Isometry3d CalcToolPose(const Vector6d& q) const;

 private:
  std::array<int, 6> q_indices_{};
  std::array<Eigen::Vector3d, 6> w_;  ///< unit axes in B at zero
  std::array<Eigen::Vector3d, 6> r_;  ///< a point on each axis in B at zero
  std::array<double, 6> lower_{}, upper_{};
  Eigen::Isometry3d X_BT0_ = Eigen::Isometry3d::Identity();
  Eigen::Vector3d p_S_ = Eigen::Vector3d::Zero();   ///< shoulder point
  Eigen::Vector3d p_W0_ = Eigen::Vector3d::Zero();  ///< wrist centre at zero
  Eigen::Vector3d p_axis6_ = Eigen::Vector3d::Zero();  ///< point on axis 6, not on axis 5
  Eigen::Vector3d p_off6_ = Eigen::Vector3d::Zero();   ///< point off axis 6
  int base_link_ = 0;
  double min_reach_ = 0.0, max_reach_ = 0.0, wrist_to_tool_ = 0.0;
};

}  // namespace imap::robot
