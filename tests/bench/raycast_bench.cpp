// Throughput of core/geometry/raycast.h on one core: first-hit rays, all-hit
// rays, occlusion, closest points and BVH build, on tori of ~1k, 10k and 100k
// triangles. items_per_second is queries per second.
//
// BM_EmbreeRawIntersect runs bare rtcIntersect1 on an identically built scene
// (same flags, same rays), so BM_CastRay minus it is the cost of our input
// checks and double refinement; BM_RefineHit isolates the refinement itself.

#include <benchmark/benchmark.h>
#include <embree3/rtcore.h>

#include <cmath>
#include <limits>
#include <map>
#include <memory>
#include <numbers>
#include <vector>

#include "core/common/rng.h"
#include "core/geometry/raycast.h"

namespace imap::geometry {
namespace {

using Eigen::Vector3d;

/// Torus about Z: major radius R, tube radius r; 2·nu·nv triangles.
Mesh MakeBenchTorus(double R, double r, int nu, int nv) {
  Mesh m;
  const double kTwoPi = 2.0 * std::numbers::pi;
  for (int i = 0; i < nu; ++i) {
    const double u = kTwoPi * i / nu;
    for (int j = 0; j < nv; ++j) {
      const double v = kTwoPi * j / nv;
      m.vertices.emplace_back((R + r * std::cos(v)) * std::cos(u),
                              (R + r * std::cos(v)) * std::sin(u), r * std::sin(v));
    }
  }
  const auto id = [&](int i, int j) { return (i % nu) * nv + (j % nv); };
  for (int i = 0; i < nu; ++i) {
    for (int j = 0; j < nv; ++j) {
      m.triangles.emplace_back(id(i, j), id(i + 1, j), id(i + 1, j + 1));
      m.triangles.emplace_back(id(i, j), id(i + 1, j + 1), id(i, j + 1));
    }
  }
  return m;
}

/// Torus with about `triangles` triangles (nu = 2 nv).
Mesh TorusWithTriangles(int triangles) {
  const int nv = std::max(3, static_cast<int>(std::lround(std::sqrt(triangles / 4.0))));
  return MakeBenchTorus(0.1, 0.03, 2 * nv, nv);
}

struct Ray {
  Vector3d origin;
  Vector3d direction;
};

constexpr int kNumQueries = 1 << 14;

/// Origins on a sphere around the mesh, aimed at random points of its bbox.
std::vector<Ray> MakeRays(const Mesh& mesh, std::uint64_t seed) {
  const Aabb box = mesh.CalcBoundingBox();
  Rng rng(seed);
  std::vector<Ray> rays;
  for (int i = 0; i < kNumQueries; ++i) {
    Vector3d u(rng.Normal(), rng.Normal(), rng.Normal());
    const Vector3d o = box.center() + box.diagonal() * u.normalized();
    const Vector3d target(rng.Uniform(box.min.x(), box.max.x()), rng.Uniform(box.min.y(), box.max.y()),
                          rng.Uniform(box.min.z(), box.max.z()));
    rays.push_back({o, (target - o).normalized()});
  }
  return rays;
}

/// Built once per mesh size and shared by all benchmarks.
struct Fixture {
  Mesh mesh;
  std::unique_ptr<RayCaster> caster;
  std::vector<Ray> rays;
  std::vector<Vector3d> points;  ///< random in the bbox
  std::vector<Vector3d> near;    ///< 1 mm off random faces (contact refinement)
};

const Fixture& GetFixture(int triangles) {
  static std::map<int, std::unique_ptr<Fixture>> fixtures;
  auto& f = fixtures[triangles];
  if (!f) {
    f = std::make_unique<Fixture>();
    f->mesh = TorusWithTriangles(triangles);
    f->caster = std::make_unique<RayCaster>(f->mesh);
    f->rays = MakeRays(f->mesh, 42);
    const Aabb box = f->mesh.CalcBoundingBox();
    Rng rng(43);
    for (int i = 0; i < kNumQueries; ++i) {
      f->points.emplace_back(rng.Uniform(box.min.x(), box.max.x()),
                             rng.Uniform(box.min.y(), box.max.y()),
                             rng.Uniform(box.min.z(), box.max.z()));
      const int face = static_cast<int>(rng.UniformIndex(f->mesh.triangles.size()));
      f->near.push_back(f->mesh.FaceCentroid(face) + 1e-3 * f->mesh.FaceNormal(face));
    }
  }
  return *f;
}

void SetCounters(benchmark::State& state, const Fixture& f) {
  state.SetItemsProcessed(state.iterations());
  state.counters["triangles"] = f.mesh.num_triangles();
}

void BM_CastRay(benchmark::State& state) {
  const Fixture& f = GetFixture(static_cast<int>(state.range(0)));
  int i = 0, hits = 0;
  for (auto _ : state) {
    const Ray& r = f.rays[i++ & (kNumQueries - 1)];
    const auto hit = f.caster->CastRay(r.origin, r.direction);
    hits += hit.has_value();
    benchmark::DoNotOptimize(hit);
  }
  SetCounters(state, f);
  state.counters["hit_fraction"] = static_cast<double>(hits) / state.iterations();
}

void BM_Occluded(benchmark::State& state) {
  const Fixture& f = GetFixture(static_cast<int>(state.range(0)));
  int i = 0;
  for (auto _ : state) {
    const Ray& r = f.rays[i++ & (kNumQueries - 1)];
    benchmark::DoNotOptimize(f.caster->Occluded(r.origin, r.direction));
  }
  SetCounters(state, f);
}

void BM_CastRayAll(benchmark::State& state) {
  const Fixture& f = GetFixture(static_cast<int>(state.range(0)));
  std::vector<RayHit> hits;
  hits.reserve(64);
  int i = 0;
  long total = 0;
  for (auto _ : state) {
    const Ray& r = f.rays[i++ & (kNumQueries - 1)];
    total += f.caster->CastRayAll(r.origin, r.direction, hits);
  }
  SetCounters(state, f);
  state.counters["hits_per_ray"] = static_cast<double>(total) / state.iterations();
}

void BM_ClosestPoint(benchmark::State& state) {
  const Fixture& f = GetFixture(static_cast<int>(state.range(0)));
  int i = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(f.caster->ClosestPoint(f.points[i++ & (kNumQueries - 1)]));
  }
  SetCounters(state, f);
}

void BM_ClosestPointNearSurface(benchmark::State& state) {
  const Fixture& f = GetFixture(static_cast<int>(state.range(0)));
  int i = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(f.caster->ClosestPoint(f.near[i++ & (kNumQueries - 1)]));
  }
  SetCounters(state, f);
}

