#include "core/geometry/repair.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "core/common/check.h"

namespace imap::geometry {
namespace {

using ::testing::Contains;
using ::testing::HasSubstr;

/// Axis-aligned cube [o, o + s]^3, outward, 8 vertices and 12 triangles (built by hand).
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

void ExpectSolidUnitVolume(const RepairReport& rep, double volume = 1.0) {
  SCOPED_TRACE(SummarizeMeshReport(rep.after));
  EXPECT_TRUE(rep.after.closed);
  EXPECT_TRUE(rep.after.oriented);
  EXPECT_TRUE(rep.after.outward);
  EXPECT_TRUE(rep.after.IsSolid());
  EXPECT_NEAR(rep.after.signed_volume, volume, 1e-12);
  EXPECT_EQ(rep.after.degenerate_faces, 0);
  EXPECT_EQ(rep.after.duplicate_faces, 0);
}

TEST(RepairMeshTest, CleanMeshIsLeftUnchanged) {
  Mesh m = Cube();
  const Mesh original = m;
  const RepairReport rep = RepairMesh(m);
  EXPECT_EQ(m.vertices, original.vertices);
  EXPECT_EQ(m.triangles, original.triangles);
  EXPECT_THAT(rep.actions, Contains("nothing to repair"));
  EXPECT_EQ(rep.flipped_faces, 0);
  ExpectSolidUnitVolume(rep);
}

TEST(RepairMeshTest, InsideOutCubeIsInverted) {
  Mesh m = Cube();
  m.FlipOrientation();
  const RepairReport rep = RepairMesh(m);
  EXPECT_TRUE(rep.inverted);
  EXPECT_EQ(rep.flipped_faces, 12);
  EXPECT_FALSE(rep.before.outward);
  ExpectSolidUnitVolume(rep);
}

TEST(RepairMeshTest, OneFlippedFaceIsReoriented) {
  Mesh m = Cube();
  std::swap(m.triangles[4][1], m.triangles[4][2]);
  const RepairReport rep = RepairMesh(m);
  EXPECT_EQ(rep.before.inconsistent_edges, 3);
  EXPECT_EQ(rep.flipped_faces, 1);
  EXPECT_FALSE(rep.inverted);
  ExpectSolidUnitVolume(rep);
}

TEST(RepairMeshTest, MissingSideIsFilled) {
  Mesh m = Cube();
  m.triangles.resize(10);
  const RepairReport rep = RepairMesh(m);
  EXPECT_EQ(rep.before.boundary_edges, 4);
  EXPECT_EQ(rep.filled_holes, 1);
  EXPECT_EQ(rep.added_faces, 2);
  EXPECT_EQ(m.num_triangles(), 12);
  EXPECT_EQ(m.num_vertices(), 8);
  ExpectSolidUnitVolume(rep);
}

TEST(RepairMeshTest, HolesLargerThanTheLimitStayOpen) {
  Mesh m = Cube();
  m.triangles.resize(10);
  const RepairReport rep = RepairMesh(m, {.max_hole_edges = 3});
  EXPECT_EQ(rep.filled_holes, 0);
  EXPECT_EQ(rep.after.boundary_edges, 4);
  EXPECT_THAT(rep.actions, Contains("left 1 holes with more than 3 edges open"));

  Mesh n = Cube();
  n.triangles.resize(10);
  EXPECT_EQ(RepairMesh(n, {.fill_holes = false}).after.boundary_edges, 4);
}

TEST(RepairMeshTest, TriangleSoupIsStitched) {
  const Mesh cube = Cube();
  Mesh soup;
  for (int f = 0; f < cube.num_triangles(); ++f) {
    for (int k = 0; k < 3; ++k) soup.vertices.push_back(cube.corner(f, k));
    soup.triangles.emplace_back(3 * f, 3 * f + 1, 3 * f + 2);
  }
  const RepairReport rep = RepairMesh(soup);
  EXPECT_EQ(rep.before.boundary_edges, 36);
  EXPECT_EQ(rep.stitched_edges, 18);
  EXPECT_EQ(soup.num_vertices(), 8);
  ExpectSolidUnitVolume(rep);
}

TEST(RepairMeshTest, FlapOfOppositeDuplicatesIsRemovedWhole) {
  // A zero-thickness flap hinged on the cube edge 0-1, as in the YCB scans: the same
  // triangle twice with opposite orientation.
  Mesh m = Cube();
  m.vertices.emplace_back(0.5, -0.5, 0.0);
  m.triangles.emplace_back(0, 1, 8);
  m.triangles.emplace_back(0, 8, 1);
  const RepairReport rep = RepairMesh(m);
  EXPECT_EQ(rep.before.non_manifold_edges, 1);
  EXPECT_EQ(rep.before.duplicate_faces, 1);
  EXPECT_EQ(rep.dropped_duplicate, 2);
  EXPECT_THAT(rep.actions, Contains("dropped 2 duplicate faces"));
  EXPECT_EQ(m.num_vertices(), 8);  // the flap's tip is no longer used
  ExpectSolidUnitVolume(rep);
}

TEST(RepairMeshTest, SameOrientationDuplicateKeepsOneCopy) {
  Mesh m = Cube();
  m.triangles.push_back(m.triangles[7]);
  m.triangles.push_back(m.triangles[7]);
  const RepairReport rep = RepairMesh(m);
  EXPECT_EQ(rep.dropped_duplicate, 2);
  EXPECT_EQ(m.num_triangles(), 12);
  ExpectSolidUnitVolume(rep);
}

TEST(RepairMeshTest, CollapsedFaceIsDropped) {
  Mesh m = Cube();
  m.triangles.emplace_back(2, 2, 5);
  const RepairReport rep = RepairMesh(m);
  EXPECT_EQ(rep.dropped_degenerate, 1);
  EXPECT_EQ(m.num_triangles(), 12);
  ExpectSolidUnitVolume(rep);
}

TEST(RepairMeshTest, ZeroAreaFaceInAClosedSurfaceIsRemoved) {
  // The bottom edge 0-1 gets a midpoint m = 8 used by the bottom face only; the zero-area
  // triangle (0, 1, 8) closes the T-junction, so the mesh is closed but has a sliver.
  Mesh m = Cube();
  m.vertices.emplace_back(0.5, 0.0, 0.0);
  // Bottom quad {0, 2, 3, 1} was triangles 0 = (0, 2, 3) and 1 = (0, 3, 1).
  m.triangles[1] = Mesh::Triangle(8, 3, 1);
  m.triangles.emplace_back(0, 3, 8);
  m.triangles.emplace_back(0, 8, 1);  // collinear: 8 lies on 0-1
  const MeshReport before = ValidateMesh(m);
  ASSERT_TRUE(before.closed) << SummarizeMeshReport(before);
  ASSERT_TRUE(before.oriented);
  ASSERT_EQ(before.degenerate_faces, 1);
  const RepairReport rep = RepairMesh(m);
  EXPECT_GE(rep.dropped_degenerate, 1);
  ExpectSolidUnitVolume(rep);
}

TEST(RepairMeshTest, CubesSharingAnEdgeAreSplitIntoTwoSolids) {
  Mesh m = Cube();
  const Mesh b = Cube(Eigen::Vector3d(1, 1, 0));
  for (auto t : b.triangles) {
    for (int k = 0; k < 3; ++k) t[k] = t[k] == 0 ? 3 : t[k] == 4 ? 7 : m.num_vertices() + t[k] - (t[k] > 4) - (t[k] > 0);
    m.triangles.push_back(t);
  }
  for (int i = 0; i < 8; ++i) {
    if (i != 0 && i != 4) m.vertices.push_back(b.vertices[i]);
  }
  const RepairReport rep = RepairMesh(m);
  EXPECT_EQ(rep.before.non_manifold_edges, 1);
  EXPECT_EQ(rep.split_non_manifold_vertices, 2);
  EXPECT_EQ(rep.after.components, 2);
  EXPECT_EQ(rep.after.non_manifold_edges, 0);
  EXPECT_EQ(m.num_vertices(), 16);
  ExpectSolidUnitVolume(rep, 2.0);
}

TEST(RepairMeshTest, CubesSharingAVertexAreSplit) {
  Mesh m = Cube();
  const Mesh b = Cube(Eigen::Vector3d(1, 1, 1));
  for (auto t : b.triangles) {
    for (int k = 0; k < 3; ++k) t[k] = t[k] == 0 ? 7 : 7 + t[k];
    m.triangles.push_back(t);
  }
  for (int i = 1; i < 8; ++i) m.vertices.push_back(b.vertices[i]);
  const RepairReport rep = RepairMesh(m);
  EXPECT_EQ(rep.before.non_manifold_vertices, 1);
  EXPECT_EQ(rep.split_non_manifold_vertices, 1);
  EXPECT_EQ(rep.after.non_manifold_vertices, 0);
  ExpectSolidUnitVolume(rep, 2.0);
}

TEST(RepairMeshTest, WithoutOrientInconsistentMeshIsLeftAsIs) {
  Mesh m = Cube();
  std::swap(m.triangles[4][1], m.triangles[4][2]);
  const RepairReport rep = RepairMesh(m, {.orient = false});
  EXPECT_FALSE(rep.after.oriented);
  EXPECT_THAT(rep.actions, Contains(HasSubstr("halfedge repairs skipped")));
}

TEST(RepairMeshTest, InvalidFacesAreDropped) {
  Mesh m = Cube();
  m.triangles.emplace_back(0, 1, 42);
  const RepairReport rep = RepairMesh(m);
  EXPECT_EQ(rep.dropped_invalid, 1);
  ExpectSolidUnitVolume(rep);
}

TEST(RepairMeshTest, BadHoleLimitThrows) {
  Mesh m = Cube();
  try {
    RepairMesh(m, {.max_hole_edges = 2});
    ADD_FAILURE();
  } catch (const InvalidArgument& e) {
    EXPECT_THAT(e.what(), HasSubstr("RepairOptions.max_hole_edges must be >= 3, got 2"));
  }
}

}  // namespace
}  // namespace imap::geometry
