#pragma once
/// @file
/// A multi-finger hand model read off a robot's kinematics, so that the hand stage plans the
/// contacts the robot's own fingers make (thesis 3.2.1: the grasp is planned for the robot's
/// hand). The sidecar's link lengths describe the finger only roughly; the URDF decides
/// where the palm, the knuckles and the fingertips are.

#include "core/grasp/fingertips.h"
#include "core/grasp/multi_finger.h"
#include "core/robot/robot_model.h"

#include <vector>

namespace imap::grasp {

/// The hand model of `model`'s end-effector in its tool frame (H = T: the palm plane is the
/// tool frame's XY plane, Z_H its approach axis). Each finger joint of FindRobotHandJoints
/// becomes one CoupledFinger named after the joint: its chain is the revolute joints from it to
/// its fingertip sphere, all driven by it (mimic joints give the couplings, tau of eq. 3.9 and
/// 3.19), their axes parallel and in the palm plane; theta is the finger's closing angle, 0 at
/// the joint's zero and growing from open to closed (theta = +-q). The spread joint, when one
/// turns a finger, must turn it about an axis along Z_H. The hand's collision shapes (less the
/// fingertip spheres) are kept in `shapes` (cylinders and meshes as the boxes round them: a
/// little larger, never smaller). `nominal` supplies the type and the palm and sweep settings.
/// Throws InvalidArgument, naming the finger, for a hand this model cannot describe, or when
/// the fitted fingertips or shapes differ from the robot's by more than 1e-9 m at any of the
/// sampled finger and spread values.
MultiFingerHandModel FitMultiFingerHand(const robot::RobotModel& model, const MultiFingerHandModel& nominal);

/// The collision shapes of a gripper3 robot's hand, fingertip spheres excluded, for
/// Gripper3BodyModel::shapes: the palm's in the tool frame, each finger's relative to its
/// fingertips (the finger link with two tip spheres carries planned tips 0 and 1, the other tip
/// 2). Throws InvalidArgument when the hand is not such a gripper or a finger turns as it opens.
std::vector<HandShape> FitGripper3Shapes(const robot::RobotModel& model);

}  // namespace imap::grasp