void BM_Contains(benchmark::State& state) {
  const Fixture& f = GetFixture(static_cast<int>(state.range(0)));
  std::vector<RayHit> scratch;
  scratch.reserve(64);
  int i = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(f.caster->Contains(f.points[i++ & (kNumQueries - 1)], scratch));
  }
  SetCounters(state, f);
}

/// The double refinement alone: Möller–Trumbore on the face each ray hits.
void BM_RefineHit(benchmark::State& state) {
  const Fixture& f = GetFixture(static_cast<int>(state.range(0)));
  std::vector<std::pair<Ray, int>> pairs;
  for (const Ray& r : f.rays) {
    if (const auto hit = f.caster->CastRay(r.origin, r.direction)) pairs.push_back({r, hit->face});
  }
  const std::size_t n = pairs.size();
  std::size_t i = 0;
  for (auto _ : state) {
    const auto& [r, face] = pairs[i++ % n];
    double t, u, v;
    benchmark::DoNotOptimize(IntersectRayTrianglePlane(r.origin, r.direction,
                                                       f.mesh.corner(face, 0), f.mesh.corner(face, 1),
                                                       f.mesh.corner(face, 2), t, u, v));
    benchmark::DoNotOptimize(t + u + v);
  }
  SetCounters(state, f);
}

