#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <iostream>

#include "core/robot/ik_analytic.h"
#include "core/robot/ik_numeric.h"
#include "core/robot/kinematics.h"
#include "core/robot/reach.h"
#include "robot_test_util.h"

namespace imap::robot {
namespace {

using testing::LoadBundled;
using testing::PoseError;
using testing::RandomConfiguration;

Vector6d ArmOf(const SphericalWristIk& ik, const Eigen::VectorXd& q) {
  Vector6d a;
  for (int j = 0; j < 6; ++j) a[j] = q[ik.q_indices()[static_cast<std::size_t>(j)]];
  return a;
}

TEST(SphericalWristIkTest, PoeMatchesUrdfForwardKinematics) {
  const auto jido = LoadBundled("jido");
  const SphericalWristIk ik(*jido);
  RobotData data(*jido);
  Rng rng(3);
  for (int t = 0; t < 100; ++t) {
    const Eigen::VectorXd q = RandomConfiguration(*jido, rng);
    CalcForwardKinematics(*jido, q, data);
    const Eigen::Isometry3d X_BT =
        data.X_WL[static_cast<std::size_t>(ik.base_link())].inverse() * CalcToolPose(*jido, data);
    EXPECT_LT(PoseError(ik.CalcToolPose(ArmOf(ik, q)), X_BT), 1e-12);
  }
}

TEST(SphericalWristIkTest, RoundTripOver10000RandomConfigurations) {
  const auto jido = LoadBundled("jido");
  const SphericalWristIk ik(*jido);
  RobotData data(*jido);
  Rng rng(20240611);
  IkSolutions sols;
  int success = 0, max_count = 0;
  constexpr int kTrials = 10000;
  for (int t = 0; t < kTrials; ++t) {
    const Eigen::VectorXd q = RandomConfiguration(*jido, rng);
    const Vector6d qa = ArmOf(ik, q);
    const Eigen::Isometry3d X_BT = ik.CalcToolPose(qa);
    const int n = ik.Solve(X_BT, sols);
    max_count = std::max(max_count, n);
    bool all_exact = n > 0, found_original = false;
    for (int k = 0; k < n; ++k) {
      const Vector6d& s = sols.q[static_cast<std::size_t>(k)];
      all_exact = all_exact && PoseError(ik.CalcToolPose(s), X_BT) < 1e-9;
      for (int j = 0; j < 6; ++j) {
        const int i = ik.q_indices()[static_cast<std::size_t>(j)];
        all_exact = all_exact && s[j] >= jido->q_lower()[i] - 1e-9 && s[j] <= jido->q_upper()[i] + 1e-9;
      }
      found_original = found_original || (s - qa).cwiseAbs().maxCoeff() < 1e-6;
    }
    success += all_exact && found_original;
  }
  EXPECT_GE(success, kTrials * 999 / 1000) << "successes " << success;
  std::cout << "[ analytic IK round trip: " << success << " / " << kTrials << " ]\n";
  EXPECT_LE(max_count, IkSolutions::kMaxSolutions);
  EXPECT_GT(max_count, 8);  // the +-255 deg wrist joints add 2 pi aliases
}

TEST(SphericalWristIkTest, BarrettJidoSharesTheArmAndItsToolFrame) {
  const auto bh = LoadBundled("jido_barrett");
  const SphericalWristIk ik(*bh);
  RobotData data(*bh);
  Rng rng(8);
  IkSolutions sols;
  int ok = 0;
  for (int t = 0; t < 1000; ++t) {
    const Eigen::VectorXd q = RandomConfiguration(*bh, rng);
    CalcForwardKinematics(*bh, q, data);
    const Eigen::Isometry3d X_BT =
        data.X_WL[static_cast<std::size_t>(ik.base_link())].inverse() * CalcToolPose(*bh, data);
    const int n = ik.Solve(X_BT, sols);
    bool found = false;
    for (int k = 0; k < n; ++k) {
      found = found || (sols.q[static_cast<std::size_t>(k)] - ArmOf(ik, q)).cwiseAbs().maxCoeff() < 1e-6;
    }
    ok += found;
  }
  EXPECT_GE(ok, 999);
}

TEST(SphericalWristIkTest, GenericPoseHasEightBranchesWithinWideLimits) {
  // Well inside the workspace, every branch exists; count distinct solutions modulo 2 pi.
  const auto jido = LoadBundled("jido");
  const SphericalWristIk ik(*jido);
  Vector6d q0;
  q0 << 0.3, 0.4, 0.8, 0.5, 0.7, 0.2;
  IkSolutions sols;
  const int n = ik.Solve(ik.CalcToolPose(q0), sols);
  std::vector<Vector6d> distinct;
  for (int k = 0; k < n; ++k) {
    Vector6d w = sols.q[static_cast<std::size_t>(k)];
    for (int j = 0; j < 6; ++j) w[j] = std::remainder(w[j], 2 * M_PI);
    bool dup = false;
    for (const Vector6d& d : distinct) dup = dup || (d - w).cwiseAbs().maxCoeff() < 1e-7;
    if (!dup) distinct.push_back(w);
  }
  // Shoulder-back branches need |q2| > 94 deg or |q3| > 137 deg for some; at least the 4
  // "elbow/wrist flip" branches with the shoulder in front are within limits.
  EXPECT_GE(distinct.size(), 4u);
  EXPECT_LE(distinct.size(), 8u);
}

TEST(SphericalWristIkTest, OutOfReachHasNoSolution) {
  const auto jido = LoadBundled("jido");
  const SphericalWristIk ik(*jido);
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.translation() = Eigen::Vector3d(3.0, 0.0, 0.5);
  IkSolutions sols;
  EXPECT_EQ(ik.Solve(X, sols), 0);
  EXPECT_NEAR(ik.max_wrist_reach(), 0.93, 1e-6);  // straight arm: 0.45 + 0.48
}

TEST(SphericalWristIkTest, RejectsArmsThatAreNotSphericalWrist6R) {
  const auto human = LoadBundled("human");
  EXPECT_THAT([&] { SphericalWristIk ik(*human); },
              ::testing::ThrowsMessage<InvalidArgument>(::testing::HasSubstr("more than 6 joints")));
}

TEST(NumericIkTest, HumanArmReachesPosesOfRandomConfigurations) {
  const auto human = LoadBundled("human");
  const IkChain chain = MakeArmChain(*human);
  EXPECT_EQ(chain.q_indices.size(), 7u);
  RobotData data(*human);
  Rng rng(11), solver_rng(12);
  int solved = 0;
  constexpr int kTrials = 200;
  for (int t = 0; t < kTrials; ++t) {
    const Eigen::VectorXd q_goal = RandomConfiguration(*human, rng);
    CalcForwardKinematics(*human, q_goal, data);
    const Eigen::Isometry3d X_WT = CalcToolPose(*human, data);
    Eigen::VectorXd q = q_goal;
    for (int i : chain.q_indices) q[i] = 0.5 * (human->q_lower()[i] + human->q_upper()[i]);
    const NumericIkResult r = SolveIkNumeric(*human, chain, X_WT, q, data, solver_rng);
    if (!r.solved) continue;
    ++solved;
    CalcForwardKinematics(*human, q, data);
    EXPECT_LT(PoseError(CalcToolPose(*human, data), X_WT), 1e-8);
    EXPECT_TRUE(human->WithinLimits(q));
  }
  EXPECT_GE(solved, kTrials * 97 / 100);
}

TEST(NumericIkTest, SameSeedSameAnswer) {
  const auto human = LoadBundled("human");
  const IkChain chain = MakeArmChain(*human);
  RobotData data(*human);
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.translation() = Eigen::Vector3d(0.35, -0.3, 1.1);
  Eigen::VectorXd a = human->NeutralConfiguration(), b = a;
  Rng r1(5), r2(5);
  const NumericIkResult ra = SolveIkNumeric(*human, chain, X, a, data, r1);
  const NumericIkResult rb = SolveIkNumeric(*human, chain, X, b, data, r2);
  EXPECT_EQ(ra.iterations, rb.iterations);
  EXPECT_EQ(a, b);  // bit-identical
}

TEST(NumericIkTest, UnreachablePoseReportsNotSolved) {
  const auto human = LoadBundled("human");
  const IkChain chain = MakeArmChain(*human);
  RobotData data(*human);
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.translation() = Eigen::Vector3d(2.0, 0.0, 1.0);
  Eigen::VectorXd q = human->NeutralConfiguration();
  Rng rng(1);
  NumericIkOptions opt;
  opt.max_restarts = 3;
  const NumericIkResult r = SolveIkNumeric(*human, chain, X, q, data, rng, opt);
  EXPECT_FALSE(r.solved);
  EXPECT_GT(r.position_error, 1.0);
  EXPECT_EQ(r.starts, 4);
}

TEST(NumericIkTest, AStalledStartIsAbandoned) {
  const auto human = LoadBundled("human");
  const IkChain chain = MakeArmChain(*human);
  RobotData data(*human);
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.translation() = Eigen::Vector3d(2.0, 0.0, 1.0);  // 2 m away: the arm stretches and stops improving
  NumericIkOptions opt;
  opt.max_restarts = 3;
  Eigen::VectorXd q = human->NeutralConfiguration();
  Rng rng(1);
  const NumericIkResult full = SolveIkNumeric(*human, chain, X, q, data, rng, opt);
  opt.stall_iterations = 5;
  q = human->NeutralConfiguration();
  Rng rng2(1);
  const NumericIkResult stalled = SolveIkNumeric(*human, chain, X, q, data, rng2, opt);
  EXPECT_FALSE(stalled.solved);
  EXPECT_EQ(stalled.starts, 4);
  EXPECT_EQ(full.iterations, 4 * opt.max_iterations);
  EXPECT_LT(stalled.iterations, full.iterations / 2);
  EXPECT_NEAR(stalled.position_error, full.position_error, 0.05);  // as close as the arm gets
  opt.stall_ratio = 0.0;
  EXPECT_THAT([&] { SolveIkNumeric(*human, chain, X, q, data, rng2, opt); },
              ::testing::ThrowsMessage<InvalidArgument>(::testing::HasSubstr("stall_ratio in (0, 1]")));
}

TEST(ReachTest, JidoPlacesItsBaseInTheAnnulusAndReachesTheGrasp) {
  const auto jido = LoadBundled("jido");
  const SphericalWristIk ik(*jido);
  RobotData data(*jido);
  Rng rng(99);
  // A top grasp 0.1 m above an object on a 0.75 m table at (3, 1).
  const Eigen::Vector3d p_WO(3.0, 1.0, 0.80);
  Eigen::Isometry3d X_WT = Eigen::Isometry3d::Identity();
  X_WT.linear() = Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitX()).toRotationMatrix();  // pointing down
  X_WT.translation() = p_WO + Eigen::Vector3d(0, 0, 0.10);
  const Eigen::VectorXd q0 = jido->NeutralConfiguration();
  const ReachResult r = FindReachingConfiguration(*jido, &ik, X_WT, p_WO, q0, data, rng);
  ASSERT_TRUE(r.found) << r.reason;
  CalcForwardKinematics(*jido, r.q, data);
  EXPECT_LT(PoseError(CalcToolPose(*jido, data), X_WT), 1e-9);
  EXPECT_TRUE(jido->WithinLimits(r.q, 1e-9));
  // The arm's shoulder is within reach of the object.
  const Eigen::Vector3d p_WS = data.X_WL[static_cast<std::size_t>(ik.base_link())] * ik.p_BS();
  EXPECT_LE((p_WS - p_WO).norm(), ik.max_wrist_reach() + ik.wrist_to_tool() + 1e-9);
  // The filter is honoured: rejecting everything gives a status, not an exception.
  const ReachResult none = FindReachingConfiguration(*jido, &ik, X_WT, p_WO, q0, data, rng, {},
                                                     [](const Eigen::VectorXd&) { return false; });
  EXPECT_FALSE(none.found);
  EXPECT_THAT(none.reason, ::testing::HasSubstr("no base placement"));
}

// The wrist sphere (arm_link5, centred where the last two axes meet), the flange fixed to the
// palm and the palm: every arm solution reaching a tool pose puts their geometry in the same place,
// and the links before the wrist are not among them.
TEST(ReachTest, ToolPlacedLinksOfJidoStayPutOverTheArmSolutionsOfAToolPose) {
  const auto jido = LoadBundled("jido");
  const std::vector<int> placed = FindToolPlacedLinks(*jido);
  std::vector<std::string> names;
  for (int l : placed) names.push_back(jido->links()[static_cast<std::size_t>(l)].name);
  EXPECT_THAT(names, ::testing::ElementsAre("arm_link5", "arm_link6", "gripper_palm"));
  const SphericalWristIk ik(*jido);
  RobotData data(*jido), other(*jido);
  Rng rng(77);
  IkSolutions sols;
  // Where link l's shapes are: sphere centres, the full pose of other shapes.
  auto placement_error = [&](int l) {
    double err = 0.0;
    for (const CollisionShape& c : jido->links()[static_cast<std::size_t>(l)].collisions) {
      const Eigen::Isometry3d a = data.X_WL[static_cast<std::size_t>(l)] * c.X_LG;
      const Eigen::Isometry3d b = other.X_WL[static_cast<std::size_t>(l)] * c.X_LG;
      err = std::max(err, c.type == ShapeType::kSphere ? (a.translation() - b.translation()).norm() : PoseError(a, b));
    }
    return err;
  };
  const int link4 = jido->GetLink("arm_link4", "test");
  double link4_moved = 0.0;
  int compared = 0;
  for (int t = 0; t < 200; ++t) {
    const Eigen::VectorXd q = RandomConfiguration(*jido, rng);
    CalcForwardKinematics(*jido, q, data);
    const int n = ik.Solve(ik.CalcToolPose(ArmOf(ik, q)), sols);
    for (int k = 0; k < n; ++k) {
      Eigen::VectorXd q2 = q;
      for (int j = 0; j < 6; ++j) {
        q2[ik.q_indices()[static_cast<std::size_t>(j)]] = sols.q[static_cast<std::size_t>(k)][j];
      }
      CalcForwardKinematics(*jido, q2, other);
      for (std::size_t i = 0; i < placed.size(); ++i) EXPECT_LT(placement_error(placed[i]), 1e-9) << names[i];
      link4_moved = std::max(link4_moved, placement_error(link4));
      ++compared;
    }
  }
  EXPECT_GT(compared, 400);
  EXPECT_GT(link4_moved, 0.05);  // the forearm does move between solutions: the test can tell
  // A link hanging below a prismatic joint (a finger) is not placed by the tool pose.
  EXPECT_EQ(std::count(placed.begin(), placed.end(), jido->GetLink("gripper_finger_left", "test")), 0);
}

// The caller can end the base-placement search: `abandon` is asked before each placement.
TEST(ReachTest, AbandonEndsTheBasePlacementSearch) {
  const auto jido = LoadBundled("jido");
  const SphericalWristIk ik(*jido);
  RobotData data(*jido);
  Rng rng(5);
  const Eigen::Vector3d p_WO(3.0, 1.0, 0.80);
  Eigen::Isometry3d X_WT = Eigen::Isometry3d::Identity();
  X_WT.linear() = Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitX()).toRotationMatrix();
  X_WT.translation() = p_WO + Eigen::Vector3d(0, 0, 0.10);
  int filter_calls = 0;
  ReachOptions opt;
  opt.abandon = [&] { return filter_calls >= 3; };
  const ReachResult r = FindReachingConfiguration(*jido, &ik, X_WT, p_WO, jido->NeutralConfiguration(), data, rng,
                                                  opt, [&](const Eigen::VectorXd&) {
                                                    ++filter_calls;
                                                    return false;
                                                  });
  EXPECT_FALSE(r.found);
  EXPECT_THAT(r.reason, ::testing::HasSubstr("abandoned"));
  EXPECT_LT(r.base_samples, opt.max_base_samples);
  EXPECT_GE(filter_calls, 3);
  EXPECT_LE(filter_calls, 3 + IkSolutions::kMaxSolutions);  // the placement under way finishes
}

