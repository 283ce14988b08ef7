#include "core/decomposition/concavity.h"

#include <gtest/gtest.h>

#include <limits>
#include <string>

#include <cmath>

#include "core/common/check.h"
#include "core/geometry/raycast.h"
#include "core/geometry/shapes.h"

namespace imap::decomposition {
namespace {

TEST(ConcavityTest, BoxHasNoNotchesNoPocketsAndConcavityZero) {
  const ConcavityAnalysis a = AnalyzeConcavity(geometry::MakeBox(0.1, 0.2, 0.3));
  EXPECT_TRUE(a.notches.empty());
  EXPECT_EQ(a.num_pockets, 0);
  EXPECT_TRUE(a.bridges.empty());
  EXPECT_EQ(a.concavity, 0.0);
}

TEST(ConcavityTest, TallLShapeNotchIsItsDistanceToTheSideBridge) {
  // Outer corner (-0.05, -0.03), inner corner (-0.02, 0); the hull's side bridge runs from
  // (0.05, 0) to (-0.02, 0.03). Distance of the inner corner from that segment (its foot
  // lies inside the segment): |(-0.07, 0) x (-0.07, 0.03)| / |(-0.07, 0.03)| = 0.0276,
  // nearer than the top and bottom facets (also bridges: the L covers only part of them)
  // at half the height, 0.1.
  const geometry::Mesh l = geometry::MakeLShape(0.1, 0.06, 0.03, 0.2);
  const ConcavityAnalysis a = AnalyzeConcavity(l);
  ASSERT_EQ(a.notches.size(), 1u);
  const double expected = 0.07 * 0.03 / std::hypot(0.07, 0.03);
  EXPECT_NEAR(a.notches[0].concavity, expected, 1e-12);
  EXPECT_NEAR(a.concavity, expected, 1e-12);
  EXPECT_NEAR(a.notches[0].bend, M_PI / 2, 1e-12);
  EXPECT_EQ(a.num_pockets, 1);
  EXPECT_EQ(a.num_pocket_faces, 4);  // the two inner walls, two triangles each
  EXPECT_EQ(a.bridges.size(), 3u);   // side, top, bottom
}

TEST(ConcavityTest, FlatLShapeNotchIsNearerToTheTopBridge) {
  // Height 0.03: the notch midpoint lies 0.015 below the top facet, whose uncovered part
  // (the bridge over the notch) starts right above it.
  const ConcavityAnalysis a = AnalyzeConcavity(geometry::MakeLShape(0.1, 0.06, 0.03, 0.03));
  ASSERT_EQ(a.notches.size(), 1u);
  EXPECT_NEAR(a.concavity, 0.015, 1e-12);
}

TEST(ConcavityTest, MugCavityIsMeasuredToTheRimNotToTheHandle) {
  // The deepest notches ring the inner bottom (z = wall); the cavity's bridge is the
  // top facet z = height, straight above: concavity = height - wall.
  const double h = 0.1, wall = 0.005;
  const geometry::Mesh mug = geometry::MakeMug(0.04, h, wall, 32);
  const ConcavityAnalysis a = AnalyzeConcavity(mug);
  EXPECT_NEAR(a.concavity, h - wall, 1e-12);
  const Notch& deepest = a.notches[a.order[0]];
  EXPECT_NEAR(mug.vertices[deepest.v0].z(), wall, 1e-15);
  EXPECT_NEAR(mug.vertices[deepest.v1].z(), wall, 1e-15);
  EXPECT_GE(a.num_pockets, 2);  // the cavity and the region under the handle
}

TEST(ConcavityTest, TorusNotchesAreMeasuredToTheBridgingDiscs) {
  // The reflex edges run along the tube's cross-section on the inner side (the ring
  // edges there are convex). The deepest, from tube angle pi to pi +- 2 pi / 16, has its
  // midpoint at |z| = r sin(2 pi / 16) / 2, i.e. r (1 - sin(pi / 8) / 2) from the disc
  // z = +-r that bridges the hole (rings at tube angle pi/2 exist: 16 % 4 == 0).
  const double R = 0.1, r = 0.03;
  const ConcavityAnalysis a = AnalyzeConcavity(geometry::MakeTorus(R, r, 32, 16));
  EXPECT_NEAR(a.concavity, r * (1.0 - std::sin(M_PI / 8) / 2.0), 1e-12);
  EXPECT_EQ(a.num_pockets, 1);
  EXPECT_EQ(a.bridges.size(), 2u);
}

TEST(ConcavityTest, OpenMeshIsRefusedNamingTheEdge) {
  geometry::Mesh box = geometry::MakeBox(1, 1, 1);
  box.triangles.pop_back();
  try {
    AnalyzeConcavity(box);
    FAIL() << "expected InvalidArgument";
  } catch (const InvalidArgument& e) {
    EXPECT_NE(std::string(e.what()).find("is not a closed oriented 2-manifold"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("has 0 opposite half-edges"), std::string::npos) << e.what();
  }
}

TEST(ConcavityTest, TwinsPairEveryHalfEdgeWithItsReverse) {
  const geometry::Mesh m = geometry::MakeIcosphere(1.0, 2);
  std::vector<int> twin;
  BuildTwins(m, twin);
  ASSERT_EQ(twin.size(), 3 * m.triangles.size());
  for (std::size_t h = 0; h < twin.size(); ++h) {
    const int g = twin[h];
    EXPECT_EQ(twin[g], static_cast<int>(h));
    const auto& t = m.triangles[h / 3];
    const auto& u = m.triangles[g / 3];
    EXPECT_EQ(t[h % 3], u[(g % 3 + 1) % 3]);
    EXPECT_EQ(t[(h % 3 + 1) % 3], u[g % 3]);
  }
}

TEST(ConcavityTest, DoubledEdgeIsRefusedAndTryFormsReturnFalse) {
  // Two copies of one tetrahedron: every edge has two half-edges each way.
  geometry::Mesh m = geometry::MakeTetrahedron(Eigen::Vector3d(0, 0, 0), Eigen::Vector3d(1, 0, 0),
                                               Eigen::Vector3d(0, 1, 0), Eigen::Vector3d(0, 0, 1));
  const std::size_t n = m.triangles.size();
  for (std::size_t f = 0; f < n; ++f) m.triangles.push_back(m.triangles[f]);
  std::vector<int> twin;
  std::string error;
  EXPECT_FALSE(TryBuildTwins(m, twin, &error));
  EXPECT_NE(error.find("has 2 opposite half-edges"), std::string::npos) << error;
  ConcavityAnalysis a;
  error.clear();
  EXPECT_FALSE(TryAnalyzeConcavity(m, {}, a, &error));
  EXPECT_NE(error.find("is not a closed oriented 2-manifold"), std::string::npos) << error;
  // One duplicated face only: its edges have one half-edge one way and two the other.
  m.triangles.resize(n + 1);
  EXPECT_FALSE(TryBuildTwins(m, twin, &error));
  EXPECT_THROW(AnalyzeConcavity(m), InvalidArgument);
  m.triangles.resize(n);
  EXPECT_TRUE(TryAnalyzeConcavity(m, {}, a, &error));
  EXPECT_EQ(a.concavity, 0.0);
}

TEST(ConcavityTest, NotchConcavityIsTheNearestOfThePocketsBridgesByBruteForce) {
  // The tree search must give the minimum over all of the pocket's bridge facets:
  // recompute it over every bridge triangle with ClosestPointOnTriangle.
  for (const geometry::Mesh& m : {geometry::MakeMug(), geometry::MakeBowl(), geometry::MakeBanana()}) {
    const ConcavityAnalysis a = AnalyzeConcavity(m);
    ASSERT_FALSE(a.notches.empty());
    std::vector<char> is_bridge(a.hull.planes.size(), 0);
    for (const int p : a.bridges) is_bridge[p] = 1;
    int checked = 0;
    for (const Notch& notch : a.notches) {
      const Eigen::Vector3d mid = 0.5 * (m.vertices[notch.v0] + m.vertices[notch.v1]);
      double all_bridges = std::numeric_limits<double>::infinity();
      for (int t = 0; t < a.hull.mesh.num_triangles(); ++t) {
        if (!is_bridge[a.hull.facet_of_triangle[t]]) continue;
        const Eigen::Vector3d c = geometry::ClosestPointOnTriangle(mid, a.hull.mesh.corner(t, 0),
                                                                   a.hull.mesh.corner(t, 1), a.hull.mesh.corner(t, 2));
        all_bridges = std::min(all_bridges, (c - mid).norm());
      }
      // The pocket's bridges are a subset of all bridges: never nearer than the nearest.
      EXPECT_GE(notch.concavity, all_bridges - 1e-12);
      ++checked;
    }
    EXPECT_GT(checked, 0);
  }
}

}  // namespace
}  // namespace imap::decomposition
