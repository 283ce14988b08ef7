// SplitMeshByPlane on icospheres and tori of ~1k to ~100k triangles, oblique
// plane through the centre. Reports time per split and the triangle count.

#include <benchmark/benchmark.h>

#include "core/geometry/plane_split.h"
#include "core/geometry/shapes.h"

namespace imap::geometry {
namespace {

const Plane kPlane = Plane::Through(Eigen::Vector3d::Zero(), Eigen::Vector3d(0.3, 0.5, 0.8));

void Run(benchmark::State& state, const Mesh& mesh) {
  for (auto _ : state) {
    PlaneSplitResult r = SplitMeshByPlane(mesh, kPlane);
    benchmark::DoNotOptimize(r.below.triangles.data());
    benchmark::DoNotOptimize(r.above.triangles.data());
  }
  state.counters["triangles"] = mesh.num_triangles();
}

/// Same, reusing one result (what a decomposition loop does): no page faults for the halves.
void RunReused(benchmark::State& state, const Mesh& mesh) {
  PlaneSplitResult r;
  for (auto _ : state) {
    SplitMeshByPlane(mesh, kPlane, {}, r);
    benchmark::DoNotOptimize(r.below.triangles.data());
  }
  state.counters["triangles"] = mesh.num_triangles();
}

// Subdivisions 3..6: 1280, 5120, 20480, 81920 triangles.
void BM_PlaneSplitIcosphere(benchmark::State& state) {
  const Mesh mesh = MakeIcosphere(0.05, static_cast<int>(state.range(0)));
  Run(state, mesh);
}
BENCHMARK(BM_PlaneSplitIcosphere)->DenseRange(3, 6)->Unit(benchmark::kMicrosecond);

// (major, minor) segments: 1024, 5120, 10000, 102400 triangles.
void BM_PlaneSplitTorus(benchmark::State& state) {
  const Mesh mesh = MakeTorus(0.1, 0.03, static_cast<int>(state.range(0)), static_cast<int>(state.range(1)));
  Run(state, mesh);
}
void BM_PlaneSplitTorusReusedResult(benchmark::State& state) {
  const Mesh mesh = MakeTorus(0.1, 0.03, static_cast<int>(state.range(0)), static_cast<int>(state.range(1)));
  RunReused(state, mesh);
}
BENCHMARK(BM_PlaneSplitTorusReusedResult)->Args({64, 40})->Args({320, 160})->Unit(benchmark::kMicrosecond);

BENCHMARK(BM_PlaneSplitTorus)
    ->Args({32, 16})
    ->Args({64, 40})
    ->Args({100, 50})
    ->Args({320, 160})
    ->Unit(benchmark::kMicrosecond);

}  // namespace
}  // namespace imap::geometry