TEST(ReachTest, HumanUsesNumericIk) {
  const auto human = LoadBundled("human");
  RobotData data(*human);
  Rng rng(4);
  const Eigen::Vector3d p_WO(1.0, 0.0, 1.1);
  Eigen::Isometry3d X_WT = Eigen::Isometry3d::Identity();
  X_WT.translation() = p_WO;
  // Hand level, fingers (the tool's Z, thesis 3.7.1 hand model) pointing forward along +x.
  X_WT.linear() = Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitY()).toRotationMatrix();
  ReachOptions opt;
  opt.numeric.max_restarts = 5;
  const ReachResult r = FindReachingConfiguration(*human, nullptr, X_WT, p_WO, human->NeutralConfiguration(), data, rng, opt);
  ASSERT_TRUE(r.found) << r.reason;
  CalcForwardKinematics(*human, r.q, data);
  EXPECT_LT(PoseError(CalcToolPose(*human, data), X_WT), 1e-8);
}

TEST(ReachTest, HumanArmHasAWristPointWithItsShell) {
  const auto human = LoadBundled("human");
  Rng rng(3);
  const ArmReach reach = CalcArmReach(*human, rng);
  ASSERT_TRUE(reach.has_wrist);
  // Forearm rotation, wrist flexion and deviation meet at the wrist, 0.1 m behind the palm
  // frame (the tool frame T; its Z points along the fingers).
  EXPECT_TRUE(reach.p_TW.isApprox(Eigen::Vector3d(0, 0, -0.1), 1e-9)) << reach.p_TW.transpose();
  // Shoulder to wrist: upper arm 0.30 m, forearm 0.26 m, elbow in [-150 deg, 0]: the shell is
  // [|0.30 - 0.26 e^{i 30 deg}|, 0.56] = [0.150, 0.56] m, widened by kReachMargin.
  EXPECT_NEAR(reach.wrist_max, 0.56 * (1 + kReachMargin), 2e-3);
  EXPECT_NEAR(reach.wrist_min, 0.150 * (1 - kReachMargin), 5e-3);
  EXPECT_LE(reach.wrist_max, 0.56 * (1 + kReachMargin) + 1e-12);  // never wider than the exact shell
  // The shoulder (first arm joint) is the reach centre.
  EXPECT_TRUE(reach.p_BC.isApprox(Eigen::Vector3d(0, -0.245, 1.4), 1e-12));
  // An analytic arm reports no wrist point here (its solver has its own).
  Rng rng2(3);
  EXPECT_FALSE(CalcArmReach(*LoadBundled("jido"), rng2).has_wrist);
}

