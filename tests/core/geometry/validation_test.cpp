#include "core/geometry/validation.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <numbers>

namespace imap::geometry {
namespace {

using ::testing::Contains;
using ::testing::HasSubstr;

// Hand-built meshes (independent of shapes.h), all counter-clockwise seen from outside.

/// Axis-aligned cube [o, o + s]^3: 8 vertices, 12 triangles.
Mesh Cube(const Eigen::Vector3d& o = Eigen::Vector3d::Zero(), double s = 1.0) {
  Mesh m;
  for (int i = 0; i < 8; ++i) m.vertices.push_back(o + s * Eigen::Vector3d(i & 1, (i >> 1) & 1, (i >> 2) & 1));
  const int quads[6][4] = {{0, 2, 3, 1}, {4, 5, 7, 6}, {0, 1, 5, 4}, {2, 6, 7, 3}, {1, 3, 7, 5}, {0, 4, 6, 2}};
  for (const auto& q : quads) {
    m.triangles.emplace_back(q[0], q[1], q[2]);
    m.triangles.emplace_back(q[0], q[2], q[3]);
  }
  return m;
}

/// Torus of major radius R and minor radius r as an n x k grid of quads split in two:
/// V = n k, E = 3 n k, F = 2 n k, chi = 0, genus 1.
Mesh GridTorus(int n, int k, double R = 2.0, double r = 0.5) {
  Mesh m;
  for (int i = 0; i < n; ++i) {
    const double u = 2.0 * std::numbers::pi * i / n;
    for (int j = 0; j < k; ++j) {
      const double v = 2.0 * std::numbers::pi * j / k;
      m.vertices.emplace_back((R + r * std::cos(v)) * std::cos(u), (R + r * std::cos(v)) * std::sin(u), r * std::sin(v));
    }
  }
  const auto id = [n, k](int i, int j) { return ((i + n) % n) * k + (j + k) % k; };
  for (int i = 0; i < n; ++i) {
    for (int j = 0; j < k; ++j) {
      // (u, v) grows counter-clockwise seen from outside: outward normal d/du x d/dv.
      m.triangles.emplace_back(id(i, j), id(i + 1, j), id(i + 1, j + 1));
      m.triangles.emplace_back(id(i, j), id(i + 1, j + 1), id(i, j + 1));
    }
  }
  return m;
}

Mesh Combined(Mesh a, const Mesh& b) {
  a.Append(b);
  return a;
}

TEST(ValidateMeshTest, ClosedCubeIsACleanSolid) {
  const MeshReport r = ValidateMesh(Cube());
  EXPECT_EQ(r.num_vertices, 8);
  EXPECT_EQ(r.num_triangles, 12);
  EXPECT_EQ(r.num_edges, 18);
  EXPECT_EQ(r.boundary_edges, 0);
  EXPECT_EQ(r.non_manifold_edges, 0);
  EXPECT_EQ(r.non_manifold_vertices, 0);
  EXPECT_EQ(r.inconsistent_edges, 0);
  EXPECT_EQ(r.components, 1);
  EXPECT_EQ(r.euler_characteristic, 2);
  ASSERT_TRUE(r.genus.has_value());
  EXPECT_EQ(*r.genus, 0);
  EXPECT_EQ(r.component_genus, std::vector<int>{0});
  EXPECT_TRUE(r.closed);
  EXPECT_TRUE(r.oriented);
  EXPECT_TRUE(r.outward);
  EXPECT_TRUE(r.IsSolid());
  EXPECT_NEAR(r.signed_volume, 1.0, 1e-15);
  EXPECT_TRUE(r.bbox.min.isZero());
  EXPECT_TRUE(r.bbox.max.isOnes());
  EXPECT_TRUE(r.issues.empty()) << r.issues.front();
}

TEST(ValidateMeshTest, CubeMissingAFaceHasExactlyFourBoundaryEdges) {
  Mesh m = Cube();
  m.triangles.resize(10);  // drop both triangles of the last side
  const MeshReport r = ValidateMesh(m);
  EXPECT_EQ(r.boundary_edges, 4);
  EXPECT_EQ(r.non_manifold_edges, 0);
  EXPECT_EQ(r.num_edges, 17);
  EXPECT_FALSE(r.closed);
  EXPECT_TRUE(r.oriented);
  EXPECT_FALSE(r.outward);
  EXPECT_FALSE(r.genus.has_value());
  EXPECT_EQ(r.euler_characteristic, 8 - 17 + 10);
  EXPECT_THAT(r.issues, Contains("4 boundary edges: mesh is not closed"));
}

TEST(ValidateMeshTest, FlippedTriangleMakesThreeEdgesInconsistent) {
  Mesh m = Cube();
  std::swap(m.triangles[5][1], m.triangles[5][2]);
  const MeshReport r = ValidateMesh(m);
  EXPECT_TRUE(r.closed);
  EXPECT_FALSE(r.oriented);
  EXPECT_FALSE(r.outward);
  EXPECT_EQ(r.inconsistent_edges, 3);
  EXPECT_FALSE(r.genus.has_value());
  EXPECT_THAT(r.issues, Contains("orientation is inconsistent across 3 edges"));
}

TEST(ValidateMeshTest, InvertedCubeIsOrientedButInsideOut) {
  Mesh m = Cube();
  m.FlipOrientation();
  const MeshReport r = ValidateMesh(m);
  EXPECT_TRUE(r.closed);
  EXPECT_TRUE(r.oriented);
  EXPECT_FALSE(r.outward);
  EXPECT_NEAR(r.signed_volume, -1.0, 1e-15);
  ASSERT_EQ(r.issues.size(), 1u);
  EXPECT_THAT(r.issues[0], HasSubstr("mesh is inside-out (negative volume -1)"));
}

TEST(ValidateMeshTest, TwoCubesSharingAnEdgeAreNonManifold) {
  // Cube A = [0,1]^3 and B = [1,2] x [1,2] x [0,1] share the edge x = y = 1: B's corners
  // (1,1,0) and (1,1,1) are A's vertices 3 and 7.
  Mesh m = Cube();
  const Mesh b = Cube(Eigen::Vector3d(1, 1, 0));
  m.vertices.insert(m.vertices.end(), b.vertices.begin(), b.vertices.end());
  for (auto t : b.triangles) {
    for (int k = 0; k < 3; ++k) {
      t[k] = t[k] == 0 ? 3 : t[k] == 4 ? 7 : t[k] + 8;
    }
    m.triangles.push_back(t);
  }
  const MeshReport r = ValidateMesh(m);
  EXPECT_EQ(r.non_manifold_edges, 1);
  EXPECT_EQ(r.boundary_edges, 0);
  EXPECT_EQ(r.unreferenced_vertices, 2);  // B's own copies of the shared corners
  EXPECT_EQ(r.components, 1);
  EXPECT_FALSE(r.closed);
  EXPECT_FALSE(r.oriented);
  EXPECT_THAT(r.issues, Contains("1 non-manifold edge (shared by more than two faces)"));
  EXPECT_THAT(r.issues, Contains("2 vertices not used by any triangle"));
}

TEST(ValidateMeshTest, TwoCubesSharingAVertexHaveOnePinchVertex) {
  Mesh m = Cube();
  const Mesh b = Cube(Eigen::Vector3d(1, 1, 1));
  m.vertices.insert(m.vertices.end(), b.vertices.begin(), b.vertices.end());
  for (auto t : b.triangles) {
    for (int k = 0; k < 3; ++k) t[k] = t[k] == 0 ? 7 : t[k] + 8;
    m.triangles.push_back(t);
  }
  const MeshReport r = ValidateMesh(m);
  EXPECT_TRUE(r.closed);
  EXPECT_TRUE(r.oriented);
  EXPECT_TRUE(r.outward);
  EXPECT_EQ(r.non_manifold_vertices, 1);
  EXPECT_EQ(r.components, 2);
  EXPECT_FALSE(r.IsSolid());
  EXPECT_FALSE(r.genus.has_value());
  EXPECT_THAT(r.issues, Contains("1 non-manifold vertex (separate face fans meet at one vertex)"));
}

TEST(ValidateMeshTest, GridTorusHasGenusOne) {
  const int n = 12;
  const int k = 8;
  const Mesh torus = GridTorus(n, k);
  const MeshReport r = ValidateMesh(torus);
  EXPECT_EQ(r.num_vertices, n * k);
  EXPECT_EQ(r.num_edges, 3 * n * k);
  EXPECT_EQ(r.num_triangles, 2 * n * k);
  EXPECT_EQ(r.euler_characteristic, 0);
  EXPECT_TRUE(r.closed);
  EXPECT_TRUE(r.oriented);
  EXPECT_TRUE(r.outward);
  ASSERT_TRUE(r.genus.has_value());
  EXPECT_EQ(*r.genus, 1);
  // Inscribed polyhedron: below 2 pi^2 R r^2 = 9.87 but within 20 % of it at this resolution.
  const double exact = 2.0 * std::numbers::pi * std::numbers::pi * 2.0 * 0.25;
  EXPECT_LT(r.signed_volume, exact);
  EXPECT_GT(r.signed_volume, 0.8 * exact);
  EXPECT_TRUE(r.issues.empty());
}

TEST(ValidateMeshTest, GenusIsReportedPerComponent) {
  const Mesh m = Combined(Combined(GridTorus(10, 6), Cube(Eigen::Vector3d(5, 5, 5))),
                          Transformed(GridTorus(9, 7), Eigen::Isometry3d(Eigen::Translation3d(0, 0, 10))));
  const MeshReport r = ValidateMesh(m);
  EXPECT_EQ(r.components, 3);
  ASSERT_TRUE(r.genus.has_value());
  EXPECT_EQ(*r.genus, 2);
  EXPECT_EQ(r.component_genus, (std::vector<int>{1, 0, 1}));
  EXPECT_EQ(r.euler_characteristic, 0 + 2 + 0);
  ASSERT_EQ(r.component_volumes.size(), 3u);
  EXPECT_NEAR(r.component_volumes[1], 1.0, 1e-12);
}

TEST(ValidateMeshTest, HollowCubeIsOutwardWithACavityComponent) {
  Mesh inner = Cube(Eigen::Vector3d::Constant(0.25), 0.5);
  inner.FlipOrientation();
  const MeshReport r = ValidateMesh(Combined(Cube(), inner));
  EXPECT_TRUE(r.outward);
  EXPECT_TRUE(r.IsSolid());
  EXPECT_NEAR(r.signed_volume, 1.0 - 0.125, 1e-15);
  EXPECT_THAT(r.issues,
              Contains("1 of 2 components have negative volume (inside-out parts or cavities)"));
}

TEST(ValidateMeshTest, CollapsedFaceIsDegenerateButLeavesTopologyAlone) {
  Mesh m = Cube();
  m.triangles.emplace_back(0, 0, 3);
  const MeshReport r = ValidateMesh(m);
  EXPECT_EQ(r.degenerate_faces, 1);
  EXPECT_EQ(r.num_edges, 18);
  EXPECT_TRUE(r.closed);
  EXPECT_TRUE(r.outward);
  EXPECT_THAT(r.issues, Contains("1 degenerate face (zero area or repeated vertex index)"));
}

TEST(ValidateMeshTest, ZeroAreaSliverIsDegenerate) {
  Mesh m = Cube();
  m.vertices.emplace_back(3, 0, 0);
  m.vertices.emplace_back(4, 0, 0);
  m.vertices.emplace_back(3.5, 0, 0);  // collinear
  m.triangles.emplace_back(8, 9, 10);
  const MeshReport r = ValidateMesh(m);
  EXPECT_EQ(r.degenerate_faces, 1);
  EXPECT_EQ(r.boundary_edges, 3);
  EXPECT_EQ(r.components, 2);
}

TEST(ValidateMeshTest, DuplicateFaceIsCountedAndMakesItsEdgesNonManifold) {
  Mesh m = Cube();
  m.triangles.push_back(m.triangles[0]);
  const MeshReport r = ValidateMesh(m);
  EXPECT_EQ(r.duplicate_faces, 1);
  EXPECT_EQ(r.non_manifold_edges, 3);
  EXPECT_FALSE(r.closed);
  EXPECT_THAT(r.issues, Contains("1 duplicate face (same vertices as another face)"));
}

TEST(ValidateMeshTest, OutOfRangeIndicesAreCountedNotFollowed) {
  Mesh m = Cube();
  m.triangles.emplace_back(0, 1, 99);
  m.triangles.emplace_back(-1, 1, 2);
  const MeshReport r = ValidateMesh(m);
  EXPECT_EQ(r.invalid_faces, 2);
  EXPECT_TRUE(r.closed);  // the 12 valid faces
  EXPECT_THAT(r.issues, Contains("2 triangles with a vertex index outside [0, 8) (ignored)"));
}

TEST(ValidateMeshTest, NonFiniteVertexIsReported) {
  Mesh m = Cube();
  m.vertices[6].z() = std::numeric_limits<double>::quiet_NaN();
  const MeshReport r = ValidateMesh(m);
  EXPECT_EQ(r.non_finite_vertices, 1);
  EXPECT_TRUE(std::isfinite(r.signed_volume));
  EXPECT_TRUE(r.bbox.max.allFinite());
  EXPECT_THAT(r.issues, Contains("1 vertex with a non-finite coordinate"));
}

TEST(ValidateMeshTest, UnreferencedVertexIsReportedButStillSolid) {
  Mesh m = Cube();
  m.vertices.emplace_back(10, 10, 10);
  const MeshReport r = ValidateMesh(m);
  EXPECT_EQ(r.unreferenced_vertices, 1);
  EXPECT_TRUE(r.IsSolid());
  EXPECT_TRUE(r.bbox.max.isOnes());  // the stray vertex is not part of the shape
  EXPECT_THAT(r.issues, Contains("1 vertex not used by any triangle"));
}

TEST(ValidateMeshTest, EmptyMeshIsNotClosed) {
  const MeshReport r = ValidateMesh(Mesh{});
  EXPECT_FALSE(r.closed);
  EXPECT_FALSE(r.oriented);
  EXPECT_EQ(r.components, 0);
  EXPECT_TRUE(r.bbox.empty());
  EXPECT_THAT(r.issues, Contains("mesh has no triangles"));
}

TEST(ValidateMeshTest, SummaryNamesTheCounts) {
  const std::string s = SummarizeMeshReport(ValidateMesh(GridTorus(6, 4)));
  EXPECT_THAT(s, HasSubstr("F=48"));
  EXPECT_THAT(s, HasSubstr("genus=1"));
  EXPECT_THAT(s, HasSubstr("closed=true"));
}

}  // namespace
}  // namespace imap::geometry
