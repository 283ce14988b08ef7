#include "core/robot/kinematics.h"

#include <fmt/format.h>

#include <cmath>

#include "core/common/check.h"
#include "core/robot/json_fields.h"

namespace imap::robot {
namespace {

/// Two unit vectors spanning the plane normal to `n`.
void PlaneBasis(const Eigen::Vector3d& n, Eigen::Vector3d& e1, Eigen::Vector3d& e2) {
  e1 = (std::abs(n.x()) < 0.9 ? Eigen::Vector3d::UnitX() : Eigen::Vector3d::UnitY());
  e1 = (e1 - n * n.dot(e1)).normalized();
  e2 = n.cross(e1);
}

}  // namespace

RobotData::RobotData(const RobotModel& model)
    : X_WL(static_cast<std::size_t>(model.num_links()), Eigen::Isometry3d::Identity()),
      X_WJ(static_cast<std::size_t>(model.num_joints()), Eigen::Isometry3d::Identity()),
      joint_value(static_cast<std::size_t>(model.num_joints()), 0.0),
      jacobian(Matrix6Xd::Zero(6, model.num_q())) {}

Eigen::Isometry3d PlanarPose(double x, double y, double yaw) {
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  const double c = std::cos(yaw), s = std::sin(yaw);
  X.linear() << c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 1.0;
  X.translation() = Eigen::Vector3d(x, y, 0.0);
  return X;
}

void CalcForwardKinematics(const RobotModel& model, const Eigen::VectorXd& q, RobotData& data,
                           const Eigen::Isometry3d& X_WM) {
  IMAP_CHECK_ARG(q.size() == model.num_q(),
                 fmt::format("CalcForwardKinematics: robot '{}' configuration must have {} entries, got {}",
                             model.name(), model.num_q(), q.size()));
  IMAP_CHECK_ARG(static_cast<int>(data.X_WL.size()) == model.num_links(),
                 fmt::format("CalcForwardKinematics: RobotData sized for {} links, robot '{}' has {}",
                             data.X_WL.size(), model.name(), model.num_links()));
  data.X_WM = X_WM;
  data.X_WL[0] = model.num_base_q() == 3 ? X_WM * PlanarPose(q[0], q[1], q[2]) : X_WM;
  const std::vector<Joint>& joints = model.joints();
  for (std::size_t j = 0; j < joints.size(); ++j) {
    const Joint& joint = joints[j];
    Eigen::Isometry3d& X_WJ = data.X_WJ[j];
    X_WJ = data.X_WL[static_cast<std::size_t>(joint.parent_link)] * joint.X_PJ;
    Eigen::Isometry3d& X_WC = data.X_WL[static_cast<std::size_t>(joint.child_link)];
    double value = 0.0;
    if (joint.q_index >= 0) value = q[joint.q_index];
    if (joint.mimic_q_index >= 0) value = joint.mimic_multiplier * q[joint.mimic_q_index] + joint.mimic_offset;
    data.joint_value[j] = value;
    switch (joint.type) {
      case JointType::kFixed:
        X_WC = X_WJ;
        break;
      case JointType::kRevolute:
      case JointType::kContinuous:
        X_WC.translation() = X_WJ.translation();
        X_WC.linear() = X_WJ.linear() * Eigen::AngleAxisd(value, joint.axis_J).toRotationMatrix();
        break;
      case JointType::kPrismatic:
        X_WC.linear() = X_WJ.linear();
        X_WC.translation() = X_WJ.translation() + X_WJ.linear() * (joint.axis_J * value);
        break;
      case JointType::kPlanar: {
        Eigen::Vector3d e1, e2;
        PlaneBasis(joint.axis_J, e1, e2);
        const int i = joint.q_index;
        Eigen::Isometry3d X_JC = Eigen::Isometry3d::Identity();
        X_JC.translation() = e1 * q[i] + e2 * q[i + 1];
        X_JC.linear() = Eigen::AngleAxisd(q[i + 2], joint.axis_J).toRotationMatrix();
        X_WC = X_WJ * X_JC;
        break;
      }
      case JointType::kFloating: {
        const int i = joint.q_index;
        Eigen::Isometry3d X_JC = Eigen::Isometry3d::Identity();
        X_JC.translation() = Eigen::Vector3d(q[i], q[i + 1], q[i + 2]);
        X_JC.linear() = json::RotationFromRpy(q[i + 3], q[i + 4], q[i + 5]);
        X_WC = X_WJ * X_JC;
        break;
      }
    }
  }
}

Eigen::Isometry3d CalcToolPose(const RobotModel& model, const RobotData& data) {
  const ToolFrame& tool = model.description().tool;
  IMAP_CHECK_ARG(!tool.link.empty(), fmt::format("robot '{}' has no tool frame (sidecar tool_frame / arm)",
                                                 model.name()));
  const int l = *model.FindLink(tool.link);
  return data.X_WL[static_cast<std::size_t>(l)] * tool.X_LT;
}

void CalcJacobian(const RobotModel& model, const RobotData& data, int link, const Eigen::Vector3d& p_LP,
                  Matrix6Xd& J) {
  IMAP_CHECK_ARG(link >= 0 && link < model.num_links(),
                 fmt::format("CalcJacobian: link index {} out of range [0, {})", link, model.num_links()));
  if (J.cols() != model.num_q()) J.resize(6, model.num_q());
  J.setZero();
  const Eigen::Vector3d p_WP = data.X_WL[static_cast<std::size_t>(link)] * p_LP;
  const std::vector<Joint>& joints = model.joints();
  for (int l = link; l > 0;) {
    const int j = model.links()[static_cast<std::size_t>(l)].parent_joint;
    const Joint& joint = joints[static_cast<std::size_t>(j)];
    const Eigen::Isometry3d& X_WJ = data.X_WJ[static_cast<std::size_t>(j)];
    const Eigen::Vector3d w = X_WJ.linear() * joint.axis_J;
    const int col = joint.q_index >= 0 ? joint.q_index : joint.mimic_q_index;
    const double scale = joint.q_index >= 0 ? 1.0 : joint.mimic_multiplier;
    switch (joint.type) {
      case JointType::kFixed:
        break;
      case JointType::kRevolute:
      case JointType::kContinuous:
        if (col >= 0) {
          J.block<3, 1>(0, col) += scale * w.cross(p_WP - X_WJ.translation());
          J.block<3, 1>(3, col) += scale * w;
        }
        break;
      case JointType::kPrismatic:
        if (col >= 0) J.block<3, 1>(0, col) += scale * w;
        break;
      case JointType::kPlanar: {
        Eigen::Vector3d e1, e2;
        PlaneBasis(joint.axis_J, e1, e2);
        const Eigen::Vector3d o = data.X_WL[static_cast<std::size_t>(joint.child_link)].translation();
        J.block<3, 1>(0, col) = X_WJ.linear() * e1;
        J.block<3, 1>(0, col + 1) = X_WJ.linear() * e2;
        J.block<3, 1>(0, col + 2) = w.cross(p_WP - o);
        J.block<3, 1>(3, col + 2) = w;
        break;
      }
      case JointType::kFloating: {
        const Eigen::Matrix3d& R = X_WJ.linear();
        for (int k = 0; k < 3; ++k) J.block<3, 1>(0, col + k) = R.col(k);
        break;
      }
    }
    // Floating joints handled after the switch to keep the Euler-rate code readable.
    if (joint.type == JointType::kFloating) {
      // Recover the rpy of the joint motion from the child rotation relative to J.
      const Eigen::Matrix3d R_JC = X_WJ.linear().transpose() * data.X_WL[static_cast<std::size_t>(joint.child_link)].linear();
      const double yaw = std::atan2(R_JC(1, 0), R_JC(0, 0));
      const double pitch = std::asin(std::clamp(-R_JC(2, 0), -1.0, 1.0));
      const Eigen::Matrix3d Rz = Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
      const Eigen::Matrix3d RzRy = Rz * Eigen::AngleAxisd(pitch, Eigen::Vector3d::UnitY()).toRotationMatrix();
      const Eigen::Vector3d o = data.X_WL[static_cast<std::size_t>(joint.child_link)].translation();
      const Eigen::Vector3d axes[3] = {X_WJ.linear() * RzRy.col(0), X_WJ.linear() * Rz.col(1),
                                       X_WJ.linear().col(2)};
      for (int k = 0; k < 3; ++k) {
        J.block<3, 1>(0, col + 3 + k) = axes[k].cross(p_WP - o);
        J.block<3, 1>(3, col + 3 + k) = axes[k];
      }
    }
    l = joint.parent_link;
  }
  if (model.num_base_q() == 3) {
    // Base entries: x, y along the mount's axes; yaw about the mount's z through the root origin.
    const Eigen::Matrix3d& R_WM = data.X_WM.linear();
    const Eigen::Vector3d z = R_WM.col(2);
    J.block<3, 1>(0, 0) = R_WM.col(0);
    J.block<3, 1>(0, 1) = R_WM.col(1);
    J.block<3, 1>(0, 2) = z.cross(p_WP - data.X_WL[0].translation());
    J.block<3, 1>(3, 2) = z;
  }
}

}  // namespace imap::robot
