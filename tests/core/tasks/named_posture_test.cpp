// The hand's named open posture in tasks: a robot that starts with the hand not open opens it
// first (its own transit), approaches with it open and releases to it; every motion re-checked
// (plan_check.h).
#include <gtest/gtest.h>

#include <algorithm>

#include "core/scene/self_collision.h"
#include "core/tasks/pick_place.h"
#include "plan_check.h"
#include "tasks_test_util.h"

namespace imap::tasks {
namespace {

/// The default scene with jido's model given open / closed postures of its gripper joint.
std::shared_ptr<const scene::SceneModel> SceneWithJidoPostures(double open, double closed) {
  const auto base = testing::DefaultScene();
  std::vector<scene::RobotInstance> robots = base->robots();
  scene::RobotInstance& jido = robots[static_cast<std::size_t>(base->GetRobot("jido"))];
  const robot::RobotModel& m = jido.model();
  robot::RobotDescription d = m.description();
  d.end_effector.open = {{"gripper_joint", open}};
  d.end_effector.closed = {{"gripper_joint", closed}};
  auto model = std::make_shared<const robot::RobotModel>(m.name(), m.links(), m.joints(), d);
  scene::AcmOptions acm;
  acm.samples = 3000;
  acm.seed = 1;
  acm.cache_dir = std::filesystem::temp_directory_path() / "imap-tasks-tests-acm";
  jido.collision = scene::MakeRobotCollisionModel(model, acm);
  return std::make_shared<const scene::SceneModel>(base->name(), base->environment(), base->objects(),
                                                   base->supports(), base->places(), std::move(robots));
}

TEST(NamedPostureTest, PickPlaceOpensAClosedHandFirstAndReleasesToTheOpenPosture) {
  const auto scene = SceneWithJidoPostures(0.05, 0.0);
  const int r = scene->GetRobot("jido"), o = scene->GetObject("glass");
  const robot::RobotModel& model = scene->robots()[static_cast<std::size_t>(r)].model();
  const int g = *model.FindQ("gripper_joint");
  scene::SceneState state(*scene);
  robot::ApplyPosture(model.closed_hand(), state.q[static_cast<std::size_t>(r)]);  // the hand starts closed
  ASSERT_EQ(state.q[static_cast<std::size_t>(r)][g], 0.0);
  PlaceTarget t;
  t.kind = PlaceTarget::Kind::kSupport;
  t.support = *scene->FindSupport("kitchen_table");
  PickPlaceOptions options;
  options.seed = 1;
  options.time_limit = 60.0 * imap::testing::kTimeScale;
  const PickPlacePlan plan = PlanPickPlace(scene, state, r, o, t, options);
  ASSERT_TRUE(plan.ok()) << plan.status.reason << "\n" << plan.trace.ToText();
  ASSERT_GE(plan.motions.size(), 8u);
  // First the opening alone: two waypoints, only the gripper moves, from closed to open.
  const Motion& opening = plan.motions[0];
  EXPECT_EQ(opening.kind, MotionKind::kTransit);
  ASSERT_EQ(opening.waypoints.size(), 2u);
  EXPECT_EQ(opening.waypoints[0][g], 0.0);
  EXPECT_EQ(opening.waypoints[1][g], 0.05);
  Eigen::VectorXd moved = opening.waypoints[1] - opening.waypoints[0];
  moved[g] = 0.0;
  EXPECT_EQ(moved.norm(), 0.0);
  // Then the transit and the approach with the hand open until the closing.
  EXPECT_EQ(plan.motions[1].kind, MotionKind::kTransit);
  EXPECT_EQ(plan.motions[2].kind, MotionKind::kApproach);
  for (const Eigen::VectorXd& q : plan.motions[1].waypoints) EXPECT_EQ(q[g], 0.05);
  const std::vector<Eigen::VectorXd>& approach = plan.motions[2].waypoints;
  for (std::size_t i = 0; i + 1 < approach.size(); ++i) EXPECT_EQ(approach[i][g], 0.05) << "approach waypoint " << i;
  EXPECT_LT(approach.back()[g], 0.05);  // closed onto the glass
  // The release opens towards the open posture, not back to the start's closed hand.
  const auto release = std::find_if(plan.motions.begin(), plan.motions.end(),
                                    [](const Motion& m) { return m.kind == MotionKind::kRelease; });
  ASSERT_NE(release, plan.motions.end());
  EXPECT_GT(release->waypoints.back()[g], release->waypoints.front()[g]);
  testing::ExpectMotionsValid(
      scene, state, o, plan.motions,
      [&](const Motion& m) -> const HeldGrasp& { return plan.grasps[static_cast<std::size_t>(m.grasp)]; },
      options.motion.resolution);

  // A hand already open adds no motion.
  scene::SceneState open_state(*scene);
  robot::ApplyPosture(model.open_hand(), open_state.q[static_cast<std::size_t>(r)]);
  const PickPlacePlan direct = PlanPickPlace(scene, open_state, r, o, t, options);
  ASSERT_TRUE(direct.ok()) << direct.status.reason;
  EXPECT_EQ(direct.motions.size(), 7u * static_cast<std::size_t>(direct.intermediate_placements + 1));
  EXPECT_EQ(direct.motions[1].kind, MotionKind::kApproach);
}

}  // namespace
}  // namespace imap::tasks
