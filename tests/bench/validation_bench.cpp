// ValidateMesh (one sort of 3F half-edges, O(F log F)) and LoadMesh throughput, on
// procedural tori and on a 16k-triangle YCB scan when ../shared/data is present.

#include <benchmark/benchmark.h>

#include <string>

#include "core/geometry/mesh_io.h"
#include "core/geometry/shapes.h"
#include "core/geometry/validation.h"
#include "test_support.h"

namespace imap::geometry {
namespace {

void SetTriangles(benchmark::State& state, const Mesh& mesh) {
  state.counters["triangles"] = mesh.num_triangles();
  state.counters["triangles_rate"] =
      benchmark::Counter(mesh.num_triangles(), benchmark::Counter::kIsIterationInvariantRate);
}

// Torus: 2 * n * n/4 triangles; n = 64, 181, 448 -> 2048, 16290, 100352.
void BM_ValidateMeshTorus(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  const Mesh mesh = MakeTorus(0.1, 0.03, n, n / 4);
  for (auto _ : state) benchmark::DoNotOptimize(ValidateMesh(mesh));
  SetTriangles(state, mesh);
}
BENCHMARK(BM_ValidateMeshTorus)->ArgName("major_segments")->Arg(64)->Arg(181)->Arg(448)->Unit(benchmark::kMillisecond);

std::string YcbMug() {
  const auto data = ::imap::testing::SharedDataDir();
  return data ? (*data / "objects/ycb_025_mug/nontextured.stl").string() : std::string();
}

void BM_ValidateMeshYcbMug(benchmark::State& state) {
  const std::string file = YcbMug();
  if (file.empty()) {
    state.SkipWithError("../shared/data not found");
    return;
  }
  const Mesh mesh = LoadMesh(file);
  for (auto _ : state) benchmark::DoNotOptimize(ValidateMesh(mesh));
  SetTriangles(state, mesh);
}
BENCHMARK(BM_ValidateMeshYcbMug)->Unit(benchmark::kMillisecond);

void BM_LoadMeshYcbMugStl(benchmark::State& state) {
  const std::string file = YcbMug();
  if (file.empty()) {
    state.SkipWithError("../shared/data not found");
    return;
  }
  int triangles = 0;
  for (auto _ : state) {
    const Mesh mesh = LoadMesh(file);
    triangles = mesh.num_triangles();
    benchmark::DoNotOptimize(mesh.vertices.data());
  }
  state.counters["triangles"] = triangles;
}
BENCHMARK(BM_LoadMeshYcbMugStl)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace imap::geometry
