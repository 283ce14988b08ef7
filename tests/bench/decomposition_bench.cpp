// Decomposition benchmarks in the style of thesis tables 5.2 / 5.3 (bottle ~80 facets,
// mug ~499, glass ~2750) plus 10k- and 100k-triangle meshes. Counters: parts, cuts,
// max concavity [m], triangles.
#include <benchmark/benchmark.h>

#include "core/decomposition/acd.h"
#include "core/decomposition/exact.h"
#include "core/decomposition/iad.h"
#include "core/geometry/shapes.h"

namespace {

using imap::geometry::Mesh;
namespace d = imap::decomposition;

// Procedural objects of about the thesis's sizes (segments chosen for the facet count).
Mesh Object(int id) {
  switch (id) {
    case 0: return imap::geometry::MakeBottle(0.035, 0.25, 8);        // 192 facets (8 segments is the least that looks like a bottle)
    case 1: return imap::geometry::MakeMug(0.04, 0.1, 0.005, 20);      // 616 facets (fewest segments the handle allows)
    case 2: return imap::geometry::MakeDrinkingGlass(0.035, 0.15, 46);  // ~2760 facets
    case 3: return imap::geometry::MakeMug(0.04, 0.1, 0.005, 100);      // ~10k facets
    default: return imap::geometry::MakeMug(0.04, 0.1, 0.005, 312);    // ~100k facets
  }
}

const char* kNames[] = {"bottle", "mug", "glass", "mug10k", "mug100k"};

void Report(benchmark::State& state, const Mesh& mesh, const d::DecompositionResult& r) {
  state.counters["tris"] = mesh.num_triangles();
  state.counters["parts"] = static_cast<double>(r.parts.size());
  state.counters["cuts"] = r.stats.cuts;
  state.counters["max_conc_mm"] = 1e3 * r.stats.max_concavity;
  state.SetLabel(kNames[state.range(0)]);
}

void BM_DecomposeAcd(benchmark::State& state) {
  const Mesh mesh = Object(static_cast<int>(state.range(0)));
  d::AcdOptions o;
  o.lambda = 0.05;
  d::DecompositionResult r;
  for (auto _ : state) {
    r = d::DecomposeApproximateConvex(mesh, o);
    benchmark::DoNotOptimize(r.parts.data());
  }
  Report(state, mesh, r);
}
BENCHMARK(BM_DecomposeAcd)->DenseRange(0, 4)->Unit(benchmark::kMillisecond);

void BM_DecomposeIad(benchmark::State& state) {
  const Mesh mesh = Object(static_cast<int>(state.range(0)));
  d::DecompositionResult r;
  for (auto _ : state) {
    r = d::DecomposeInertialAxes(mesh);
    benchmark::DoNotOptimize(r.parts.data());
  }
  Report(state, mesh, r);
}
BENCHMARK(BM_DecomposeIad)->DenseRange(0, 4)->Unit(benchmark::kMillisecond);

void BM_DecomposeExact(benchmark::State& state) {
  const Mesh mesh = Object(static_cast<int>(state.range(0)));
  d::DecompositionResult r;
  for (auto _ : state) {
    r = d::DecomposeExact(mesh);
    benchmark::DoNotOptimize(r.parts.data());
  }
  Report(state, mesh, r);
}
BENCHMARK(BM_DecomposeExact)->DenseRange(0, 1)->Unit(benchmark::kMillisecond)->Iterations(1);

}  // namespace
