#include "core/grasp/fingertips.h"

#include <gtest/gtest.h>

#include "core/robot/kinematics.h"
#include "core/scene/scene_file.h"
#include "test_support.h"

namespace imap::grasp {
namespace {

using Eigen::Isometry3d;
using Eigen::Vector3d;

const scene::SceneModel& Scene() {
  static const auto scene = scene::LoadScene(testing::SourceDir() / "deploy/scenes/default.json",
                                             testing::SourceDir() / "deploy/models");
  return *scene;
}

TEST(FingertipsTest, JidosThreeTipsAreFoundThroughTheMimicFinger) {
  const robot::RobotModel& jido = Scene().robots()[Scene().GetRobot("jido")].model();
  const int q = *jido.FindQ("gripper_joint");
  const std::vector<RobotFingertip> tips = FindRobotFingertips(jido, std::vector<int>{q});
  ASSERT_EQ(tips.size(), 3u);
  int left = 0, right = 0;
  for (const RobotFingertip& t : tips) {
    const std::string& name = jido.links()[static_cast<std::size_t>(t.link)].name;
    left += name == "gripper_finger_left";
    right += name == "gripper_finger_right";
    EXPECT_EQ(jido.links()[static_cast<std::size_t>(t.link)].collisions[static_cast<std::size_t>(t.shape)].type,
              robot::ShapeType::kSphere);
  }
  EXPECT_EQ(left, 2);
  EXPECT_EQ(right, 1);
  EXPECT_TRUE(FindRobotFingertips(jido, std::vector<int>{}).empty());
}

TEST(FingertipsTest, GapIsTheFarthestPlannedTipFromItsNearestRobotTip) {
  const robot::RobotModel& jido = Scene().robots()[Scene().GetRobot("jido")].model();
  const int q_finger = *jido.FindQ("gripper_joint");
  const std::vector<RobotFingertip> tips = FindRobotFingertips(jido, std::vector<int>{q_finger});
  robot::RobotData data(jido);
  Eigen::VectorXd q = jido.NeutralConfiguration();
  q[q_finger] = 0.02;
  robot::CalcForwardKinematics(jido, q, data);
  Isometry3d X_WO = Isometry3d::Identity();
  X_WO.translation() = Vector3d(0.3, -0.2, 0.7);
  std::vector<Vector3d> planned;  // the robot's own tip centres, in O
  for (const RobotFingertip& t : tips) {
    const auto& shape = jido.links()[static_cast<std::size_t>(t.link)].collisions[static_cast<std::size_t>(t.shape)];
    planned.push_back(X_WO.inverse() * (data.X_WL[static_cast<std::size_t>(t.link)] * shape.X_LG.translation()));
  }
  EXPECT_LT(CalcFingertipGap(jido, tips, data.X_WL, X_WO, planned), 1e-12);
  planned[1] += Vector3d(0.0, 0.0, 0.003);
  EXPECT_NEAR(CalcFingertipGap(jido, tips, data.X_WL, X_WO, planned), 0.003, 1e-12);
  EXPECT_EQ(CalcFingertipGap(jido, {}, data.X_WL, X_WO, planned), std::numeric_limits<double>::infinity());
}

}  // namespace
}  // namespace imap::grasp
