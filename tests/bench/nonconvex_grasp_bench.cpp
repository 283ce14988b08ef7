// Thesis tables 5.2 / 5.3: grasps with decomposition — cut time (one ACD of the object), grasp
// time (the non-convex planner, alg. 15, to the first grasp) and total; and double grasps (alg. 16).
#include <benchmark/benchmark.h>

#include <chrono>

#include "core/geometry/shapes.h"
#include "core/grasp/nonconvex_planner.h"

namespace imap::grasp {
namespace {

geometry::Mesh Object(int which) {
  switch (which) {
    case 0: return geometry::MakeBottle(0.035, 0.25, 24);
    case 1: return geometry::MakeMug(0.04, 0.1, 0.005, 32);
    default: return geometry::MakeDrinkingGlass(0.035, 0.15, 32);
  }
}
const char* kNames[] = {"bottle", "mug", "glass"};

HandModel SmallGripper() {  // narrower than the bottle's body and the mug's
  HandModel h;
  h.type = EndEffectorType::kGripper3;
  h.gripper3.tip_radius = 0.008;
  h.gripper3.tip_spacing = 0.02;
  h.gripper3.max_opening = 0.05;
  h.gripper3_body.finger_length = 0.06;
  return h;
}

decomposition::DecompositionOptions Acd() {
  decomposition::DecompositionOptions d;
  d.acd.lambda = 0.01;
  return d;
}

void BM_NonConvexGrasp(benchmark::State& state) {
  const int which = static_cast<int>(state.range(0));
  const auto whole = MakeGraspObject(Object(which), true);
  NonConvexOptions opt;
  opt.grasp.max_grasps = 1;
  opt.grasp.frames.displacement_steps = 0;
  double cut_ms = 0, grasp_ms = 0;
  NonConvexGraspResult r;
  decomposition::DecompositionResult dec;
  for (auto _ : state) {
    const auto t0 = std::chrono::steady_clock::now();
    dec = decomposition::Decompose(whole->mesh, Acd());
    const auto t1 = std::chrono::steady_clock::now();
    r = PlanNonConvexGrasps(*whole, dec, SmallGripper(), opt, nullptr);
    const auto t2 = std::chrono::steady_clock::now();
    cut_ms += std::chrono::duration<double, std::milli>(t1 - t0).count();
    grasp_ms += std::chrono::duration<double, std::milli>(t2 - t1).count();
  }
  const double n = static_cast<double>(state.iterations());
  state.counters["facets"] = whole->mesh.num_triangles();
  state.counters["parts"] = static_cast<double>(dec.parts.size());
  state.counters["cut_ms"] = cut_ms / n;
  state.counters["grasp_ms"] = grasp_ms / n;
  state.counters["found"] = static_cast<double>(r.grasps.size());
  state.counters["components_tried"] = static_cast<double>(r.attempts.size());
  state.counters["best_quality"] = r.grasps.empty() ? 0.0 : r.grasps[0].quality.epsilon;
  state.SetLabel(kNames[which]);
}
BENCHMARK(BM_NonConvexGrasp)->DenseRange(0, 2)->ArgName("object")->Unit(benchmark::kMillisecond);

void BM_DoubleGrasp(benchmark::State& state) {
  const int which = static_cast<int>(state.range(0));
  const auto whole = MakeGraspObject(Object(which), true);
  const auto dec = decomposition::Decompose(whole->mesh, Acd());
  HandModel hand = SmallGripper();
  hand.gripper3.max_opening = 0.09;
  DoubleGraspResult r;
  for (auto _ : state) {
    r = PlanDoubleGrasps(*whole, dec, hand, hand, {}, nullptr);
    benchmark::DoNotOptimize(r.tries);
  }
  state.counters["found"] = r.grasp ? 1 : 0;
  state.counters["tries"] = r.tries;
  state.counters["pairs_checked"] = r.pairs_checked;
  state.SetLabel(kNames[which]);
}
BENCHMARK(BM_DoubleGrasp)->DenseRange(0, 2)->ArgName("object")->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace imap::grasp
