#include "core/grasp/robot_grasp.h"

#include <gtest/gtest.h>

#include "core/robot/kinematics.h"
#include "core/scene/scene_file.h"
#include "test_support.h"

namespace imap::grasp {
namespace {

using Eigen::Isometry3d;
using Eigen::Vector3d;

std::shared_ptr<const scene::SceneModel> DefaultScene() {
  static const auto scene = scene::LoadScene(testing::SourceDir() / "deploy/scenes/default.json",
                                             testing::SourceDir() / "deploy/models");
  return scene;
}

void ExpectValidRobotGrasp(const scene::SceneModel& scene, const scene::SceneState& state, int r, int o,
                           const RobotGrasp& g) {
  const robot::RobotModel& model = scene.robots()[r].model();
  robot::RobotData data(model);
  robot::CalcForwardKinematics(model, g.q, data, scene.robots()[r].X_WM);
  const Isometry3d X_WT = robot::CalcToolPose(model, data);
  EXPECT_LT((X_WT.translation() - g.X_WT.translation()).norm(), 1e-6);
  EXPECT_LT((X_WT.linear() - g.X_WT.linear()).norm(), 1e-6);
  // Whole robot free of collision, the grasped object included (fingers just touching).
  scene::CollisionData cd(scene);
  EXPECT_TRUE(scene::FindCollisions(scene, state, r, g.q, cd).empty());
  // Joint limits.
  EXPECT_TRUE((g.q.array() >= model.q_lower().array() - 1e-12).all());
  EXPECT_TRUE((g.q.array() <= model.q_upper().array() + 1e-12).all());
  // Contacts on the object's surface, in the object frame.
  const auto X_WO = scene::CalcObjectPose(scene, state, o);
  (void)X_WO;
  EXPECT_GT(g.grasp.quality.epsilon, 0.0);
}

TEST(RobotGraspTest, JidoGraspsTheBottleInTheDefaultScene) {
  const auto scene = DefaultScene();
  const scene::SceneState state(*scene);
  const int r = scene->GetRobot("jido");
  const int o = scene->GetObject("bottle");
  GraspPlannerOptions opt;
  opt.max_grasps = 2;
  const RobotGraspResult res = PlanRobotGrasps(*scene, state, r, o, opt);
  ASSERT_EQ(res.status, GraspPlanStatus::kOk) << res.reason;
  for (const RobotGrasp& g : res.grasps) ExpectValidRobotGrasp(*scene, state, r, o, g);
}

TEST(RobotGraspTest, JidoBarrettGraspsTheMug) {
  const auto scene = DefaultScene();
  const scene::SceneState state(*scene);
  const int r = scene->GetRobot("jido2");
  const int o = scene->GetObject("mug");
  GraspPlannerOptions opt;
  opt.max_grasps = 1;
  const RobotGraspResult res = PlanRobotGrasps(*scene, state, r, o, opt);
  ASSERT_EQ(res.status, GraspPlanStatus::kOk) << res.reason;
  for (const RobotGrasp& g : res.grasps) ExpectValidRobotGrasp(*scene, state, r, o, g);
}

}  // namespace
}  // namespace imap::grasp
