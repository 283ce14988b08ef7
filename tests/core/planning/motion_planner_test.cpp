#include "core/planning/motion_planner.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <string>
#include <vector>

#include "core/common/check.h"
#include "planning_test_util.h"
#include "tests/core/common/recording_sink.h"

namespace imap::planning {
namespace {

using ::testing::HasSubstr;
using testing::DefaultScene;
using testing::FirstInvalidSegment;
using testing::NarrowPassageScene;
using testing::SceneFromText;
using testing::WithBase;

PathRequest DefaultRequest(PlannerType type) {
  PathRequest r;
  r.scene = DefaultScene();
  r.robot = r.scene->GetRobot("jido");
  r.start = r.scene->robots()[static_cast<std::size_t>(r.robot)].q_start;
  r.goal = WithBase(*r.scene, r.robot, 6.0, 1.0, 0.0);  // living room -> kitchen through the door
  r.planner = type;
  r.time_limit = 10.0 * imap::testing::kTimeScale;
  r.seed = 7;
  return r;
}

void ExpectSound(const PathRequest& r, const PathResult& res) {
  ASSERT_TRUE(res.ok()) << PlanStatusName(res.status) << ": " << res.reason;
  ASSERT_GE(res.waypoints.size(), 2u);
  EXPECT_EQ(res.waypoints.front(), r.start);  // bit-exact
  EXPECT_EQ(res.waypoints.back(), r.goal);
  EXPECT_EQ(res.joint_names, r.scene->robots()[static_cast<std::size_t>(r.robot)].model().q_names());
  EXPECT_GE(res.length, (r.goal.head<2>() - r.start.head<2>()).norm() - 1e-9);
  const scene::SceneState state = r.state ? *r.state : scene::SceneState(*r.scene);
  EXPECT_EQ(FirstInvalidSegment(r.scene, state, r.robot, res.waypoints, r.resolution / 10), -1);
}

TEST(MotionPlannerTest, RrtConnectCrossesToKitchenCollisionFreeAtTenfoldResolution) {
  const PathRequest r = DefaultRequest(PlannerType::kRrtConnect);
  const PathResult res = PlanPath(r);
  ExpectSound(r, res);
  EXPECT_GT(res.collision_checks, 0);
}

TEST(MotionPlannerTest, RrtAndPrmAlsoSolveTheDefaultTransit) {
  for (PlannerType type : {PlannerType::kRrt, PlannerType::kPrm}) {
    PathRequest r = DefaultRequest(type);
    r.space.plan_arm = false;  // base only: keeps OMPL's RRT / PRM quick
    r.time_limit = 5.0 * imap::testing::kTimeScale;
    SCOPED_TRACE(PlannerTypeName(type));
    ExpectSound(r, PlanPath(r));
  }
}

TEST(MotionPlannerTest, SameSeedGivesBitIdenticalPath) {
  for (PlannerType type : {PlannerType::kRrtConnect, PlannerType::kVisibilityPrm}) {
    PathRequest r = DefaultRequest(type);
    r.space.plan_arm = type == PlannerType::kRrtConnect;  // Visibility-PRM: base only, quick
    const PathResult a = PlanPath(r), b = PlanPath(r);
    ASSERT_TRUE(a.ok() && b.ok()) << a.reason << b.reason;
    EXPECT_EQ(a.waypoints, b.waypoints) << PlannerTypeName(type);
    r.seed = 8;
    const PathResult c = PlanPath(r);
    ASSERT_TRUE(c.ok()) << c.reason;
    EXPECT_NE(a.waypoints, c.waypoints) << PlannerTypeName(type);
  }
}

/// True when a segment of the path crosses the divider (x = 5) inside the door.
bool GoesThroughDoor(const std::vector<Eigen::VectorXd>& path, double gap) {
  for (std::size_t i = 0; i + 1 < path.size(); ++i) {
    const Eigen::VectorXd& a = path[i];
    const Eigen::VectorXd& b = path[i + 1];
    if ((a[0] - 5.0) * (b[0] - 5.0) <= 0.0 && a[0] != b[0]) {
      const double y = a[1] + (b[1] - a[1]) * (5.0 - a[0]) / (b[0] - a[0]);
      if (std::abs(y - 2.0) < gap / 2) return true;
    }
  }
  return false;
}

TEST(MotionPlannerTest, NarrowPassageSolvedByRrtConnectAndByRoadmapWithFallback) {
  const double gap = 0.75;  // base 0.6 m wide: 7.5 cm each side
  const auto scene = SceneFromText(NarrowPassageScene(gap));
  PathRequest r;
  r.scene = scene;
  r.start = WithBase(*scene, 0, 2.0, 0.8, 0.0);
  r.goal = WithBase(*scene, 0, 8.0, 3.2, M_PI / 2);
  r.space.plan_arm = false;
  r.seed = 3;
  const PathResult rrt = PlanPath(r);
  ExpectSound(r, rrt);
  EXPECT_TRUE(GoesThroughDoor(rrt.waypoints, gap));

  // A Visibility-PRM roadmap does not cross the door (guards on both sides, no connector in
  // it): the query falls back to RRT-Connect and keeps its path; the next query through the
  // door is answered by the roadmap alone.
  RoadmapOptions o;
  o.space.plan_arm = false;
  o.vis_prm.max_failures = 50;
  auto roadmap = std::make_shared<Roadmap>(scene, 0, o);
  roadmap->Build();
  r.planner = PlannerType::kRoadmap;
  r.roadmap = roadmap;
  const PathResult first = PlanPath(r);
  ExpectSound(r, first);
  EXPECT_TRUE(GoesThroughDoor(first.waypoints, gap));
  PathRequest again = r;
  again.start = WithBase(*scene, 0, 1.5, 3.0, 1.0);
  again.goal = WithBase(*scene, 0, 8.5, 0.8, -2.0);
  const PathResult second = PlanPath(again);
  ExpectSound(again, second);
  EXPECT_EQ(second.solved_by, PlannerType::kRoadmap);
  EXPECT_TRUE(GoesThroughDoor(second.waypoints, gap));
  std::printf("narrow passage: rrt-connect %.3f s, roadmap %s %.3f s then %s %.4f s (%d nodes)\n", rrt.planning_time,
              PlannerTypeName(first.solved_by), first.planning_time, PlannerTypeName(second.solved_by),
              second.planning_time, second.roadmap.nodes);
}

TEST(MotionPlannerTest, ImpossibleQueryFailsWithinTimeLimitWithReason) {
  const auto scene = SceneFromText(NarrowPassageScene(0.0));  // the door is walled up
  for (PlannerType type : {PlannerType::kRrtConnect, PlannerType::kVisibilityPrm}) {
    PathRequest r;
    r.scene = scene;
    r.start = scene->robots()[0].q_start;
    r.goal = WithBase(*scene, 0, 8.0, 2.0, 0.0);
    r.space.plan_arm = false;
    r.planner = type;
    r.time_limit = 1.0;
    r.vis_prm.max_failures = 30;
    const PathResult res = PlanPath(r);
    SCOPED_TRACE(PlannerTypeName(type));
    EXPECT_FALSE(res.ok());
    EXPECT_TRUE(res.status == PlanStatus::kTimeout || res.status == PlanStatus::kNoPath) << PlanStatusName(res.status);
    EXPECT_FALSE(res.reason.empty());
    EXPECT_LT(res.planning_time, 1.5);
    EXPECT_TRUE(res.waypoints.empty());
  }
}

TEST(MotionPlannerTest, CancelledRequestReturnsCancelled) {
  const auto scene = SceneFromText(NarrowPassageScene(0.0));
  PathRequest r;
  r.scene = scene;
  r.start = scene->robots()[0].q_start;
  r.goal = WithBase(*scene, 0, 8.0, 2.0, 0.0);
  StopSource source;
  source.RequestStop(StopReason::kCancelled);
  r.stop = source.token();
  const PathResult res = PlanPath(r);
  EXPECT_EQ(res.status, PlanStatus::kCancelled) << res.reason;
}

TEST(MotionPlannerTest, StartOrGoalInCollisionNamesThePair) {
  PathRequest r = DefaultRequest(PlannerType::kRrtConnect);
  r.goal = WithBase(*r.scene, r.robot, 1.5, 2.0, 0.0);  // under / through the living-room table
  PathResult res = PlanPath(r);
  EXPECT_EQ(res.status, PlanStatus::kInvalidGoal);
  EXPECT_THAT(res.reason, HasSubstr("living_table"));
  std::swap(r.start, r.goal);
  res = PlanPath(r);
  EXPECT_EQ(res.status, PlanStatus::kInvalidStart);
  EXPECT_THAT(res.reason, HasSubstr("living_table"));
}

TEST(MotionPlannerTest, MalformedRequestsThrowNamingTheField) {
  PathRequest r = DefaultRequest(PlannerType::kRrtConnect);
  PathRequest bad = r;
  bad.goal = Eigen::VectorXd::Zero(2);
  EXPECT_THAT([&] { PlanPath(bad); }, ::testing::ThrowsMessage<InvalidArgument>(HasSubstr("PathRequest.goal")));
  bad = r;
  bad.time_limit = 0.0;
  EXPECT_THAT([&] { PlanPath(bad); }, ::testing::ThrowsMessage<InvalidArgument>(HasSubstr("time_limit must be > 0 s")));
  bad = r;
  bad.robot = 9;
  EXPECT_THAT([&] { PlanPath(bad); }, ::testing::ThrowsMessage<InvalidArgument>(HasSubstr("PathRequest.robot 9")));
  bad = r;
  bad.goal[bad.scene->robots()[0].model().FindQ("gripper_joint").value()] = 0.01;
  EXPECT_THAT([&] { PlanPath(bad); },
              ::testing::ThrowsMessage<InvalidArgument>(HasSubstr("goal entry 'gripper_joint' = 0.01")));
  bad = r;
  bad.planner = PlannerType::kRoadmap;
  EXPECT_THAT([&] { PlanPath(bad); }, ::testing::ThrowsMessage<InvalidArgument>(HasSubstr("PathRequest.roadmap is null")));
}

}  // namespace
}  // namespace imap::planning

