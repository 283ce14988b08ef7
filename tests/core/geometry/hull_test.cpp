#include "core/geometry/hull.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <numbers>

#include "core/common/check.h"
#include "core/common/rng.h"
#include "core/geometry/mass_properties.h"
#include "core/geometry/shapes.h"

namespace imap::geometry {
namespace {

using ::testing::AllOf;
using ::testing::HasSubstr;
constexpr double kPi = std::numbers::pi;

// Every directed edge once and its reverse once, no degenerate triangle; V - E + F = 2.
void ExpectClosedConvexMesh(const ConvexHull& hull) {
  std::map<std::pair<int, int>, int> directed;
  const double scale = hull.mesh.CalcBoundingBox().diagonal();
  for (int f = 0; f < hull.mesh.num_triangles(); ++f) {
    const Mesh::Triangle& t = hull.mesh.triangles[f];
    EXPECT_GT(hull.mesh.FaceArea(f), 1e-12 * scale * scale) << "triangle " << f;
    for (int k = 0; k < 3; ++k) EXPECT_EQ(++directed[std::pair(t[k], t[(k + 1) % 3])], 1);
  }
  for (const auto& [e, count] : directed) EXPECT_TRUE(directed.contains({e.second, e.first}));
  EXPECT_EQ(hull.mesh.num_vertices() - static_cast<int>(directed.size()) / 2 + hull.mesh.num_triangles(), 2);
  // Triangles lie in their facet's plane and face the same way.
  ASSERT_EQ(hull.facet_of_triangle.size(), hull.mesh.triangles.size());
  for (int f = 0; f < hull.mesh.num_triangles(); ++f) {
    const Eigen::Vector4d& plane = hull.planes[hull.facet_of_triangle[f]];
    EXPECT_NEAR(plane.head<3>().norm(), 1.0, 1e-12);
    EXPECT_GT(hull.mesh.FaceNormal(f).dot(plane.head<3>()), 1.0 - 1e-9) << "triangle " << f;
    // Qhull merges facets whose centrums are within the tolerance, so a merged
    // facet's vertices may sit a few tolerances off its plane.
    for (int k = 0; k < 3; ++k) {
      EXPECT_NEAR(plane.head<3>().dot(hull.mesh.corner(f, k)), plane[3], 4.0 * hull.tolerance + 1e-14 * scale);
    }
  }
  EXPECT_NEAR(hull.volume, CalcSignedVolume(hull.mesh), 1e-12 * hull.volume);
  EXPECT_GT(hull.volume, 0.0);
}

void ExpectAllInside(const ConvexHull& hull, const std::vector<Eigen::Vector3d>& points) {
  double worst = -1e300;
  for (const auto& plane : hull.planes) {
    for (const auto& p : points) worst = std::max(worst, plane.head<3>().dot(p) - plane[3]);
  }
  EXPECT_LE(worst, hull.tolerance + 1e-13);
}

// Independent reference: supporting planes through every point triple, then each
// facet's area from a 2-D hull of the points on it; V = sum A_f (d_f - n_f . c) / 3.
double BruteForceHullVolume(const std::vector<Eigen::Vector3d>& pts) {
  const int n = static_cast<int>(pts.size());
  Eigen::Vector3d c = Eigen::Vector3d::Zero();
  for (const auto& p : pts) c += p / n;
  const double eps = 1e-10;
  std::vector<Eigen::Vector4d> planes;
  for (int i = 0; i < n; ++i) {
    for (int j = i + 1; j < n; ++j) {
      for (int k = j + 1; k < n; ++k) {
        Eigen::Vector3d nrm = (pts[j] - pts[i]).cross(pts[k] - pts[i]);
        if (nrm.norm() < 1e-12) continue;
        nrm.normalize();
        double lo = 0, hi = 0;
        for (const auto& p : pts) {
          const double s = nrm.dot(p - pts[i]);
          lo = std::min(lo, s), hi = std::max(hi, s);
        }
        if (hi > eps && lo < -eps) continue;
        if (hi > eps) nrm = -nrm;
        const Eigen::Vector4d plane(nrm.x(), nrm.y(), nrm.z(), nrm.dot(pts[i]));
        const bool seen = std::any_of(planes.begin(), planes.end(), [&](const Eigen::Vector4d& q) {
          return (q - plane).norm() < 1e-8;
        });
        if (!seen) planes.push_back(plane);
      }
    }
  }
  double volume = 0.0;
  for (const auto& plane : planes) {
    const Eigen::Vector3d nrm = plane.head<3>();
    const Eigen::Vector3d u = nrm.unitOrthogonal(), v = nrm.cross(u);
    std::vector<Eigen::Vector2d> q;
    for (const auto& p : pts) {
      if (std::abs(nrm.dot(p) - plane[3]) < eps) q.emplace_back(u.dot(p), v.dot(p));
    }
    // Andrew's monotone chain, then the shoelace area.
    std::sort(q.begin(), q.end(), [](const auto& a, const auto& b) { return a.x() < b.x() || (a.x() == b.x() && a.y() < b.y()); });
    std::vector<Eigen::Vector2d> h(2 * q.size());
    int m = 0;
    auto cross = [](const Eigen::Vector2d& o, const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
      return (a - o).x() * (b - o).y() - (a - o).y() * (b - o).x();
    };
    for (size_t i = 0; i < q.size(); ++i) {
      while (m >= 2 && cross(h[m - 2], h[m - 1], q[i]) <= 0) --m;
      h[m++] = q[i];
    }
    for (int i = static_cast<int>(q.size()) - 2, lower = m + 1; i >= 0; --i) {
      while (m >= lower && cross(h[m - 2], h[m - 1], q[i]) <= 0) --m;
      h[m++] = q[i];
    }
    double area = 0.0;
    for (int i = 0; i + 1 < m; ++i) area += 0.5 * (h[i].x() * h[i + 1].y() - h[i + 1].x() * h[i].y());
    volume += area * (plane[3] - nrm.dot(c)) / 3.0;
  }
  return volume;
}

TEST(HullTest, CubeIsItsOwnHullWithSixFacetsOfTwoFaces) {
  const Mesh cube = MakeCube(2.0);
  const ConvexHull hull = CalcConvexHull(cube);
  ExpectClosedConvexMesh(hull);
  EXPECT_NEAR(hull.volume, 8.0, 1e-14);
  EXPECT_EQ(hull.mesh.num_vertices(), 8);
  EXPECT_EQ(hull.mesh.num_triangles(), 12);
  ASSERT_EQ(hull.planes.size(), 6u);
  ASSERT_EQ(hull.mesh_faces_on_facet.size(), 6u);
  std::vector<int> seen(12, 0);
  for (size_t p = 0; p < 6; ++p) {
    EXPECT_NEAR(hull.planes[p][3], 1.0, 1e-15);
    EXPECT_NEAR(hull.planes[p].head<3>().cwiseAbs().maxCoeff(), 1.0, 1e-15);
    ASSERT_EQ(hull.mesh_faces_on_facet[p].size(), 2u);
    for (const int f : hull.mesh_faces_on_facet[p]) {
      ++seen[f];
      EXPECT_GT(cube.FaceNormal(f).dot(hull.planes[p].head<3>()), 1.0 - 1e-12);
    }
    EXPECT_EQ(std::count(hull.facet_of_triangle.begin(), hull.facet_of_triangle.end(), static_cast<int>(p)), 2);
  }
  EXPECT_EQ(std::count(seen.begin(), seen.end(), 1), 12);
  EXPECT_DOUBLE_EQ(hull.tolerance, 1e-9 * std::sqrt(12.0));
}

TEST(HullTest, PointsOnFacesAndEdgesAreDropped) {
  // A 0.4 x 0.3 x 0.2 box sampled on a 5 x 5 x 5 grid of its surface: the hull is
  // still the 8-corner box, its facets fanned without degenerate triangles.
  std::vector<Eigen::Vector3d> points;
  for (int i = 0; i <= 4; ++i) {
    for (int j = 0; j <= 4; ++j) {
      for (int k = 0; k <= 4; ++k) {
        if (i % 4 && j % 4 && k % 4) continue;  // interior
        points.emplace_back(0.1 * i, 0.075 * j, 0.05 * k);
      }
    }
  }
  const ConvexHull hull = CalcConvexHull(points);
  ExpectClosedConvexMesh(hull);
  EXPECT_EQ(hull.mesh.num_vertices(), 8);
  EXPECT_EQ(hull.mesh.num_triangles(), 12);
  EXPECT_EQ(hull.planes.size(), 6u);
  EXPECT_NEAR(hull.volume, 0.4 * 0.3 * 0.2, 1e-15);
  ExpectAllInside(hull, points);
  for (const auto& faces : hull.mesh_faces_on_facet) EXPECT_TRUE(faces.empty());

  // Noise far below the tolerance (1e-9 * diagonal) merges back into the same 6 facets.
  Rng rng(3);
  for (auto& p : points) {
    const bool corner = (p.array().abs() < 1e-12 || (p - Eigen::Vector3d(0.4, 0.3, 0.2)).array().abs() < 1e-12).all();
    if (!corner) p += 1e-12 * Eigen::Vector3d(rng.Uniform(-1, 1), rng.Uniform(-1, 1), rng.Uniform(-1, 1));
  }
  const ConvexHull noisy = CalcConvexHull(points);
  ExpectClosedConvexMesh(noisy);
  EXPECT_EQ(noisy.planes.size(), 6u);
  EXPECT_EQ(noisy.mesh.num_vertices(), 8);
  EXPECT_NEAR(noisy.volume, 0.4 * 0.3 * 0.2, 1e-11);
  ExpectAllInside(noisy, points);
}

TEST(HullTest, LShapeHullIsAPentagonalPrism) {
  const double a = 0.1, b = 0.06, t = 0.03, h = 0.02;
  const Mesh l = MakeLShape(a, b, t, h);
  const ConvexHull hull = CalcConvexHull(l);
  ExpectClosedConvexMesh(hull);
  // Outline (0,0) (a,0) (a,t) (t,b) (0,b): the rectangle minus the cut corner triangle.
  EXPECT_NEAR(hull.volume, h * (a * b - 0.5 * (a - t) * (b - t)), 1e-16);
  EXPECT_GT(hull.volume, CalcSignedVolume(l));
  ASSERT_EQ(hull.planes.size(), 7u);
  std::vector<int> sizes;
  for (const auto& faces : hull.mesh_faces_on_facet) sizes.push_back(static_cast<int>(faces.size()));
  std::sort(sizes.begin(), sizes.end());
  // Diagonal facet: none; four outer walls: 2 each; top and bottom caps: 4 each.
  EXPECT_EQ(sizes, (std::vector<int>{0, 2, 2, 2, 2, 4, 4}));
  ExpectAllInside(hull, l.vertices);
}

TEST(HullTest, SmallTorusMatchesBruteForce) {
  const Mesh torus = MakeTorus(0.1, 0.04, 12, 6);
  const ConvexHull hull = CalcConvexHull(torus);
  ExpectClosedConvexMesh(hull);
  EXPECT_NEAR(hull.volume, BruteForceHullVolume(torus.vertices), 1e-12 * hull.volume);
  ExpectAllInside(hull, torus.vertices);
  EXPECT_GT(hull.volume, CalcSignedVolume(torus));
}

TEST(HullTest, FineTorusBelowTheSmoothTorusHull) {
  // Hull of the smooth torus: rho <= R + sqrt(r^2 - z^2), |z| <= r, so
  // V = 2 pi r R^2 + pi^2 R r^2 + 4/3 pi r^3; the mesh's points lie on the torus.
  const double R = 0.1, r = 0.04;
  const Mesh torus = MakeTorus(R, r, 96, 32);
  const ConvexHull hull = CalcConvexHull(torus);
  ExpectClosedConvexMesh(hull);
  const double smooth = 2 * kPi * r * R * R + kPi * kPi * R * r * r + 4.0 / 3.0 * kPi * r * r * r;
  EXPECT_LT(hull.volume, smooth);
  EXPECT_GT(hull.volume, 0.99 * smooth);
  ExpectAllInside(hull, torus.vertices);
  // The flat top and bottom rings are single facets holding the innermost... no
  // mesh faces (the torus is curved there), but every facet has a plane.
  EXPECT_EQ(hull.mesh_faces_on_facet.size(), hull.planes.size());
}

TEST(HullTest, RandomPointsMatchBruteForce) {
  Rng rng(7);
  std::vector<Eigen::Vector3d> points;
  for (int i = 0; i < 40; ++i) points.emplace_back(rng.Uniform(-1, 1), rng.Uniform(-1, 1), rng.Uniform(-1, 1));
  const ConvexHull hull = CalcConvexHull(points);
  ExpectClosedConvexMesh(hull);
  ExpectAllInside(hull, points);
  EXPECT_NEAR(hull.volume, BruteForceHullVolume(points), 1e-12 * hull.volume);
  // Deterministic, and translation only shifts it.
  const ConvexHull again = CalcConvexHull(points);
  EXPECT_EQ(again.mesh.triangles, hull.mesh.triangles);
  for (auto& p : points) p += Eigen::Vector3d(1e3, -2e3, 5e2);
  EXPECT_NEAR(CalcConvexHull(points).volume, hull.volume, 1e-9 * hull.volume);
}

TEST(HullTest, ConvexMeshFacesMapOneToOne) {
  const Mesh sphere = MakeIcosphere(0.05, 2);
  const ConvexHull hull = CalcConvexHull(sphere);
  ExpectClosedConvexMesh(hull);
  EXPECT_NEAR(hull.volume, CalcSignedVolume(sphere), 1e-14);
  ASSERT_EQ(hull.planes.size(), 320u);
  std::vector<int> count(sphere.num_triangles(), 0);
  for (const auto& faces : hull.mesh_faces_on_facet) {
    ASSERT_EQ(faces.size(), 1u);
    ++count[faces[0]];
  }
  EXPECT_EQ(std::count(count.begin(), count.end(), 1), sphere.num_triangles());
}

// The face map against brute force: a mesh face lies on a planar facet exactly when its three
// vertices are within the tolerance of the facet's plane and its normal points the same way
// (on a supporting plane the hull's section is the facet itself, so no outline test is needed).
TEST(HullTest, FaceMapMatchesBruteForceOnNonConvexShapes) {
  for (const Mesh& mesh : {MakeMug(), MakeLShape(), MakeTorus(0.05, 0.02, 12, 8), MakeBottle(), MakeBox(0.1, 0.2, 0.3),
                           MakeBowl()}) {
    const ConvexHull hull = CalcConvexHull(mesh);
    ASSERT_EQ(hull.mesh_faces_on_facet.size(), hull.planes.size());
    for (std::size_t f = 0; f < hull.planes.size(); ++f) {
      const Eigen::Vector3d n = hull.planes[f].head<3>();
      const double d = hull.planes[f].w();
      std::vector<int> expected;
      for (int t = 0; t < mesh.num_triangles(); ++t) {
        bool on = n.dot(mesh.FaceNormal(t)) > 0.0;
        for (int k = 0; k < 3 && on; ++k) on = std::abs(n.dot(mesh.corner(t, k)) - d) <= hull.tolerance;
        if (on) expected.push_back(t);
      }
      EXPECT_EQ(hull.mesh_faces_on_facet[f], expected) << "facet " << f << " of " << mesh.num_triangles() << " faces";
    }
  }
}

TEST(HullTest, HullContainsNonConvexShapes) {
  for (const Mesh& mesh : {MakeMug(), MakeBanana(), MakeBottle(), MakeDrinkingGlass(), MakeBowl()}) {
    const ConvexHull hull = CalcConvexHull(mesh);
    ExpectClosedConvexMesh(hull);
    EXPECT_GT(hull.volume, CalcSignedVolume(mesh));
    ExpectAllInside(hull, mesh.vertices);
    // Faces on facets lie in their plane and face outward.
    for (size_t p = 0; p < hull.planes.size(); ++p) {
      for (const int f : hull.mesh_faces_on_facet[p]) {
        EXPECT_GT(mesh.FaceNormal(f).dot(hull.planes[p].head<3>()), 0.0);
        for (int k = 0; k < 3; ++k) {
          EXPECT_NEAR(hull.planes[p].head<3>().dot(mesh.corner(f, k)), hull.planes[p][3], hull.tolerance);
        }
      }
    }
  }
  // The bowl's flat bottom disc is one facet holding all its fan triangles.
  const Mesh bowl = MakeBowl(0.08, 0.055, 0.006, 32);
  const ConvexHull hull = CalcConvexHull(bowl);
  const auto bottom = std::find_if(hull.planes.begin(), hull.planes.end(),
                                   [](const Eigen::Vector4d& p) { return p.z() < -1.0 + 1e-12; });
  ASSERT_NE(bottom, hull.planes.end());
  EXPECT_EQ(hull.mesh_faces_on_facet[bottom - hull.planes.begin()].size(), 32u);
}

TEST(HullTest, RejectsDegenerateInput) {
  auto throws = [](const std::vector<Eigen::Vector3d>& pts, const std::string& what) {
    EXPECT_THAT([&] { CalcConvexHull(pts); }, ::testing::ThrowsMessage<InvalidArgument>(HasSubstr(what)));
  };
  throws({{0, 0, 0}, {1, 0, 0}, {0, 1, 0}}, "needs >= 4 non-coplanar points, got 3 points");
  throws({{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {1, 1, 0}, {0.5, 0.2, 0}}, "coplanar");
  throws({{0, 0, 0}, {1, 1, 1}, {2, 2, 2}, {3, 3, 3}}, "collinear");
  throws({{1, 2, 3}, {1, 2, 3}, {1, 2, 3}, {1, 2, 3}}, "coincide");
  throws({{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, std::nan("")}}, "point 3 is not finite");
  EXPECT_THAT([] { CalcConvexHull(Mesh{}); }, ::testing::ThrowsMessage<InvalidArgument>(HasSubstr("no triangles")));
  Mesh bad = MakeCube(1.0);
  bad.triangles[0] = {0, 1, 99};
  EXPECT_THAT([&] { CalcConvexHull(bad); },
              ::testing::ThrowsMessage<InvalidArgument>(HasSubstr("mesh.triangles[0] = (0, 1, 99)")));
}

TEST(HullTest, QhullErrorsBecomeInvalidArgumentAndNeverPrint) {
  // Flat far below roundoff but not exactly, with a zero tolerance: our own
  // check passes, Qhull's initial simplex is flat.
  const Mesh flat = MakeBox(1.0, 1.0, 1e-300);
  ::testing::internal::CaptureStdout();
  ::testing::internal::CaptureStderr();
  EXPECT_THAT([&] { CalcConvexHull(flat, 0.0); },
              ::testing::ThrowsMessage<InvalidArgument>(AllOf(HasSubstr("(Qhull code 2): QH6154"), HasSubstr("flat"))));
  // Flat to roundoff: Qhull copes; still silent.
  EXPECT_GT(CalcConvexHull(MakeBox(1.0, 1.0, 1e-14), 0.0).volume, 0.0);
  EXPECT_EQ(::testing::internal::GetCapturedStdout(), "");
  EXPECT_EQ(::testing::internal::GetCapturedStderr(), "");
}

}  // namespace
}  // namespace imap::geometry
