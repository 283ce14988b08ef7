#include "core/decomposition/iad.h"

#include <gtest/gtest.h>

#include "core/common/check.h"
#include "core/geometry/mass_properties.h"
#include "core/geometry/shapes.h"
#include "decomposition_test_util.h"

namespace imap::decomposition {
namespace {

using testing::ExpectValidPartition;

TEST(IadTest, BottleGivesSixPartsTwoPerPrincipalPlane) {
  // Thesis fig. 4.5: each of the three planes through the COM splits the bottle in two.
  const geometry::Mesh bottle = geometry::MakeBottle(0.035, 0.25, 32);
  const DecompositionResult r = DecomposeInertialAxes(bottle);
  ASSERT_EQ(r.parts.size(), 6u);
  EXPECT_EQ(r.num_partitions, 3);
  EXPECT_EQ(r.stats.cuts, 3);
  const double volume = geometry::CalcSignedVolume(bottle);
  ExpectValidPartition(r, volume);
  const geometry::MassProperties mp = geometry::CalcMassProperties(bottle);
  int per_partition[3] = {0, 0, 0};
  for (const Part& p : r.parts) ++per_partition[p.partition];
  for (int k = 0; k < 3; ++k) {
    EXPECT_EQ(per_partition[k], 2);
    const TreeNode& cut = r.tree[r.tree[0].children[k]];
    ASSERT_TRUE(cut.cut);
    EXPECT_NEAR(cut.plane.SignedDistance(mp.center_of_mass), 0.0, 1e-12);
    EXPECT_NEAR(std::abs(cut.plane.normal.dot(mp.principal_axes.col(k))), 1.0, 1e-12);
  }
  // Axis 0 (least moment) is the bottle's axis: that cut is horizontal through the COM,
  // and its section is the body's 32-gon of radius 0.035 (the COM is in the body).
  const TreeNode& horizontal = r.tree[r.tree[0].children[0]];
  EXPECT_NEAR(std::abs(horizontal.plane.normal.z()), 1.0, 1e-9);
  EXPECT_NEAR(horizontal.section_area, 16 * std::sin(2 * M_PI / 32) * 0.035 * 0.035, 1e-12);
  // The two side planes contain the axis: their halves are mirror images (equal volume).
  for (int k = 1; k < 3; ++k) {
    double v[2] = {0, 0};
    int i = 0;
    for (const Part& p : r.parts) {
      if (p.partition == k) v[i++] = p.volume;
    }
    EXPECT_NEAR(v[0], v[1], 1e-9 * volume);
  }
}

TEST(IadTest, RecursiveModeHalvesLevelByLevel) {
  IadOptions o;
  o.mode = IadMode::kRecursive;
  o.max_depth = 3;
  const geometry::Mesh banana = geometry::MakeBanana();
  const DecompositionResult r = DecomposeInertialAxes(banana, o);
  EXPECT_EQ(r.parts.size(), 8u);
  EXPECT_EQ(r.num_partitions, 1);
  ExpectValidPartition(r, geometry::CalcSignedVolume(banana));
  o.max_parts = 5;
  const DecompositionResult limited = DecomposeInertialAxes(banana, o);
  EXPECT_EQ(limited.parts.size(), 5u);
  EXPECT_EQ(limited.stop_reason, StopReason::kMaxParts);
}

TEST(IadTest, BadAxesAreRefused) {
  IadOptions o;
  o.axes = {0, 3};
  try {
    DecomposeInertialAxes(geometry::MakeCube(1.0), o);
    FAIL();
  } catch (const InvalidArgument& e) {
    EXPECT_STREQ(e.what(), "iad.axes[1] must be in [0, 2], got 3");
  }
  o.axes = {1, 1};
  EXPECT_THROW(DecomposeInertialAxes(geometry::MakeCube(1.0), o), InvalidArgument);
  o.axes = {};
  EXPECT_THROW(DecomposeInertialAxes(geometry::MakeCube(1.0), o), InvalidArgument);
}

}  // namespace
}  // namespace imap::decomposition