TEST(ReachTest, SharedArmReachIsTheComputedOnePerModelAndSeed) {
  std::shared_ptr<const RobotModel> human = LoadBundled("human");
  Rng rng(11);
  const ArmReach direct = CalcArmReach(*human, rng, 500);
  auto same = [](const ArmReach& a, const ArmReach& b) {
    return a.min == b.min && a.max == b.max && a.p_BC == b.p_BC && a.has_wrist == b.has_wrist && a.p_TW == b.p_TW &&
           a.wrist_min == b.wrist_min && a.wrist_max == b.wrist_max;
  };
  EXPECT_TRUE(same(CalcArmReachShared(human, 11, 500), direct));
  EXPECT_TRUE(same(CalcArmReachShared(human, 11, 500), direct));  // served from the memo
  // Another seed or sample count is another entry.
  Rng rng12(12);
  EXPECT_TRUE(same(CalcArmReachShared(human, 12, 500), CalcArmReach(*human, rng12, 500)));
  EXPECT_FALSE(same(CalcArmReachShared(human, 12, 500), direct));
  // Another model (a copy: same contents, another owner) is computed for itself; the memo
  // never answers by address, so a model freed and replaced is never served a stale value.
  auto copy = std::make_shared<const RobotModel>(*human);
  EXPECT_TRUE(same(CalcArmReachShared(copy, 11, 500), direct));
  copy.reset();
  auto jido = LoadBundled("jido");
  Rng rng_j(11);
  EXPECT_TRUE(same(CalcArmReachShared(jido, 11, 500), CalcArmReach(*jido, rng_j, 500)));
  EXPECT_THAT([] { CalcArmReachShared(nullptr, 1); },
              ::testing::ThrowsMessage<InvalidArgument>(::testing::HasSubstr("model is null")));
  EXPECT_THAT([&] { CalcArmReachShared(human, 1, 0); },
              ::testing::ThrowsMessage<InvalidArgument>(::testing::HasSubstr("samples must be > 0, got 0")));
}

