// The L-infinity Ferrari-Canny quality: the exact hull search against a full Qhull hull of the
// Minkowski-sum points, built here independently of CalcLInfWrenchPoints.
#include <gtest/gtest.h>

#include <vector>

#include "core/common/check.h"
#include "core/geometry/shapes.h"
#include "core/grasp/grasp_planner.h"
#include "core/grasp/qhull_epsilon.h"
#include "core/grasp/quality.h"
#include "random_grasps.h"

namespace imap::grasp {
namespace {

// Every sum choosing one of {0, w_i1, .., w_im} per contact, by nested enumeration.
std::vector<Wrench> MinkowskiPoints(const std::vector<Contact>& contacts, const WrenchSpaceParams& params) {
  const int n = static_cast<int>(contacts.size());
  std::vector<Wrench> w(NumPrimitiveWrenches(n, params));
  CalcPrimitiveWrenches(contacts, params, w);
  const int m = static_cast<int>(w.size()) / n;
  std::vector<Wrench> out;
  std::vector<int> choice(n, 0);  // 0 = no force, j + 1 = edge j
  while (true) {
    Wrench s = Wrench::Zero();
    for (int i = 0; i < n; ++i) {
      if (choice[i] > 0) s += w[static_cast<std::size_t>(i * m + choice[i] - 1)];
    }
    out.push_back(s);
    int i = 0;
    while (i < n && ++choice[i] > m) choice[i++] = 0;
    if (i == n) break;
  }
  return out;
}

// `count` random grasps, half of them force closure (chosen by the cheap L1 test), so both
// outcomes are exercised; each compared with Qhull on the independently built points.
void CheckAgainstQhull(int count, int num_contacts, int edges, std::uint64_t seed) {
  Rng rng(seed);
  QualityData data;
  int quota[2] = {count / 2, count - count / 2};
  for (int k = 0; quota[0] + quota[1] > 0; ++k) {
    testing::RandomGrasp g = testing::MakeRandomGrasp(rng, num_contacts);
    g.params.num_edges = edges;
    const HullMargin l1 = CalcEpsilonQuality(g.contacts, g.params, data);
    if (quota[l1.force_closure] == 0) continue;
    --quota[l1.force_closure];
    const HullMargin linf = CalcEpsilonQualityLInf(g.contacts, g.params, data);
    const HullMargin ref = CalcWrenchHullMarginQhull(MinkowskiPoints(g.contacts, g.params));
    ASSERT_EQ(linf.force_closure, ref.force_closure) << "grasp " << k;
    ASSERT_NEAR(linf.epsilon, ref.epsilon, 1e-9) << "grasp " << k;
    // The L1 wrench set lies inside the L-infinity one; force closure is the same property.
    ASSERT_EQ(linf.force_closure, l1.force_closure) << "grasp " << k;
    ASSERT_GE(linf.epsilon, l1.epsilon - 1e-12) << "grasp " << k;
  }
}

TEST(QualityLInfTest, MatchesQhullOnRandomThreeContactGraspsWithFourEdgeCones) {
  CheckAgainstQhull(80, 3, 4, 11);
}

TEST(QualityLInfTest, MatchesQhullOnRandomThreeContactGraspsWithEightEdgeCones) {
  CheckAgainstQhull(6, 3, 8, 12);
}

TEST(QualityLInfTest, MatchesQhullOnRandomFourContactGrasps) {
  CheckAgainstQhull(12, 4, 3, 13);
}

TEST(QualityLInfTest, GeneratorMatchesTheIndependentEnumeration) {
  Rng rng(5);
  const testing::RandomGrasp g = testing::MakeRandomGrasp(rng, 3);
  std::vector<Wrench> primitive, sums;
  CalcLInfWrenchPoints(g.contacts, g.params, primitive, sums);
  const std::vector<Wrench> ref = MinkowskiPoints(g.contacts, g.params);
  ASSERT_EQ(sums.size(), ref.size());
  ASSERT_EQ(sums.size(), 729u);  // (8 + 1)^3
  // Same multiset of points (order may differ): compare sorted by coordinates.
  auto less = [](const Wrench& a, const Wrench& b) {
    return std::lexicographical_compare(a.data(), a.data() + 6, b.data(), b.data() + 6);
  };
  std::vector<Wrench> a = sums, b = ref;
  std::sort(a.begin(), a.end(), less);
  std::sort(b.begin(), b.end(), less);
  for (std::size_t i = 0; i < a.size(); ++i) EXPECT_LT((a[i] - b[i]).norm(), 1e-12) << i;
}

TEST(QualityLInfTest, RefusesAnExplodingPointCount) {
  Rng rng(6);
  testing::RandomGrasp g = testing::MakeRandomGrasp(rng, 6);
  g.params.num_edges = 16;  // 17^6 sums
  QualityData data;
  EXPECT_THROW(CalcEpsilonQualityLInf(g.contacts, g.params, data), InvalidArgument);
}

TEST(QualityLInfTest, PlannerRanksByTheLInfinityEpsilonWhenAsked) {
  const auto obj = MakeGraspObject(geometry::MakeCylinder(0.03, 0.12, 40), true);
  HandModel hand;
  hand.type = EndEffectorType::kGripper3;
  hand.gripper3.tip_radius = 0.008;
  hand.gripper3.tip_spacing = 0.03;
  hand.gripper3.max_opening = 0.14;
  GraspPlannerOptions opt;
  opt.max_grasps = 5;
  const GraspPlanResult l1 = PlanGrasps(*obj, hand, opt, nullptr);
  opt.quality_metric = QualityMetric::kLInf;
  const GraspPlanResult linf = PlanGrasps(*obj, hand, opt, nullptr);
  ASSERT_EQ(linf.grasps.size(), 5u);
  WrenchSpaceParams p;
  p.friction = opt.friction;
  p.num_edges = opt.cone_edges;
  p.center_of_mass = obj->mass.center_of_mass;
  p.torque_radius = obj->mass.max_radius;
  QualityData data;
  for (const Grasp& g : linf.grasps) {
    // Recomputed from the reported contacts, through Qhull on the independently built sums.
    const HullMargin ref = CalcWrenchHullMarginQhull(MinkowskiPoints(g.contacts, p));
    EXPECT_NEAR(g.quality.epsilon, ref.epsilon, 1e-9);
    EXPECT_GE(g.quality.epsilon, CalcEpsilonQuality(g.contacts, p, data).epsilon - 1e-12);
  }
  // The same candidates pass the filters (force closure does not depend on the metric).
  ASSERT_EQ(l1.grasps.size(), linf.grasps.size());
  EXPECT_EQ(l1.stats.force_closure, linf.stats.force_closure);
}

}  // namespace
}  // namespace imap::grasp
