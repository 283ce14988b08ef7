// Primitive-mesh collision: our MeshCollider against FCL's mesh-shape collision (its oracle in
// tests/core/geometry/mesh_collider_test.cpp) on the same queries: spheres, capsules and boxes
// of fingertip to finger size placed on and near the surface of the default scene's mug
// (1232 facets). arg 0: 0 sphere, 1 capsule, 2 box; arg 1: 0 MeshCollider, 1 FCL OBBRSS tree
// (the scene's), 2 FCL OBB tree.
#include <benchmark/benchmark.h>
#include <fcl/geometry/bvh/BVH_model.h>
#include <fcl/geometry/shape/box.h>
#include <fcl/geometry/shape/capsule.h>
#include <fcl/geometry/shape/sphere.h>
#include <fcl/math/bv/OBB.h>
#include <fcl/math/bv/OBBRSS.h>
#include <fcl/narrowphase/collision.h>

#include <random>

#include "core/geometry/mesh_collider.h"
#include "core/geometry/shapes.h"

namespace {

using Eigen::Isometry3d;
using Eigen::Vector3d;
namespace geometry = imap::geometry;

template <typename Bv>
std::shared_ptr<fcl::BVHModel<Bv>> FclMesh(const geometry::Mesh& mesh) {
  auto bvh = std::make_shared<fcl::BVHModel<Bv>>();
  std::vector<fcl::Triangle> t;
  for (const auto& tri : mesh.triangles) t.emplace_back(tri[0], tri[1], tri[2]);
  bvh->beginModel(static_cast<int>(t.size()), mesh.num_vertices());
  bvh->addSubModel(mesh.vertices, t);
  bvh->endModel();
  return bvh;
}

struct Query {
  Isometry3d X_MP = Isometry3d::Identity();
  double radius = 0.01, length = 0.04;
  Vector3d half = Vector3d(0.03, 0.005, 0.04);
};

/// 256 queries: centres on random facets, pushed off the surface by up to 1.5 sizes.
std::vector<Query> Queries(const geometry::Mesh& mesh) {
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::vector<Query> out(256);
  for (Query& q : out) {
    const int f = static_cast<int>(rng() % static_cast<std::uint64_t>(mesh.num_triangles()));
    q.X_MP.linear() = Eigen::Quaterniond::UnitRandom().toRotationMatrix();
    q.X_MP.translation() = mesh.FaceCentroid(f) + (u(rng) * 0.03 - 0.01) * mesh.FaceNormal(f);
  }
  return out;
}

void BM_PrimitiveMeshCollision(benchmark::State& state) {
  static const geometry::Mesh mesh = geometry::MakeMug(0.04, 0.1, 0.005, 32);
  static const geometry::MeshCollider collider(mesh);
  static const auto obbrss = FclMesh<fcl::OBBRSSd>(mesh);
  static const auto obb = FclMesh<fcl::OBBd>(mesh);
  static const std::vector<Query> queries = Queries(mesh);
  const int kind = static_cast<int>(state.range(0));
  const int method = static_cast<int>(state.range(1));
  const fcl::Sphered sphere(0.01);
  const fcl::Capsuled capsule(0.01, 0.04);
  const fcl::Boxd box(0.06, 0.01, 0.08);
  const fcl::CollisionGeometryd* shape = kind == 0 ? static_cast<const fcl::CollisionGeometryd*>(&sphere)
                                         : kind == 1 ? static_cast<const fcl::CollisionGeometryd*>(&capsule)
                                                     : &box;
  const fcl::CollisionGeometryd* tree = method == 1 ? static_cast<const fcl::CollisionGeometryd*>(obbrss.get()) : obb.get();
  std::size_t k = 0;
  int hits = 0;
  for (auto _ : state) {
    const Query& q = queries[k++ % queries.size()];
    bool hit = false;
    if (method == 0) {
      switch (kind) {
        case 0: hit = collider.HitsSphere(q.X_MP.translation(), q.radius); break;
        case 1: {
          const Vector3d a = q.X_MP * Vector3d(0, 0, -0.5 * q.length), b = q.X_MP * Vector3d(0, 0, 0.5 * q.length);
          hit = collider.HitsCapsule(a, b, q.radius);
          break;
        }
        default: hit = collider.HitsBox(q.X_MP, q.half);
      }
    } else {
      fcl::CollisionRequestd request;
      fcl::CollisionResultd result;
      fcl::collide(shape, q.X_MP, tree, Isometry3d::Identity(), request, result);
      hit = result.isCollision();
    }
    hits += hit;
    benchmark::DoNotOptimize(hit);
  }
  state.counters["hit_fraction"] = static_cast<double>(hits) / static_cast<double>(std::max<std::size_t>(k, 1));
  static const char* kKinds[] = {"sphere", "capsule", "box"};
  static const char* kMethods[] = {"MeshCollider", "FCL OBBRSS", "FCL OBB"};
  state.SetLabel(std::string(kKinds[kind]) + ", " + kMethods[method]);
}
BENCHMARK(BM_PrimitiveMeshCollision)->ArgsProduct({{0, 1, 2}, {0, 1, 2}})->Unit(benchmark::kMicrosecond);

}  // namespace
