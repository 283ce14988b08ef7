#pragma once
/// @file
/// Forward kinematics of every link and geometric Jacobians (Model / Data split: the
/// RobotModel is shared, RobotData is per-thread scratch; no allocation per call).

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <vector>

#include "core/robot/robot_model.h"

namespace imap::robot {

/// 6 x n Jacobian: rows 0-2 linear velocity [m/s], rows 3-5 angular velocity [rad/s],
/// both in the world frame W, per unit rate of each configuration entry.
using Matrix6Xd = Eigen::Matrix<double, 6, Eigen::Dynamic>;

/// Per-thread kinematic scratch for one RobotModel.
struct RobotData {
  /// Sized for `model`; allocation happens here only.
  explicit RobotData(const RobotModel& model);

  /// Pose of every link frame L in the world W after CalcForwardKinematics, by link index.
  std::vector<Eigen::Isometry3d> X_WL;
  /// Pose of every joint frame J (before its motion) in W, by joint index.
  std::vector<Eigen::Isometry3d> X_WJ;
  /// The mount pose X_WM of the last CalcForwardKinematics call.
  Eigen::Isometry3d X_WM = Eigen::Isometry3d::Identity();
  /// Joint values after mimic resolution (single-DOF joints), by joint index.
  std::vector<double> joint_value;
  /// Jacobian scratch, 6 x num_q.
  Matrix6Xd jacobian;
};

/// Mobile-base pose Planar(x, y, yaw): translation (x, y, 0), rotation yaw about +Z.
Eigen::Isometry3d PlanarPose(double x, double y, double yaw);

/// Computes data.X_WL for every link at configuration q (size num_q(), checked). The root
/// link's pose is X_WM * Planar(q_base) for a mobile base, X_WM otherwise, where X_WM is the
/// robot's mount in the world (the scene's base pose for a fixed robot). Cost O(links).
void CalcForwardKinematics(const RobotModel& model, const Eigen::VectorXd& q, RobotData& data,
                           const Eigen::Isometry3d& X_WM = Eigen::Isometry3d::Identity());

/// Pose of the sidecar's tool frame T in W from data after CalcForwardKinematics.
Eigen::Isometry3d CalcToolPose(const RobotModel& model, const RobotData& data);

/// Geometric Jacobian of the point P fixed on `link` (p_LP in the link frame) after
/// CalcForwardKinematics: twist [v_WP; w_WL] = J * qdot, written into J (resized to
/// 6 x num_q only if needed; columns of entries that do not move the link are zero).
/// Throws imap::InvalidArgument for a bad link index.
void CalcJacobian(const RobotModel& model, const RobotData& data, int link,
                  const Eigen::Vector3d& p_LP, Matrix6Xd& J);

}  // namespace imap::robot
