// Contact generation alone (thesis alg. 9 and 10): CalcGripper3Contacts with jido's gripper
// on the default scene's objects, CalcMultiFingerContacts with the bench Barrett hand on the
// free-hand bench objects, over every candidate frame the planner makes (default frame
// options). One iteration runs every frame once; us_per_candidate is the CPU time per call.
#include <benchmark/benchmark.h>

#include <numbers>
#include <string>

#include "core/geometry/shapes.h"
#include "core/grasp/grasp_frames.h"
#include "core/grasp/grasp_planner.h"
#include "core/grasp/gripper3.h"
#include "core/grasp/multi_finger.h"
#include "core/grasp/robot_grasp.h"
#include "core/scene/scene_file.h"

namespace imap::grasp {
namespace {

const char* const kSceneObjects[] = {"box", "bottle", "mug", "glass", "book", "banana"};

void BM_Gripper3Contacts(benchmark::State& state) {
  static const auto scene = scene::LoadScene(std::string(IMAP_SOURCE_DIR) + "/deploy/scenes/default.json",
                                             std::string(IMAP_SOURCE_DIR) + "/deploy/models");
  const char* name = kSceneObjects[state.range(0)];
  const scene::SceneState st(*scene);
  const auto target = PrepareSceneGraspTarget(*scene, st, scene->GetObject(name));
  const GraspObject& obj = *target->grasp_object;
  const HandModel hand =
      MakeHandModel(scene->robots()[static_cast<std::size_t>(scene->GetRobot("jido"))].model());
  const std::vector<GraspFrame> frames = GenerateGraspFrames(obj.mesh, obj.mass);
  const ObjectGeometry geom{*obj.caster, obj.extent};
  Gripper3Contacts out;
  int found = 0;
  for (auto _ : state) {
    found = 0;
    for (const GraspFrame& f : frames) {
      found += CalcGripper3Contacts(hand.gripper3, geom, f.X_OG, out) == Gripper3Reject::kNone;
      benchmark::DoNotOptimize(out);
    }
  }
  state.counters["facets"] = obj.mesh.num_triangles();
  state.counters["candidates"] = static_cast<double>(frames.size());
  state.counters["found"] = found;
  state.counters["us_per_candidate"] = benchmark::Counter(
      static_cast<double>(frames.size()) * 1e-6, benchmark::Counter::kIsIterationInvariantRate |
                                                    benchmark::Counter::kInvert);
  state.SetLabel(name);
}
BENCHMARK(BM_Gripper3Contacts)->DenseRange(0, 5)->ArgName("object")->Unit(benchmark::kMicrosecond);

geometry::Mesh FreeHandObject(int which) {
  switch (which) {
    case 0: return geometry::MakeCube(0.06);
    case 1: return geometry::MakeCylinder(0.03, 0.12, 125);
    case 2: return geometry::MakeBottle(0.035, 0.25, 20);
    case 3: return geometry::MakeDrinkingGlass(0.035, 0.15, 20);
    default: return geometry::MakeTorus(0.05, 0.018, 25, 20);
  }
}

// As the planner calls it: per frame, the palm standoffs and then the spreads, with its memo.
void BM_BarrettContacts(benchmark::State& state) {
  const auto obj = MakeGraspObject(FreeHandObject(static_cast<int>(state.range(0))), true);
  const MultiFingerHandModel hand = MakeBarrettHand(0.07, 0.058, 1.0 / 3.0, 2.44, std::numbers::pi, 0.008);
  const std::vector<GraspFrame> frames = GenerateGraspFrames(obj->mesh, obj->mass);
  const ObjectGeometry geom{*obj->caster, obj->extent};
  constexpr int kStandoffs = 4, kSpreads = 3;
  const double finger_length = 0.07 + 0.058;
  MultiFingerContacts out;
  MultiFingerMemo memo;
  int found = 0;
  for (auto _ : state) {
    found = 0;
    for (const GraspFrame& f : frames) {
      for (int j = 0; j < kStandoffs; ++j) {
        for (int k = 0; k < kSpreads; ++k) {
          const double spread = hand.spread_max * k / (kSpreads - 1);
          found += CalcMultiFingerContacts(hand, geom, f.X_OG, spread, out, finger_length * j / kStandoffs, &memo) ==
                   MultiFingerReject::kNone;
          benchmark::DoNotOptimize(out);
        }
      }
    }
  }
  const double candidates = static_cast<double>(frames.size()) * kStandoffs * kSpreads;
  state.counters["facets"] = obj->mesh.num_triangles();
  state.counters["candidates"] = candidates;
  state.counters["found"] = found;
  state.counters["us_per_candidate"] = benchmark::Counter(
      candidates * 1e-6, benchmark::Counter::kIsIterationInvariantRate | benchmark::Counter::kInvert);
}
BENCHMARK(BM_BarrettContacts)->DenseRange(0, 4)->ArgName("object")->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace imap::grasp
