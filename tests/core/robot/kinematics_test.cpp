#include "core/robot/kinematics.h"

#include <gtest/gtest.h>

#include "robot_test_util.h"

namespace imap::robot {
namespace {

using testing::LoadBundled;

int Q(const RobotModel& m, const char* name) { return *m.FindQ(name); }

TEST(KinematicsTest, JidoToolAtZeroIsStraightUpAboveTheMount) {
  const auto jido = LoadBundled("jido");
  RobotData data(*jido);
  Eigen::VectorXd q = Eigen::VectorXd::Zero(jido->num_q());
  CalcForwardKinematics(*jido, q, data);
  // Mount (0.2, 0, 0.6) + 0.317 + 0.45 + 0.48 + 0.07 (flange) + 0.12 (tool on the palm).
  const Eigen::Isometry3d X_WT = CalcToolPose(*jido, data);
  EXPECT_TRUE(X_WT.translation().isApprox(Eigen::Vector3d(0.2, 0.0, 0.6 + 0.317 + 0.45 + 0.48 + 0.07 + 0.12), 1e-12));
  EXPECT_TRUE(X_WT.linear().isIdentity(1e-12));
}

TEST(KinematicsTest, JidoHandComputedPoseWithBaseShoulderAndElbow) {
  const auto jido = LoadBundled("jido");
  RobotData data(*jido);
  Eigen::VectorXd q = Eigen::VectorXd::Zero(jido->num_q());
  q[0] = 1.0;
  q[1] = 2.0;
  q[2] = M_PI_2;                        // base facing +y
  q[Q(*jido, "arm_joint2")] = M_PI_2;   // upper arm horizontal along the base's +x
  q[Q(*jido, "arm_joint3")] = -M_PI_2;  // forearm back up
  CalcForwardKinematics(*jido, q, data);
  // In the base frame: shoulder at (0.2, 0, 0.917); elbow at (0.2 + 0.45, 0, 0.917);
  // tool 0.48 + 0.07 + 0.12 above the elbow, pointing up. Base yaw 90 deg maps x -> y.
  const Eigen::Vector3d p_BT(0.65, 0.0, 0.917 + 0.67);
  const Eigen::Vector3d expected(1.0 - p_BT.y(), 2.0 + p_BT.x(), p_BT.z());
  const Eigen::Isometry3d X_WT = CalcToolPose(*jido, data);
  EXPECT_TRUE(X_WT.translation().isApprox(expected, 1e-12)) << X_WT.translation().transpose();
  // Tool z up; tool x = base x rotated by 90 deg about z, then rotated by 0 net about y.
  EXPECT_TRUE(X_WT.linear().col(2).isApprox(Eigen::Vector3d::UnitZ(), 1e-12));
  EXPECT_TRUE(X_WT.linear().col(0).isApprox(Eigen::Vector3d::UnitY(), 1e-12));
}

TEST(KinematicsTest, MountPoseIsPrependedAndMimicFingerMirrors) {
  const auto jido = LoadBundled("jido");
  RobotData data(*jido);
  Eigen::VectorXd q = Eigen::VectorXd::Zero(jido->num_q());
  q[Q(*jido, "gripper_joint")] = 0.03;
  Eigen::Isometry3d X_WM = Eigen::Isometry3d::Identity();
  X_WM.translation() = Eigen::Vector3d(0, 0, 0.5);
  CalcForwardKinematics(*jido, q, data, X_WM);
  const int left = *jido->FindLink("gripper_finger_left");
  const int right = *jido->FindLink("gripper_finger_right");
  EXPECT_NEAR(data.X_WL[static_cast<std::size_t>(left)].translation().y(), 0.04, 1e-12);
  EXPECT_NEAR(data.X_WL[static_cast<std::size_t>(right)].translation().y(), -0.04, 1e-12);
  EXPECT_NEAR(data.X_WL[0].translation().z(), 0.5, 1e-15);
}

TEST(KinematicsTest, JacobianMatchesFiniteDifferences) {
  Rng rng(7);
  for (const char* name : {"jido", "jido_barrett", "human"}) {
    const auto m = LoadBundled(name);
    RobotData data(*m);
    const int tip = m->GetLink(m->description().tool.link, "tool");
    const Eigen::Vector3d p_LP = m->description().tool.X_LT.translation();
    for (int trial = 0; trial < 20; ++trial) {
      const Eigen::VectorXd q = testing::RandomConfiguration(*m, rng);
      CalcForwardKinematics(*m, q, data);
      Matrix6Xd J;
      CalcJacobian(*m, data, tip, p_LP, J);
      const Eigen::Isometry3d X0 = data.X_WL[static_cast<std::size_t>(tip)];
      constexpr double h = 1e-6;
      for (int i = 0; i < m->num_q(); ++i) {
        Eigen::VectorXd qp = q;
        qp[i] += h;
        CalcForwardKinematics(*m, qp, data);
        const Eigen::Isometry3d X1 = data.X_WL[static_cast<std::size_t>(tip)];
        const Eigen::Vector3d v = (X1 * p_LP - X0 * p_LP) / h;
        const Eigen::AngleAxisd aa(X1.linear() * X0.linear().transpose());
        const Eigen::Vector3d w = aa.axis() * aa.angle() / h;
        EXPECT_TRUE((J.block<3, 1>(0, i) - v).norm() < 1e-5) << name << " entry " << m->q_name(i);
        EXPECT_TRUE((J.block<3, 1>(3, i) - w).norm() < 1e-5) << name << " entry " << m->q_name(i);
      }
    }
  }
}

TEST(KinematicsTest, WrongSizesAreRejected) {
  const auto jido = LoadBundled("jido");
  const auto human = LoadBundled("human");
  RobotData data(*jido);
  EXPECT_THROW(CalcForwardKinematics(*jido, Eigen::VectorXd::Zero(2), data), InvalidArgument);
  EXPECT_THROW(CalcForwardKinematics(*human, human->NeutralConfiguration(), data), InvalidArgument);
  Matrix6Xd J;
  EXPECT_THROW(CalcJacobian(*jido, data, 99, Eigen::Vector3d::Zero(), J), InvalidArgument);
}

}  // namespace
}  // namespace imap::robot
