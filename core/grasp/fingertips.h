#pragma once

// Where a robot's real fingertips are, against the hand model's planned tips: the robot
// stage closes the robot's fingers until they touch (thesis 3.6), and a finger whose other
// parts touch first stops short of its planned contact. Such a grasp's contacts and quality
// would describe a grasp the robot does not make.

#include <Eigen/Geometry>

#include <span>
#include <utility>
#include <vector>

#include "core/robot/robot_model.h"

namespace imap::grasp {

/// A finger joint of a robot's hand, as the robot stage closes it (thesis 3.6: from open).
struct RobotFingerJoint {
  int joint = -1;  ///< index into RobotModel::joints()
  int q = -1;      ///< configuration index
  double open = 0.0, closed = 0.0;
};

/// The joints of a robot's end-effector. gripper3: the sidecar's opening joint, open at its
/// upper limit. Multi-finger hands: every single-DOF, non-mimic joint that moves an
/// end-effector link and not the tool link (a wrist joint carrying a hand link is the arm's),
/// open at the limit nearest zero (straight fingers); a joint named "*spread*" is the spread.
struct RobotHandJoints {
  std::vector<RobotFingerJoint> fingers;
  int spread_joint = -1;
  int spread_q = -1;
};
RobotHandJoints FindRobotHandJoints(const robot::RobotModel& model);

/// One fingertip of a robot: sphere collision shape `shape` of link `link`.
struct RobotFingertip {
  int link = -1;
  int shape = -1;
};

/// The robot's fingertips: every sphere collision shape of a link that one of the finger
/// joints `finger_q` (configuration indices) moves, mimic-coupled links included (jido: the
/// left finger's two tips and the right finger's one; a Barrett or human hand: one per
/// finger), in link then shape order.
std::vector<RobotFingertip> FindRobotFingertips(const robot::RobotModel& model, std::span<const int> finger_q);

/// The largest distance [m] from a planned fingertip centre (`tips_O`, object frame O) to the
/// nearest of the robot's fingertip centres, with the links at `X_WL` (world frame, e.g.
/// robot::RobotData::X_WL after forward kinematics) and the object at X_WO. +inf when the
/// robot has no fingertip.
double CalcFingertipGap(const robot::RobotModel& model, std::span<const RobotFingertip> fingertips,
                        std::span<const Eigen::Isometry3d> X_WL, const Eigen::Isometry3d& X_WO,
                        std::span<const Eigen::Vector3d> tips_O);

}  // namespace imap::grasp
