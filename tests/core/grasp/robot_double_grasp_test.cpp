// Double grasps for two scene robots (thesis 4.6, alg. 16) in the default scene.
#include "core/grasp/robot_double_grasp.h"

#include <gtest/gtest.h>

#include "core/common/check.h"
#include "core/robot/kinematics.h"
#include "core/scene/scene_file.h"
#include "test_support.h"

namespace imap::grasp {
namespace {

std::shared_ptr<const scene::SceneModel> DefaultScene() {
  static const auto scene = scene::LoadScene(testing::SourceDir() / "deploy/scenes/default.json",
                                             testing::SourceDir() / "deploy/models");
  return scene;
}

// The configuration puts the tool at the grasp, within limits, free of collision (fingers touch).
void ExpectRealised(const scene::SceneModel& scene, const scene::SceneState& state, int r, const RobotGrasp& g,
                    const Eigen::Isometry3d& X_WO) {
  const robot::RobotModel& model = scene.robots()[static_cast<std::size_t>(r)].model();
  robot::RobotData data(model);
  robot::CalcForwardKinematics(model, g.q, data, scene.robots()[static_cast<std::size_t>(r)].X_WM);
  const Eigen::Isometry3d X_WT = robot::CalcToolPose(model, data);
  EXPECT_LT((X_WT.translation() - g.X_WT.translation()).norm(), 1e-6);
  EXPECT_LT((X_WT.linear() - g.X_WT.linear()).norm(), 1e-6);
  EXPECT_LT((X_WT.translation() - X_WO * (g.grasp.X_OG * CalcToolInGrasp(MakeHandModel(model), g.grasp)).translation())
                .norm(),
            1e-6);
  scene::CollisionData cd(scene);
  EXPECT_TRUE(scene::FindCollisions(scene, state, r, g.q, cd).empty());
}

void CheckPair(const char* object, const char* first, const char* second) {
  const auto scene = DefaultScene();
  const scene::SceneState state(*scene);
  const int o = scene->GetObject(object);
  const int r1 = scene->GetRobot(first), r2 = scene->GetRobot(second);
  const auto target = PrepareSceneGraspTarget(*scene, state, o);
  decomposition::DecompositionOptions d;
  d.acd.lambda = 0.01;
  const auto dec = decomposition::Decompose(target->grasp_object->mesh, d);
  ASSERT_GE(dec.parts.size(), 2u);
  const RobotDoubleGraspResult r = PlanRobotDoubleGrasps(*scene, state, r1, r2, *target, dec, {});
  ASSERT_EQ(r.status, GraspPlanStatus::kOk) << r.reason;
  const RobotDoubleGrasp& g = *r.grasp;
  EXPECT_NE(g.first_node, g.second_node);
  ExpectRealised(*scene, state, r1, g.first, target->X_WO);
  ExpectRealised(*scene, state, r2, g.second, target->X_WO);
  // The two robots at their grasp configurations do not touch each other.
  scene::SceneState both = state;
  both.q[static_cast<std::size_t>(r2)] = g.second.q;
  scene::CollisionData cd(*scene);
  EXPECT_TRUE(scene::FindCollisions(*scene, both, r1, g.first.q, cd).empty());
  EXPECT_FALSE(HandBodiesIntersect(g.first.grasp.body, g.second.grasp.body));
}

TEST(RobotDoubleGraspTest, JidoAndJido2HoldTheGlass) { CheckPair("glass", "jido", "jido2"); }

TEST(RobotDoubleGraspTest, OneRobotTwiceIsRefused) {
  const auto scene = DefaultScene();
  const scene::SceneState state(*scene);
  const auto target = PrepareSceneGraspTarget(*scene, state, scene->GetObject("bottle"));
  const auto dec = decomposition::Decompose(target->grasp_object->mesh, {});
  const int r = scene->GetRobot("jido");
  EXPECT_THROW(PlanRobotDoubleGrasps(*scene, state, r, r, *target, dec, {}), InvalidArgument);
}

}  // namespace
}  // namespace imap::grasp
