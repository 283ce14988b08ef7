#include "core/geometry/raycast.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <set>
#include <thread>
#include <utility>

#include "core/common/check.h"
#include "core/common/rng.h"

namespace imap::geometry {
namespace {

using Eigen::Vector3d;
using ::testing::HasSubstr;
using ::testing::ThrowsMessage;

// ---------------------------------------------------------------------------
// Fixtures built here (independent of shapes.cpp), each checked for closedness
// and outward orientation before use.

/// Cube [0,1]^3; vertex index x + 2y + 4z. Faces 0,1: z=0; 2,3: z=1; 4,5: x=0;
/// 6,7: x=1; 8,9: y=0; 10,11: y=1. The z faces are split along x = y.
Mesh MakeUnitCube() {
  Mesh m;
  for (int i = 0; i < 8; ++i) m.vertices.emplace_back(i & 1, (i >> 1) & 1, (i >> 2) & 1);
  m.triangles = {{0, 2, 3}, {0, 3, 1}, {4, 5, 7}, {4, 7, 6}, {0, 4, 6}, {0, 6, 2},
                 {1, 3, 7}, {1, 7, 5}, {0, 1, 5}, {0, 5, 4}, {2, 6, 7}, {2, 7, 3}};
  return m;
}

void AddQuad(Mesh& m, int a, int b, int c, int d) {
  m.triangles.emplace_back(a, b, c);
  m.triangles.emplace_back(a, c, d);
}

/// Square ring (genus 1): outer square [-2,2]^2, hole [-1,1]^2, z in [-0.5, 0.5].
/// Volume 12. A ray along +X at y=0.3, z=0.1 crosses x = -2, -1, 1, 2.
Mesh MakeSquareRing() {
  Mesh m;
  const double outer[4][2] = {{-2, -2}, {2, -2}, {2, 2}, {-2, 2}};
  for (const double z : {-0.5, 0.5}) {
    for (const auto& c : outer) m.vertices.emplace_back(c[0], c[1], z);
  }
  for (const double z : {-0.5, 0.5}) {
    for (const auto& c : outer) m.vertices.emplace_back(0.5 * c[0], 0.5 * c[1], z);
  }
  const auto ob = [](int k) { return k % 4; };
  const auto ot = [](int k) { return 4 + k % 4; };
  const auto ib = [](int k) { return 8 + k % 4; };
  const auto it = [](int k) { return 12 + k % 4; };
  for (int k = 0; k < 4; ++k) {
    AddQuad(m, ob(k), ob(k + 1), ot(k + 1), ot(k));  // outer wall
    AddQuad(m, ib(k + 1), ib(k), it(k), it(k + 1));  // inner wall, facing the hole
    AddQuad(m, ot(k), ot(k + 1), it(k + 1), it(k));  // top
    AddQuad(m, ob(k), ib(k), ib(k + 1), ob(k + 1));  // bottom
  }
  return m;
}

/// Icosphere of radius r centred at c: 20 * 4^s triangles.
Mesh MakeTestIcosphere(double r, int subdivisions, const Vector3d& c) {
  const double t = (1.0 + std::sqrt(5.0)) / 2.0;
  Mesh m;
  m.vertices = {{-1, t, 0}, {1, t, 0}, {-1, -t, 0}, {1, -t, 0}, {0, -1, t}, {0, 1, t},
                {0, -1, -t}, {0, 1, -t}, {t, 0, -1}, {t, 0, 1}, {-t, 0, -1}, {-t, 0, 1}};
  m.triangles = {{0, 11, 5}, {0, 5, 1},  {0, 1, 7},   {0, 7, 10}, {0, 10, 11},
                 {1, 5, 9},  {5, 11, 4}, {11, 10, 2}, {10, 7, 6}, {7, 1, 8},
                 {3, 9, 4},  {3, 4, 2},  {3, 2, 6},   {3, 6, 8},  {3, 8, 9},
                 {4, 9, 5},  {2, 4, 11}, {6, 2, 10},  {8, 6, 7},  {9, 8, 1}};
  for (Vector3d& v : m.vertices) v.normalize();
  for (int s = 0; s < subdivisions; ++s) {
    std::map<std::pair<int, int>, int> midpoint;
    const auto mid = [&](int a, int b) {
      const auto key = std::minmax(a, b);
      const auto found = midpoint.find(key);
      if (found != midpoint.end()) return found->second;
      m.vertices.push_back((m.vertices[a] + m.vertices[b]).normalized());
      const int index = m.num_vertices() - 1;
      midpoint.emplace(key, index);
      return index;
    };
    std::vector<Mesh::Triangle> next;
    for (const Mesh::Triangle& tri : m.triangles) {
      const int ab = mid(tri[0], tri[1]), bc = mid(tri[1], tri[2]), ca = mid(tri[2], tri[0]);
      next.emplace_back(tri[0], ab, ca);
      next.emplace_back(tri[1], bc, ab);
      next.emplace_back(tri[2], ca, bc);
      next.emplace_back(ab, bc, ca);
    }
    m.triangles = std::move(next);
  }
  for (Vector3d& v : m.vertices) v = c + r * v;
  return m;
}

double SignedVolume(const Mesh& m) {
  double v = 0.0;
  for (int f = 0; f < m.num_triangles(); ++f) {
    v += m.corner(f, 0).dot(m.corner(f, 1).cross(m.corner(f, 2))) / 6.0;
  }
  return v;
}

/// Closed and consistently oriented: every directed edge once, with its reverse.
bool IsClosedOriented(const Mesh& m) {
  std::set<std::pair<int, int>> edges;
  for (const Mesh::Triangle& t : m.triangles) {
    for (int k = 0; k < 3; ++k) {
      if (!edges.emplace(t[k], t[(k + 1) % 3]).second) return false;
    }
  }
  for (const auto& [a, b] : edges) {
    if (!edges.count({b, a})) return false;
  }
  return true;
}

// ---------------------------------------------------------------------------
// Brute-force references, written differently from the library (plane
// intersection + edge functions; projection + segment distances).

struct BruteHit {
  double t = std::numeric_limits<double>::infinity();
  int face = -1;
  double margin = 0.0;  ///< smallest barycentric coordinate (negative: outside)
};

/// A sphere around each face (centroid, farthest corner), so that the brute
/// force can skip faces soundly and stay affordable under sanitizers.
struct FaceSpheres {
  std::vector<Vector3d> center;
  std::vector<double> radius;
  explicit FaceSpheres(const Mesh& m) {
    for (int f = 0; f < m.num_triangles(); ++f) {
      center.push_back(m.FaceCentroid(f));
      double r = 0.0;
      for (int k = 0; k < 3; ++k) r = std::max(r, (m.corner(f, k) - center.back()).norm());
      radius.push_back(r * (1.0 + 1e-9) + 1e-12);
    }
  }
};

/// Ray (unit d) against one triangle: t along the ray and the smallest
/// barycentric coordinate, or false when parallel / behind.
bool BruteRayTriangle(const Mesh& m, int f, const Vector3d& o, const Vector3d& d, double& t,
                      double& margin) {
  const Vector3d& a = m.corner(f, 0);
  const Vector3d& b = m.corner(f, 1);
  const Vector3d& c = m.corner(f, 2);
  const Vector3d n = (b - a).cross(c - a);
  const double denom = n.dot(d);
  if (std::abs(denom) < 1e-14 * n.norm()) return false;
  t = n.dot(a - o) / denom;
  if (t < 0.0) return false;
  const Vector3d p = o + t * d;
  const double n2 = n.squaredNorm();
  const double wa = (c - b).cross(p - b).dot(n) / n2;
  const double wb = (a - c).cross(p - c).dot(n) / n2;
  const double wc = (b - a).cross(p - a).dot(n) / n2;
  margin = std::min({wa, wb, wc});
  return true;
}

/// Nearest hit whose barycentric margin is >= +tol ("clear") and >= -tol
/// ("loose"), in one pass over all faces.
std::pair<BruteHit, BruteHit> BruteFirstHits(const Mesh& m, const FaceSpheres& spheres,
                                             const Vector3d& o, const Vector3d& d, double tol) {
  BruteHit clear, loose;
  for (int f = 0; f < m.num_triangles(); ++f) {
    if ((spheres.center[f] - o).cross(d).norm() > spheres.radius[f]) continue;  // line misses
    double t, margin;
    if (!BruteRayTriangle(m, f, o, d, t, margin)) continue;
    if (margin >= tol && t < clear.t) clear = {t, f, margin};
    if (margin >= -tol && t < loose.t) loose = {t, f, margin};
  }
  return {clear, loose};
}

Vector3d ClosestOnSegment(const Vector3d& p, const Vector3d& a, const Vector3d& b) {
  const Vector3d ab = b - a;
  const double s = std::clamp((p - a).dot(ab) / ab.squaredNorm(), 0.0, 1.0);
  return a + s * ab;
}

/// Closest point on the mesh by brute force: projection when it falls inside,
/// else the best of the three edges.
std::pair<double, Vector3d> BruteClosest(const Mesh& m, const FaceSpheres& spheres,
                                         const Vector3d& p) {
  double best = std::numeric_limits<double>::infinity();
  Vector3d best_point = Vector3d::Zero();
  for (int f = 0; f < m.num_triangles(); ++f) {
    if ((spheres.center[f] - p).norm() - spheres.radius[f] > best) continue;  // cannot be closer
    const Vector3d& a = m.corner(f, 0);
    const Vector3d& b = m.corner(f, 1);
    const Vector3d& c = m.corner(f, 2);
    const Vector3d n = (b - a).cross(c - a).normalized();
    const Vector3d q = p - n.dot(p - a) * n;
    Vector3d candidate;
    if ((b - a).cross(q - a).dot(n) >= 0 && (c - b).cross(q - b).dot(n) >= 0 &&
        (a - c).cross(q - c).dot(n) >= 0) {
      candidate = q;
    } else {
      candidate = ClosestOnSegment(p, a, b);
      for (const Vector3d& e : {ClosestOnSegment(p, b, c), ClosestOnSegment(p, c, a)}) {
        if ((e - p).squaredNorm() < (candidate - p).squaredNorm()) candidate = e;
      }
    }
    const double dist = (candidate - p).norm();
    if (dist < best) {
      best = dist;
      best_point = candidate;
    }
  }
  return {best, best_point};
}

Vector3d RandomInBox(Rng& rng, const Aabb& box) {
  return {rng.Uniform(box.min.x(), box.max.x()), rng.Uniform(box.min.y(), box.max.y()),
          rng.Uniform(box.min.z(), box.max.z())};
}

Vector3d RandomUnit(Rng& rng) {
  Vector3d v(rng.Normal(), rng.Normal(), rng.Normal());
  return v.normalized();
}

/// Distance of `point` from the plane of face f [m].
double PlaneResidual(const Mesh& m, int f, const Vector3d& point) {
  return std::abs(m.FaceNormal(f).dot(point - m.corner(f, 0)));
}

// ---------------------------------------------------------------------------

TEST(RayCastFixtureTest, FixturesAreClosedAndOutward) {
  EXPECT_TRUE(IsClosedOriented(MakeUnitCube()));
  EXPECT_NEAR(SignedVolume(MakeUnitCube()), 1.0, 1e-15);
  EXPECT_TRUE(IsClosedOriented(MakeSquareRing()));
  EXPECT_NEAR(SignedVolume(MakeSquareRing()), 12.0, 1e-13);
  const Mesh sphere = MakeTestIcosphere(1.0, 3, Vector3d::Zero());
  EXPECT_EQ(sphere.num_triangles(), 1280);
  EXPECT_TRUE(IsClosedOriented(sphere));
  EXPECT_GT(SignedVolume(sphere), 4.0);  // 4/3 pi = 4.19
}

TEST(RayCasterTest, HitsCubeBottomFromBelowWithKnownPointFaceAndNormal) {
  const RayCaster caster(MakeUnitCube());
  // Non-unit direction: the distance is along the unit direction.
  const auto hit = caster.CastRay({0.3, 0.4, -1.0}, {0.0, 0.0, 5.0});
  ASSERT_TRUE(hit.has_value());
  EXPECT_TRUE(hit->point.isApprox(Vector3d(0.3, 0.4, 0.0), 1e-15));
  EXPECT_EQ(hit->face, 0);  // (0,0)-(0,1)-(1,1): the y > x half of the bottom
  EXPECT_TRUE(hit->normal.isApprox(Vector3d(0, 0, -1), 1e-15));
  EXPECT_NEAR(hit->distance, 1.0, 1e-15);
  EXPECT_TRUE(hit->front_facing);

  const auto side = caster.CastRay({3.0, 0.25, 0.6}, {-1.0, 0.0, 0.0});
  ASSERT_TRUE(side.has_value());
  EXPECT_TRUE(side->point.isApprox(Vector3d(1.0, 0.25, 0.6), 1e-15));
  EXPECT_TRUE(side->face == 6 || side->face == 7);
  // Face 7 is (1,0,0)-(1,1,1)-(1,0,1): z > y there.
  EXPECT_EQ(side->face, 7);
  EXPECT_TRUE(side->normal.isApprox(Vector3d(1, 0, 0), 1e-15));
  EXPECT_NEAR(side->distance, 2.0, 1e-15);
}

TEST(RayCasterTest, ObliqueHitIsExact) {
  const RayCaster caster(MakeUnitCube());
  const Vector3d o(-1.0, 0.2, 0.3);
  const Vector3d d = Vector3d(1.0, 0.1, 0.2);  // reaches x = 0 at (0, 0.3, 0.5)
  const auto hit = caster.CastRay(o, d);
  ASSERT_TRUE(hit.has_value());
  EXPECT_TRUE(hit->point.isApprox(Vector3d(0.0, 0.3, 0.5), 1e-15));
  EXPECT_NEAR(hit->distance, d.norm(), 1e-15);
  EXPECT_TRUE(hit->normal.isApprox(Vector3d(-1, 0, 0), 1e-15));
}

TEST(RayCasterTest, RayStartingInsideHitsInnerSide) {
  const RayCaster caster(MakeUnitCube());
  const auto hit = caster.CastRay({0.5, 0.5, 0.5}, {1.0, 0.0, 0.0});
  ASSERT_TRUE(hit.has_value());
  EXPECT_TRUE(hit->point.isApprox(Vector3d(1.0, 0.5, 0.5), 1e-15));
  EXPECT_NEAR(hit->distance, 0.5, 1e-15);
  EXPECT_FALSE(hit->front_facing);
  EXPECT_TRUE(hit->normal.isApprox(Vector3d(1, 0, 0), 1e-15));
}

TEST(RayCasterTest, MissesReturnNullopt) {
  const RayCaster caster(MakeUnitCube());
  EXPECT_FALSE(caster.CastRay({2, 2, 2}, {1, 0, 0}).has_value());
  EXPECT_FALSE(caster.CastRay({0.5, 0.5, -1}, {0, 0, -1}).has_value());  // pointing away
  EXPECT_FALSE(caster.CastRay({1.5, 0.5, -1}, {0, 0, 1}).has_value());   // passes beside
}

TEST(RayCasterTest, TMinAndTMaxCutOffHits) {
  const RayCaster caster(MakeUnitCube());
  const Vector3d o(0.3, 0.4, -1.0), d(0, 0, 1);
  EXPECT_FALSE(caster.CastRay(o, d, 0.0, 0.99).has_value());
  const auto near = caster.CastRay(o, d, 0.0, 1.01);
  ASSERT_TRUE(near.has_value());
  EXPECT_NEAR(near->distance, 1.0, 1e-15);
  // Starting past the bottom, the next hit is the top from inside.
  const auto far = caster.CastRay(o, d, 1.5);
  ASSERT_TRUE(far.has_value());
  EXPECT_NEAR(far->distance, 2.0, 1e-15);
  EXPECT_TRUE(far->face == 2 || far->face == 3);
  EXPECT_FALSE(far->front_facing);
  EXPECT_FALSE(caster.CastRay(o, d, 2.5).has_value());
}

TEST(RayCasterTest, OccludedRespectsTMax) {
  const RayCaster caster(MakeUnitCube());
  EXPECT_FALSE(caster.Occluded({0.3, 0.4, -1.0}, {0, 0, 1}, 0.5));
  EXPECT_TRUE(caster.Occluded({0.3, 0.4, -1.0}, {0, 0, 1}, 1.5));
  EXPECT_TRUE(caster.Occluded({0.3, 0.4, -1.0}, {0, 0, 2}));
  EXPECT_FALSE(caster.Occluded({0.3, 0.4, -1.0}, {0, 0, -1}));
}

TEST(RayCasterTest, CastRayAllThroughCubeGivesEntryAndExit) {
  const RayCaster caster(MakeUnitCube());
  std::vector<RayHit> hits;
  ASSERT_EQ(caster.CastRayAll({0.3, 0.4, -1.0}, {0, 0, 1}, hits), 2);
  ASSERT_EQ(hits.size(), 2u);
  EXPECT_EQ(hits[0].face, 0);
  EXPECT_NEAR(hits[0].distance, 1.0, 1e-15);
  EXPECT_TRUE(hits[0].front_facing);
  EXPECT_EQ(hits[1].face, 3);  // (0,0,1)-(1,1,1)-(0,1,1): y > x half of the top
  EXPECT_NEAR(hits[1].distance, 2.0, 1e-15);
  EXPECT_FALSE(hits[1].front_facing);
  EXPECT_TRUE(hits[1].point.isApprox(Vector3d(0.3, 0.4, 1.0), 1e-15));
}

TEST(RayCasterTest, CastRayAllThroughRingGivesFourAnalyticHits) {
  const RayCaster caster(MakeSquareRing());
  std::vector<RayHit> hits;
  ASSERT_EQ(caster.CastRayAll({-5.0, 0.3, 0.1}, {1, 0, 0}, hits), 4);
  const double expected[4] = {3.0, 4.0, 6.0, 7.0};
  for (int i = 0; i < 4; ++i) {
    EXPECT_NEAR(hits[i].distance, expected[i], 1e-14) << i;
    EXPECT_TRUE(hits[i].point.isApprox(Vector3d(-5.0 + expected[i], 0.3, 0.1), 1e-15)) << i;
    EXPECT_EQ(hits[i].front_facing, i % 2 == 0) << i;
    EXPECT_NEAR(std::abs(hits[i].normal.x()), 1.0, 1e-15) << i;
  }
  // A window of the ray keeps only the hits inside it.
  ASSERT_EQ(caster.CastRayAll({-5.0, 0.3, 0.1}, {1, 0, 0}, hits, 3.5, 6.5), 2);
  EXPECT_NEAR(hits[0].distance, 4.0, 1e-14);
  EXPECT_NEAR(hits[1].distance, 6.0, 1e-14);
  // Through the hole along Z: nothing.
  EXPECT_EQ(caster.CastRayAll({0.1, 0.2, -3.0}, {0, 0, 1}, hits), 0);
}

TEST(RayCasterTest, CastRayAllReusesCallerStorage) {
  const RayCaster caster(MakeSquareRing());
  std::vector<RayHit> hits;
  hits.reserve(64);
  const RayHit* data = hits.data();
  for (int i = 0; i < 10; ++i) {
    EXPECT_EQ(caster.CastRayAll({-5.0, 0.3 + 0.01 * i, 0.1}, {1, 0, 0}, hits), 4);
  }
  EXPECT_EQ(hits.data(), data);
  EXPECT_EQ(hits.capacity(), 64u);
}

/// Checks a CastRayAll answer for a ray whose crossings are at `expected`
/// distances, each possibly through an edge or vertex: no face twice, every hit
/// at one of the expected distances on its face, every crossing reported.
void ExpectCrossings(const Mesh& mesh, const std::vector<RayHit>& hits,
                     const std::vector<double>& expected) {
  std::set<int> faces;
  std::vector<int> per_crossing(expected.size(), 0);
  for (const RayHit& h : hits) {
    EXPECT_TRUE(faces.insert(h.face).second) << "face " << h.face << " reported twice";
    const auto it = std::find_if(expected.begin(), expected.end(),
                                 [&](double t) { return std::abs(t - h.distance) < 1e-12; });
    ASSERT_NE(it, expected.end()) << "unexpected hit at " << h.distance;
    ++per_crossing[it - expected.begin()];
    EXPECT_LT(PlaneResidual(mesh, h.face, h.point), 1e-15);
    EXPECT_LT((ClosestPointOnTriangle(h.point, mesh.corner(h.face, 0), mesh.corner(h.face, 1),
                                      mesh.corner(h.face, 2)) -
               h.point)
                  .norm(),
              1e-15);
  }
  for (std::size_t i = 0; i < expected.size(); ++i) {
    EXPECT_GE(per_crossing[i], 1) << "crossing at " << expected[i] << " missed";
  }
}

TEST(RayCasterTest, RaysThroughEdgesAndVerticesReportEachFaceOnce) {
  const Mesh cube = MakeUnitCube();
  const RayCaster caster(cube);
  std::vector<RayHit> hits;
  // Through the x = y diagonal edges of the bottom and top faces.
  caster.CastRayAll({0.3, 0.3, -1.0}, {0, 0, 1}, hits);
  ExpectCrossings(cube, hits, {1.0, 2.0});
  const auto first = caster.CastRay({0.3, 0.3, -1.0}, {0, 0, 1});
  ASSERT_TRUE(first.has_value());
  EXPECT_NEAR(first->distance, 1.0, 1e-15);
  EXPECT_TRUE(first->face == 0 || first->face == 1);

  // Through the cube edges y-axis-parallel at (0, *, 0) and (1, *, 1).
  caster.CastRayAll({-1.0, 0.5, -1.0}, {1, 0, 1}, hits);
  ExpectCrossings(cube, hits, {std::sqrt(2.0), 2.0 * std::sqrt(2.0)});

  // Through the vertices (0,0,0) and (1,1,1).
  caster.CastRayAll({-1.0, -1.0, -1.0}, {1, 1, 1}, hits);
  ExpectCrossings(cube, hits, {std::sqrt(3.0), 2.0 * std::sqrt(3.0)});
  const auto corner = caster.CastRay({-1.0, -1.0, -1.0}, {1, 1, 1});
  ASSERT_TRUE(corner.has_value());
  EXPECT_LT(corner->point.norm(), 1e-15);
}

TEST(RayCasterTest, DegenerateFacesIgnoredByRaysCountedByClosestPoint) {
  Mesh cube = MakeUnitCube();
  cube.vertices.emplace_back(0.5, 0.5, 0.5);
  cube.vertices.emplace_back(0.5, 0.5, 0.5);
  cube.triangles.emplace_back(0, 8, 9);  // the segment (0,0,0)-(0.5,0.5,0.5)
  cube.triangles.emplace_back(8, 8, 9);  // a point
  const RayCaster caster(cube);
  EXPECT_EQ(caster.face_normals()[12], Vector3d::Zero());
  std::vector<RayHit> hits;
  // Crosses the segment at (0.25, 0.25, 0.25).
  ASSERT_EQ(caster.CastRayAll({0.25, 0.25, -1.0}, {0, 0, 1}, hits), 4);
  for (const RayHit& h : hits) EXPECT_LT(h.face, 12);
  const ClosestPointResult cp = caster.ClosestPoint({0.5, 0.5, 0.55});
  EXPECT_EQ(cp.face, 12);
  EXPECT_NEAR(cp.distance, 0.05, 1e-15);
}

TEST(RayCasterTest, RandomRaysMatchBruteForceInDouble) {
  // Far from the origin, so that float coordinates would be visibly inexact.
  const Mesh sphere = MakeTestIcosphere(0.1, 3, Vector3d(10.0, -5.0, 3.0));
  const RayCaster caster(sphere);
  const FaceSpheres spheres(sphere);
  const Aabb box = sphere.CalcBoundingBox();
  const double scale = box.diagonal();
  Rng rng(20240611);
  int hits = 0, ambiguous = 0;
  double worst_residual = 0.0;
  for (int i = 0; i < 10000; ++i) {
    const Vector3d o = box.center() + 1.5 * scale * RandomUnit(rng);
    const Vector3d d = (RandomInBox(rng, box) - o).normalized();
    const auto got = caster.CastRay(o, d);
    const auto [clear, loose] = BruteFirstHits(sphere, spheres, o, d, 1e-5);
    if (loose.face < 0) {
      EXPECT_FALSE(got.has_value()) << "ray " << i;
      continue;
    }
    if (clear.face < 0 || clear.t != loose.t) {
      ++ambiguous;  // within float tolerance of an edge or the silhouette
      continue;
    }
    ASSERT_TRUE(got.has_value()) << "ray " << i;
    ++hits;
    EXPECT_TRUE(got->face == clear.face || std::abs(got->distance - clear.t) < 1e-9) << i;
    EXPECT_NEAR(got->distance, clear.t, 1e-9) << i;
    EXPECT_TRUE(got->point.isApprox(o + got->distance * d, 1e-12)) << i;
    EXPECT_TRUE(got->normal.isApprox(sphere.FaceNormal(got->face), 1e-15));
    EXPECT_TRUE(got->front_facing);
    worst_residual = std::max(worst_residual, PlaneResidual(sphere, got->face, got->point));
  }
  EXPECT_LT(worst_residual, 1e-12 * scale);
  EXPECT_GT(hits, 5000);
  EXPECT_LT(ambiguous, 20);
}

TEST(RayCasterTest, RandomCastRayAllMatchesBruteForceHitSets) {
  const Mesh sphere = MakeTestIcosphere(1.0, 3, Vector3d(0.2, 0.1, -0.3));
  const RayCaster caster(sphere);
  const Aabb box = sphere.CalcBoundingBox();
  Rng rng(7);
  std::vector<RayHit> hits;
  int checked = 0;
  for (int i = 0; i < 2000; ++i) {
    const Vector3d o = RandomInBox(rng, box);  // inside or outside
    const Vector3d d = RandomUnit(rng);
    std::vector<std::pair<double, int>> expected;
    bool ambiguous = false;
    for (int f = 0; f < sphere.num_triangles(); ++f) {
      double t, margin;
      if (!BruteRayTriangle(sphere, f, o, d, t, margin)) continue;
      if (std::abs(margin) < 1e-5) ambiguous = true;
      if (margin >= 0.0) expected.emplace_back(t, f);
    }
    if (ambiguous) continue;
    ++checked;
    std::sort(expected.begin(), expected.end());
    ASSERT_EQ(caster.CastRayAll(o, d, hits), static_cast<int>(expected.size())) << i;
    for (std::size_t k = 0; k < expected.size(); ++k) {
      EXPECT_EQ(hits[k].face, expected[k].second) << i;
      EXPECT_NEAR(hits[k].distance, expected[k].first, 1e-9) << i;
    }
  }
  EXPECT_GT(checked, 1900);
}

TEST(RayCasterTest, ClosestPointMatchesBruteForce) {
  const Mesh sphere = MakeTestIcosphere(0.5, 3, Vector3d(3.0, 1.0, -2.0));
  const RayCaster caster(sphere);
  const FaceSpheres spheres(sphere);
  Aabb box = sphere.CalcBoundingBox();
  box.min -= 0.5 * box.size();
  box.max += 0.5 * box.size();
  Rng rng(99);
  for (int i = 0; i < 10000; ++i) {
    const Vector3d p = RandomInBox(rng, box);
    const ClosestPointResult got = caster.ClosestPoint(p);
    const auto [distance, point] = BruteClosest(sphere, spheres, p);
    ASSERT_NEAR(got.distance, distance, 1e-12) << i;
    EXPECT_LT((got.point - point).norm(), 1e-9) << i;
    EXPECT_NEAR((got.point - p).norm(), got.distance, 1e-15) << i;
    // The reported face really carries the point.
    EXPECT_LT((ClosestPointOnTriangle(got.point, sphere.corner(got.face, 0),
                                      sphere.corner(got.face, 1), sphere.corner(got.face, 2)) -
               got.point)
                  .norm(),
              1e-12)
        << i;
  }
  // Far away (float pruning margins scale with the distance).
  for (int i = 0; i < 200; ++i) {
    const Vector3d p = box.center() + rng.Uniform(10.0, 1000.0) * RandomUnit(rng);
    const ClosestPointResult got = caster.ClosestPoint(p);
    const auto [distance, point] = BruteClosest(sphere, spheres, p);
    ASSERT_NEAR(got.distance, distance, 1e-12 * distance) << i;
    EXPECT_LT((got.point - point).norm(), 1e-9) << i;
  }
}

// The sphere-overlap queries decide exactly as the closest-point distance does,
// including at radii equal to that distance, and the face lists are exactly the
// faces within the radius.
TEST(RayCasterTest, OverlapQueriesAgreeWithClosestPoint) {
  const Mesh sphere = MakeTestIcosphere(0.5, 3, Vector3d(3.0, 1.0, -2.0));
  const RayCaster caster(sphere);
  Aabb box = sphere.CalcBoundingBox();
  EXPECT_EQ(caster.bounding_box().min, box.min);
  EXPECT_EQ(caster.bounding_box().max, box.max);
  box.min -= 0.5 * box.size();
  box.max += 0.5 * box.size();
  Rng rng(7);
  std::vector<int> faces;
  int touching = 0;
  for (int i = 0; i < 5000; ++i) {
    const Vector3d p = RandomInBox(rng, box);
    const double d = caster.ClosestPoint(p).distance;
    for (const double r : {rng.Uniform(0.0, 0.3), d, std::nextafter(d, 0.0), std::nextafter(d, 1.0)}) {
      const bool expected = d <= r;
      ASSERT_EQ(caster.IsWithinDistance(p, r), expected) << i << " r " << r;
      touching += expected;
    }
    const double r = rng.Uniform(0.0, 0.3);
    caster.CollectFacesNear(p, r, faces);
    std::set<int> got(faces.begin(), faces.end());
    ASSERT_EQ(got.size(), faces.size()) << i;  // each face once
    std::set<int> want;
    for (int f = 0; f < sphere.num_triangles(); ++f) {
      const Vector3d q = ClosestPointOnTriangle(p, sphere.corner(f, 0), sphere.corner(f, 1), sphere.corner(f, 2));
      if ((q - p).norm() <= r) want.insert(f);
    }
    ASSERT_EQ(got, want) << i;
    // Queries of nearby points over the list answer as the whole-mesh query,
    // also while the list is being pruned.
    for (int j = 0; j < 8; ++j) {
      const double s = rng.Uniform(0.0, 0.9 * r);
      const Vector3d q = p + s * RandomUnit(rng);
      const double rq = r - s;
      const bool whole = caster.IsWithinDistance(q, rq);
      ASSERT_EQ(caster.IsWithinDistance(q, rq, faces), whole) << i << " " << j;
      std::vector<int> pruned = faces;
      ASSERT_EQ(caster.IsWithinDistancePruning(q, rq, r, pruned), whole) << i << " " << j;
      if (whole) {
        const int first = pruned.front();
        const Vector3d c = ClosestPointOnTriangle(q, sphere.corner(first, 0), sphere.corner(first, 1),
                                                  sphere.corner(first, 2));
        EXPECT_LE((c - q).norm(), rq) << i;
      }
      for (const int f : pruned) EXPECT_TRUE(want.count(f)) << i;
    }
  }
  EXPECT_GT(touching, 5000);
  EXPECT_THAT([&] { caster.IsWithinDistance(Vector3d(0, 0, std::nan("")), 0.1); },
              ThrowsMessage<InvalidArgument>(HasSubstr("IsWithinDistance: p must be finite")));
  EXPECT_THAT([&] { caster.IsWithinDistance(Vector3d::Zero(), -0.1); },
              ThrowsMessage<InvalidArgument>(HasSubstr("radius must be finite and >= 0, got -0.1")));
  EXPECT_THAT([&] { caster.CollectFacesNear(Vector3d::Zero(), -1.0, faces); },
              ThrowsMessage<InvalidArgument>(HasSubstr("CollectFacesNear: radius must be finite")));
  const std::vector<int> bad = {sphere.num_triangles()};
  EXPECT_THAT([&] { caster.IsWithinDistance(Vector3d::Zero(), 0.1, bad); },
              ThrowsMessage<InvalidArgument>(HasSubstr("out of range")));
}

/// The exact closest-point answer by definition: the (squared distance, face
/// index) minimum over every face, with ClosestPointOnTriangle's own rounding.
ClosestPointResult LexicographicClosest(const Mesh& m, const Vector3d& p) {
  ClosestPointResult best{Vector3d::Zero(), -1, 0.0};
  double best_d2 = std::numeric_limits<double>::infinity();
  for (int f = 0; f < m.num_triangles(); ++f) {
    const Vector3d q = ClosestPointOnTriangle(p, m.corner(f, 0), m.corner(f, 1), m.corner(f, 2));
    const double d2 = (q - p).squaredNorm();
    if (d2 < best_d2) {
      best_d2 = d2;
      best = {q, f, 0.0};
    }
  }
  best.distance = std::sqrt(best_d2);
  return best;
}

/// A fan of slivers (base 1e-9, length 1) and thin wedges about `offset`: the
/// slivers' unit normals are rounded to ~1e-7, so their corners lie off their
/// stored planes by ~1e-7, which the plane-bound pruning must allow for.
Mesh MakeSliverFan(const Vector3d& offset) {
  Mesh m;
  m.vertices.push_back(offset);
  for (int k = 0; k < 16; ++k) {
    const double a = 0.37 * k;
    m.vertices.push_back(offset + Vector3d(std::cos(a), std::sin(a), 0.05 * k));
    m.vertices.push_back(offset + Vector3d(std::cos(a), std::sin(a), 0.05 * k + 1e-9));
    m.triangles.emplace_back(0, 2 * k + 1, 2 * k + 2);
  }
  for (int k = 0; k + 1 < 16; ++k) m.triangles.emplace_back(0, 2 * k + 2, 2 * k + 3);  // thin wedges
  return m;
}

// ClosestPoint (with or without a hint face) returns exactly the lexicographic
// minimum, bit for bit, on a BVH-searched mesh (icosphere), on meshes small
// enough to be scanned (cube, 12 faces; sliver fans, 31), near their faces,
// where the per-face plane bounds are tight, and far away; and every hint gives
// the same answer.
TEST(RayCasterTest, SeededClosestPointIsExactlyTheLexicographicMinimum) {
  const std::vector<Mesh> meshes = {MakeTestIcosphere(0.5, 3, Vector3d(3.0, 1.0, -2.0)), MakeUnitCube(),
                                    MakeSliverFan(Vector3d::Zero()), MakeSliverFan(Vector3d(100.0, -50.0, 20.0)),
                                    MakeTestIcosphere(0.05, 2, Vector3d(-40.0, 7.0, 0.0))};
  Rng rng(2024);
  for (std::size_t k = 0; k < meshes.size(); ++k) {
    const Mesh& mesh = meshes[k];
    const RayCaster caster(mesh);
    Aabb box = mesh.CalcBoundingBox();
    const double scale = box.diagonal();
    for (int i = 0; i < 3000; ++i) {
      Vector3d p;
      if (i % 4 == 3) {  // just off a corner: where a sliver's plane is off by most
        const int f = static_cast<int>(rng.Uniform() * mesh.num_triangles());
        p = mesh.corner(f, i % 3) + std::pow(10.0, rng.Uniform(-12.0, -8.0)) * scale * RandomUnit(rng);
      } else if (i % 3 == 0) {  // just off a face, or off one of its edges
        const int f = static_cast<int>(rng.Uniform() * mesh.num_triangles());
        const double u = rng.Uniform(), v = rng.Uniform() * (1.0 - u);
        const Vector3d on = mesh.corner(f, 0) + u * (mesh.corner(f, 1) - mesh.corner(f, 0)) +
                            v * (mesh.corner(f, 2) - mesh.corner(f, 0));
        p = on + std::pow(10.0, rng.Uniform(-9.0, -1.0)) * scale * RandomUnit(rng);
      } else if (i % 3 == 1) {
        p = box.center() + scale * rng.Uniform(0.0, 2.0) * RandomUnit(rng);
      } else {
        p = box.center() + scale * rng.Uniform(10.0, 1000.0) * RandomUnit(rng);
      }
      const ClosestPointResult want = LexicographicClosest(mesh, p);
      const ClosestPointResult got = caster.ClosestPoint(p);
      ASSERT_EQ(got.face, want.face) << k << " " << i;
      ASSERT_EQ(got.point, want.point) << k << " " << i;
      ASSERT_EQ(got.distance, want.distance) << k << " " << i;
      for (const int hint : {want.face, static_cast<int>(rng.Uniform() * mesh.num_triangles())}) {
        const ClosestPointResult seeded = caster.ClosestPoint(p, hint);
        ASSERT_EQ(seeded.face, want.face) << k << " " << i << " hint " << hint;
        ASSERT_EQ(seeded.point, want.point) << k << " " << i << " hint " << hint;
        ASSERT_EQ(seeded.distance, want.distance) << k << " " << i << " hint " << hint;
      }
    }
  }
  const RayCaster cube(MakeUnitCube());
  EXPECT_THAT([&] { cube.ClosestPoint(Vector3d::Zero(), 12); },
              ThrowsMessage<InvalidArgument>(HasSubstr("ClosestPoint: hint face 12 out of range [0, 12)")));
  EXPECT_THAT([&] { cube.ClosestPoint(Vector3d(std::nan(""), 0, 0), 0); },
              ThrowsMessage<InvalidArgument>(HasSubstr("ClosestPoint: p must be finite")));
}

// ClosestPointIfClear answers nullopt exactly when the closest distance minus the
// radius is below -tol (as computed), and otherwise the closest point itself;
// also at radii where that difference is exactly -tol.
TEST(RayCasterTest, ClosestPointIfClearDecidesAsTheClosestDistance) {
  const std::vector<Mesh> meshes = {MakeTestIcosphere(0.5, 3, Vector3d(3.0, 1.0, -2.0)), MakeUnitCube()};
  Rng rng(77);
  for (std::size_t k = 0; k < meshes.size(); ++k) {
    const RayCaster caster(meshes[k]);
    Aabb box = meshes[k].CalcBoundingBox();
    box.min -= 0.5 * box.size();
    box.max += 0.5 * box.size();
    int clear = 0, blocked = 0;
    for (int i = 0; i < 3000; ++i) {
      const Vector3d p = RandomInBox(rng, box);
      const ClosestPointResult cp = caster.ClosestPoint(p);
      const double tol = i % 2 == 0 ? 0.0 : 1e-3;
      const int hint = static_cast<int>(rng.Uniform() * meshes[k].num_triangles());
      for (const double r : {rng.Uniform(0.0, 0.5), cp.distance + tol, std::nextafter(cp.distance + tol, 0.0),
                             std::nextafter(cp.distance + tol, 10.0)}) {
        const auto got = caster.ClosestPointIfClear(p, hint, r, tol);
        ASSERT_EQ(got.has_value(), !(cp.distance - r < -tol)) << k << " " << i << " r " << r;
        if (got) {
          ++clear;
          ASSERT_EQ(got->face, cp.face);
          ASSERT_EQ(got->point, cp.point);
          ASSERT_EQ(got->distance, cp.distance);
        } else {
          ++blocked;
        }
      }
    }
    EXPECT_GT(clear, 3000) << k;
    EXPECT_GT(blocked, 3000) << k;
    EXPECT_THAT([&] { caster.ClosestPointIfClear(Vector3d::Zero(), 0, 0.1, -1.0); },
                ThrowsMessage<InvalidArgument>(HasSubstr("ClosestPointIfClear: radius and tol must be finite")));
  }
}

// The overlap queries of a mesh small enough to be scanned (the cube) decide as
// its closest-point distance does, and list exactly the faces within the radius.
TEST(RayCasterTest, OverlapQueriesOnScannedMeshAgreeWithClosestPoint) {
  const Mesh cube = MakeUnitCube();
  const RayCaster caster(cube);
  Rng rng(5);
  std::vector<int> faces;
  for (int i = 0; i < 3000; ++i) {
    const Vector3d p = Vector3d::Constant(0.5) + rng.Uniform(0.0, 1.5) * RandomUnit(rng);
    const double d = caster.ClosestPoint(p).distance;
    for (const double r : {rng.Uniform(0.0, 0.5), d, std::nextafter(d, 0.0), std::nextafter(d, 1.0)}) {
      ASSERT_EQ(caster.IsWithinDistance(p, r), d <= r) << i << " r " << r;
    }
    const double r = rng.Uniform(0.0, 0.8);
    caster.CollectFacesNear(p, r, faces);
    std::set<int> want;
    for (int f = 0; f < cube.num_triangles(); ++f) {
      if ((ClosestPointOnTriangle(p, cube.corner(f, 0), cube.corner(f, 1), cube.corner(f, 2)) - p).norm() <= r) {
        want.insert(f);
      }
    }
    ASSERT_EQ(std::set<int>(faces.begin(), faces.end()), want) << i;
    ASSERT_EQ(faces.size(), want.size()) << i;
  }
}

TEST(RayCasterTest, ClosestPointOnCubeIsAnalytic) {
  const RayCaster caster(MakeUnitCube());
  const ClosestPointResult above = caster.ClosestPoint({0.25, 0.75, 3.0});
  EXPECT_TRUE(above.point.isApprox(Vector3d(0.25, 0.75, 1.0), 1e-15));
  EXPECT_NEAR(above.distance, 2.0, 1e-15);
  EXPECT_EQ(above.face, 3);
  // Nearest to a vertex: all incident faces tie, the lowest index wins.
  const ClosestPointResult corner = caster.ClosestPoint({-1.0, -1.0, -1.0});
  EXPECT_LT(corner.point.norm(), 1e-15);
  EXPECT_NEAR(corner.distance, std::sqrt(3.0), 1e-15);
  EXPECT_EQ(corner.face, 0);
  const ClosestPointResult inside = caster.ClosestPoint({0.5, 0.5, 0.9});
  EXPECT_NEAR(inside.distance, 0.1, 1e-15);
}

TEST(RayCasterTest, ContainsCubeRingAndSphere) {
  const RayCaster cube(MakeUnitCube());
  Rng rng(3);
  std::vector<RayHit> scratch;
  for (int i = 0; i < 500; ++i) {
    const Vector3d p(rng.Uniform(-0.5, 1.5), rng.Uniform(-0.5, 1.5), rng.Uniform(-0.5, 1.5));
    const double margin = std::min((p.array()).minCoeff(), (1.0 - p.array()).minCoeff());
    if (std::abs(margin) < 1e-6) continue;
    EXPECT_EQ(cube.Contains(p, scratch), margin > 0.0) << p.transpose();
  }
  EXPECT_TRUE(cube.Contains({0.5, 0.5, 0.5}));
  EXPECT_FALSE(cube.Contains({0.5, 0.5, 1.5}));

  const RayCaster ring(MakeSquareRing());
  EXPECT_FALSE(ring.Contains({0.0, 0.0, 0.0}));   // in the hole
  EXPECT_TRUE(ring.Contains({1.5, 0.0, 0.0}));    // in the wall
  EXPECT_TRUE(ring.Contains({-1.5, -1.5, 0.4}));  // in a corner of the wall
  EXPECT_FALSE(ring.Contains({3.0, 0.0, 0.0}));

  const Vector3d c(0.1, 0.2, 0.3);
  const RayCaster sphere(MakeTestIcosphere(1.0, 3, c));
  for (int i = 0; i < 500; ++i) {
    const Vector3d p = c + rng.Uniform(0.0, 1.5) * RandomUnit(rng);
    const double r = (p - c).norm();
    if (r > 0.98 && r < 1.0) continue;  // between inscribed and circumscribed spheres
    EXPECT_EQ(sphere.Contains(p, scratch), r < 0.98) << r;
  }
}

TEST(RayCasterTest, ConcurrentQueriesMatchSequential) {
  const Mesh sphere = MakeTestIcosphere(1.0, 4, Vector3d(1.0, 2.0, 3.0));
  const RayCaster caster(sphere);
  const Aabb box = sphere.CalcBoundingBox();
  constexpr int kQueries = 4000;
  std::vector<Vector3d> origins, directions;
  Rng rng(11);
  for (int i = 0; i < kQueries; ++i) {
    origins.push_back(box.center() + 2.0 * RandomUnit(rng));
    directions.push_back(RandomInBox(rng, box) - origins.back());
  }
  struct Answer {
    int face = -2;
    Vector3d point = Vector3d::Zero();
    int num_all = 0;
    double last_all = 0.0;
    int closest_face = -1;
    Vector3d closest = Vector3d::Zero();
    bool inside = false;
  };
  const auto answer = [&](int i, std::vector<RayHit>& scratch) {
    Answer a;
    if (const auto hit = caster.CastRay(origins[i], directions[i])) {
      a.face = hit->face;
      a.point = hit->point;
    }
    a.num_all = caster.CastRayAll(origins[i], directions[i], scratch);
    a.last_all = scratch.empty() ? 0.0 : scratch.back().distance;
    const ClosestPointResult cp = caster.ClosestPoint(origins[i]);
    a.closest_face = cp.face;
    a.closest = cp.point;
    a.inside = caster.Contains(0.5 * (origins[i] + box.center()), scratch);
    return a;
  };
  std::vector<Answer> sequential(kQueries);
  std::vector<RayHit> scratch;
  for (int i = 0; i < kQueries; ++i) sequential[i] = answer(i, scratch);

  std::vector<Answer> parallel(kQueries);
  std::vector<std::thread> threads;
  for (int t = 0; t < 4; ++t) {
    threads.emplace_back([&, t] {
      std::vector<RayHit> own;
      for (int i = t; i < kQueries; i += 4) parallel[i] = answer(i, own);
    });
  }
  for (std::thread& th : threads) th.join();
  for (int i = 0; i < kQueries; ++i) {
    EXPECT_EQ(parallel[i].face, sequential[i].face) << i;
    EXPECT_EQ(parallel[i].point, sequential[i].point) << i;
    EXPECT_EQ(parallel[i].num_all, sequential[i].num_all) << i;
    EXPECT_EQ(parallel[i].last_all, sequential[i].last_all) << i;
    EXPECT_EQ(parallel[i].closest_face, sequential[i].closest_face) << i;
    EXPECT_EQ(parallel[i].closest, sequential[i].closest) << i;
    EXPECT_EQ(parallel[i].inside, sequential[i].inside) << i;
  }
}

TEST(RayCasterTest, RebuiltCasterBreaksTiesIdentically) {
  // Rays aimed exactly at vertices hit 5–6 faces at the same distance; which
  // one is reported must not change between builds (Embree's builder is
  // deterministic), so that a seed gives the same grasps every run.
  const Mesh sphere = MakeTestIcosphere(1.0, 3, Vector3d(0.5, 0.0, 0.0));
  const Vector3d origin(3.0, 2.0, 1.0);
  std::vector<int> first;
  for (int build = 0; build < 5; ++build) {
    const RayCaster caster(sphere);
    std::vector<int> faces;
    for (const Vector3d& v : sphere.vertices) {
      const auto hit = caster.CastRay(origin, v - origin);
      faces.push_back(hit ? hit->face : -1);
      faces.push_back(caster.ClosestPoint(v + 0.01 * (v - Vector3d(0.5, 0, 0))).face);
    }
    if (build == 0) {
      first = faces;
    } else {
      EXPECT_EQ(faces, first) << "build " << build;
    }
  }
}

TEST(RayCasterTest, MovedCasterKeepsWorking) {
  RayCaster a(MakeUnitCube());
  RayCaster b(std::move(a));
  ASSERT_TRUE(b.CastRay({0.3, 0.4, -1.0}, {0, 0, 1}).has_value());
  RayCaster c(MakeSquareRing());
  c = std::move(b);
  EXPECT_EQ(c.mesh().num_triangles(), 12);
  EXPECT_EQ(c.face_normals().size(), 12u);
  EXPECT_NEAR(c.CastRay({0.3, 0.4, -1.0}, {0, 0, 1})->distance, 1.0, 1e-15);
}

TEST(RayCasterTest, RejectsBadInputWithMessages) {
  EXPECT_THAT([] { RayCaster caster{Mesh{}}; },
              ThrowsMessage<InvalidArgument>(HasSubstr("mesh must have at least one triangle")));
  Mesh bad_index = MakeUnitCube();
  bad_index.triangles[5] = {0, 1, 8};
  EXPECT_THAT([&] { RayCaster caster(bad_index); },
              ThrowsMessage<InvalidArgument>(
                  HasSubstr("triangle 5 has vertex indices (0, 1, 8) out of range [0, 8)")));
  Mesh bad_vertex = MakeUnitCube();
  bad_vertex.vertices[2].y() = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THAT([&] { RayCaster caster(bad_vertex); },
              ThrowsMessage<InvalidArgument>(HasSubstr("vertex 2 must be finite")));

  const RayCaster caster(MakeUnitCube());
  std::vector<RayHit> hits;
  EXPECT_THAT([&] { caster.CastRay({0, 0, 0}, {0, 0, 0}); },
              ThrowsMessage<InvalidArgument>(
                  HasSubstr("CastRay: direction must be non-zero, got (0, 0, 0)")));
  EXPECT_THAT([&] { caster.CastRayAll({0, 0, 0}, {0, 0, 0}, hits); },
              ThrowsMessage<InvalidArgument>(HasSubstr("CastRayAll: direction must be non-zero")));
  EXPECT_THAT([&] { caster.Occluded({0, 0, 0}, {0, 0, 0}); },
              ThrowsMessage<InvalidArgument>(HasSubstr("Occluded: direction must be non-zero")));
  const double nan = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THAT([&] { caster.CastRay({0, nan, 0}, {1, 0, 0}); },
              ThrowsMessage<InvalidArgument>(HasSubstr("CastRay: origin must be finite")));
  EXPECT_THAT([&] { caster.CastRay({0, 0, 0}, {1, nan, 0}); },
              ThrowsMessage<InvalidArgument>(HasSubstr("CastRay: direction must be finite")));
  EXPECT_THAT([&] { caster.CastRay({0, 0, 0}, {1, 0, 0}, -1.0); },
              ThrowsMessage<InvalidArgument>(HasSubstr("t_min must be finite and >= 0, got -1")));
  EXPECT_THAT([&] { caster.CastRay({0, 0, 0}, {1, 0, 0}, 2.0, 1.0); },
              ThrowsMessage<InvalidArgument>(HasSubstr("t_max must be >= t_min = 2, got 1")));
  EXPECT_THAT([&] { caster.ClosestPoint({nan, 0, 0}); },
              ThrowsMessage<InvalidArgument>(HasSubstr("ClosestPoint: p must be finite")));
  // Tiny directions are fine (normalised without underflow).
  EXPECT_TRUE(caster.CastRay({0.3, 0.4, -1.0}, {0, 0, 1e-300}).has_value());
}

// Embree asserts (and aborts the process) on a float ray origin beyond FLT_LARGE = 1.844e18:
// origins and mesh extents that far are refused with InvalidArgument before any ray is filled.
TEST(RayCasterTest, CoordinatesBeyondEmbreesFloatRangeAreRefusedNotAsserted) {
  const RayCaster caster(MakeUnitCube());
  for (const double far : {1.5e18, 1e25}) {
    EXPECT_THAT([&] { caster.CastRay({far, 0.5, 0.5}, {-1, 0, 0}); },
                ThrowsMessage<InvalidArgument>(HasSubstr("CastRay: origin must be finite and within")));
    EXPECT_THAT([&] { caster.Occluded({0.5, far, 0.5}, {0, -1, 0}); },
                ThrowsMessage<InvalidArgument>(HasSubstr("Occluded: origin must be finite and within")));
    Mesh huge = MakeUnitCube();
    for (Vector3d& v : huge.vertices) v *= far;
    EXPECT_THAT([&] { RayCaster c(huge); }, ThrowsMessage<InvalidArgument>(HasSubstr("mesh extent must be below")));
  }
  // Just inside the bound the ray is cast (its float precision is the caller's concern).
  EXPECT_NO_THROW((void)caster.CastRay({9e17, 0.5, 0.5}, {-1, 0, 0}));
}

TEST(TrianglePrimitivesTest, IntersectRayTrianglePlaneSolvesAndDetectsParallel) {
  const Vector3d a(0, 0, 0), b(2, 0, 0), c(0, 2, 0);
  double t, u, v;
  ASSERT_TRUE(IntersectRayTrianglePlane({0.5, 0.25, 3}, {0, 0, -2}, a, b, c, t, u, v));
  EXPECT_DOUBLE_EQ(t, 1.5);  // in units of |direction| = 2
  EXPECT_DOUBLE_EQ(u, 0.25);
  EXPECT_DOUBLE_EQ(v, 0.125);
  // Outside the triangle: still solved, barycentrics say so.
  ASSERT_TRUE(IntersectRayTrianglePlane({3, 3, 1}, {0, 0, -1}, a, b, c, t, u, v));
  EXPECT_GT(u + v, 1.0);
  EXPECT_FALSE(IntersectRayTrianglePlane({0, 0, 1}, {1, 1, 0}, a, b, c, t, u, v));
  EXPECT_FALSE(IntersectRayTrianglePlane({0, 0, 1}, {0, 0, 1}, a, b, 2.0 * b, t, u, v));
}

TEST(TrianglePrimitivesTest, ClosestPointOnTriangleCoversAllRegions) {
  const Vector3d a(0, 0, 0), b(1, 0, 0), c(0, 1, 0);
  const auto cp = [&](const Vector3d& p) { return ClosestPointOnTriangle(p, a, b, c); };
  EXPECT_EQ(cp({-1, -1, 1}), a);
  EXPECT_EQ(cp({2, -0.5, -1}), b);
  EXPECT_EQ(cp({-0.5, 2, 3}), c);
  EXPECT_TRUE(cp({0.5, -1, 1}).isApprox(Vector3d(0.5, 0, 0)));
  EXPECT_TRUE(cp({-1, 0.25, 1}).isApprox(Vector3d(0, 0.25, 0)));
  EXPECT_TRUE(cp({1, 1, 0}).isApprox(Vector3d(0.5, 0.5, 0)));
  EXPECT_TRUE(cp({0.2, 0.3, -4}).isApprox(Vector3d(0.2, 0.3, 0)));
  // Degenerate (collinear) triangle: closest point on the segment.
  EXPECT_TRUE(ClosestPointOnTriangle({0.5, 1, 0}, a, b, 0.5 * b).isApprox(Vector3d(0.5, 0, 0)));
}

}  // namespace
}  // namespace imap::geometry
