// Full task planning in the default scene (issue 8): PickPlace (jido, the glass from the
// living-room table to the kitchen table) and HandOver (jido gives the glass to jido2), with the
// robots' warm roadmaps (Visibility-PRM, built once and cached, as imapd keeps them) and cold
// (RRT-Connect for every transit and transfer). Counter median_ms: median over seeds.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <filesystem>
#include <vector>

#include "core/planning/roadmap.h"
#include "core/planning/roadmap_cache.h"
#include "core/scene/scene_file.h"
#include "core/tasks/hand_over.h"
#include "core/tasks/pick_place.h"

namespace imap::tasks {
namespace {

std::shared_ptr<const scene::SceneModel> Scene() {
  static const std::shared_ptr<const scene::SceneModel> scene = [] {
    scene::SceneLoadOptions o;
    o.acm.samples = 3000;
    o.acm.seed = 1;
    o.acm.cache_dir = std::filesystem::temp_directory_path() / "imap-tasks-bench-acm";
    return scene::LoadScene(std::filesystem::path(IMAP_SOURCE_DIR) / "deploy/scenes/default.json",
                            std::filesystem::path(IMAP_SOURCE_DIR) / "deploy/models", o);
  }();
  return scene;
}

/// The warm roadmap of a robot (the daemon's default options), built once per process.
std::shared_ptr<planning::Roadmap> Warm(int robot) {
  static std::vector<std::shared_ptr<planning::Roadmap>> roadmaps(Scene()->robots().size());
  auto& r = roadmaps[static_cast<std::size_t>(robot)];
  if (!r) {
    r = std::make_shared<planning::Roadmap>(Scene(), robot, planning::RoadmapOptions{});
    planning::LoadOrBuildRoadmap(*r, std::filesystem::temp_directory_path() / "imap-tasks-bench-roadmaps");
  }
  return r;
}

MotionOptions Motion(bool warm, int robot) {
  MotionOptions m;
  if (warm) {
    m.planner = planning::PlannerType::kRoadmap;
    m.roadmap = Warm(robot);
  }
  return m;
}

double MedianMs(std::vector<double> v) {
  if (v.empty()) return 0.0;
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2), v.end());
  return v[v.size() / 2] * 1e3;
}

/// arg 0: cold (RRT-Connect), 1: warm roadmap.
void BM_PickPlaceGlassToKitchenTable(benchmark::State& st) {
  const auto scene = Scene();
  const scene::SceneState state(*scene);
  const int r = scene->GetRobot("jido"), o = scene->GetObject("glass");
  PlaceTarget t;
  t.kind = PlaceTarget::Kind::kSupport;
  t.support = *scene->FindSupport("kitchen_table");
  PickPlaceOptions opt;
  opt.motion = Motion(st.range(0) == 1, r);
  opt.time_limit = 60.0;
  std::vector<double> times;
  int failures = 0;
  std::uint64_t seed = 1;
  for (auto _ : st) {
    opt.seed = seed++;
    const PickPlacePlan plan = PlanPickPlace(scene, state, r, o, t, opt);
    failures += !plan.ok();
    times.push_back(plan.planning_time);
  }
  st.counters["median_ms"] = MedianMs(times);
  st.counters["failures"] = failures;
  st.SetLabel(st.range(0) == 1 ? "warm roadmap" : "cold rrt_connect");
}
BENCHMARK(BM_PickPlaceGlassToKitchenTable)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond)->Iterations(5);

void BM_HandOverGlassJidoToJido2(benchmark::State& st) {
  const auto scene = Scene();
  const scene::SceneState state(*scene);
  const int g = scene->GetRobot("jido"), r = scene->GetRobot("jido2"), o = scene->GetObject("glass");
  HandOverOptions opt;
  opt.giver_motion = Motion(st.range(0) == 1, g);
  opt.receiver_motion = Motion(st.range(0) == 1, r);
  opt.time_limit = 120.0;
  std::vector<double> times;
  int failures = 0;
  std::uint64_t seed = 1;
  for (auto _ : st) {
    opt.seed = seed++;
    const HandOverPlan plan = PlanHandOver(scene, state, g, r, o, opt);
    failures += !plan.ok();
    times.push_back(plan.planning_time);
  }
  st.counters["median_ms"] = MedianMs(times);
  st.counters["failures"] = failures;
  st.SetLabel(st.range(0) == 1 ? "warm roadmaps" : "cold rrt_connect");
}
BENCHMARK(BM_HandOverGlassJidoToJido2)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond)->Iterations(5);

}  // namespace
}  // namespace imap::tasks