namespace imap::planning {
namespace {

using RecordingSink = imap::testing::RecordingSink;

TEST(MotionPlannerTest, ProgressReportsThePhasesWithoutChangingThePath) {
  for (PlannerType type : {PlannerType::kRrtConnect, PlannerType::kVisibilityPrm}) {
    SCOPED_TRACE(PlannerTypeName(type));
    PathRequest r = DefaultRequest(type);
    r.space.plan_arm = type == PlannerType::kRrtConnect;  // Visibility-PRM: base only, quick
    const PathResult quiet = PlanPath(r);
    RecordingSink sink;
    r.progress = Progress(&sink);
    const PathResult res = PlanPath(r);
    ASSERT_TRUE(quiet.ok() && res.ok()) << quiet.reason << res.reason;
    EXPECT_EQ(res.waypoints, quiet.waypoints);
    ASSERT_GE(sink.states.size(), 4u);
    EXPECT_EQ(sink.states.front(), "checking");
    EXPECT_EQ(sink.states[1], "searching");
    EXPECT_EQ(sink.messages[1], PlannerTypeName(type));
    EXPECT_EQ(sink.states.back(), "validating");
    EXPECT_NE(std::find(sink.states.begin(), sink.states.end(), "shortcutting"), sink.states.end());
    EXPECT_TRUE(std::is_sorted(sink.fractions.begin(), sink.fractions.end()));
    if (type == PlannerType::kVisibilityPrm) {
      // Reports from inside the search name the growing roadmap.
      const auto it = std::find_if(sink.messages.begin(), sink.messages.end(),
                                   [](const std::string& m) { return m.find(" nodes, ") != std::string::npos; });
      EXPECT_NE(it, sink.messages.end());
    }
  }
}

}  // namespace
}  // namespace imap::planning
