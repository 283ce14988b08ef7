// MeshCollider against two oracles: a brute-force pass over every triangle with the same
// exact leaf tests (the tree never loses a hit), and FCL's mesh-shape collision (the leaf
// tests decide what FCL decides). The distance kernels against dense sampling.
#include "core/geometry/mesh_collider.h"

#include <fcl/geometry/bvh/BVH_model.h>
#include <fcl/geometry/shape/box.h>
#include <fcl/geometry/shape/capsule.h>
#include <fcl/geometry/shape/sphere.h>
#include <fcl/math/bv/OBBRSS.h>
#include <fcl/narrowphase/collision.h>
#include <fcl/narrowphase/distance.h>
#include <gtest/gtest.h>

#include <random>

#include "core/geometry/raycast.h"
#include "core/geometry/shapes.h"

namespace imap::geometry {
namespace {

using Eigen::Isometry3d;
using Eigen::Vector3d;

std::shared_ptr<fcl::BVHModel<fcl::OBBRSSd>> FclMesh(const Mesh& mesh) {
  auto bvh = std::make_shared<fcl::BVHModel<fcl::OBBRSSd>>();
  std::vector<fcl::Triangle> t;
  for (const auto& tri : mesh.triangles) t.emplace_back(tri[0], tri[1], tri[2]);
  bvh->beginModel(static_cast<int>(t.size()), mesh.num_vertices());
  bvh->addSubModel(mesh.vertices, t);
  bvh->endModel();
  return bvh;
}

/// A random primitive near the mesh surface: its size up to `scale`, its centre on a random
/// triangle pushed off the surface by up to 1.5 sizes either way.
struct Primitive {
  int kind;  // 0 sphere, 1 capsule, 2 box
  Isometry3d X_MP = Isometry3d::Identity();
  double radius = 0, length = 0;
  Vector3d half = Vector3d::Zero();
  Vector3d a() const { return X_MP * Vector3d(0, 0, -0.5 * length); }
  Vector3d b() const { return X_MP * Vector3d(0, 0, 0.5 * length); }
};

Primitive RandomPrimitive(const Mesh& mesh, double scale, std::mt19937_64& rng) {
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::uniform_int_distribution<int> face(0, mesh.num_triangles() - 1);
  const int f = face(rng);
  double s = u(rng), t = u(rng);
  if (s + t > 1.0) {
    s = 1.0 - s;
    t = 1.0 - t;
  }
  const Vector3d p = mesh.corner(f, 0) + s * (mesh.corner(f, 1) - mesh.corner(f, 0)) +
                     t * (mesh.corner(f, 2) - mesh.corner(f, 0));
  Primitive out;
  out.kind = static_cast<int>(rng() % 3);
  const double size = scale * (0.05 + u(rng));
  out.radius = 0.5 * size;
  out.length = size * u(rng) * 2.0;
  out.half = Vector3d(u(rng) + 0.1, u(rng) + 0.1, u(rng) + 0.1) * (0.5 * size);
  const Eigen::Quaterniond q = Eigen::Quaterniond::UnitRandom();
  out.X_MP.linear() = q.toRotationMatrix();
  out.X_MP.translation() = p + (u(rng) * 3.0 - 1.5) * size * mesh.FaceNormal(f);
  return out;
}

bool Hits(const MeshCollider& c, const Primitive& p) {
  switch (p.kind) {
    case 0: return c.HitsSphere(p.X_MP.translation(), p.radius);
    case 1: return c.HitsCapsule(p.a(), p.b(), p.radius);
    default: return c.HitsBox(p.X_MP, p.half);
  }
}

bool BruteHits(const Mesh& m, const Primitive& p) {
  for (int f = 0; f < m.num_triangles(); ++f) {
    const Vector3d &a = m.corner(f, 0), &b = m.corner(f, 1), &c = m.corner(f, 2);
    switch (p.kind) {
      case 0:
        if ((ClosestPointOnTriangle(p.X_MP.translation(), a, b, c) - p.X_MP.translation()).squaredNorm() <
            p.radius * p.radius)
          return true;
        break;
      case 1:
        if (SegmentTriangleDistanceSquared(p.a(), p.b(), a, b, c) < p.radius * p.radius) return true;
        break;
      default: {
        const Isometry3d X_PM = p.X_MP.inverse();
        if (TriangleOverlapsCenteredBox(X_PM * a, X_PM * b, X_PM * c, p.half)) return true;
      }
    }
  }
  return false;
}

std::shared_ptr<fcl::CollisionGeometryd> FclShape(const Primitive& p) {
  switch (p.kind) {
    case 0: return std::make_shared<fcl::Sphered>(p.radius);
    case 1: return std::make_shared<fcl::Capsuled>(p.radius, p.length);
    default: return std::make_shared<fcl::Boxd>(2.0 * p.half);
  }
}

std::vector<Mesh> TestMeshes() {
  return {MakeMug(0.04, 0.1, 0.005, 32), MakeBanana(), MakeTorus(0.05, 0.018, 25, 20), MakeCube(0.06),
          MakeDrinkingGlass(0.035, 0.15, 20)};
}

TEST(MeshColliderTest, TreeAnswersAsTheBruteForcePassOverEveryTriangle) {
  std::mt19937_64 rng(7);
  int hits = 0, total = 0;
  for (const Mesh& mesh : TestMeshes()) {
    const MeshCollider collider(mesh);
    EXPECT_EQ(collider.num_triangles(), mesh.num_triangles());
    for (int i = 0; i < 4000; ++i) {
      const Primitive p = RandomPrimitive(mesh, 0.02, rng);
      const bool h = Hits(collider, p);
      ASSERT_EQ(h, BruteHits(mesh, p)) << "kind " << p.kind << " case " << i;
      hits += h;
      ++total;
    }
  }
  // Both answers occur often: the cases test something.
  EXPECT_GT(hits, total / 5);
  EXPECT_LT(hits, 4 * total / 5);
}

TEST(MeshColliderTest, AgreesWithFclOnPrimitivesNearTheSurface) {
  std::mt19937_64 rng(11);
  int total = 0, disagree = 0, hits = 0;
  for (const Mesh& mesh : TestMeshes()) {
    const MeshCollider collider(mesh);
    const auto fcl_mesh = FclMesh(mesh);
    for (int i = 0; i < 24000; ++i) {
      const Primitive p = RandomPrimitive(mesh, 0.02, rng);
      const auto shape = FclShape(p);
      fcl::CollisionRequestd request;
      fcl::CollisionResultd result;
      fcl::collide(shape.get(), p.X_MP, fcl_mesh.get(), Isometry3d::Identity(), request, result);
      const bool ours = Hits(collider, p);
      hits += ours;
      ++total;
      if (ours == result.isCollision()) continue;
      // FCL's capsule and box leaf tests are GJK/EPA with a 1e-6 tolerance: a disagreement
      // is only allowed that close to touching.
      ++disagree;
      fcl::DistanceRequestd dreq;
      fcl::DistanceResultd dres;
      fcl::distance(shape.get(), p.X_MP, fcl_mesh.get(), Isometry3d::Identity(), dreq, dres);
      EXPECT_LT(std::abs(dres.min_distance), 1e-6) << "kind " << p.kind << " ours " << ours;
    }
  }
  EXPECT_LE(disagree, total / 10000) << disagree << " of " << total;
  EXPECT_GT(hits, total / 5);
  EXPECT_LT(hits, 4 * total / 5);
}

TEST(MeshColliderTest, SegmentDistancesMatchDenseSampling) {
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  auto rv = [&] { return Vector3d(u(rng), u(rng), u(rng)); };
  for (int i = 0; i < 2000; ++i) {
    const Vector3d p = rv(), q = rv(), a = rv(), b = rv(), c = rv();
    // Sampled along the segment: an upper bound within (step/2)^2-ish of the true value.
    constexpr int kSamples = 2000;
    double sampled = std::numeric_limits<double>::infinity(), sampled_ss = sampled;
    for (int k = 0; k <= kSamples; ++k) {
      const Vector3d x = p + (static_cast<double>(k) / kSamples) * (q - p);
      sampled = std::min(sampled, (ClosestPointOnTriangle(x, a, b, c) - x).squaredNorm());
      for (int j = 0; j <= 200; ++j) {
        const Vector3d y = a + (j / 200.0) * (b - a);
        sampled_ss = std::min(sampled_ss, (x - y).squaredNorm());
      }
    }
    const double d = std::sqrt(SegmentTriangleDistanceSquared(p, q, a, b, c));
    EXPECT_LE(d, std::sqrt(sampled) + 1e-12);
    EXPECT_GE(d, std::sqrt(sampled) - 2.0 * (q - p).norm() / kSamples - 1e-12);
    const double dss = std::sqrt(SegmentSegmentDistanceSquared(p, q, a, b));
    EXPECT_LE(dss, std::sqrt(sampled_ss) + 1e-12);
    EXPECT_GE(dss, std::sqrt(sampled_ss) - 2.0 * ((q - p).norm() / kSamples + (b - a).norm() / 200) - 1e-12);
  }
  // Degenerate segments and a crossing.
  EXPECT_DOUBLE_EQ(SegmentSegmentDistanceSquared(Vector3d(0, 0, 0), Vector3d(0, 0, 0), Vector3d(1, 0, 0),
                                                 Vector3d(1, 0, 0)),
                   1.0);
  EXPECT_EQ(SegmentTriangleDistanceSquared(Vector3d(0.2, 0.2, -1), Vector3d(0.2, 0.2, 1), Vector3d(0, 0, 0),
                                           Vector3d(1, 0, 0), Vector3d(0, 1, 0)),
            0.0);
}

TEST(MeshColliderTest, RejectsAnEmptyMesh) {
  EXPECT_THROW(MeshCollider{Mesh{}}, std::invalid_argument);
}

}  // namespace
}  // namespace imap::geometry
