#include "core/decomposition/acd.h"

#include <gtest/gtest.h>

#include "core/common/check.h"
#include "core/geometry/shapes.h"
#include "core/geometry/validation.h"
#include "decomposition_test_util.h"

namespace imap::decomposition {
namespace {

using testing::ExpectValidPartition;

void ExpectConverged(const DecompositionResult& r) {
  EXPECT_EQ(r.stop_reason, StopReason::kConverged) << StopReasonName(r.stop_reason);
  for (std::size_t i = 0; i < r.parts.size(); ++i) {
    EXPECT_LE(r.parts[i].concavity, r.stats.lambda) << "part " << i;
  }
}

TEST(AcdTest, ConvexBoxIsReturnedWholeWithConcavityZero) {
  const geometry::Mesh box = geometry::MakeBox(0.1, 0.2, 0.3);
  const DecompositionResult r = DecomposeApproximateConvex(box);
  ASSERT_EQ(r.parts.size(), 1u);
  EXPECT_EQ(r.parts[0].concavity, 0.0);
  EXPECT_EQ(r.stats.cuts, 0);
  EXPECT_EQ(r.parts[0].mesh.num_triangles(), 12);
  EXPECT_NEAR(r.parts[0].hull_volume, 0.006, 1e-15);
  ExpectValidPartition(r, 0.006);
  ExpectConverged(r);
}

TEST(AcdTest, LShapeIsCutAtItsNotchIntoTwoConvexBoxes) {
  const geometry::Mesh l = geometry::MakeLShape(0.1, 0.06, 0.03, 0.2);
  AcdOptions o;
  o.lambda = 1e-4;
  o.lambda_mode = LambdaMode::kAbsolute;
  const DecompositionResult r = DecomposeApproximateConvex(l, o);
  ASSERT_EQ(r.parts.size(), 2u);
  EXPECT_EQ(r.stats.cuts, 1);
  const double volume = 0.2 * (0.1 * 0.03 + 0.03 * (0.06 - 0.03));
  ExpectValidPartition(r, volume, 1e-12);
  ExpectConverged(r);
  for (const Part& p : r.parts) {
    EXPECT_EQ(p.concavity, 0.0);
    EXPECT_NEAR(p.hull_volume, p.volume, 1e-12 * volume);  // convex
  }
  // The cut is a face plane of the notch (smallest section, 0.03 x 0.2).
  EXPECT_TRUE(r.tree[0].cut);
  EXPECT_NEAR(r.tree[0].section_area, 0.03 * 0.2, 1e-15);
  ASSERT_TRUE(r.tree[0].notch.has_value());
  EXPECT_NEAR(r.tree[0].notch->first.x(), -0.02, 1e-15);
  EXPECT_NEAR(r.tree[0].notch->first.y(), 0.0, 1e-15);
}

TEST(AcdTest, MugHandleIsSeparatedFromTheBody) {
  const double R = 0.04, h = 0.1, wall = 0.005;
  const geometry::Mesh mug = geometry::MakeMug(R, h, wall, 32);
  AcdOptions o;
  o.lambda = 0.05;  // 5 % of the diagonal (~0.17 m): the cup is sliced too
  const DecompositionResult r = DecomposeApproximateConvex(mug, o);
  ExpectValidPartition(r, geometry::CalcSignedVolume(mug));
  ExpectConverged(r);
  // Handle parts lie outside the cavity (x > R - wall: the cut may take a sliver of the
  // wall along). No part may hold both the handle's far end and body material.
  double handle_volume = 0.0;
  for (const Part& p : r.parts) {
    const geometry::Aabb box = p.mesh.CalcBoundingBox();
    const bool reaches_handle_end = box.max.x() > R + 0.25 * h;
    const bool reaches_body = box.min.x() < 0.0;
    EXPECT_FALSE(reaches_handle_end && reaches_body) << "a part spans body and handle";
    if (box.min.x() > R - wall) handle_volume += p.volume;  // at most a sliver of the wall
  }
  // The handle tube: radius b (whole wall columns nearest 0.06 h), half circle of radius h/4.
  const double column = 2 * M_PI * R / 32;
  const double b = std::round(0.06 * h / column) * column;
  const double tube = M_PI * b * b * M_PI * 0.25 * h;
  EXPECT_GT(handle_volume, 0.8 * tube);
  EXPECT_LT(handle_volume, 1.2 * tube);
}

TEST(AcdTest, TorusComesApartIntoGenusZeroParts) {
  const geometry::Mesh torus = geometry::MakeTorus(0.1, 0.03, 32, 16);
  const DecompositionResult r = DecomposeApproximateConvex(torus);
  ASSERT_GE(r.parts.size(), 2u);
  ExpectValidPartition(r, geometry::CalcSignedVolume(torus));
  ExpectConverged(r);
  for (const Part& p : r.parts) {
    const geometry::MeshReport report = geometry::ValidateMesh(p.mesh);
    ASSERT_TRUE(report.genus.has_value());
    EXPECT_EQ(*report.genus, 0);
  }
}

TEST(AcdTest, EveryCutMakesExactlyTwoChildrenAndTheTreeIsConsistent) {
  const geometry::Mesh mug = geometry::MakeMug();
  const DecompositionResult r = DecomposeApproximateConvex(mug);
  int cuts = 0;
  for (std::size_t n = 0; n < r.tree.size(); ++n) {
    const TreeNode& node = r.tree[n];
    if (node.cut) {
      ++cuts;
      EXPECT_EQ(node.children.size(), 2u) << "node " << n;
      EXPECT_GT(node.section_area, 0.0);
      EXPECT_GT(node.notch_concavity, r.stats.lambda);
      double v = 0.0;
      for (const int c : node.children) {
        EXPECT_EQ(r.tree[c].parent, static_cast<int>(n));
        v += r.tree[c].volume;
      }
      EXPECT_NEAR(v, node.volume, 1e-9 * node.volume);
    } else {
      EXPECT_TRUE(node.children.empty());
      EXPECT_GE(node.part, 0);
    }
  }
  EXPECT_EQ(cuts, r.stats.cuts);
  EXPECT_EQ(static_cast<int>(r.parts.size()), r.stats.cuts + 1);
}

TEST(AcdTest, MaxPartsStopsWithTheReason) {
  AcdOptions o;
  o.max_parts = 2;
  o.lambda = 0.01;
  const DecompositionResult r = DecomposeApproximateConvex(geometry::MakeMug(), o);
  EXPECT_EQ(r.parts.size(), 2u);
  EXPECT_EQ(r.stop_reason, StopReason::kMaxParts);
  EXPECT_GT(r.stats.max_concavity, r.stats.lambda);
}

TEST(AcdTest, IsDeterministic) {
  const geometry::Mesh mug = geometry::MakeMug();
  const DecompositionResult a = DecomposeApproximateConvex(mug), b = DecomposeApproximateConvex(mug);
  ASSERT_EQ(a.parts.size(), b.parts.size());
  for (std::size_t i = 0; i < a.parts.size(); ++i) {
    EXPECT_EQ(a.parts[i].mesh.vertices, b.parts[i].mesh.vertices);
    EXPECT_EQ(a.parts[i].volume, b.parts[i].volume);
  }
}

TEST(AcdTest, BadOptionsAreRefusedNamingTheField) {
  const geometry::Mesh box = geometry::MakeCube(1.0);
  AcdOptions o;
  o.lambda = 0.0;
  try {
    DecomposeApproximateConvex(box, o);
    FAIL();
  } catch (const InvalidArgument& e) {
    EXPECT_STREQ(e.what(), "acd.lambda must be finite and > 0, got 0");
  }
  o = {};
  o.fan_steps = 40;
  try {
    DecomposeApproximateConvex(box, o);
    FAIL();
  } catch (const InvalidArgument& e) {
    EXPECT_STREQ(e.what(), "acd.fan_steps must be in [0, 32], got 40");
  }
  o = {};
  o.max_parts = 0;
  EXPECT_THROW(DecomposeApproximateConvex(box, o), InvalidArgument);
}

TEST(AcdTest, OpenMeshIsRefused) {
  geometry::Mesh box = geometry::MakeCube(1.0);
  box.triangles.pop_back();
  try {
    DecomposeApproximateConvex(box);
    FAIL();
  } catch (const InvalidArgument& e) {
    EXPECT_NE(std::string(e.what()).find("DecomposeApproximateConvex: mesh is not a closed outward solid"),
              std::string::npos)
        << e.what();
  }
}

}  // namespace
}  // namespace imap::decomposition
