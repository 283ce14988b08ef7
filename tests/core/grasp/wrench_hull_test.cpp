#include "core/grasp/wrench_hull.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <vector>

#include "core/geometry/mass_properties.h"
#include "core/geometry/raycast.h"
#include "core/geometry/shapes.h"
#include "core/grasp/grasp_frames.h"
#include "core/grasp/gripper3.h"
#include "core/grasp/qhull_epsilon.h"
#include "core/grasp/quality.h"
#include "random_grasps.h"

namespace imap::grasp {
namespace {

struct Agreement {
  int grasps = 0;
  int force_closure = 0;
  int fc_mismatch = 0;
  int fallbacks = 0;
  double max_diff = 0.0;
};

// Fast exact search vs a full Qhull hull on `count` random grasps of [min_c, max_c] contacts.
Agreement CompareWithQhull(std::uint64_t seed, int count, int min_c, int max_c) {
  Rng rng(seed);
  WrenchHullData data;
  Agreement a;
  std::vector<Wrench> w;
  for (int it = 0; it < count; ++it) {
    const int nc = min_c + static_cast<int>(rng.UniformIndex(max_c - min_c + 1));
    const testing::RandomGrasp g = testing::MakeRandomGrasp(rng, nc);
    w.resize(NumPrimitiveWrenches(nc, g.params));
    CalcPrimitiveWrenches(g.contacts, g.params, w);
    const HullMargin fast = CalcWrenchHullMargin(w, HullMode::kEpsilon, data);
    const HullMargin fc_only = CalcWrenchHullMargin(w, HullMode::kForceClosureOnly, data);
    const HullMargin ref = CalcWrenchHullMarginQhull(w);
    const double diff = std::abs(fast.epsilon - ref.epsilon);
    // A force-closure verdict may differ only for grasps within 1e-9 of the boundary.
    const bool marginal = std::max(fast.epsilon, ref.epsilon) < 1e-9;
    if (!marginal && (fast.force_closure != ref.force_closure || fc_only.force_closure != ref.force_closure))
      ++a.fc_mismatch;
    if (diff > 1e-9)
      ADD_FAILURE() << "seed " << seed << " grasp " << it << ": fast " << fast.epsilon << " qhull " << ref.epsilon;
    a.max_diff = std::max(a.max_diff, diff);
    a.force_closure += ref.force_closure;
    a.fallbacks += fast.used_fallback;
    ++a.grasps;
  }
  std::printf("seed %llu: %d grasps (%d force closure), max |d eps| = %.3g, fallbacks %d\n",
              static_cast<unsigned long long>(seed), a.grasps, a.force_closure, a.max_diff, a.fallbacks);
  return a;
}

TEST(WrenchHullTest, MatchesQhullOnRandomGrasps) {
  const Agreement a = CompareWithQhull(1, 500, 2, 4);
  EXPECT_EQ(a.fc_mismatch, 0);
  EXPECT_LT(a.max_diff, 1e-9);
  EXPECT_GT(a.force_closure, 50);  // the sample exercises both outcomes
  EXPECT_LT(a.force_closure, 450);
}

TEST(WrenchHullTest, RankDeficientWrenchesAreNotForceClosure) {
  // 30 wrenches with zero torque: they span only 3 dimensions.
  Rng rng(3);
  std::vector<Wrench> w(30);
  for (Wrench& x : w) x << rng.Normal(), rng.Normal(), rng.Normal(), 0, 0, 0;
  WrenchHullData data;
  const HullMargin m = CalcWrenchHullMargin(w, HullMode::kEpsilon, data);
  EXPECT_FALSE(m.force_closure);
  EXPECT_EQ(m.epsilon, 0.0);
  EXPECT_FALSE(CalcWrenchHullMargin(std::span<const Wrench>(w.data(), 3), HullMode::kEpsilon, data).force_closure);
}

TEST(WrenchHullTest, OriginOnAFacetIsNotForceClosure) {
  // The 12 vertices +-e_i of the cross-polytope have epsilon 1/sqrt(6); shifting them by the
  // facet normal's length puts the origin exactly on a facet.
  std::vector<Wrench> w;
  for (int i = 0; i < 6; ++i)
    for (double s : {1.0, -1.0}) w.push_back(s * Wrench::Unit(i));
  WrenchHullData data;
  const HullMargin m = CalcWrenchHullMargin(w, HullMode::kEpsilon, data);
  ASSERT_TRUE(m.force_closure);
  EXPECT_NEAR(m.epsilon, 1.0 / std::sqrt(6.0), 1e-14);
  const Wrench shift = Wrench::Constant(1.0 / 6.0);  // the facet x_1+..+x_6 = 1 passes through it
  for (Wrench& x : w) x -= shift;
  EXPECT_FALSE(CalcWrenchHullMargin(w, HullMode::kEpsilon, data).force_closure);
  EXPECT_FALSE(CalcWrenchHullMargin(w, HullMode::kForceClosureOnly, data).force_closure);
  EXPECT_FALSE(CalcWrenchHullMarginQhull(w).force_closure);
}

// The planner's own grasps, not random ones: gripper3 contacts on boxes put several contacts
// on one face, with tangents in the grasp plane (the degenerate, nearly coplanar wrench sets
// where the search builds its neighbours' planes from the ridge and must fall back to an
// elimination), and on a faceted cylinder.
TEST(WrenchHullTest, MatchesQhullOnThePlannersContactsOnBoxesAndACylinder) {
  Gripper3Model hand;
  hand.tip_radius = 0.01;
  hand.tip_spacing = 0.04;
  hand.max_opening = 0.2;
  WrenchHullData data;
  std::vector<Wrench> w;
  int compared = 0, force_closure = 0;
  double max_diff = 0.0;
  for (const geometry::Mesh& mesh : {geometry::MakeBox(0.16, 0.23, 0.03), geometry::MakeBox(0.06, 0.06, 0.06),
                                     geometry::MakeCylinder(0.04, 0.1, 24)}) {
    const geometry::RayCaster caster(mesh);
    const geometry::MassProperties mass = geometry::CalcMassProperties(mesh);
    const ObjectGeometry object{caster, 1.5 * mesh.CalcBoundingBox().diagonal()};
    WrenchSpaceParams params;
    params.center_of_mass = mass.center_of_mass;
    params.torque_radius = mass.max_radius;
    GraspFrameOptions fo;
    fo.tilt_steps = 2;
    fo.roll_steps = 4;
    int n = 0;
    for (const GraspFrame& f : GenerateGraspFrames(mesh, mass, fo)) {
      Gripper3Contacts out;
      if (CalcGripper3Contacts(hand, object, f.X_OG, out) != Gripper3Reject::kNone || n++ >= 150) continue;
      w.resize(NumPrimitiveWrenches(3, params));
      CalcPrimitiveWrenches(out.contacts, params, w);
      const HullMargin fast = CalcWrenchHullMargin(w, HullMode::kEpsilon, data);
      const HullMargin ref = CalcWrenchHullMarginQhull(w);
      EXPECT_NEAR(fast.epsilon, ref.epsilon, 1e-9) << mesh.num_triangles() << " frame " << n;
      max_diff = std::max(max_diff, std::abs(fast.epsilon - ref.epsilon));
      force_closure += ref.force_closure;
      ++compared;
    }
  }
  std::printf("%d planner grasps (%d force closure), max |d eps| = %.3g\n", compared, force_closure, max_diff);
  EXPECT_GT(compared, 300);
  EXPECT_GT(force_closure, 100);
}

// The large comparison (>= 100k grasps) runs as 20 ctest shards named "...Oracle...", so that
// `ctest -E Oracle` skips it (Qhull needs ~3 ms per 3-contact hull: ~6 min of CPU in all).
class WrenchHullOracleTest : public ::testing::TestWithParam<int> {};

TEST_P(WrenchHullOracleTest, MatchesQhull) {
  const int shard = GetParam();
  // Shards 0-13: 3 contacts (the planner's case); 14-19: 2..8 contacts.
  const Agreement a = shard < 14 ? CompareWithQhull(1000 + shard, 5000, 3, 3) : CompareWithQhull(1000 + shard, 5000, 2, 8);
  EXPECT_EQ(a.fc_mismatch, 0);
  EXPECT_LT(a.max_diff, 1e-9);
}

INSTANTIATE_TEST_SUITE_P(Shards, WrenchHullOracleTest, ::testing::Range(0, 20));

}  // namespace
}  // namespace imap::grasp
