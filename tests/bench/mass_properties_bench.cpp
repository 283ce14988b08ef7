// Mass properties (Mirtich 1996, O(F)) and convex hull (Qhull) throughput.
// Counters: "triangles" / "points" per call, and the rate per element.

#include <benchmark/benchmark.h>

#include <vector>

#include "core/common/rng.h"
#include "core/geometry/hull.h"
#include "core/geometry/mass_properties.h"
#include "core/geometry/shapes.h"

namespace imap::geometry {
namespace {

void SetCounters(benchmark::State& state, const char* name, double count) {
  state.counters[name] = count;
  // Per-element rate; benchmark reports its inverse as time per element.
  state.counters[std::string(name) + "_rate"] =
      benchmark::Counter(count, benchmark::Counter::kIsIterationInvariantRate);
}

// Icosphere: 20 * 4^s triangles; s = 3, 5, 6 -> 1280, 20480, 81920.
void BM_MassPropertiesIcosphere(benchmark::State& state) {
  const Mesh mesh = MakeIcosphere(0.05, static_cast<int>(state.range(0)));
  for (auto _ : state) benchmark::DoNotOptimize(CalcMassProperties(mesh, 1000.0));
  SetCounters(state, "triangles", mesh.num_triangles());
}
BENCHMARK(BM_MassPropertiesIcosphere)->ArgName("subdiv")->Arg(3)->Arg(5)->Arg(6);

// Torus: 2 * n * n/4 triangles; n = 46, 142, 448 -> 1058, 10082, 100352.
void BM_MassPropertiesTorus(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  const Mesh mesh = MakeTorus(0.1, 0.03, n, n / 4);
  for (auto _ : state) benchmark::DoNotOptimize(CalcMassProperties(mesh, 1000.0));
  SetCounters(state, "triangles", mesh.num_triangles());
}
BENCHMARK(BM_MassPropertiesTorus)->ArgName("major_segments")->Arg(46)->Arg(142)->Arg(448);

void BM_SignedVolumeTorus(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  const Mesh mesh = MakeTorus(0.1, 0.03, n, n / 4);
  for (auto _ : state) benchmark::DoNotOptimize(CalcSignedVolume(mesh));
  SetCounters(state, "triangles", mesh.num_triangles());
}
BENCHMARK(BM_SignedVolumeTorus)->ArgName("major_segments")->Arg(448);

// Hull of random points in a ball (seeded): 1k and 10k points.
void BM_ConvexHullBallPoints(benchmark::State& state) {
  Rng rng(42);
  std::vector<Eigen::Vector3d> points;
  while (static_cast<int64_t>(points.size()) < state.range(0)) {
    const Eigen::Vector3d p(rng.Uniform(-1, 1), rng.Uniform(-1, 1), rng.Uniform(-1, 1));
    if (p.squaredNorm() <= 1.0) points.push_back(0.05 * p);
  }
  for (auto _ : state) benchmark::DoNotOptimize(CalcConvexHull(points));
  SetCounters(state, "points", static_cast<double>(points.size()));
}
BENCHMARK(BM_ConvexHullBallPoints)->ArgName("points")->Arg(1000)->Arg(10000)->Unit(benchmark::kMicrosecond);

// Hull of a mesh with the facet -> mesh-face map (O(V * P) part included):
// icosphere s = 4 (2562 points, all on the hull) and the mug.
void BM_ConvexHullMesh(benchmark::State& state) {
  const Mesh mesh = state.range(0) == 0 ? MakeIcosphere(0.05, 4) : MakeMug();
  for (auto _ : state) benchmark::DoNotOptimize(CalcConvexHull(mesh));
  SetCounters(state, "points", mesh.num_vertices());
}
BENCHMARK(BM_ConvexHullMesh)->ArgName("mug")->Arg(0)->Arg(1)->Unit(benchmark::kMicrosecond);

}  // namespace
}  // namespace imap::geometry
