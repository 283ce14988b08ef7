// Transit, approach (thesis 5.3.4) and transfer (2.3.1) paths of the pick-and-place example of
// thesis 5.4: jido takes the glass from the living-room table to the kitchen table.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "core/common/check.h"
#include "core/grasp/robot_grasp.h"
#include "core/planning/motion_planner.h"
#include "core/robot/ik_numeric.h"
#include "core/robot/kinematics.h"
#include "core/robot/reach.h"
#include "planning_test_util.h"

namespace imap::planning {
namespace {

using ::testing::HasSubstr;
using testing::DefaultScene;
using testing::FirstInvalidSegment;

struct Pick {
  grasp::RobotGrasp grasp;
  PathResult approach;
};

/// Plans grasps of the glass and the approach to the first grasp that has one.
Pick PlanPick(const std::shared_ptr<const scene::SceneModel>& scene, int robot, int glass) {
  grasp::GraspPlannerOptions opt;
  opt.max_grasps = 4;
  const grasp::RobotGraspResult grasps = grasp::PlanRobotGrasps(*scene, scene::SceneState(*scene), robot, glass, opt);
  EXPECT_EQ(grasps.status, grasp::GraspPlanStatus::kOk) << grasps.reason;
  Pick pick;
  for (const grasp::RobotGrasp& g : grasps.grasps) {
    ApproachRequest a;
    a.path.scene = scene;
    a.path.robot = robot;
    a.path.start = scene->robots()[static_cast<std::size_t>(robot)].q_start;
    a.path.goal = g.q;
    a.path.seed = 2;
    a.approach_T = Eigen::Vector3d::UnitZ();  // gripper3: T's Z is the approach (robot_grasp.h)
    a.distance = 0.08;
    a.steps = 8;
    a.object = glass;
    pick.approach = PlanApproach(a);
    pick.grasp = g;
    if (pick.approach.ok()) break;
  }
  return pick;
}

TEST(TransferTest, ApproachEndsWithAStraightToolMotionOntoTheGrasp) {
  const auto scene = DefaultScene();
  const int robot = scene->GetRobot("jido"), glass = scene->GetObject("glass");
  const Pick pick = PlanPick(scene, robot, glass);
  ASSERT_TRUE(pick.approach.ok()) << pick.approach.reason;
  const std::vector<Eigen::VectorXd>& w = pick.approach.waypoints;
  const Eigen::VectorXd& q_start = scene->robots()[static_cast<std::size_t>(robot)].q_start;
  EXPECT_EQ(w.front(), q_start);
  EXPECT_EQ(w.back(), pick.grasp.q);  // ends exactly at the grasp, hand closed
  ASSERT_GE(w.size(), 10u);
  // The last 8 intervals before the closing: the tool moves on a line along its Z by 8 cm.
  const auto& ri = scene->robots()[static_cast<std::size_t>(robot)];
  const robot::RobotModel& m = ri.model();
  robot::RobotData data(m);
  robot::CalcForwardKinematics(m, w[w.size() - 2], data, ri.X_WM);
  const Eigen::Isometry3d X_WT_grasp = robot::CalcToolPose(m, data);
  const Eigen::Vector3d z_W = X_WT_grasp.linear().col(2);
  for (int k = 0; k <= 8; ++k) {
    robot::CalcForwardKinematics(m, w[w.size() - 2 - static_cast<std::size_t>(k)], data, ri.X_WM);
    const Eigen::Isometry3d X_WT = robot::CalcToolPose(m, data);
    const Eigen::Vector3d expected = X_WT_grasp.translation() - z_W * (0.01 * k);
    EXPECT_LT((X_WT.translation() - expected).norm(), 1e-6) << "step " << k;
    EXPECT_LT((X_WT.linear() - X_WT_grasp.linear()).norm(), 1e-6) << "step " << k;
  }
  // Up to the pre-grasp the path is free in the real world (10x finer); the straight part may
  // touch only the glass.
  const std::vector<Eigen::VectorXd> transit(w.begin(), w.end() - 9);
  EXPECT_EQ(FirstInvalidSegment(scene, scene::SceneState(*scene), robot, transit, 0.002), -1);
  scene::SceneState no_glass(*scene);
  no_glass.X_WO[static_cast<std::size_t>(glass)] = Eigen::Translation3d(1e4, 0, 0) * Eigen::Isometry3d::Identity();
  EXPECT_EQ(FirstInvalidSegment(scene, no_glass, robot, w, 0.002), -1);
}

TEST(TransferTest, GlassCarriedFromLivingRoomTableToKitchenTable) {
  const auto scene = DefaultScene();
  const int robot = scene->GetRobot("jido"), glass = scene->GetObject("glass");
  const auto& ri = scene->robots()[static_cast<std::size_t>(robot)];
  const robot::RobotModel& m = ri.model();
  grasp::GraspPlannerOptions opt;
  opt.max_grasps = 4;
  const grasp::RobotGraspResult grasps = grasp::PlanRobotGrasps(*scene, scene::SceneState(*scene), robot, glass, opt);
  ASSERT_EQ(grasps.status, grasp::GraspPlanStatus::kOk) << grasps.reason;

  const Eigen::Isometry3d X_WO_pick = scene->objects()[static_cast<std::size_t>(glass)].X_WB;
  const Eigen::Isometry3d X_WO_place =
      Eigen::Translation3d(0, 0, 0.05) * scene->places()[static_cast<std::size_t>(scene->FindPlace("kitchen_table_free").value())].X_WP;
  bool planned = false;
  for (const grasp::RobotGrasp& g : grasps.grasps) {
    // Grasped: the glass is part of the robot (attached to the tool link where it stands).
    auto state = std::make_shared<scene::SceneState>(*scene);
    state->q[static_cast<std::size_t>(robot)] = g.q;
    scene::AttachInPlace(*scene, *state, glass, robot, m.description().tool.link);
    robot::RobotData data(m);
    robot::CalcForwardKinematics(m, g.q, data, ri.X_WM);
    const Eigen::Isometry3d X_WT_pick = robot::CalcToolPose(m, data);
    const Eigen::Isometry3d X_OT = X_WO_pick.inverse() * X_WT_pick;
    // Lift 5 cm, then plan to a pre-place 5 cm above the kitchen table.
    Eigen::VectorXd q_lift = g.q;
    Rng rng(1);
    const robot::NumericIkResult lift = robot::SolveIkNumeric(m, robot::MakeArmChain(m),
                                                              Eigen::Translation3d(0, 0, 0.05) * X_WT_pick, q_lift,
                                                              data, rng, {}, ri.X_WM);
    if (!lift.solved) continue;
    scene::CollisionData cd(*scene);
    const robot::ConfigurationFilter free = [&](const Eigen::VectorXd& q) {
      return !scene::IsInCollision(*scene, *state, robot, q, cd);
    };
    if (!free(q_lift)) continue;
    const robot::ReachResult place = robot::FindReachingConfiguration(
        m, ri.collision->ik.get(), X_WO_place * X_OT, X_WO_place.translation(), q_lift, data, rng, {}, free, ri.X_WM);
    if (!place.found) continue;

    PathRequest r;
    r.scene = scene;
    r.state = state;
    r.robot = robot;
    r.start = q_lift;
    r.goal = place.q;
    r.seed = 4;
    r.time_limit = 30.0 * imap::testing::kTimeScale;  // a bound for loaded test machines; ~2 s CPU when idle
    const PathResult res = PlanPath(r);
    ASSERT_TRUE(res.ok()) << res.reason;
    std::printf("transfer: %zu waypoints, %.2f s, %ld checks\n", res.waypoints.size(), res.planning_time,
                res.collision_checks);
    EXPECT_EQ(res.waypoints.front(), q_lift);
    EXPECT_EQ(res.waypoints.back(), place.q);
    EXPECT_EQ(FirstInvalidSegment(scene, *state, robot, res.waypoints, r.resolution / 10), -1);
    // The glass travels with the hand and arrives above the kitchen table.
    scene::SceneState end = *state;
    end.q[static_cast<std::size_t>(robot)] = res.waypoints.back();
    const Eigen::Isometry3d X_WO_end = scene::CalcObjectPose(*scene, end, glass);
    EXPECT_LT((X_WO_end.translation() - X_WO_place.translation()).norm(), 1e-5);
    // The attached glass is checked as part of the robot: pushed 2 cm into the table it
    // collides, and the collision is reported for the glass.
    Eigen::VectorXd q_down = g.q;
    ASSERT_TRUE(robot::SolveIkNumeric(m, robot::MakeArmChain(m), Eigen::Translation3d(0, 0, -0.02) * X_WT_pick, q_down,
                                      data, rng, {}, ri.X_WM)
                    .solved);
    const auto pairs = scene::FindCollisions(*scene, *state, robot, q_down, cd);
    EXPECT_TRUE(std::any_of(pairs.begin(), pairs.end(), [](const scene::CollisionPair& p) {
      return (p.a == "object/glass" && p.b == "environment/living_table") ||
             (p.b == "object/glass" && p.a == "environment/living_table");
    }));
    planned = true;
    break;
  }
  EXPECT_TRUE(planned) << "no grasp of the glass could be carried to the kitchen table";
}

TEST(TransferTest, ApproachRejectsBadArguments) {
  ApproachRequest a;
  a.path.scene = DefaultScene();
  a.path.start = a.path.scene->robots()[0].q_start;
  a.path.goal = a.path.start;
  a.approach_T = Eigen::Vector3d::Zero();
  EXPECT_THAT([&] { PlanApproach(a); }, ::testing::ThrowsMessage<InvalidArgument>(HasSubstr("approach_T")));
  a.approach_T = Eigen::Vector3d::UnitZ();
  a.distance = -1;
  EXPECT_THAT([&] { PlanApproach(a); }, ::testing::ThrowsMessage<InvalidArgument>(HasSubstr("distance must be >= 0 m")));
}

}  // namespace
}  // namespace imap::planning
