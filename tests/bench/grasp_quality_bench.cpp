// Grasp-quality benchmarks: Ferrari-Canny epsilon by the exact best-first hull search vs a full
// Qhull hull, the force-closure-only test and Li's three-finger test. A fixed pool of random
// grasps (seeded, contacts on spheres / cylinders / boxes) is cycled through.

#include <benchmark/benchmark.h>

#include <vector>

#include "../core/grasp/random_grasps.h"
#include "core/grasp/force_closure.h"
#include "core/grasp/li_force_closure.h"
#include "core/grasp/qhull_epsilon.h"
#include "core/grasp/quality.h"

namespace imap::grasp {
namespace {

struct Pool {
  std::vector<testing::RandomGrasp> grasps;
  std::vector<std::vector<Wrench>> wrenches;
};

const Pool& GetPool(int num_contacts) {
  static Pool pools[9];
  Pool& pool = pools[num_contacts];
  if (pool.grasps.empty()) {
    Rng rng(2024 + num_contacts);
    for (int i = 0; i < 256; ++i) {
      pool.grasps.push_back(testing::MakeRandomGrasp(rng, num_contacts));
      const auto& g = pool.grasps.back();
      pool.wrenches.emplace_back(NumPrimitiveWrenches(num_contacts, g.params));
      CalcPrimitiveWrenches(g.contacts, g.params, pool.wrenches.back());
    }
  }
  return pool;
}

void BM_EpsilonFast(benchmark::State& state) {
  const Pool& pool = GetPool(static_cast<int>(state.range(0)));
  QualityData data;
  std::size_t i = 0;
  for (auto _ : state) {
    const auto& g = pool.grasps[i++ % pool.grasps.size()];
    benchmark::DoNotOptimize(CalcEpsilonQuality(g.contacts, g.params, data));
  }
}
BENCHMARK(BM_EpsilonFast)->Arg(3)->Arg(4)->Arg(6);

// L-infinity: (m + 1)^n Minkowski-sum points (729 for 3 contacts, m = 8).
void BM_EpsilonFastLInf(benchmark::State& state) {
  const Pool& pool = GetPool(static_cast<int>(state.range(0)));
  QualityData data;
  std::size_t i = 0;
  for (auto _ : state) {
    const auto& g = pool.grasps[i++ % pool.grasps.size()];
    benchmark::DoNotOptimize(CalcEpsilonQualityLInf(g.contacts, g.params, data));
  }
}
BENCHMARK(BM_EpsilonFastLInf)->Arg(3)->Unit(benchmark::kMicrosecond);

void BM_EpsilonQhullLInf(benchmark::State& state) {
  const Pool& pool = GetPool(static_cast<int>(state.range(0)));
  std::vector<Wrench> primitive, sums;
  std::size_t i = 0;
  for (auto _ : state) {
    const auto& g = pool.grasps[i++ % pool.grasps.size()];
    CalcLInfWrenchPoints(g.contacts, g.params, primitive, sums);
    benchmark::DoNotOptimize(CalcWrenchHullMarginQhull(sums));
  }
}
BENCHMARK(BM_EpsilonQhullLInf)->Arg(3)->Unit(benchmark::kMillisecond);

void BM_EpsilonQhull(benchmark::State& state) {
  const Pool& pool = GetPool(static_cast<int>(state.range(0)));
  std::size_t i = 0;
  for (auto _ : state) benchmark::DoNotOptimize(CalcWrenchHullMarginQhull(pool.wrenches[i++ % pool.wrenches.size()]));
}
BENCHMARK(BM_EpsilonQhull)->Arg(3)->Arg(4)->Unit(benchmark::kMicrosecond);

void BM_ForceClosureFast(benchmark::State& state) {
  const Pool& pool = GetPool(static_cast<int>(state.range(0)));
  QualityData data;
  std::size_t i = 0;
  for (auto _ : state) {
    const auto& g = pool.grasps[i++ % pool.grasps.size()];
    benchmark::DoNotOptimize(IsForceClosure(g.contacts, g.params, data));
  }
}
BENCHMARK(BM_ForceClosureFast)->Arg(3)->Arg(4);

void BM_ForceClosureLi(benchmark::State& state) {
  const Pool& pool = GetPool(3);
  std::size_t i = 0;
  for (auto _ : state) {
    const auto& g = pool.grasps[i++ % pool.grasps.size()];
    benchmark::DoNotOptimize(IsForceClosureLi(g.contacts, g.params.friction, g.params.num_edges));
  }
}
BENCHMARK(BM_ForceClosureLi);

}  // namespace
}  // namespace imap::grasp