TEST(ReachTest, HumanFailsCheaplyOutOfReach) {
  const auto human = LoadBundled("human");
  RobotData data(*human);
  Rng rng(4);
  Eigen::Isometry3d X_WT = Eigen::Isometry3d::Identity();
  // 2.5 m above the floor: the wrist point is beyond every shoulder position, no IK at all.
  X_WT.translation() = Eigen::Vector3d(1.0, 0.0, 2.5);
  const ReachResult high = FindReachingConfiguration(*human, nullptr, X_WT, X_WT.translation(),
                                                     human->NeutralConfiguration(), data, rng);
  EXPECT_FALSE(high.found);
  EXPECT_EQ(high.base_samples, 0);
  EXPECT_THAT(high.reason, ::testing::HasSubstr("wrist point is"));
  // Reachable position, impossible orientation for a filter that rejects everything: the IK
  // runs on at most max_numeric_base_samples placements, then a status says so.
  X_WT.translation() = Eigen::Vector3d(1.0, 0.0, 1.1);
  X_WT.linear() = Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitY()).toRotationMatrix();
  ReachOptions opt;
  opt.max_numeric_base_samples = 5;
  int calls = 0;
  const ReachResult none = FindReachingConfiguration(*human, nullptr, X_WT, X_WT.translation(),
                                                     human->NeutralConfiguration(), data, rng, opt,
                                                     [&](const Eigen::VectorXd&) { ++calls; return false; });
  EXPECT_FALSE(none.found);
  EXPECT_LE(calls, 5);
  EXPECT_EQ(calls, none.ik_solutions);
  EXPECT_THAT(none.reason, ::testing::HasSubstr("5 IK solves"));
  // A base filter rejecting every placement means no IK at all.
  opt.base_filter = [](const Eigen::VectorXd&) { return false; };
  const ReachResult blocked = FindReachingConfiguration(*human, nullptr, X_WT, X_WT.translation(),
                                                        human->NeutralConfiguration(), data, rng, opt);
  EXPECT_FALSE(blocked.found);
  EXPECT_EQ(blocked.ik_solutions, 0);
  EXPECT_THAT(blocked.reason, ::testing::HasSubstr("rejected before IK, 0 IK solves"));
}

}  // namespace
}  // namespace imap::robot
