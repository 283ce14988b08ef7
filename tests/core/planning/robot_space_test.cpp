#include "core/planning/robot_space.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <ompl/base/ScopedState.h>
#include <ompl/base/spaces/RealVectorStateProjections.h>
#include <ompl/base/spaces/RealVectorStateSpace.h>

#include "core/common/check.h"
#include "core/robot/robot_loader.h"
#include "planning_test_util.h"

namespace imap::planning {
namespace {

using ::testing::HasSubstr;
using testing::DefaultScene;

const scene::RobotInstance& Jido() { return DefaultScene()->robots()[0]; }

TEST(RobotSpaceTest, WholeRobotSpaceIsBasePlusArmAndRoundTrips) {
  RobotSpace space(Jido().collision->robot, Jido().q_start);
  const robot::RobotModel& m = space.robot();
  ASSERT_EQ(space.dimension(), 9);  // SE(2) + 6 arm joints; the gripper is not planned
  EXPECT_EQ(space.planned(), (std::vector<int>{0, 1, 2, m.FindQ("arm_joint1").value(), m.FindQ("arm_joint2").value(),
                                               m.FindQ("arm_joint3").value(), m.FindQ("arm_joint4").value(),
                                               m.FindQ("arm_joint5").value(), m.FindQ("arm_joint6").value()}));
  Eigen::VectorXd q = Jido().q_start;
  q << 1.25, -3.5, 2.5, 0.1, -0.2, 0.3, -0.4, 0.5, -0.6, q.tail(q.size() - 9);
  ompl::base::ScopedState<> s(space.space());
  space.ToState(q, s.get());
  Eigen::VectorXd back = space.q_template();
  space.FromState(s.get(), back);
  EXPECT_EQ(back.head(9), q.head(9));
  EXPECT_EQ(back.tail(back.size() - 9), Jido().q_start.tail(back.size() - 9));  // template entries
  double reals[9];
  space.ToReals(s.get(), reals);
  EXPECT_DOUBLE_EQ(reals[2], 2.5);
  EXPECT_DOUBLE_EQ(reals[8], -0.6);
}

TEST(RobotSpaceTest, ArmOnlyAndBaseOnlySubspaces) {
  SpaceOptions arm;
  arm.plan_base = false;
  EXPECT_EQ(RobotSpace(Jido().collision->robot, Jido().q_start, arm).dimension(), 6);
  SpaceOptions base;
  base.plan_arm = false;
  RobotSpace b(Jido().collision->robot, Jido().q_start, base);
  EXPECT_EQ(b.dimension(), 3);
  Eigen::VectorXd q = Jido().q_start;
  q[0] += 1.0;
  EXPECT_TRUE(b.MatchesTemplate(q));
  q[b.robot().FindQ("arm_joint3").value()] += 0.1;
  EXPECT_FALSE(b.MatchesTemplate(q));
  EXPECT_EQ(b.FirstTemplateMismatch(q), b.robot().FindQ("arm_joint3").value());
  SpaceOptions hand;
  hand.plan_hand = true;
  EXPECT_EQ(RobotSpace(Jido().collision->robot, Jido().q_start, hand).dimension(), 10);
}

TEST(RobotSpaceTest, PassiveJointsAreNeverPlanned) {
  const robot::RobotModel& jido = Jido().model();
  robot::RobotDescription d = jido.description();
  d.passive_joints = {"arm_joint4", "gripper_joint"};
  const auto passive = std::make_shared<const robot::RobotModel>(jido.name(), jido.links(), jido.joints(), d);
  const int j4 = *passive->FindQ("arm_joint4"), g = *passive->FindQ("gripper_joint");
  EXPECT_EQ(passive->passive_q(), (std::vector<int>{j4, g}));
  SpaceOptions hand;
  hand.plan_hand = true;
  RobotSpace space(passive, Jido().q_start, hand);
  EXPECT_EQ(space.dimension(), 8);  // SE(2) + 5 arm joints; neither arm_joint4 nor the gripper
  const std::vector<int>& planned = space.planned();
  EXPECT_EQ(std::count(planned.begin(), planned.end(), j4), 0);
  EXPECT_EQ(std::count(planned.begin(), planned.end(), g), 0);
  Eigen::VectorXd q = Jido().q_start;
  q[j4] += 0.1;
  EXPECT_EQ(space.FirstTemplateMismatch(q), j4);  // held at the template's value
}

// The joints' default projection is the orthogonal one onto their first two coordinates, with
// cell sizes from the bounds (no random matrix, no sampling at setup: a fixed cost of every
// planning request otherwise).
TEST(RobotSpaceTest, JointSubspaceProjectsOrthogonallyWithCellSizesFromBounds) {
  SpaceOptions arm;
  arm.plan_base = false;
  RobotSpace space(Jido().collision->robot, Jido().q_start, arm);
  const auto* joints = space.space()->as<ompl::base::CompoundStateSpace>()->getSubspace(0).get();
  ASSERT_EQ(joints->getDimension(), 6u);
  const ompl::base::ProjectionEvaluatorPtr& p = joints->getDefaultProjection();
  ASSERT_NE(dynamic_cast<const ompl::base::RealVectorOrthogonalProjectionEvaluator*>(p.get()), nullptr);
  EXPECT_EQ(p->getDimension(), 2u);
  const auto& bounds = joints->as<ompl::base::RealVectorStateSpace>()->getBounds();
  ASSERT_EQ(p->getCellSizes().size(), 2u);
  for (unsigned k = 0; k < 2; ++k) {
    EXPECT_GT(p->getCellSizes()[k], 0.0);
    EXPECT_LE(p->getCellSizes()[k], bounds.high[k] - bounds.low[k]);
  }
}

TEST(RobotSpaceTest, BaseRegionIsIntersectedWithModelBounds) {
  SpaceOptions o;
  o.base_region = Eigen::AlignedBox2d(Eigen::Vector2d(-1, 0.5), Eigen::Vector2d(9, 3.5));
  RobotSpace space(Jido().collision->robot, Jido().q_start, o);
  SeededStateSampler sampler(space, 5);
  ompl::base::ScopedState<> s(space.space());
  for (int i = 0; i < 200; ++i) {
    sampler.sampleUniform(s.get());
    double r[9];
    space.ToReals(s.get(), r);
    ASSERT_GE(r[0], -1.0);
    ASSERT_LE(r[0], 9.0);
    ASSERT_GE(r[1], 0.5);
    ASSERT_LE(r[1], 3.5);
    ASSERT_TRUE(space.space()->satisfiesBounds(s.get()));
  }
}

TEST(RobotSpaceTest, SeededSamplerIsDeterministicAndSeedDependent) {
  RobotSpace space(Jido().collision->robot, Jido().q_start);
  SeededStateSampler a(space, 11), b(space, 11), c(space, 12);
  ompl::base::ScopedState<> sa(space.space()), sb(space.space()), sc(space.space());
  bool differs = false;
  for (int i = 0; i < 20; ++i) {
    a.sampleUniform(sa.get());
    b.sampleUniform(sb.get());
    c.sampleUniform(sc.get());
    ASSERT_EQ(sa, sb);
    differs = differs || !(sa == sc);
  }
  EXPECT_TRUE(differs);
}

TEST(RobotSpaceTest, RejectsBadTemplate) {
  EXPECT_THAT([] { RobotSpace(Jido().collision->robot, Eigen::VectorXd::Zero(3)); },
              ::testing::ThrowsMessage<InvalidArgument>(HasSubstr("RobotSpace q_template")));
  Eigen::VectorXd q = Jido().q_start;
  q[Jido().model().FindQ("arm_joint2").value()] = 3.0;  // limit 1.64
  EXPECT_THAT([&] { RobotSpace(Jido().collision->robot, q); },
              ::testing::ThrowsMessage<InvalidArgument>(HasSubstr("outside the joint limits")));
  SpaceOptions none;
  none.plan_base = false;
  none.plan_arm = false;
  EXPECT_THAT([&] { RobotSpace(Jido().collision->robot, Jido().q_start, none); },
              ::testing::ThrowsMessage<InvalidArgument>(HasSubstr("nothing to plan")));
}

// The flat metric (roadmap scans) is the OMPL space's distance, bit for bit: SE(2) + bounded
// entries (jido), and bounded + continuous joints (a small arm from URDF text).
TEST(RobotSpaceTest, RealsDistanceIsTheSpaceDistance) {
  const std::string xml =
      "<robot name='arm'><link name='a'/><link name='b'/><link name='c'/>"
      "<joint name='j1' type='revolute'><parent link='a'/><child link='b'/><axis xyz='0 0 1'/>"
      "<limit lower='-2' upper='2' effort='1' velocity='1'/></joint>"
      "<joint name='j2' type='continuous'><parent link='b'/><child link='c'/><axis xyz='1 0 0'/></joint></robot>";
  auto arm = std::make_shared<const robot::RobotModel>(robot::LoadUrdfFromString(xml, ".", {}));
  SpaceOptions base_only;
  base_only.plan_arm = false;
  const RobotSpace spaces[] = {RobotSpace(Jido().collision->robot, Jido().q_start),
                               RobotSpace(Jido().collision->robot, Jido().q_start, base_only),
                               RobotSpace(arm, Eigen::VectorXd::Zero(arm->num_q()))};
  ASSERT_EQ(spaces[2].kinds(), (std::vector<EntryKind>{EntryKind::kBounded, EntryKind::kContinuous}));
  for (const RobotSpace& space : spaces) {
    SeededStateSampler sampler(space, 3);
    ompl::base::ScopedState<> a(space.space()), b(space.space());
    std::vector<double> ra(static_cast<std::size_t>(space.dimension())), rb(ra.size());
    for (int i = 0; i < 2000; ++i) {
      sampler.sampleUniform(a.get());
      sampler.sampleUniform(b.get());
      if (i % 7 == 0) space.space()->copyState(b.get(), a.get());  // zero distances too
      space.ToReals(a.get(), ra.data());
      space.ToReals(b.get(), rb.data());
      const double d = space.RealsDistance(ra.data(), rb.data());
      ASSERT_EQ(d, space.space()->distance(a.get(), b.get()))
          << "dimension " << space.dimension() << ", sample " << i;
      // The bounded scan's variant: exact below the bound (just above it too), >= the bound
      // otherwise (at it, and far below).
      for (const double bound : {d * (1.0 + 1e-15) + 1e-300, d + 1e-9, 2.0 * d + 1.0}) {
        ASSERT_EQ(space.RealsDistanceBelow(ra.data(), rb.data(), bound), d) << "bound " << bound << ", sample " << i;
      }
      for (const double bound : {d, 0.5 * d, 0.01 * d, 0.0}) {
        ASSERT_GE(space.RealsDistanceBelow(ra.data(), rb.data(), bound), bound) << "bound " << bound << ", sample " << i;
      }
    }
  }
}

}  // namespace
}  // namespace imap::planning
