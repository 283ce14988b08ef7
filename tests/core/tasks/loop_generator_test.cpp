#include "core/tasks/loop_generator.h"

#include <gtest/gtest.h>

#include <optional>

#include "core/common/check.h"
#include "core/grasp/robot_grasp.h"
#include "holding_test_util.h"
#include "tasks_test_util.h"

namespace imap::tasks {
namespace {

using Eigen::Isometry3d;
using Eigen::Vector3d;

std::vector<HeldGrasp> PlannedGrasps(const scene::SceneModel& scene, const scene::SceneState& state, int r, int o) {
  grasp::GraspPlannerOptions opt;
  opt.max_grasps = 6;
  const grasp::RobotGraspResult res = grasp::PlanRobotGrasps(scene, state, r, o, opt);
  std::vector<HeldGrasp> out;
  for (std::size_t i = 0; i < res.grasps.size(); ++i) {
    out.push_back(MakeHeldGrasp(scene.robots()[static_cast<std::size_t>(r)].model(),
                                state.X_WO[static_cast<std::size_t>(o)], res.grasps[i], static_cast<int>(i)));
  }
  return out;
}

/// The two grasps whose tool origins are farthest apart (a stand-in for the double-grasp planner).
std::pair<HeldGrasp, HeldGrasp> FarthestPair(const std::vector<HeldGrasp>& a, const std::vector<HeldGrasp>& b) {
  double best = -1;
  std::pair<HeldGrasp, HeldGrasp> pair;
  for (const HeldGrasp& ga : a) {
    for (const HeldGrasp& gb : b) {
      const double d = (ga.X_OT.translation() - gb.X_OT.translation()).norm();
      if (d > best) {
        best = d;
        pair = {ga, gb};
      }
    }
  }
  return pair;
}

std::string First(const std::vector<scene::CollisionPair>& p) { return p.empty() ? "" : p[0].a + " - " + p[0].b; }

/// Independent re-check of a closed-chain configuration.
void ExpectExchangeValid(const scene::SceneModel& scene, const scene::SceneState& state, const LoopProblem& p,
                         const ExchangeConfiguration& x) {
  // Closure: both hands at their grasps (forward kinematics recomputed), within limits.
  testing::ExpectToolAtGrasp(scene, p.robot_a, x.q_a, x.X_WO, p.grasp_a);
  testing::ExpectToolAtGrasp(scene, p.robot_b, x.q_b, x.X_WO, p.grasp_b);
  scene::SceneState both = state;
  both.q[static_cast<std::size_t>(p.robot_a)] = x.q_a;
  both.q[static_cast<std::size_t>(p.robot_b)] = x.q_b;
  scene::CollisionData cd(scene);
  for (const auto& [r, q, g] : {std::tuple{p.robot_a, x.q_a, p.grasp_a}, std::tuple{p.robot_b, x.q_b, p.grasp_b}}) {
    scene::SceneState held = both;
    AttachHeld(scene, held, r, p.object, g);
    scene::CollisionFilter links;  // the robot's links against everything, the other robot included
    links.attached = false;
    EXPECT_TRUE(scene::FindCollisions(scene, held, r, q, cd, links).empty())
        << First(scene::FindCollisions(scene, held, r, q, cd, links));
    scene::CollisionFilter object_env;  // the object against the environment and its holder's arm
    object_env.objects = false;
    object_env.other_robots = false;
    EXPECT_TRUE(scene::FindCollisions(scene, held, r, q, cd, object_env).empty())
        << First(scene::FindCollisions(scene, held, r, q, cd, object_env));
  }
}

class LoopGeneratorTest : public ::testing::Test {
 protected:
  std::shared_ptr<const scene::SceneModel> scene_ = testing::DefaultScene();
  LoopProblem Problem(const scene::SceneState& state, int a, int b) {
    const int o = scene_->GetObject("box");
    const auto ga = PlannedGrasps(*scene_, state, a, o);
    const auto gb = PlannedGrasps(*scene_, state, b, o);
    EXPECT_FALSE(ga.empty());
    EXPECT_FALSE(gb.empty());
    LoopProblem p;
    p.object = o;
    p.robot_a = a;
    p.robot_b = b;
    std::tie(p.grasp_a, p.grasp_b) = FarthestPair(ga, gb);
    p.xy_lower = {2.0, 1.2};  // the middle of the living room
    p.xy_upper = {4.5, 2.8};
    p.R_upright = state.X_WO[static_cast<std::size_t>(o)].linear();
    return p;
  }
};

TEST_F(LoopGeneratorTest, JidoHandsTheBoxToJido2) {
  const scene::SceneState state(*scene_);
  const LoopProblem p = Problem(state, scene_->GetRobot("jido"), scene_->GetRobot("jido2"));
  ASSERT_FALSE(p.grasp_a.hand_q.empty());
  HoldingData da(*scene_, p.robot_a), db(*scene_, p.robot_b);
  LoopOptions opt;
  opt.count = 3;
  const LoopResult r = SampleExchangeConfigurations(*scene_, state, p, da, db, opt);
  ASSERT_TRUE(r.status.ok()) << r.status.reason;
  ASSERT_EQ(r.configurations.size(), 3u);
  for (const ExchangeConfiguration& x : r.configurations) {
    ExpectExchangeValid(*scene_, state, p, x);
    EXPECT_GE(x.X_WO.translation().x(), p.xy_lower.x());
    EXPECT_LE(x.X_WO.translation().y(), p.xy_upper.y());
    // Upright kept: the box's z axis stays vertical.
    EXPECT_TRUE(x.X_WO.linear().col(2).isApprox(p.R_upright.col(2), 1e-12));
  }
  // Deterministic.
  const LoopResult again = SampleExchangeConfigurations(*scene_, state, p, da, db, opt);
  ASSERT_EQ(again.configurations.size(), r.configurations.size());
  EXPECT_EQ(again.configurations[2].q_b, r.configurations[2].q_b);
  EXPECT_EQ(again.configurations[2].X_WO.matrix(), r.configurations[2].X_WO.matrix());
}

/// Planned whole-robot grasps of both robots on the object in its state pose, paired so that
/// the two hands do not touch: robot a's end-effector links at its grasp configuration
/// against robot b at its own (both hold the object at the same pose). Of those pairs, the
/// one with the tool origins farthest apart.
std::optional<std::pair<HeldGrasp, HeldGrasp>> HandsApartPair(const scene::SceneModel& scene,
                                                              const scene::SceneState& state, int a, int b, int o) {
  grasp::GraspPlannerOptions opt;
  opt.max_grasps = 12;
  const grasp::RobotGraspResult ra = grasp::PlanRobotGrasps(scene, state, a, o, opt);
  opt.max_grasps = 6;
  const grasp::RobotGraspResult rb = grasp::PlanRobotGrasps(scene, state, b, o, opt);
  const robot::RobotModel& ma = scene.robots()[static_cast<std::size_t>(a)].model();
  const robot::RobotModel& mb = scene.robots()[static_cast<std::size_t>(b)].model();
  std::vector<int> hand_a;
  for (const std::string& l : ma.description().end_effector.links) hand_a.push_back(ma.GetLink(l, "test"));
  scene::CollisionFilter hands;
  hands.self = hands.environment = hands.objects = hands.attached = false;
  hands.links = hand_a;
  scene::CollisionData cd(scene);
  scene::SceneState both = state;
  const Eigen::Isometry3d& X_WO = state.X_WO[static_cast<std::size_t>(o)];
  std::optional<std::pair<HeldGrasp, HeldGrasp>> best;
  double best_d = -1;
  for (std::size_t i = 0; i < ra.grasps.size(); ++i) {
    for (std::size_t j = 0; j < rb.grasps.size(); ++j) {
      both.q[static_cast<std::size_t>(b)] = rb.grasps[j].q;
      if (scene::IsInCollision(scene, both, a, ra.grasps[i].q, cd, hands)) continue;
      const double d = (ra.grasps[i].X_WT.translation() - rb.grasps[j].X_WT.translation()).norm();
      if (d <= best_d) continue;
      best_d = d;
      best = std::pair{MakeHeldGrasp(ma, X_WO, ra.grasps[i], static_cast<int>(i)),
                       MakeHeldGrasp(mb, X_WO, rb.grasps[j], static_cast<int>(j))};
    }
  }
  return best;
}

// Robot -> human hand-over (thesis 2.4): the human's grasp comes from its own whole-robot grasp
// planner (human_hand, numeric arm), as the robot's does.
TEST_F(LoopGeneratorTest, JidoHandsTheGlassToTheHuman) {
  const scene::SceneState state(*scene_);
  const int o = scene_->GetObject("glass");
  LoopProblem p;
  p.object = o;
  p.robot_a = scene_->GetRobot("jido");
  p.robot_b = scene_->GetRobot("human");
  const auto pair = HandsApartPair(*scene_, state, p.robot_a, p.robot_b, o);
  ASSERT_TRUE(pair.has_value()) << "no pair of planned grasps with the hands apart";
  std::tie(p.grasp_a, p.grasp_b) = *pair;
  ASSERT_FALSE(p.grasp_b.hand_q.empty());  // the human's fingers closed onto the glass
  p.xy_lower = {2.0, 1.2};
  p.xy_upper = {4.5, 2.8};
  p.R_upright = state.X_WO[static_cast<std::size_t>(o)].linear();
  HoldingData da(*scene_, p.robot_a), db(*scene_, p.robot_b);
  LoopOptions opt;
  opt.count = 2;
  const LoopResult r = SampleExchangeConfigurations(*scene_, state, p, da, db, opt);
  ASSERT_TRUE(r.status.ok()) << r.status.reason;
  ASSERT_EQ(r.configurations.size(), 2u);
  for (const ExchangeConfiguration& x : r.configurations) {
    ExpectExchangeValid(*scene_, state, p, x);
    EXPECT_TRUE(x.X_WO.linear().col(2).isApprox(p.R_upright.col(2), 1e-12));  // the glass stays upright
  }
}

TEST_F(LoopGeneratorTest, EmptyClosureIntervalWhenTheObjectMustBeTooHigh) {
  const scene::SceneState state(*scene_);
  LoopProblem p;
  p.object = scene_->GetObject("box");
  p.robot_a = scene_->GetRobot("jido");
  p.robot_b = scene_->GetRobot("jido2");
  p.grasp_a.X_OT.translation() = Vector3d(0, 0, 0.1);
  p.grasp_b.X_OT.translation() = Vector3d(0, 0, -0.1);
  p.xy_lower = {3, 2};
  p.xy_upper = {3.5, 2.5};
  p.z_bounds = {2.6, 3.0};  // above both shells
  HoldingData da(*scene_, p.robot_a), db(*scene_, p.robot_b);
  LoopOptions opt;
  opt.max_object_samples = 20;
  const LoopResult r = SampleExchangeConfigurations(*scene_, state, p, da, db, opt);
  EXPECT_EQ(r.status.flag, Flag::kNoSolution);
  EXPECT_EQ(r.closure_empty, 20);
  EXPECT_NE(r.status.reason.find("20 empty closure intervals"), std::string::npos);
}

TEST_F(LoopGeneratorTest, RejectsBadProblems) {
  const scene::SceneState state(*scene_);
  LoopProblem p;
  p.object = scene_->GetObject("box");
  p.robot_a = p.robot_b = scene_->GetRobot("jido");
  p.xy_upper = {1, 1};
  HoldingData da(*scene_, p.robot_a);
  try {
    SampleExchangeConfigurations(*scene_, state, p, da, da);
    FAIL();
  } catch (const InvalidArgument& e) {
    EXPECT_STREQ(e.what(), "SampleExchangeConfigurations: robot_a and robot_b are both 0");
  }
  p.robot_b = scene_->GetRobot("jido2");
  try {
    SampleExchangeConfigurations(*scene_, state, p, da, da);
    FAIL();
  } catch (const InvalidArgument& e) {
    EXPECT_STREQ(e.what(), "SampleExchangeConfigurations: HoldingData for robot_b was built for robot 0, not 1");
  }
}

}  // namespace
}  // namespace imap::tasks