/// Bare Embree (float rays prepared in advance): the reference. Second
/// argument: scene flags, 0 = RayCaster's (ROBUST | CONTEXT_FILTER_FUNCTION),
/// 1 = ROBUST only, 2 = none — the cost of the flags RayCaster needs.
void BM_EmbreeRawIntersect(benchmark::State& state) {
  const Fixture& f = GetFixture(static_cast<int>(state.range(0)));
  const RTCSceneFlags flags[3] = {
      static_cast<RTCSceneFlags>(RTC_SCENE_FLAG_ROBUST | RTC_SCENE_FLAG_CONTEXT_FILTER_FUNCTION),
      RTC_SCENE_FLAG_ROBUST, RTC_SCENE_FLAG_NONE};
  RTCDevice device = rtcNewDevice("verbose=0");
  RTCScene scene = rtcNewScene(device);
  rtcSetSceneFlags(scene, flags[state.range(1)]);
  rtcSetSceneBuildQuality(scene, RTC_BUILD_QUALITY_HIGH);
  RTCGeometry geometry = rtcNewGeometry(device, RTC_GEOMETRY_TYPE_TRIANGLE);
  rtcSetGeometryBuildQuality(geometry, RTC_BUILD_QUALITY_HIGH);
  auto* vertices = static_cast<float*>(rtcSetNewGeometryBuffer(
      geometry, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3, 12, f.mesh.num_vertices()));
  auto* indices = static_cast<unsigned*>(rtcSetNewGeometryBuffer(
      geometry, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3, 12, f.mesh.num_triangles()));
  for (int i = 0; i < f.mesh.num_vertices(); ++i) {
    for (int k = 0; k < 3; ++k) vertices[3 * i + k] = static_cast<float>(f.mesh.vertices[i][k]);
  }
  for (int t = 0; t < f.mesh.num_triangles(); ++t) {
    for (int k = 0; k < 3; ++k) indices[3 * t + k] = static_cast<unsigned>(f.mesh.triangles[t][k]);
  }
  rtcCommitGeometry(geometry);
  rtcAttachGeometry(scene, geometry);
  rtcReleaseGeometry(geometry);
  rtcCommitScene(scene);
  std::vector<RTCRay> rays(kNumQueries);
  for (int i = 0; i < kNumQueries; ++i) {
    const Ray& r = f.rays[i];
    rays[i] = RTCRay{static_cast<float>(r.origin.x()), static_cast<float>(r.origin.y()),
                     static_cast<float>(r.origin.z()), 0.0f,
                     static_cast<float>(r.direction.x()), static_cast<float>(r.direction.y()),
                     static_cast<float>(r.direction.z()), 0.0f,
                     std::numeric_limits<float>::infinity(), 0xFFFFFFFFu, 0, 0};
  }
  int i = 0;
  for (auto _ : state) {
    RTCIntersectContext context;
    rtcInitIntersectContext(&context);
    RTCRayHit rh;
    rh.ray = rays[i++ & (kNumQueries - 1)];
    rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
    rtcIntersect1(scene, &context, &rh);
    benchmark::DoNotOptimize(rh.hit.primID);
  }
  rtcReleaseScene(scene);
  rtcReleaseDevice(device);
  SetCounters(state, f);
}

void BM_BuildRayCaster(benchmark::State& state) {
  const Mesh mesh = TorusWithTriangles(static_cast<int>(state.range(0)));
  for (auto _ : state) {
    RayCaster caster(mesh);
    benchmark::DoNotOptimize(&caster);
  }
  state.SetItemsProcessed(state.iterations());
  state.counters["triangles"] = mesh.num_triangles();
}

#define IMAP_RAYCAST_SIZES Arg(1000)->Arg(10000)->Arg(100000)
BENCHMARK(BM_CastRay)->IMAP_RAYCAST_SIZES;
BENCHMARK(BM_EmbreeRawIntersect)
    ->Args({1000, 0})->Args({10000, 0})->Args({100000, 0})->Args({10000, 1})->Args({10000, 2});
BENCHMARK(BM_Occluded)->IMAP_RAYCAST_SIZES;
BENCHMARK(BM_RefineHit)->Arg(10000);
BENCHMARK(BM_CastRayAll)->IMAP_RAYCAST_SIZES;
BENCHMARK(BM_ClosestPoint)->IMAP_RAYCAST_SIZES;
BENCHMARK(BM_ClosestPointNearSurface)->IMAP_RAYCAST_SIZES;
BENCHMARK(BM_Contains)->Arg(10000);
// Real time: Embree builds on its own worker threads.
BENCHMARK(BM_BuildRayCaster)->IMAP_RAYCAST_SIZES->Unit(benchmark::kMillisecond)->UseRealTime();
#undef IMAP_RAYCAST_SIZES

}  // namespace
}  // namespace imap::geometry
