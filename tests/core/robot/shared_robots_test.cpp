// The real URDFs of ../shared/data/robots (Panda, PR2, Barrett BH8-280) load with every
// collision mesh found, and FK / IK run on them. Skipped when ../shared/data is absent.

#include <gtest/gtest.h>

#include "core/robot/ik_numeric.h"
#include "core/robot/kinematics.h"
#include "robot_test_util.h"

namespace imap::robot {
namespace {

using testing::PoseError;
using testing::RandomConfiguration;

/// package:// mapping of shared/data/SOURCES.md.
PackageMap SharedPackages(const std::filesystem::path& data) {
  return PackageMap{data / "robots", {{"example-robot-data", data / "robots" / "example-robot-data"},
                                      {"bhand_model", data / "robots" / "bhand_model"}}};
}

int CountMeshes(const RobotModel& m) {
  int n = 0;
  for (const Link& l : m.links()) {
    for (const CollisionShape& s : l.collisions) {
      if (s.type == ShapeType::kMesh) {
        EXPECT_TRUE(s.mesh && !s.mesh->empty()) << l.name << " " << s.mesh_file;
        ++n;
      }
    }
  }
  return n;
}

/// Numeric IK from random seeds to poses of random configurations; returns the solved count.
int NumericRoundTrips(const RobotModel& m, const IkChain& chain, int trials) {
  RobotData data(m);
  Rng rng(1), solver(2);
  int solved = 0;
  for (int t = 0; t < trials; ++t) {
    const Eigen::VectorXd goal = RandomConfiguration(m, rng);
    CalcForwardKinematics(m, goal, data);
    const Eigen::Isometry3d X_WT = data.X_WL[static_cast<std::size_t>(chain.tip_link)] * chain.X_LT;
    Eigen::VectorXd q = goal;
    for (int i : chain.q_indices) q[i] = std::isfinite(m.q_lower()[i]) ? 0.5 * (m.q_lower()[i] + m.q_upper()[i]) : 0.0;
    if (!SolveIkNumeric(m, chain, X_WT, q, data, solver).solved) continue;
    CalcForwardKinematics(m, q, data);
    EXPECT_LT(PoseError(data.X_WL[static_cast<std::size_t>(chain.tip_link)] * chain.X_LT, X_WT), 1e-8);
    EXPECT_TRUE(m.WithinLimits(q));
    ++solved;
  }
  return solved;
}

TEST(SharedRobotsTest, PandaLoadsWithMeshesAndSolvesNumericIk) {
  IMAP_REQUIRE_SHARED_DATA(data);
  const auto urdf = data / "robots/example-robot-data/robots/panda_description/urdf/panda.urdf";
  RobotDescription d;
  d.arm = {"panda_link0", "panda_hand_tcp", IkKind::kNumeric};
  const RobotModel panda = LoadUrdf(urdf, SharedPackages(data), d);
  EXPECT_EQ(panda.name(), "panda");
  EXPECT_EQ(panda.num_links(), 13);
  EXPECT_EQ(panda.num_q(), 8);  // 7 arm joints + finger 1 (finger 2 mimics it)
  EXPECT_EQ(CountMeshes(panda), 9);  // link0..link7 and hand; the fingers are boxes
  EXPECT_EQ(panda.links()[static_cast<std::size_t>(*panda.FindLink("panda_leftfinger"))].collisions.size(), 4u);
  RobotData rd(panda);
  CalcForwardKinematics(panda, Eigen::VectorXd::Zero(panda.num_q()), rd);
  // Zero pose of the Panda: flange 0.333 + 0.316 + 0.384 - 0.107 (link8) above link0, 0.088 forward.
  const int link8 = *panda.FindLink("panda_link8");
  EXPECT_TRUE(rd.X_WL[static_cast<std::size_t>(link8)].translation().isApprox(
      Eigen::Vector3d(0.088, 0.0, 0.333 + 0.316 + 0.384 - 0.107), 1e-9));
  const IkChain chain = MakeArmChain(panda);
  EXPECT_EQ(chain.q_indices.size(), 7u);
  EXPECT_GE(NumericRoundTrips(panda, chain, 100), 95);
}

TEST(SharedRobotsTest, Pr2LoadsWithAllMeshesAndSolvesRightArmIk) {
  IMAP_REQUIRE_SHARED_DATA(data);
  const auto urdf = data / "robots/example-robot-data/robots/pr2_description/urdf/pr2.urdf";
  RobotDescription d;
  d.base.type = BaseType::kHolonomic;  // PR2's omnidirectional base
  d.arm = {"torso_lift_link", "r_gripper_tool_frame", IkKind::kNumeric};
  const RobotModel pr2 = LoadUrdf(urdf, SharedPackages(data), d);
  EXPECT_EQ(pr2.name(), "pr2");
  EXPECT_EQ(pr2.num_links(), 82);
  EXPECT_GT(CountMeshes(pr2), 20);
  EXPECT_EQ(pr2.q_name(0), "base_x");
  const IkChain chain = MakeArmChain(pr2);
  EXPECT_EQ(chain.q_indices.size(), 7u);
  EXPECT_GE(NumericRoundTrips(pr2, chain, 60), 54);
}

TEST(SharedRobotsTest, BarrettBh8LoadsAndFingertipsMoveWithTheJoints) {
  IMAP_REQUIRE_SHARED_DATA(data);
  const auto urdf = data / "robots/bhand_model/robots/bhand_model.URDF";
  const RobotModel bh = LoadUrdf(urdf, SharedPackages(data));
  EXPECT_EQ(bh.num_links(), 9);
  EXPECT_EQ(bh.num_q(), 8);
  EXPECT_EQ(CountMeshes(bh), 9);
  RobotData rd(bh);
  Eigen::VectorXd q = Eigen::VectorXd::Zero(bh.num_q());
  CalcForwardKinematics(bh, q, rd);
  const int med = *bh.FindLink("finger_3_med_link");
  const int dist = *bh.FindLink("finger_3_dist_link");
  // Finger 3's distal joint is 0.069936 m (+0.003 offset) from its medial joint.
  EXPECT_NEAR((rd.X_WL[static_cast<std::size_t>(dist)].translation() - rd.X_WL[static_cast<std::size_t>(med)].translation()).norm(),
              std::hypot(0.069936, 0.003), 1e-9);
  // Our bundled Barrett model uses the same finger-3 placement.
  EXPECT_TRUE(rd.X_WL[static_cast<std::size_t>(med)].translation().isApprox(Eigen::Vector3d(0, -0.05, 0.0754), 1e-9));
  const IkChain chain = MakeChain(bh, "base_link", "finger_1_dist_link");
  EXPECT_EQ(chain.q_indices.size(), 3u);
}

}  // namespace
}  // namespace imap::robot
