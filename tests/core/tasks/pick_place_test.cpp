// The pick-and-place task planner (thesis 2.3, figure 2.3) in the default scene: every plan
// re-validated by replaying its motions (plan_check.h).
#include "core/tasks/pick_place.h"

#include <gtest/gtest-spi.h>
#include <gtest/gtest.h>

#include <chrono>
#include <fstream>
#include <nlohmann/json.hpp>

#include "core/common/check.h"
#include "core/planning/roadmap.h"
#include "core/scene/scene_file.h"
#include "holding_test_util.h"
#include "plan_check.h"
#include "tasks_test_util.h"

namespace imap::tasks {
namespace {

using Eigen::Isometry3d;
using Eigen::Vector3d;

PickPlaceOptions Options(std::uint64_t seed = 1) {
  PickPlaceOptions o;
  o.seed = seed;
  o.time_limit = 60.0 * imap::testing::kTimeScale;
  return o;
}

/// Checks a successful plan: the motions (plan_check.h), the grasps (tool at the object's pose
/// within 1e-6 at each grasp and placement), the trace and the final object pose.
void ExpectPlanValid(const std::shared_ptr<const scene::SceneModel>& scene, const scene::SceneState& state, int robot,
                     int object, const PickPlacePlan& plan, const PickPlaceOptions& options) {
  ASSERT_TRUE(plan.ok()) << plan.status.reason << "\n" << plan.trace.ToText();
  ASSERT_GE(plan.steps.size(), 2u);
  EXPECT_FALSE(plan.trace.empty());
  for (const RegraspStep& s : plan.steps) {
    const HeldGrasp& g = plan.grasps[static_cast<std::size_t>(s.grasp)];
    testing::ExpectToolAtGrasp(*scene, robot, s.q, s.X_WO, g);
    testing::ExpectHoldingFree(*scene, state, robot, object, s.q, g);
  }
  const scene::SceneState end = testing::ExpectMotionsValid(
      scene, state, object, plan.motions,
      [&](const Motion& m) -> const HeldGrasp& { return plan.grasps[static_cast<std::size_t>(m.grasp)]; },
      options.motion.resolution);
  // The motions carry the object where the plan says it ends.
  const Isometry3d& X = end.X_WO[static_cast<std::size_t>(object)];
  EXPECT_LT((X.translation() - plan.X_WO_final.translation()).norm(), 1e-6);
  EXPECT_LT((X.linear() - plan.X_WO_final.linear()).norm(), 1e-6);
  EXPECT_EQ(FindRestingSupport(*scene, object, plan.X_WO_final), plan.final_support);
  // Motion kinds in order: transit, approach, lift, transfer, lower, release, retreat per leg.
  ASSERT_GE(plan.motions.size(), 7u);
  EXPECT_EQ(plan.motions[0].kind, MotionKind::kTransit);
  EXPECT_EQ(plan.motions[1].kind, MotionKind::kApproach);
  EXPECT_EQ(plan.motions[2].kind, MotionKind::kLift);
  EXPECT_EQ(plan.motions[3].kind, MotionKind::kTransfer);
  EXPECT_EQ(plan.motions[4].kind, MotionKind::kLower);
  EXPECT_EQ(plan.motions.back().kind, MotionKind::kRetreat);
  // Per transfer: transit, approach, lift, transfer, lower, release, retreat.
  EXPECT_EQ(plan.motions.size(), 7u * static_cast<std::size_t>(plan.intermediate_placements + 1));
}

TEST(PickPlaceTest, GlassFromTheLivingRoomTableToTheKitchenTable) {
  const auto scene = testing::DefaultScene();
  const scene::SceneState state(*scene);
  const int r = scene->GetRobot("jido"), o = scene->GetObject("glass");
  PlaceTarget t;
  t.kind = PlaceTarget::Kind::kSupport;
  t.support = *scene->FindSupport("kitchen_table");
  const PickPlacePlan plan = PlanPickPlace(scene, state, r, o, t, Options());
  ExpectPlanValid(scene, state, r, o, plan, Options());
  EXPECT_EQ(plan.final_support, t.support);
  EXPECT_EQ(plan.intermediate_placements, 0);
  // Still upright: the glass rests the way it stood.
  EXPECT_LT((plan.X_WO_final.linear().col(2) - Vector3d::UnitZ()).norm(), 1e-9);
  // The transfer moved the base across the flat (living room x < 5, kitchen x > 5).
  EXPECT_GT(plan.X_WO_final.translation().x(), 5.0);
  // The re-check can fail: a transfer waypoint moved into the south wall (y = -0.1 .. 0).
  std::vector<Motion> wrong = plan.motions;
  ASSERT_GE(wrong[3].waypoints.size(), 3u);
  wrong[3].waypoints[1][1] = -0.05;
  EXPECT_NONFATAL_FAILURE(testing::ExpectMotionsValid(
                              scene, state, o, wrong,
                              [&](const Motion& m) -> const HeldGrasp& {
                                return plan.grasps[static_cast<std::size_t>(m.grasp)];
                              },
                              Options().motion.resolution),
                          "colliding states");
}

TEST(TaskGraspsTest, TheBowlTooWideForTheGripperIsGraspedByTheNonConvexFallback) {
  // The default scene's bowl is 0.24 m across; jido's gripper opens 0.1 m.
  const auto scene = testing::DefaultScene();
  const scene::SceneState state(*scene);
  const int r = scene->GetRobot("jido"), o = scene->GetObject("bowl");
  grasp::GraspPlannerOptions go;
  go.max_grasps = 3;
  std::optional<decomposition::DecompositionResult> slot;
  const TaskGraspResult plain = TaskGrasps(*scene, state, r, o, go, std::nullopt, &slot, {});
  EXPECT_TRUE(plain.grasps.grasps.empty());
  EXPECT_FALSE(plain.non_convex);
  EXPECT_EQ(plain.planner, "plain planner");
  EXPECT_FALSE(slot.has_value());
  NonConvexFallback fallback;
  fallback.decomposition.acd.lambda = 0.01;
  const TaskGraspResult t = TaskGrasps(*scene, state, r, o, go, fallback, &slot, {});
  ASSERT_FALSE(t.grasps.grasps.empty()) << t.planner;
  EXPECT_TRUE(t.non_convex);
  EXPECT_EQ(t.plain_found, 0);
  EXPECT_EQ(t.planner.rfind("non-convex planner (iterative; ", 0), 0u) << t.planner;
  ASSERT_TRUE(slot.has_value());
  EXPECT_GE(slot->parts.size(), 2u);
  for (const grasp::RobotGrasp& g : t.grasps.grasps) {
    // A pinch of the wall: the contacts closer together than the gripper opens.
    for (const grasp::Contact& a : g.grasp.contacts)
      for (const grasp::Contact& b : g.grasp.contacts) EXPECT_LT((a.point - b.point).norm(), 0.1);
    EXPECT_EQ(g.q.size(), scene->robots()[static_cast<std::size_t>(r)].model().num_q());
  }
  // The decomposition is computed once: a slot already filled is used as it is.
  const std::size_t parts = slot->parts.size();
  NonConvexFallback coarse = fallback;
  coarse.decomposition.acd.max_parts = 1;
  const TaskGraspResult again = TaskGrasps(*scene, state, r, o, go, coarse, &slot, {});
  EXPECT_EQ(slot->parts.size(), parts);
  EXPECT_EQ(again.grasps.grasps.size(), t.grasps.grasps.size());
}

TEST(PickPlaceTest, BottleFromTheUpperShelfBoardToTheLowerOne) {
  const auto scene = testing::DefaultScene();
  const scene::SceneState state(*scene);
  const int r = scene->GetRobot("jido"), o = scene->GetObject("bottle");
  PlaceTarget t;
  t.kind = PlaceTarget::Kind::kSupport;
  t.support = *scene->FindSupport("shelf_lower");
  const PickPlacePlan plan = PlanPickPlace(scene, state, r, o, t, Options());
  ExpectPlanValid(scene, state, r, o, plan, Options());
  EXPECT_EQ(plan.final_support, t.support);
  EXPECT_NEAR(plan.X_WO_final.translation().z() - state.X_WO[static_cast<std::size_t>(o)].translation().z(), -0.4,
              1e-6);
}

TEST(PickPlaceTest, OnTheWarmRoadmapTheGlassPlanIsValidToo) {
  // The robot's roadmap against the static scene; the glass (moving, then attached) is handled
  // by the queries' lazy re-validation.
  const auto scene = testing::DefaultScene();
  const scene::SceneState state(*scene);
  const int r = scene->GetRobot("jido"), o = scene->GetObject("glass");
  planning::RoadmapOptions ro;
  ro.vis_prm.max_failures = 50;
  auto roadmap = std::make_shared<planning::Roadmap>(scene, r, ro);
  roadmap->Build();
  PickPlaceOptions opt = Options(5);
  opt.motion.planner = planning::PlannerType::kRoadmap;
  opt.motion.roadmap = roadmap;
  PlaceTarget t;
  t.kind = PlaceTarget::Kind::kSupport;
  t.support = *scene->FindSupport("kitchen_table");
  const PickPlacePlan plan = PlanPickPlace(scene, state, r, o, t, opt);
  ExpectPlanValid(scene, state, r, o, plan, opt);
  int on_roadmap = 0;
  for (const Motion& m : plan.motions) on_roadmap += m.solved_by == planning::PlannerType::kRoadmap;
  EXPECT_GE(on_roadmap, 1) << "neither the transit nor the transfer was answered by the roadmap";
}

TEST(PickPlaceTest, SameSeedSamePlan) {
  const auto scene = testing::DefaultScene();
  const scene::SceneState state(*scene);
  const int r = scene->GetRobot("jido"), o = scene->GetObject("glass");
  PlaceTarget t;
  t.kind = PlaceTarget::Kind::kPose;
  const scene::Place& p = scene->places()[static_cast<std::size_t>(*scene->FindPlace("kitchen_table_free"))];
  t.X_WO = state.X_WO[static_cast<std::size_t>(o)];
  t.X_WO.translation().head<2>() = p.X_WP.translation().head<2>();
  // Both table tops are 0.75 m high: the glass keeps its height.
  const PickPlacePlan a = PlanPickPlace(scene, state, r, o, t, Options(7));
  const PickPlacePlan b = PlanPickPlace(scene, state, r, o, t, Options(7));
  ASSERT_TRUE(a.ok()) << a.status.reason << "\n" << a.trace.ToText();
  ASSERT_EQ(a.motions.size(), b.motions.size());
  for (std::size_t i = 0; i < a.motions.size(); ++i) {
    ASSERT_EQ(a.motions[i].waypoints.size(), b.motions[i].waypoints.size());
    for (std::size_t j = 0; j < a.motions[i].waypoints.size(); ++j)
      EXPECT_EQ(a.motions[i].waypoints[j], b.motions[i].waypoints[j]);
  }
  // An exact place pose is where the object ends.
  EXPECT_EQ(a.X_WO_final.matrix(), t.X_WO.matrix());
  ExpectPlanValid(scene, state, r, o, a, Options(7));
}

/// The box of the regrasp test: upright against the counter's wall (only reachable from the
/// top), to be placed lying with its top 1 cm from the wall (top grasps impossible there).
TEST(PickPlaceTest, ARegraspThroughAnIntermediatePlacement) {
  const auto scene = testing::DefaultScene();
  const int r = scene->GetRobot("jido"), o = scene->GetObject("box");
  const int counter = *scene->FindSupport("counter");
  const std::vector<RestingPose> poses = CalcRestingPoses(*scene->objects()[static_cast<std::size_t>(o)].mesh);
  int upright = -1, lying = -1;
  for (std::size_t i = 0; i < poses.size(); ++i) {
    if ((poses[i].n_O + Vector3d::UnitZ()).norm() < 1e-9) upright = static_cast<int>(i);
    if ((poses[i].n_O + Vector3d::UnitX()).norm() < 1e-9) lying = static_cast<int>(i);
  }
  ASSERT_GE(upright, 0);
  ASSERT_GE(lying, 0);
  const scene::Support& c = scene->supports()[static_cast<std::size_t>(counter)];
  scene::SceneState state(*scene);
  state.X_WO[static_cast<std::size_t>(o)] =
      CalcPlacementPose(poses[static_cast<std::size_t>(upright)], c, 8.90, 2.7, 0.0);
  PlaceTarget t;
  t.kind = PlaceTarget::Kind::kPose;
  t.X_WO = CalcPlacementPose(poses[static_cast<std::size_t>(lying)], c, 8.885, 3.2, M_PI);
  PickPlaceOptions opt = Options(3);
  opt.holding.reach.max_base_samples = 2000;
  opt.grasp.max_grasps = 16;
  const PickPlacePlan plan = PlanPickPlace(scene, state, r, o, t, opt);
  ExpectPlanValid(scene, state, r, o, plan, opt);
  EXPECT_GE(plan.intermediate_placements, 1);
  EXPECT_NE(plan.steps.front().grasp, plan.steps.back().grasp);
  bool regrasped = false;
  for (const TraceEntry& e : plan.trace.entries()) regrasped = regrasped || (e.op == OperatorKind::kRegrasp && e.flag == Flag::kSuccess);
  EXPECT_TRUE(regrasped) << plan.trace.ToText();
  EXPECT_EQ(plan.X_WO_final.matrix(), t.X_WO.matrix());
  // Without regrasping the same task fails at compatibility.
  opt.allow_regrasp = false;
  const PickPlacePlan direct = PlanPickPlace(scene, state, r, o, t, opt);
  ASSERT_FALSE(direct.ok());
  ASSERT_NE(direct.trace.LastFailure(), nullptr);
  EXPECT_EQ(direct.trace.LastFailure()->op, OperatorKind::kCompatibility);
}

/// The default scene with extra environment bodies and supports.
std::shared_ptr<const scene::SceneModel> SceneWith(const nlohmann::json& bodies, const nlohmann::json& supports) {
  std::ifstream in(imap::testing::SourceDir() / "deploy/scenes/default.json");
  nlohmann::json doc = nlohmann::json::parse(in);
  for (const auto& b : bodies) doc["environment"].push_back(b);
  for (const auto& s : supports) doc["supports"].push_back(s);
  scene::SceneLoadOptions lo;
  lo.acm.samples = 3000;
  lo.acm.cache_dir = std::filesystem::temp_directory_path() / "imap-tasks-tests-acm";
  return scene::LoadSceneFromJson(doc, "test scene", imap::testing::SourceDir() / "deploy/models", lo);
}

TEST(PickPlaceTest, ACagedObjectFailsAtTheGraspSetWithinTheTimeLimit) {
  // A closed box of 1 cm walls round the mug on the living-room table (mug at 1.75, 1.85).
  nlohmann::json cage = {{"name", "cage"}, {"shapes", nlohmann::json::array()}};
  auto wall = [&](double sx, double sy, double sz, double x, double y, double z) {
    cage["shapes"].push_back({{"box", {sx, sy, sz}}, {"pose", {{"xyz", {x, y, z}}}}});
  };
  wall(0.2, 0.01, 0.2, 1.75, 1.75, 0.85);
  wall(0.2, 0.01, 0.2, 1.75, 1.95, 0.85);
  wall(0.01, 0.2, 0.2, 1.65, 1.85, 0.85);
  wall(0.01, 0.2, 0.2, 1.85, 1.85, 0.85);
  wall(0.2, 0.2, 0.01, 1.75, 1.85, 0.955);
  const auto scene = SceneWith(nlohmann::json::array({cage}), nlohmann::json::array());
  const scene::SceneState state(*scene);
  PlaceTarget t;
  t.kind = PlaceTarget::Kind::kSupport;
  t.support = *scene->FindSupport("kitchen_table");
  PickPlaceOptions opt = Options();
  opt.time_limit = 20.0 * imap::testing::kTimeScale;
  const auto t0 = std::chrono::steady_clock::now();
  const PickPlacePlan plan = PlanPickPlace(scene, state, scene->GetRobot("jido"), scene->GetObject("mug"), t, opt);
  const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  EXPECT_FALSE(plan.ok());
  EXPECT_TRUE(plan.motions.empty());
  ASSERT_NE(plan.trace.LastFailure(), nullptr) << plan.trace.ToText();
  EXPECT_EQ(plan.trace.LastFailure()->op, OperatorKind::kGraspSet) << plan.trace.ToText();
  EXPECT_NE(plan.status.reason.find("grasp_set"), std::string::npos) << plan.status.reason;
  EXPECT_LT(s, opt.time_limit + 1.0);
}

TEST(PickPlaceTest, APlaceOutOfEveryReachFailsNamingTheOperator) {
  // A board 2.3 m up on the kitchen's south wall: nothing reaches it.
  const nlohmann::json board = {{"name", "high_board"}, {"pose", {{"xyz", {6.0, 0.2, 2.29}}}}, {"box", {0.8, 0.3, 0.02}}};
  const nlohmann::json support = {{"name", "high_board"}, {"top_of", "high_board"}};
  const auto scene = SceneWith(nlohmann::json::array({board}), nlohmann::json::array({support}));
  const scene::SceneState state(*scene);
  PlaceTarget t;
  t.kind = PlaceTarget::Kind::kSupport;
  t.support = *scene->FindSupport("high_board");
  PickPlaceOptions opt = Options();
  opt.time_limit = 30.0 * imap::testing::kTimeScale;
  const auto t0 = std::chrono::steady_clock::now();
  const PickPlacePlan plan = PlanPickPlace(scene, state, scene->GetRobot("jido"), scene->GetObject("glass"), t, opt);
  const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  EXPECT_FALSE(plan.ok());
  ASSERT_NE(plan.trace.LastFailure(), nullptr) << plan.trace.ToText();
  const OperatorKind op = plan.trace.LastFailure()->op;
  EXPECT_TRUE(op == OperatorKind::kRegrasp || op == OperatorKind::kCompatibility) << plan.trace.ToText();
  EXPECT_EQ(plan.status.flag, Flag::kUnreachable) << plan.trace.ToText();
  EXPECT_LT(s, opt.time_limit + 1.0);
}

TEST(PickPlaceTest, AShortTimeLimitStopsWithTheStateNamed) {
  const auto scene = testing::DefaultScene();
  const scene::SceneState state(*scene);
  PlaceTarget t;
  t.kind = PlaceTarget::Kind::kSupport;
  t.support = *scene->FindSupport("kitchen_table");
  PickPlaceOptions opt = Options();
  opt.time_limit = 1e-4;
  const PickPlacePlan plan = PlanPickPlace(scene, state, scene->GetRobot("jido"), scene->GetObject("glass"), t, opt);
  EXPECT_FALSE(plan.ok());
  EXPECT_EQ(plan.status.flag, Flag::kStopped) << plan.trace.ToText();
}

TEST(PickPlaceTest, BadInputIsRefused) {
  const auto scene = testing::DefaultScene();
  const scene::SceneState state(*scene);
  PlaceTarget t;
  t.kind = PlaceTarget::Kind::kSupport;
  t.support = 99;
  EXPECT_THROW(PlanPickPlace(scene, state, 0, 99, t), InvalidArgument);
  EXPECT_THROW(PlanPickPlace(scene, state, 7, 0, t), InvalidArgument);
  try {
    PlanPickPlace(scene, state, 0, 0, t);
    FAIL() << "a bad support index must be refused";
  } catch (const InvalidArgument& e) {
    EXPECT_STREQ(e.what(), "PlaceTarget.support 99 out of range [0, 5)");
  }
  // A pose in the air rests on nothing.
  t.kind = PlaceTarget::Kind::kPose;
  t.support = -1;
  t.X_WO = Eigen::Translation3d(4.0, 2.0, 1.0) * Isometry3d::Identity();
  const PickPlacePlan air = PlanPickPlace(scene, state, scene->GetRobot("jido"), scene->GetObject("glass"), t, Options());
  EXPECT_EQ(air.status.flag, Flag::kInvalidInput) << air.trace.ToText();
}

}  // namespace
}  // namespace imap::tasks
