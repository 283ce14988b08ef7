#include "core/tasks/regrasp.h"

#include <gtest/gtest.h>

#include "core/common/check.h"
#include "holding_test_util.h"
#include "tasks_test_util.h"

namespace imap::tasks {
namespace {

using Eigen::Isometry3d;
using Eigen::Matrix3d;
using Eigen::Vector3d;

/// Gripper3 grasps of the 0.16 x 0.06 x 0.21 box across its 6 cm side (tool Z = approach,
/// tool Y = closing direction, CalcToolInGrasp's convention), fingers opened to 0.04 of 0.05.
HeldGrasp BoxGrasp(const scene::SceneModel& scene, int robot, const Vector3d& approach_O, const Vector3d& p_OT,
                   int id) {
  HeldGrasp g;
  const Vector3d z = approach_O.normalized();
  const Vector3d y = Vector3d::UnitY();
  g.X_OT.linear().col(0) = y.cross(z);
  g.X_OT.linear().col(1) = y;
  g.X_OT.linear().col(2) = z;
  g.X_OT.translation() = p_OT;
  g.id = id;
  const robot::RobotModel& m = scene.robots()[static_cast<std::size_t>(robot)].model();
  g.hand_q.emplace_back(*m.FindQ("gripper_joint"), 0.04);
  return g;
}

class RegraspTest : public ::testing::Test {
 protected:
  void SetUp() override {
    r_ = scene_->GetRobot("jido");
    o_ = scene_->GetObject("box");
    counter_ = *scene_->FindSupport("counter");
    kitchen_ = *scene_->FindSupport("kitchen_table");
    poses_ = CalcRestingPoses(*scene_->objects()[static_cast<std::size_t>(o_)].mesh);
    for (std::size_t i = 0; i < poses_.size(); ++i) {
      if ((poses_[i].n_O + Vector3d::UnitZ()).norm() < 1e-9) upright_ = static_cast<int>(i);
      if ((poses_[i].n_O + Vector3d::UnitX()).norm() < 1e-9) lying_ = static_cast<int>(i);
    }
    // A: from the top of the upright box; B: from its +x end.
    top_ = BoxGrasp(*scene_, r_, -Vector3d::UnitZ(), Vector3d(0, 0, 0.075), 0);
    side_ = BoxGrasp(*scene_, r_, -Vector3d::UnitX(), Vector3d(0.05, 0, 0), 1);
    const scene::Support& c = scene_->supports()[static_cast<std::size_t>(counter_)];
    // Pick: upright against the east wall (x = 9.0), its +x end 2 cm from it: no room for the
    // side grasp. Place: lying on its -x end with its top (+z_O) 1 cm from the wall: no room
    // for the top grasp.
    pick_ = {CalcPlacementPose(poses_[static_cast<std::size_t>(upright_)], c, 8.90, 2.7, 0.0), counter_};
    place_ = {CalcPlacementPose(poses_[static_cast<std::size_t>(lying_)], c, 8.885, 3.2, M_PI), counter_};
  }
  std::shared_ptr<const scene::SceneModel> scene_ = testing::DefaultScene();
  int r_ = -1, o_ = -1, counter_ = -1, kitchen_ = -1, upright_ = -1, lying_ = -1;
  std::vector<RestingPose> poses_;
  HeldGrasp top_, side_;
  ObjectPose pick_, place_;
  /// The counter is 0.6 m deep and the box stands at its back: few base placements reach it.
  static RegraspOptions Options() {
    RegraspOptions o;
    o.holding.reach.max_base_samples = 2000;
    return o;
  }
  static CompatibilityOptions CompatOptions() {
    CompatibilityOptions o;
    o.holding = Options().holding;
    return o;
  }
};

TEST_F(RegraspTest, PremiseEachGraspWorksAtOnlyOneEnd) {
  ASSERT_GE(upright_, 0);
  ASSERT_GE(lying_, 0);
  EXPECT_TRUE(place_.X_WO.linear().col(2).isApprox(Vector3d::UnitX(), 1e-12));  // top towards the wall
  const scene::SceneState state(*scene_);
  HoldingData data(*scene_, r_);
  const CompatibilityResult top = CheckCompatibility(*scene_, state, o_, top_, pick_, place_, data, CompatOptions());
  EXPECT_EQ(top.failed, FailedPose::kPlace) << top.status.reason;
  const CompatibilityResult side = CheckCompatibility(*scene_, state, o_, side_, pick_, place_, data, CompatOptions());
  EXPECT_EQ(side.failed, FailedPose::kPick) << side.status.reason;
  // The side grasp does hold it at the place pose.
  const CompatibilityResult side_rev =
      CheckCompatibility(*scene_, state, o_, side_, place_, pick_, data, CompatOptions());
  EXPECT_EQ(side_rev.failed, FailedPose::kPlace)
      << "side grasp must fail at the pick pose only" << side_rev.status.reason;
}

TEST_F(RegraspTest, FindsASequenceThroughAnIntermediatePlacement) {
  const scene::SceneState state(*scene_);
  HoldingData data(*scene_, r_);
  scene::CollisionData cd(*scene_);
  RegraspProblem problem;
  problem.object = o_;
  problem.grasps = {top_, side_};
  problem.pick = pick_;
  problem.place = place_;
  PlacementOptions popt;
  popt.count = 4;
  popt.resting = {upright_};
  const PlacementResult inter = SamplePlacements(*scene_, state, o_, kitchen_, poses_, popt, cd);
  ASSERT_TRUE(inter.status.ok()) << inter.status.reason;
  problem.intermediate = inter.placements;
  const RegraspResult r = PlanRegrasp(*scene_, state, problem, data, Options());
  ASSERT_TRUE(r.status.ok()) << r.status.reason;
  ASSERT_EQ(r.steps.size(), 4u);
  EXPECT_EQ(r.intermediate_placements(), 1);
  EXPECT_EQ(r.steps[0].move, RegraspMove::kStart);
  EXPECT_EQ(r.steps[0].placement, 0);
  EXPECT_EQ(r.steps[0].grasp, 0);  // only the top grasp at the pick
  EXPECT_EQ(r.steps[1].move, RegraspMove::kTransfer);
  EXPECT_GE(r.steps[1].placement, 2);
  EXPECT_EQ(r.steps[1].grasp, 0);
  EXPECT_EQ(r.steps[2].move, RegraspMove::kTransit);
  EXPECT_EQ(r.steps[2].placement, r.steps[1].placement);
  EXPECT_EQ(r.steps[2].grasp, 1);
  EXPECT_EQ(r.steps[3].move, RegraspMove::kTransfer);
  EXPECT_EQ(r.steps[3].placement, 1);
  EXPECT_EQ(r.steps[3].grasp, 1);
  EXPECT_TRUE(r.steps[3].X_WO.isApprox(place_.X_WO, 1e-12));
  for (const RegraspStep& s : r.steps) {
    const HeldGrasp& g = problem.grasps[static_cast<std::size_t>(s.grasp)];
    testing::ExpectToolAtGrasp(*scene_, r_, s.q, s.X_WO, g);
    testing::ExpectHoldingFree(*scene_, state, r_, o_, s.q, g);
  }
}

TEST_F(RegraspTest, DirectWhenOneGraspIsCompatible) {
  const scene::SceneState state(*scene_);
  HoldingData data(*scene_, r_);
  RegraspProblem problem;
  problem.object = o_;
  problem.grasps = {side_, top_};
  problem.pick = pick_;
  const scene::Support& k = scene_->supports()[static_cast<std::size_t>(kitchen_)];
  problem.place = {CalcPlacementPose(poses_[static_cast<std::size_t>(upright_)], k, 7.2, 1.3, 0.4), kitchen_};
  const RegraspResult r = PlanRegrasp(*scene_, state, problem, data, Options());
  ASSERT_TRUE(r.status.ok()) << r.status.reason;
  ASSERT_EQ(r.steps.size(), 2u);
  EXPECT_EQ(r.intermediate_placements(), 0);
  EXPECT_EQ(r.steps[0].grasp, 1);
  EXPECT_EQ(r.steps[1].grasp, 1);
}

TEST_F(RegraspTest, NoSequenceWithoutIntermediatePlacements) {
  const scene::SceneState state(*scene_);
  HoldingData data(*scene_, r_);
  RegraspProblem problem;
  problem.object = o_;
  problem.grasps = {top_, side_};
  problem.pick = pick_;
  problem.place = place_;
  const RegraspResult r = PlanRegrasp(*scene_, state, problem, data, Options());
  EXPECT_EQ(r.status.flag, Flag::kNoSolution);
  EXPECT_TRUE(r.steps.empty());
  EXPECT_NE(r.status.reason.find("no regrasp sequence"), std::string::npos);
  problem.grasps = {side_};
  const RegraspResult none = PlanRegrasp(*scene_, state, problem, data, Options());
  EXPECT_EQ(none.status.flag, Flag::kUnreachable);
  EXPECT_NE(none.status.reason.find("pick pose"), std::string::npos);
  problem.grasps.clear();
  try {
    PlanRegrasp(*scene_, state, problem, data, Options());
    FAIL();
  } catch (const InvalidArgument& e) {
    EXPECT_STREQ(e.what(), "PlanRegrasp: problem.grasps is empty");
  }
}

TEST_F(RegraspTest, StopsWhenAsked) {
  const scene::SceneState state(*scene_);
  HoldingData data(*scene_, r_);
  RegraspProblem problem;
  problem.object = o_;
  problem.grasps = {top_, side_};
  problem.pick = pick_;
  problem.place = place_;
  StopSource source;
  source.RequestStop(StopReason::kDeadline);
  const RegraspResult r = PlanRegrasp(*scene_, state, problem, data, {}, source.token());
  EXPECT_EQ(r.status.flag, Flag::kStopped);
  EXPECT_EQ(r.nodes_tested, 0);
}

}  // namespace
}  // namespace imap::tasks
