#include "core/tasks/compatibility.h"

#include <gtest/gtest.h>

#include "core/common/check.h"
#include "core/grasp/robot_grasp.h"
#include "core/tasks/stable_placements.h"
#include "holding_test_util.h"
#include "tasks_test_util.h"

namespace imap::tasks {
namespace {

using Eigen::Isometry3d;
using Eigen::Vector3d;

TEST(CompatibilityTest, GlassFromLivingTableToKitchenTable) {
  const auto scene = testing::DefaultScene();
  const scene::SceneState state(*scene);
  const int r = scene->GetRobot("jido");
  const int o = scene->GetObject("glass");
  grasp::GraspPlannerOptions gopt;
  gopt.max_grasps = 2;
  const grasp::RobotGraspResult grasps = grasp::PlanRobotGrasps(*scene, state, r, o, gopt);
  ASSERT_EQ(grasps.status, grasp::GraspPlanStatus::kOk) << grasps.reason;
  const Isometry3d X_WO_pick = state.X_WO[static_cast<std::size_t>(o)];
  const HeldGrasp g =
      MakeHeldGrasp(scene->robots()[static_cast<std::size_t>(r)].model(), X_WO_pick, grasps.grasps[0], 0);
  ASSERT_FALSE(g.hand_q.empty());  // the gripper opening
  // Place: upright on the kitchen table.
  const auto& body = scene->objects()[static_cast<std::size_t>(o)];
  const std::vector<RestingPose> poses = CalcRestingPoses(*body.mesh);
  const int kitchen = *scene->FindSupport("kitchen_table");
  int upright = -1;
  for (std::size_t i = 0; i < poses.size(); ++i) {
    if ((poses[i].n_O + Vector3d::UnitZ()).norm() < 1e-9) upright = static_cast<int>(i);
  }
  ASSERT_GE(upright, 0);
  const Isometry3d X_WO_place = CalcPlacementPose(poses[static_cast<std::size_t>(upright)],
                                                  scene->supports()[static_cast<std::size_t>(kitchen)], 7.2, 1.3, 0.0);
  HoldingData data(*scene, r);
  const CompatibilityResult c = CheckCompatibility(
      *scene, state, o, g, {X_WO_pick, *scene->FindSupport("living_table")}, {X_WO_place, kitchen}, data);
  ASSERT_TRUE(c.compatible()) << c.status.reason;
  EXPECT_EQ(c.failed, FailedPose::kNone);
  testing::ExpectToolAtGrasp(*scene, r, c.q_pick, X_WO_pick, g);
  testing::ExpectToolAtGrasp(*scene, r, c.q_place, X_WO_place, g);
  testing::ExpectHoldingFree(*scene, state, r, o, c.q_pick, g);
  testing::ExpectHoldingFree(*scene, state, r, o, c.q_place, g);
  // The held object follows the tool: CalcHeldObjectPose gives the place pose back.
  robot::RobotData kin(scene->robots()[static_cast<std::size_t>(r)].model());
  EXPECT_TRUE(CalcHeldObjectPose(*scene, r, g, c.q_place, kin).isApprox(X_WO_place, 1e-9));
  // Deterministic.
  HoldingData data2(*scene, r);
  const CompatibilityResult again = CheckCompatibility(
      *scene, state, o, g, {X_WO_pick, *scene->FindSupport("living_table")}, {X_WO_place, kitchen}, data2);
  EXPECT_EQ(again.q_place, c.q_place);
}

TEST(CompatibilityTest, AStoppedHoldingSearchIsFlaggedStoppedNotUnreachable) {
  const auto scene = testing::DefaultScene();
  const scene::SceneState state(*scene);
  const int r = scene->GetRobot("jido");
  const int o = scene->GetObject("glass");
  grasp::GraspPlannerOptions gopt;
  gopt.max_grasps = 1;
  const grasp::RobotGraspResult grasps = grasp::PlanRobotGrasps(*scene, state, r, o, gopt);
  ASSERT_EQ(grasps.status, grasp::GraspPlanStatus::kOk) << grasps.reason;
  const Isometry3d X_WO = state.X_WO[static_cast<std::size_t>(o)];
  const HeldGrasp g = MakeHeldGrasp(scene->robots()[static_cast<std::size_t>(r)].model(), X_WO, grasps.grasps[0], 0);
  HoldingData data(*scene, r);
  Rng rng(1);
  HoldingOptions options;
  const int table = SupportBody(*scene, *scene->FindSupport("living_table"));
  const HoldingResult found = FindHoldingConfiguration(*scene, state, o, g, X_WO, table, data, rng, options);
  ASSERT_TRUE(found.status.ok()) << found.status.reason;
  StopSource source;
  source.RequestStop(imap::StopReason::kCancelled);
  options.stop = source.token();
  Rng rng2(1);
  const HoldingResult stopped = FindHoldingConfiguration(*scene, state, o, g, X_WO, table, data, rng2, options);
  EXPECT_EQ(stopped.status.flag, Flag::kStopped);
  EXPECT_EQ(stopped.status.reason, "cancelled");
  EXPECT_EQ(stopped.base_samples, 0);  // abandoned before the first placement's IK
}

TEST(CompatibilityTest, ReportsWhichPoseFails) {
  const auto scene = testing::DefaultScene();
  const scene::SceneState state(*scene);
  const int r = scene->GetRobot("jido");
  const int o = scene->GetObject("glass");
  HeldGrasp g;  // tool 5 cm above the glass's origin, approaching downwards
  g.X_OT.linear() = Eigen::AngleAxisd(M_PI, Vector3d::UnitX()).toRotationMatrix();
  g.X_OT.translation() = Vector3d(0, 0, 0.2);
  const Isometry3d X_WO_pick = state.X_WO[static_cast<std::size_t>(o)];
  Isometry3d X_WO_high = X_WO_pick;
  X_WO_high.translation().z() = 3.0;  // far above every reach (the arm's shell is < 1 m)
  HoldingData data(*scene, r);
  const CompatibilityResult c = CheckCompatibility(*scene, state, o, g, {X_WO_pick, 0}, {X_WO_high, -1}, data);
  EXPECT_FALSE(c.compatible());
  if (c.failed == FailedPose::kPlace) {
    EXPECT_EQ(c.status.flag, Flag::kUnreachable);
    EXPECT_EQ(c.q_pick.size(), scene->robots()[static_cast<std::size_t>(r)].model().num_q());
    EXPECT_NE(c.status.reason.find("at the place pose"), std::string::npos);
  } else {
    ADD_FAILURE() << "pick failed: " << c.status.reason;
  }
  // An object pose inside the table top collides before any IK is tried.
  Isometry3d X_WO_sunk = X_WO_pick;
  X_WO_sunk.translation().z() -= 0.05;
  const CompatibilityResult sunk = CheckCompatibility(*scene, state, o, g, {X_WO_sunk, -1}, {X_WO_pick, 0}, data);
  EXPECT_EQ(sunk.failed, FailedPose::kPick);
  EXPECT_EQ(sunk.status.flag, Flag::kInCollision);
}

}  // namespace
}  // namespace imap::tasks

