// The hand-over task planner (thesis 2.4, figure 2.6) in the default scene: both grasps on the
// object at the exchange within 1e-6, the robots mutually free, every motion re-validated.
#include "core/tasks/hand_over.h"

#include <gtest/gtest.h>

#include <fstream>
#include <nlohmann/json.hpp>

#include "core/common/check.h"
#include "core/scene/scene_file.h"
#include "holding_test_util.h"
#include "plan_check.h"
#include "tasks_test_util.h"

namespace imap::tasks {
namespace {

using Eigen::Isometry3d;

HandOverOptions Options(std::uint64_t seed = 1) {
  HandOverOptions o;
  o.seed = seed;
  o.time_limit = 90.0 * imap::testing::kTimeScale;
  return o;
}

/// One robot holding the object at the exchange, the other robot ignored (its hand touches
/// the object too): links free of everything, the object free of all but the hand.
void ExpectHolds(const scene::SceneModel& scene, const scene::SceneState& state, int robot, int object,
                 const Eigen::VectorXd& q, const HeldGrasp& g) {
  scene::SceneState held = state;
  AttachHeld(scene, held, robot, object, g);
  scene::CollisionData cd(scene);
  scene::CollisionFilter f;
  f.other_robots = false;
  const auto pairs = scene::FindCollisions(scene, held, robot, q, cd, f);
  EXPECT_TRUE(pairs.empty()) << (pairs.empty() ? "" : pairs[0].a + " - " + pairs[0].b);
}

void ExpectHandOverValid(const std::shared_ptr<const scene::SceneModel>& scene, const scene::SceneState& state,
                         int giver, int receiver, int object, const HandOverPlan& plan, const HandOverOptions& o) {
  ASSERT_TRUE(plan.ok()) << plan.status.reason << "\n" << plan.trace.ToText();
  ASSERT_FALSE(plan.fallback) << plan.fallback_reason;
  ASSERT_TRUE(plan.exchange.has_value());
  const ExchangeConfiguration& x = *plan.exchange;
  // The closed chain: both tools at their grasps of the object at the exchange pose.
  testing::ExpectToolAtGrasp(*scene, giver, x.q_a, x.X_WO, plan.giver_grasp);
  testing::ExpectToolAtGrasp(*scene, receiver, x.q_b, x.X_WO, plan.receiver_grasp);
  // Mutually free: the two robots' links do not touch; each holding is free.
  scene::SceneState both = state;
  both.q[static_cast<std::size_t>(receiver)] = x.q_b;
  scene::CollisionData cd(*scene);
  scene::CollisionFilter robots_only;
  robots_only.self = false;
  robots_only.environment = false;
  robots_only.objects = false;
  robots_only.attached = false;
  EXPECT_TRUE(scene::FindCollisions(*scene, both, giver, x.q_a, cd, robots_only).empty());
  ExpectHolds(*scene, state, giver, object, x.q_a, plan.giver_grasp);
  ExpectHolds(*scene, state, receiver, object, x.q_b, plan.receiver_grasp);
  // The motions, replayed.
  const scene::SceneState end = testing::ExpectMotionsValid(
      scene, state, object, plan.motions,
      [&](const Motion& m) -> const HeldGrasp& { return m.grasp == 1 ? plan.receiver_grasp : plan.giver_grasp; },
      o.giver_motion.resolution);
  EXPECT_EQ(end.q[static_cast<std::size_t>(receiver)], x.q_b);
  const Isometry3d& X = end.X_WO[static_cast<std::size_t>(object)];
  EXPECT_LT((X.translation() - x.X_WO.translation()).norm(), 1e-6);
  // Order: giver transit, approach, lift, transfer; receiver transit, approach; giver release, retreat.
  ASSERT_EQ(plan.motions.size(), 8u);
  EXPECT_EQ(plan.motions[3].kind, MotionKind::kTransfer);
  EXPECT_EQ(plan.motions[3].waypoints.back(), x.q_a);
  EXPECT_EQ(plan.motions[4].robot, receiver);
  EXPECT_EQ(plan.motions[5].kind, MotionKind::kApproach);
  EXPECT_EQ(plan.motions[7].kind, MotionKind::kRetreat);
  EXPECT_EQ(plan.motions[7].robot, giver);
}

TEST(HandOverTest, JidoHandsTheGlassToJido2) {
  const auto scene = testing::DefaultScene();
  const scene::SceneState state(*scene);
  const int g = scene->GetRobot("jido"), r = scene->GetRobot("jido2"), o = scene->GetObject("glass");
  // Seed 2: no straight approach is free for the giver; it reaches the open grasp directly.
  const HandOverPlan other = PlanHandOver(scene, state, g, r, o, Options(2));
  ExpectHandOverValid(scene, state, g, r, o, other, Options(2));
  const HandOverPlan plan = PlanHandOver(scene, state, g, r, o, Options());
  ExpectHandOverValid(scene, state, g, r, o, plan, Options());
  // The trace follows figure 2.6.
  std::vector<std::string> states;
  for (const TraceEntry& e : plan.trace.entries())
    if (e.flag == Flag::kSuccess) states.push_back(e.state);
  ASSERT_GE(states.size(), 8u);
  EXPECT_EQ(states[0], "decomposition");
  EXPECT_EQ(states[1], "double_grasp");
  EXPECT_EQ(states[2], "exchange_configurations");
  EXPECT_EQ(states[3], "compatibility");
}

TEST(HandOverTest, LearntExchangeConfigurationsServeTheNextHandOver) {
  const auto scene = testing::DefaultScene();
  const scene::SceneState state(*scene);
  const int g = scene->GetRobot("jido"), r = scene->GetRobot("jido2"), o = scene->GetObject("glass");
  HandOverOptions opt = Options(3);
  opt.exchange_cache = std::make_shared<ExchangeCache>();
  opt.learn_count = 4;
  const HandOverPlan first = PlanHandOver(scene, state, g, r, o, opt);
  ExpectHandOverValid(scene, state, g, r, o, first, opt);
  EXPECT_EQ(first.exchange_source, "learnt");
  EXPECT_EQ(opt.exchange_cache->size(), 1u);
  const HandOverPlan second = PlanHandOver(scene, state, g, r, o, opt);
  ExpectHandOverValid(scene, state, g, r, o, second, opt);
  EXPECT_EQ(second.exchange_source, "cache");
  EXPECT_EQ(second.exchange->X_WO.matrix(), first.exchange->X_WO.matrix());
  // With the mug moved onto the learnt exchange pose, that configuration is re-checked away.
  scene::SceneState moved = state;
  moved.X_WO[static_cast<std::size_t>(scene->GetObject("mug"))] = first.exchange->X_WO;
  const HandOverPlan third = PlanHandOver(scene, moved, g, r, o, opt);
  ExpectHandOverValid(scene, moved, g, r, o, third, opt);
  EXPECT_NE(third.exchange->X_WO.matrix(), first.exchange->X_WO.matrix());
}

TEST(HandOverTest, JidoHandsTheGlassToTheHuman) {
  const auto scene = testing::DefaultScene();
  const scene::SceneState state(*scene);
  const int g = scene->GetRobot("jido"), r = scene->GetRobot("human"), o = scene->GetObject("glass");
  const HandOverPlan plan = PlanHandOver(scene, state, g, r, o, Options());
  ExpectHandOverValid(scene, state, g, r, o, plan, Options());
}

TEST(HandOverTest, AnObjectTooSmallForTwoHandsIsPlacedNearTheReceiver) {
  std::ifstream in(imap::testing::SourceDir() / "deploy/scenes/default.json");
  nlohmann::json doc = nlohmann::json::parse(in);
  doc["objects"].push_back({{"name", "die"}, {"box", {0.04, 0.04, 0.04}}, {"on", "living_table"}, {"xy", {1.3, 1.8}}});
  scene::SceneLoadOptions lo;
  lo.acm.samples = 3000;
  lo.acm.cache_dir = std::filesystem::temp_directory_path() / "imap-tasks-tests-acm";
  const std::shared_ptr<const scene::SceneModel> scene =
      scene::LoadSceneFromJson(doc, "die scene", imap::testing::SourceDir() / "deploy/models", lo);
  const scene::SceneState state(*scene);
  const int g = scene->GetRobot("jido"), r = scene->GetRobot("jido2"), o = scene->GetObject("die");
  const HandOverPlan plan = PlanHandOver(scene, state, g, r, o, Options());
  ASSERT_TRUE(plan.ok()) << plan.status.reason << "\n" << plan.trace.ToText();
  EXPECT_TRUE(plan.fallback);
  EXPECT_FALSE(plan.fallback_reason.empty());
  EXPECT_FALSE(plan.exchange.has_value());
  EXPECT_GE(plan.final_support, 0);
  // The receiver can take it there: its configuration holds the object at the final pose.
  testing::ExpectToolAtGrasp(*scene, r, plan.q_receiver, plan.X_WO_final, plan.receiver_grasp);
  // The giver's pick-and-place, replayed.
  const scene::SceneState end = testing::ExpectMotionsValid(
      scene, state, o, plan.motions, [&](const Motion&) -> const HeldGrasp& { return plan.giver_grasp; },
      Options().giver_motion.resolution);
  EXPECT_LT((end.X_WO[static_cast<std::size_t>(o)].translation() - plan.X_WO_final.translation()).norm(), 1e-6);
  bool fell_back = false;
  for (const TraceEntry& e : plan.trace.entries()) fell_back = fell_back || e.state == "fallback_placement";
  EXPECT_TRUE(fell_back) << plan.trace.ToText();
}

TEST(HandOverTest, BadInputIsRefused) {
  const auto scene = testing::DefaultScene();
  const scene::SceneState state(*scene);
  EXPECT_THROW(PlanHandOver(scene, state, 0, 0, 0), InvalidArgument);
  EXPECT_THROW(PlanHandOver(scene, state, 0, 9, 0), InvalidArgument);
  EXPECT_THROW(PlanHandOver(scene, state, 0, 1, 99), InvalidArgument);
}

}  // namespace
}  // namespace imap::tasks
