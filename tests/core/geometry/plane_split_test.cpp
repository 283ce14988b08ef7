#include "core/geometry/plane_split.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <numbers>
#include <utility>

#include "core/common/check.h"
#include "core/common/rng.h"
#include "core/geometry/shapes.h"

namespace imap::geometry {
namespace {

using Eigen::Vector3d;
using Outcome = PlaneSplitResult::Outcome;
using ::testing::HasSubstr;
constexpr double kPi = std::numbers::pi;

// ---- Independent helpers (no library code) --------------------------------

/// Signed volume by the divergence theorem, about the first vertex (less cancellation).
double Volume(const Mesh& m) {
  if (m.vertices.empty()) return 0.0;
  const Vector3d o = m.vertices[0];
  double v6 = 0.0;
  for (const auto& t : m.triangles) {
    v6 += (m.vertices[t[0]] - o).dot((m.vertices[t[1]] - o).cross(m.vertices[t[2]] - o));
  }
  return v6 / 6.0;
}

/// "" when every directed edge has exactly one reverse twin, every vertex is
/// used, indices are valid and no triangle has zero area; else what is wrong.
std::string ClosedManifoldProblem(const Mesh& m, bool allow_degenerate = false) {
  std::map<std::pair<int, int>, int> directed;
  std::vector<char> used(m.vertices.size(), 0);
  const double scale = m.CalcBoundingBox().diagonal();
  for (int f = 0; f < m.num_triangles(); ++f) {
    const auto& t = m.triangles[f];
    for (int k = 0; k < 3; ++k) {
      if (t[k] < 0 || t[k] >= m.num_vertices()) return "index out of range";
      used[t[k]] = 1;
      if (++directed[{t[k], t[(k + 1) % 3]}] > 1) return "directed edge used twice";
    }
    // Degenerate = height below 1e-12 of the longest edge (small but well-shaped is fine).
    double longest = 0.0;
    for (int k = 0; k < 3; ++k) longest = std::max(longest, (m.corner(f, k) - m.corner(f, (k + 1) % 3)).norm());
    if (!allow_degenerate && (2.0 * m.FaceArea(f) <= 1e-12 * longest * longest || longest <= 1e-15 * scale)) {
      return "degenerate triangle " + std::to_string(f);
    }
  }
  for (const auto& [e, count] : directed) {
    if (directed.count({e.second, e.first}) == 0) return "open edge";
  }
  if (std::count(used.begin(), used.end(), 0) > 0) return "unused vertex";
  return "";
}

/// Area of the faces of `part` lying in the plane with normal sign*n (the cap).
double CapArea(const Mesh& part, const Plane& plane, double sign) {
  double area = 0.0;
  for (int f = 0; f < part.num_triangles(); ++f) {
    bool on = true;
    for (int k = 0; k < 3; ++k) on = on && std::abs(plane.SignedDistance(part.corner(f, k))) < 1e-9;
    if (on && sign * part.FaceCross(f).dot(plane.normal) > 0.0) area += part.FaceArea(f);
  }
  return area;
}

/// Volume of {x in [0,1]^3 : a·x <= b}, exact (inclusion-exclusion), all a_i != 0.
double UnitCubeHalfspaceVolume(Vector3d a, double b) {
  for (int i = 0; i < 3; ++i) {
    if (a[i] < 0.0) {  // x_i -> 1 - x_i
      b -= a[i];
      a[i] = -a[i];
    }
  }
  double sum = 0.0;
  for (int v = 0; v < 8; ++v) {
    const Vector3d c(v & 1, (v >> 1) & 1, (v >> 2) & 1);
    const double s = std::max(0.0, b - a.dot(c));
    sum += ((v & 1) + ((v >> 1) & 1) + ((v >> 2) & 1)) % 2 ? -s * s * s : s * s * s;
  }
  return sum / (6.0 * a[0] * a[1] * a[2]);
}

/// Checks a split: both parts closed and outward, volumes add up, caps match.
/// `in_plane_below` is the area of input faces lying in the plane with normal +n (kept by below).
void ExpectValidSplit(const Mesh& mesh, const Plane& plane, const PlaneSplitResult& r, const std::string& what,
                      double in_plane_below = 0.0) {
  SCOPED_TRACE(what);
  const double v = Volume(mesh);
  ASSERT_EQ(r.outcome, Outcome::kSplit);
  EXPECT_EQ(ClosedManifoldProblem(r.below), "");
  EXPECT_EQ(ClosedManifoldProblem(r.above), "");
  EXPECT_GT(Volume(r.below), 0.0);
  EXPECT_GT(Volume(r.above), 0.0);
  EXPECT_NEAR(Volume(r.below) + Volume(r.above), v, 1e-9 * std::abs(v));
  EXPECT_TRUE(r.caps_complete);
  EXPECT_EQ(r.open_chains, 0);
  const double cap_below = CapArea(r.below, plane, +1.0), cap_above = CapArea(r.above, plane, -1.0);
  EXPECT_NEAR(cap_below, r.section_area + in_plane_below, 1e-9 * r.section_area);
  EXPECT_NEAR(cap_above, r.section_area, 1e-9 * r.section_area);
  for (const auto& part : {&r.below, &r.above}) {
    const bool is_below = part == &r.below;
    for (const auto& p : part->vertices) {
      const double d = plane.SignedDistance(p);
      if (is_below) {
        EXPECT_LE(d, 1e-9);
      } else {
        EXPECT_GE(d, -1e-9);
      }
    }
  }
}

Vector3d RandomUnit(Rng& rng) {
  Vector3d n;
  do {
    n = Vector3d(rng.Normal(), rng.Normal(), rng.Normal());
  } while (n.norm() < 1e-3);
  return n.normalized();
}

/// Two unit cubes side by side (two components), the second shifted by +3 in x.
Mesh TwoCubes() {
  Mesh m = MakeCube(1.0);
  Mesh other = MakeCube(1.0);
  for (auto& p : other.vertices) p.x() += 3.0;
  m.Append(other);
  return m;
}

// ---- Tests -------------------------------------------------------------

TEST(PlaneSplitTest, CubeThroughTheMiddleGivesTwoHalves) {
  const Mesh cube = MakeCube(1.0);
  const Plane plane{Vector3d::UnitZ(), 0.0};
  const PlaneSplitResult r = SplitMeshByPlane(cube, plane);
  ExpectValidSplit(cube, plane, r, "z = 0");
  EXPECT_NEAR(Volume(r.below), 0.5, 1e-15);
  EXPECT_NEAR(Volume(r.above), 0.5, 1e-15);
  EXPECT_EQ(r.section_loops, 1);
  EXPECT_NEAR(r.section_area, 1.0, 1e-15);
  ASSERT_EQ(r.loops.size(), 1u);
  EXPECT_FALSE(r.loops[0].is_hole);
  // Square corners plus the four face-diagonal crossings.
  EXPECT_EQ(r.loops[0].points.size(), 8u);
}

TEST(PlaneSplitTest, CubeOffCentreMatchesExactVolumes) {
  const Mesh cube = MakeCube(1.0);
  const Plane plane{-Vector3d::UnitX(), -0.25};  // below: -x < -0.25, i.e. x > 0.25
  const PlaneSplitResult r = SplitMeshByPlane(cube, plane);
  ExpectValidSplit(cube, plane, r, "x = 0.25");
  EXPECT_NEAR(Volume(r.below), 0.25, 1e-15);
  EXPECT_NEAR(Volume(r.above), 0.75, 1e-15);
}

TEST(PlaneSplitTest, CubeHexagonalSectionThroughCentre) {
  const Mesh cube = MakeCube(1.0);
  const Plane plane = Plane::Through(Vector3d::Zero(), Vector3d(1, 1, 1));
  const PlaneSplitResult r = SplitMeshByPlane(cube, plane);
  ExpectValidSplit(cube, plane, r, "x + y + z = 0");
  EXPECT_NEAR(Volume(r.below), 0.5, 1e-14);
  EXPECT_NEAR(r.section_area, 3.0 * std::sqrt(3.0) / 4.0, 1e-14);
}

TEST(PlaneSplitTest, CubeCutThroughThreeCornersLeavesTetrahedron) {
  const Mesh cube = MakeCube(1.0);
  const Plane plane = Plane::Through(Vector3d(0.5, 0.5, -0.5), Vector3d(1, 1, 1));
  const PlaneSplitResult r = SplitMeshByPlane(cube, plane);
  ExpectValidSplit(cube, plane, r, "through corners");
  EXPECT_NEAR(Volume(r.above), 1.0 / 6.0, 1e-14);
  EXPECT_NEAR(Volume(r.below), 5.0 / 6.0, 1e-14);
  EXPECT_NEAR(r.section_area, std::sqrt(3.0) / 2.0, 1e-14);
  EXPECT_GE(r.loops[0].points.size(), 3u);  // the corners, plus face diagonals crossing the plane
  EXPECT_LE(r.loops[0].points.size(), 6u);
}

TEST(PlaneSplitTest, CubeCutAlongFaceDiagonals) {
  const Mesh cube = MakeCube(1.0);
  for (const Vector3d& n : {Vector3d(1, -1, 0), Vector3d(-1, 1, 0), Vector3d(1, 1, 0)}) {
    const Plane plane = Plane::Through(Vector3d::Zero(), n);
    const PlaneSplitResult r = SplitMeshByPlane(cube, plane);
    ExpectValidSplit(cube, plane, r, "diagonal plane");
    EXPECT_NEAR(Volume(r.below), 0.5, 1e-14);
    EXPECT_NEAR(r.section_area, std::sqrt(2.0), 1e-14);
  }
}

TEST(PlaneSplitTest, RandomObliqueCubeCutsMatchInclusionExclusion) {
  Mesh cube = MakeCube(1.0);
  for (auto& p : cube.vertices) p += Vector3d::Constant(0.5);  // [0, 1]^3
  Rng rng(7);
  for (int i = 0; i < 200; ++i) {
    const Vector3d n = RandomUnit(rng);
    const Vector3d point(rng.Uniform(0.1, 0.9), rng.Uniform(0.1, 0.9), rng.Uniform(0.1, 0.9));
    const Plane plane = Plane::Through(point, n);
    const PlaneSplitResult r = SplitMeshByPlane(cube, plane);
    ExpectValidSplit(cube, plane, r, "random cube plane " + std::to_string(i));
    EXPECT_NEAR(Volume(r.below), UnitCubeHalfspaceVolume(plane.normal, plane.offset), 1e-12);
  }
}

TEST(PlaneSplitTest, PlaneMissingTheMeshReturnsItWhole) {
  const Mesh cube = MakeCube(1.0);
  const PlaneSplitResult above = SplitMeshByPlane(cube, Plane{Vector3d::UnitZ(), -2.0});
  EXPECT_EQ(above.outcome, Outcome::kAllAbove);
  EXPECT_TRUE(above.below.empty());
  EXPECT_EQ(above.above.num_triangles(), 12);
  EXPECT_NEAR(Volume(above.above), 1.0, 1e-15);
  const PlaneSplitResult below = SplitMeshByPlane(cube, Plane{Vector3d::UnitZ(), 2.0});
  EXPECT_EQ(below.outcome, Outcome::kAllBelow);
  EXPECT_TRUE(below.above.empty());
  EXPECT_EQ(below.section_loops, 0);
}

TEST(PlaneSplitTest, PlaneTouchingAFaceOrWithinSnapToleranceDoesNotCut) {
  const Mesh cube = MakeCube(1.0);
  for (const double offset : {0.5, 0.5 - 1e-13, 0.5 + 1e-13}) {
    const PlaneSplitResult r = SplitMeshByPlane(cube, Plane{Vector3d::UnitZ(), offset});
    EXPECT_EQ(r.outcome, Outcome::kAllBelow) << offset;
    EXPECT_EQ(r.below.num_triangles(), 12);
  }
  const PlaneSplitResult r = SplitMeshByPlane(cube, Plane{Vector3d::UnitZ(), -0.5});
  EXPECT_EQ(r.outcome, Outcome::kAllAbove);
}

TEST(PlaneSplitTest, FaceInThePlaneGoesToTheSideItBounds) {
  // L outline (0,0) (a,0) (a,t) (t,t) (t,b) (0,b); the inner wall x = t lies in the plane.
  const double a = 0.1, b = 0.06, t = 0.03, h = 0.03;
  const Mesh l = MakeLShape(a, b, t, h);
  const Plane plane{Vector3d::UnitX(), t - 0.5 * a};
  const PlaneSplitResult r = SplitMeshByPlane(l, plane);
  ExpectValidSplit(l, plane, r, "L-shape", (b - t) * h);
  EXPECT_NEAR(Volume(r.below), t * b * h, 1e-15);
  EXPECT_NEAR(Volume(r.above), (a - t) * t * h, 1e-15);
  EXPECT_NEAR(r.section_area, t * h, 1e-15);
  EXPECT_EQ(r.section_loops, 1);
}

TEST(PlaneSplitTest, TorusThroughItsAxisGivesTwoLoops) {
  const double R = 0.1, rr = 0.03;
  const int M = 32, N = 16;
  const Mesh torus = MakeTorus(R, rr, M, N);
  const Plane plane{Vector3d::UnitY(), 0.0};
  const PlaneSplitResult r = SplitMeshByPlane(torus, plane);
  ExpectValidSplit(torus, plane, r, "torus axis plane");
  EXPECT_EQ(r.section_loops, 2);
  ASSERT_EQ(r.loops.size(), 2u);
  const double ngon = 0.5 * N * rr * rr * std::sin(2.0 * kPi / N);
  for (const auto& loop : r.loops) {
    EXPECT_FALSE(loop.is_hole);
    EXPECT_NEAR(loop.area, ngon, 1e-14);
  }
  EXPECT_NEAR(r.section_area, 2.0 * ngon, 1e-14);
  // The torus is symmetric under y -> -y: equal halves.
  EXPECT_NEAR(Volume(r.below), Volume(r.above), 1e-14);
}

TEST(PlaneSplitTest, TorusEquatorGivesAnnulus) {
  const double R = 0.1, rr = 0.03;
  const int M = 24, N = 12;
  const Mesh torus = MakeTorus(R, rr, M, N);
  const Plane plane{Vector3d::UnitZ(), 0.0};
  const PlaneSplitResult r = SplitMeshByPlane(torus, plane);
  ExpectValidSplit(torus, plane, r, "torus equator");
  ASSERT_EQ(r.section_loops, 2);
  const int hole = r.loops[0].is_hole ? 0 : 1;
  ASSERT_TRUE(r.loops[hole].is_hole);
  EXPECT_FALSE(r.loops[1 - hole].is_hole);
  EXPECT_EQ(r.loops[hole].parent, 1 - hole);
  const double k = 0.5 * M * std::sin(2.0 * kPi / M);
  EXPECT_NEAR(r.loops[1 - hole].area, k * (R + rr) * (R + rr), 1e-14);
  EXPECT_NEAR(r.loops[hole].area, k * (R - rr) * (R - rr), 1e-14);
  EXPECT_NEAR(r.section_area, k * ((R + rr) * (R + rr) - (R - rr) * (R - rr)), 1e-14);
  EXPECT_NEAR(Volume(r.below), Volume(r.above), 1e-14);  // symmetric under z -> -z
}

TEST(PlaneSplitTest, RandomPlanesThroughIcosphereCentre) {
  const Mesh sphere = MakeIcosphere(0.05, 3);
  const double v = Volume(sphere);
  Rng rng(11);
  for (int i = 0; i < 200; ++i) {
    const Plane plane = Plane::Through(Vector3d::Zero(), RandomUnit(rng));
    const PlaneSplitResult r = SplitMeshByPlane(sphere, plane);
    ExpectValidSplit(sphere, plane, r, "icosphere plane " + std::to_string(i));
    // The icosphere is centrally symmetric: the halves are equal.
    EXPECT_NEAR(Volume(r.below), 0.5 * v, 1e-12 * v);
    EXPECT_EQ(r.section_loops, 1);
    EXPECT_LT(r.section_area, kPi * 0.05 * 0.05);
    EXPECT_GT(r.section_area, 0.9 * kPi * 0.05 * 0.05);
  }
}

TEST(PlaneSplitTest, RandomPlanesThroughTorusCentroid) {
  const Mesh torus = MakeTorus(0.1, 0.03, 48, 24);
  Rng rng(13);
  int annuli = 0, two_disks = 0;
  for (int i = 0; i < 200; ++i) {
    // Every other plane close to the equator, to get annuli too.
    const Vector3d n = i % 2 ? RandomUnit(rng) : Vector3d(0.2 * rng.Normal(), 0.2 * rng.Normal(), 1.0);
    const Plane plane = Plane::Through(Vector3d::Zero(), n);
    const PlaneSplitResult r = SplitMeshByPlane(torus, plane);
    ExpectValidSplit(torus, plane, r, "torus plane " + std::to_string(i));
    const double tilt = std::abs(plane.normal.z());
    const int holes = static_cast<int>(std::count_if(r.loops.begin(), r.loops.end(),
                                                      [](const SectionLoop& l) { return l.is_hole; }));
    // The tube is tangent to the plane (Villarceau) at sin(angle to equator) = r / R = 0.3.
    if (tilt > 0.97) {  // closer to the equator: an annulus-like section
      EXPECT_EQ(r.section_loops, 2);
      EXPECT_EQ(holes, 1);
      ++annuli;
    } else if (tilt < 0.93) {  // steeper: two tube sections
      EXPECT_EQ(r.section_loops, 2);
      EXPECT_EQ(holes, 0);
      ++two_disks;
    }
  }
  EXPECT_GT(annuli, 10);
  EXPECT_GT(two_disks, 10);
}

TEST(PlaneSplitTest, MugAndBottleSplitCleanly) {
  const Mesh mug = MakeMug();
  const Plane mid{Vector3d::UnitZ(), 0.05};
  const PlaneSplitResult r = SplitMeshByPlane(mug, mid);
  ExpectValidSplit(mug, mid, r, "mug");
  EXPECT_EQ(r.section_loops, 3);  // body outer, body hole, handle
  const Mesh bottle = MakeBottle();
  Rng rng(5);
  for (int i = 0; i < 50; ++i) {
    const Plane plane = Plane::Through(Vector3d(0, 0, rng.Uniform(0.02, 0.23)), RandomUnit(rng));
    const PlaneSplitResult rb = SplitMeshByPlane(bottle, plane);
    if (rb.outcome != Outcome::kSplit) continue;
    ExpectValidSplit(bottle, plane, rb, "bottle " + std::to_string(i));
  }
}

TEST(PlaneSplitTest, ReusedResultEqualsFreshOne) {
  const Mesh torus = MakeTorus(0.1, 0.03, 24, 12);
  PlaneSplitResult reused;
  const Plane planes[] = {Plane{Vector3d::UnitZ(), 0.0}, Plane{Vector3d::UnitY(), 0.0},
                          Plane{Vector3d::UnitZ(), 1.0}, Plane::Through(Vector3d::Zero(), Vector3d(1, 2, 3))};
  for (const Plane& plane : planes) {
    SplitMeshByPlane(torus, plane, {}, reused);
    const PlaneSplitResult fresh = SplitMeshByPlane(torus, plane);
    EXPECT_EQ(reused.outcome, fresh.outcome);
    EXPECT_EQ(reused.below.vertices, fresh.below.vertices);
    EXPECT_EQ(reused.below.triangles, fresh.below.triangles);
    EXPECT_EQ(reused.above.triangles, fresh.above.triangles);
    EXPECT_EQ(reused.section_loops, fresh.section_loops);
    EXPECT_EQ(reused.loop_areas, fresh.loop_areas);
  }
}

// Planes through mesh vertices (many on-plane vertices) and axis-aligned planes
// at vertex heights (faces lying in the plane) on every procedural shape.
TEST(PlaneSplitTest, DegeneratePlanesOnAllShapesGiveClosedParts) {
  const std::vector<std::pair<std::string, Mesh>> shapes = {
      {"bottle", MakeBottle()}, {"glass", MakeDrinkingGlass()}, {"bowl", MakeBowl()},
      {"mug", MakeMug()},       {"banana", MakeBanana()},       {"lshape", MakeLShape()},
      {"cylinder", MakeCylinder(0.03, 0.1, 16)}};
  Rng rng(17);
  int splits = 0, with_slivers = 0;
  for (const auto& [name, mesh] : shapes) {
    for (int i = 0; i < 60; ++i) {
      const Vector3d& p = mesh.vertices[rng.UniformIndex(mesh.vertices.size())];
      Plane plane;
      if (i % 3 == 0) {  // through three vertices
        const Vector3d& q = mesh.vertices[rng.UniformIndex(mesh.vertices.size())];
        const Vector3d& r = mesh.vertices[rng.UniformIndex(mesh.vertices.size())];
        const Vector3d n = (q - p).cross(r - p);
        if (n.norm() < 1e-9) continue;
        plane = Plane::Through(p, n);
      } else if (i % 3 == 1) {  // axis-aligned through a vertex
        Vector3d n = Vector3d::Zero();
        n[rng.UniformIndex(3)] = rng.Uniform() < 0.5 ? -1.0 : 1.0;
        plane = Plane::Through(p, n);
      } else {
        plane = Plane::Through(p, RandomUnit(rng));
      }
      const PlaneSplitResult r = SplitMeshByPlane(mesh, plane);
      if (r.outcome != Outcome::kSplit) continue;
      ++splits;
      const std::string what = name + " plane " + std::to_string(i);
      // Known limitation: a section whose boundary has collinear runs with gaps
      // between them (a plane containing a wall facet's line) can get zero-area
      // cap triangles; the parts stay closed and volume-exact.
      EXPECT_EQ(ClosedManifoldProblem(r.below, /*allow_degenerate=*/true), "") << what;
      EXPECT_EQ(ClosedManifoldProblem(r.above, true), "") << what;
      if (!ClosedManifoldProblem(r.below).empty() || !ClosedManifoldProblem(r.above).empty()) ++with_slivers;
      EXPECT_TRUE(r.caps_complete) << what;
      const double v = Volume(mesh);
      EXPECT_NEAR(Volume(r.below) + Volume(r.above), v, 1e-9 * v) << what;
      EXPECT_GT(Volume(r.below), 0.0) << what;
      EXPECT_GT(Volume(r.above), 0.0) << what;
    }
  }
  EXPECT_GT(splits, 250);
  EXPECT_LE(with_slivers, 2);
}

TEST(PlaneSplitTest, NonUnitNormalIsNormalised) {
  const Mesh cube = MakeCube(1.0);
  const PlaneSplitResult r = SplitMeshByPlane(cube, Plane{Vector3d(0, 0, 4), 1.0});  // z = 0.25
  ASSERT_EQ(r.outcome, Outcome::kSplit);
  EXPECT_NEAR(Volume(r.below), 0.75, 1e-15);
}

TEST(PlaneSplitTest, BadInputThrowsWithMessage) {
  const Mesh cube = MakeCube(1.0);
  const auto message = [&](const Plane& plane, const PlaneSplitOptions& opt = {}) {
    try {
      SplitMeshByPlane(cube, plane, opt);
    } catch (const InvalidArgument& e) {
      return std::string(e.what());
    }
    return std::string("no throw");
  };
  EXPECT_THAT(message(Plane{Vector3d::Zero(), 0.0}), HasSubstr("plane.normal must be non-zero"));
  const double nan = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THAT(message(Plane{Vector3d(nan, 0, 1), 0.0}), HasSubstr("plane.normal"));
  EXPECT_THAT(message(Plane{Vector3d::UnitZ(), std::numeric_limits<double>::infinity()}),
              HasSubstr("plane.offset must be finite"));
  PlaneSplitOptions opt;
  opt.snap_tolerance = -1.0;
  EXPECT_THAT(message(Plane{Vector3d::UnitZ(), 0.0}, opt), HasSubstr("snap_tolerance"));
  Mesh bad = cube;
  bad.vertices[3].x() = nan;
  EXPECT_THROW(
      {
        try {
          SplitMeshByPlane(bad, Plane{Vector3d::UnitZ(), 0.0});
        } catch (const InvalidArgument& e) {
          EXPECT_THAT(e.what(), HasSubstr("vertex 3 is not finite"));
          throw;
        }
      },
      InvalidArgument);
  bad = cube;
  bad.triangles[5][1] = 99;
  EXPECT_THROW(SplitMeshByPlane(bad, Plane{Vector3d::UnitZ(), 0.0}), InvalidArgument);
  EXPECT_THROW(Plane::Through(Vector3d::Zero(), Vector3d::Zero()), InvalidArgument);
}

TEST(PlaneSplitTest, OpenMeshIsCutAndReportsIncompleteCaps) {
  Mesh open = MakeCube(1.0);
  open.triangles.erase(open.triangles.begin() + 4, open.triangles.begin() + 6);  // drop the -y face
  const PlaneSplitResult r = SplitMeshByPlane(open, Plane{Vector3d::UnitZ(), 0.0});
  EXPECT_EQ(r.outcome, Outcome::kSplit);
  EXPECT_FALSE(r.caps_complete);
  EXPECT_GT(r.open_chains, 0);
  EXPECT_EQ(r.section_loops, 0);
  EXPECT_FALSE(r.below.empty());
  EXPECT_FALSE(r.above.empty());
}

// ---- Single-polygon cuts (thesis alg. 14) ---------------------------------

TEST(PlaneSplitTest, OnlyLoopThroughOneTubeOfATorusKeepsItConnected) {
  const Mesh torus = MakeTorus(0.1, 0.03, 32, 16);
  const Plane plane{Vector3d::UnitY(), 0.0};
  PlaneSplitOptions opt;
  opt.only_loop_through = Vector3d(0.1, 0.0, 0.0);
  opt.cut_until_separated = false;
  const PlaneSplitResult r = SplitMeshByPlane(torus, plane, opt);
  EXPECT_EQ(r.outcome, Outcome::kNotSeparated);
  EXPECT_TRUE(r.above.empty());
  EXPECT_EQ(ClosedManifoldProblem(r.below), "");
  EXPECT_NEAR(Volume(r.below), Volume(torus), 1e-12 * Volume(torus));
  ASSERT_EQ(r.loops.size(), 2u);
  int cut = 0;
  for (const auto& loop : r.loops) {
    if (loop.cut) {
      ++cut;
      EXPECT_GT(loop.points[0].x(), 0.0);  // the tube at +x
    }
  }
  EXPECT_EQ(cut, 1);
  EXPECT_NEAR(r.section_area, r.loops[0].area, 1e-15);
  // Cut until separated: the second tube is cut too, as in the full split.
  opt.cut_until_separated = true;
  const PlaneSplitResult s = SplitMeshByPlane(torus, plane, opt);
  ExpectValidSplit(torus, plane, s, "torus both tubes");
  const PlaneSplitResult full = SplitMeshByPlane(torus, plane);
  EXPECT_NEAR(Volume(s.below), Volume(full.below), 1e-15);
}

TEST(PlaneSplitTest, OnlyLoopThroughOneCubeLeavesTheOtherWhole) {
  const Mesh cubes = TwoCubes();
  const Plane plane{Vector3d::UnitZ(), 0.25};
  PlaneSplitOptions opt;
  opt.only_loop_through = Vector3d(3.2, 0.1, 0.25);  // inside the second cube's section
  const PlaneSplitResult r = SplitMeshByPlane(cubes, plane, opt);
  EXPECT_EQ(r.outcome, Outcome::kSplit);
  EXPECT_EQ(ClosedManifoldProblem(r.below), "");
  EXPECT_EQ(ClosedManifoldProblem(r.above), "");
  // Below: the piece under the chosen section; above: the rest, with the first cube whole.
  EXPECT_NEAR(Volume(r.below), 0.75, 1e-14);
  EXPECT_NEAR(Volume(r.above), 1.25, 1e-14);
  for (const auto& p : r.below.vertices) EXPECT_GT(p.x(), 2.0);
  EXPECT_NEAR(r.section_area, 1.0, 1e-14);
  EXPECT_EQ(r.section_loops, 2);
  // A point nearer the first cube's section picks that one.
  opt.only_loop_through = Vector3d(1.0, 0.0, 0.0);
  const PlaneSplitResult q = SplitMeshByPlane(cubes, plane, opt);
  EXPECT_NEAR(Volume(q.below), 0.75, 1e-14);
  for (const auto& p : q.below.vertices) EXPECT_LT(p.x(), 1.0);
}

TEST(PlaneSplitTest, OnlyLoopThroughMugHandleNeedsTheBodyCutToo) {
  const Mesh mug = MakeMug();
  const Plane plane{Vector3d::UnitZ(), 0.05};
  PlaneSplitOptions opt;
  opt.only_loop_through = Vector3d(0.065, 0.0, 0.05);  // the handle lies on +x beyond the wall
  opt.cut_until_separated = false;
  const PlaneSplitResult one = SplitMeshByPlane(mug, plane, opt);
  EXPECT_EQ(one.outcome, Outcome::kNotSeparated);
  EXPECT_EQ(ClosedManifoldProblem(one.below), "");
  opt.cut_until_separated = true;
  const PlaneSplitResult both = SplitMeshByPlane(mug, plane, opt);
  ExpectValidSplit(mug, plane, both, "mug handle then body");
  const PlaneSplitResult full = SplitMeshByPlane(mug, plane);
  EXPECT_NEAR(Volume(both.below), Volume(full.below), 1e-15);
}

}  // namespace
}  // namespace imap::geometry