namespace imap::tasks {
namespace {

TEST(HoldingTest, RejectsHandValuesOutsideTheLimits) {
  const auto scene = testing::DefaultScene();
  const scene::SceneState state(*scene);
  const int r = scene->GetRobot("jido");
  const int o = scene->GetObject("glass");
  HeldGrasp g;
  g.hand_q.emplace_back(*scene->robots()[static_cast<std::size_t>(r)].model().FindQ("gripper_joint"), 0.08);
  HoldingData data(*scene, r);
  Rng rng(1);
  try {
    FindHoldingConfiguration(*scene, state, o, g, state.X_WO[static_cast<std::size_t>(o)], -1, data, rng);
    FAIL();
  } catch (const InvalidArgument& e) {
    EXPECT_STREQ(e.what(), "FindHoldingConfiguration: hand entry 'gripper_joint' = 0.08 is outside [0, 0.05]");
  }
  scene::SceneState held = state;
  AttachHeld(*scene, held, r, o, g);
  EXPECT_THROW(FindHoldingConfiguration(*scene, held, o, g, state.X_WO[static_cast<std::size_t>(o)], -1, data, rng),
               InvalidArgument);
}

}  // namespace
}  // namespace imap::tasks

namespace imap::tasks {
namespace {

TEST(HoldingTest, HeldObjectClearOfTheEnvironment) {
  const auto scene = testing::DefaultScene();
  const scene::SceneState state(*scene);
  const int o = scene->GetObject("glass");
  const int table = SupportBody(*scene, *scene->FindSupport("living_table"));
  ASSERT_EQ(table, *scene->FindEnvironmentBody("living_table"));
  const Isometry3d X_WO = state.X_WO[static_cast<std::size_t>(o)];
  EXPECT_TRUE(IsHeldObjectClear(*scene, o, X_WO, table, 1e-3));
  Isometry3d up = X_WO;
  up.translation().z() += 0.01;
  EXPECT_TRUE(IsHeldObjectClear(*scene, o, up, -1, 0.0));
  Isometry3d sunk = X_WO;
  sunk.translation().z() -= 0.05;  // inside the table top: the lifted test catches it
  EXPECT_FALSE(IsHeldObjectClear(*scene, o, sunk, table, 1e-3));
  EXPECT_FALSE(IsHeldObjectClear(*scene, o, sunk, -1, 0.0));
  Isometry3d in_wall = X_WO;
  in_wall.translation() = Vector3d(5.0, 0.5, 1.0);  // inside the wall between the rooms
  EXPECT_FALSE(IsHeldObjectClear(*scene, o, in_wall, table, 1e-3));
  EXPECT_EQ(SupportBody(*scene, -1), -1);
  EXPECT_THROW(IsHeldObjectClear(*scene, 99, X_WO, -1, 0.0), InvalidArgument);
}

}  // namespace
}  // namespace imap::tasks
