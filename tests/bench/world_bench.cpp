// Scene edits and planning in an edited world (issue: the caller's world). Targets: an
// UpdateScene of one object < 1 ms (ApplySceneEdits, what the handler does besides decoding:
// the next scene version and its world warnings); a warm PlanPath after a move_object within
// 2x of one in an unchanged world.

#include <benchmark/benchmark.h>

#include <filesystem>
#include <ompl/util/Console.h>
#include <random>

// test_support.h trips -Wrange-loop-construct on GCC 12 (reported to the lead).
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wrange-loop-construct"
#include "test_support.h"
#pragma GCC diagnostic pop

#include "core/planning/motion_planner.h"
#include "core/planning/roadmap_cache.h"
#include "core/scene/collision_checker.h"
#include "core/scene/scene_file.h"
#include "server/dispatcher.h"
#include "server/roadmaps.h"
#include "server/scene_edits.h"
#include "server/server_state.h"
#include "server/worker_pool.h"

namespace {

namespace scene = imap::scene;
namespace planning = imap::planning;
namespace server = imap::server;
namespace protocol = imap::protocol;

std::shared_ptr<const scene::SceneModel> Default() {
  static const auto s = [] {
    ompl::msg::setLogLevel(ompl::msg::LOG_WARN);
    const std::filesystem::path src = imap::testing::SourceDir();
    return scene::LoadScene(src / "deploy/scenes/default.json", src / "deploy/models");
  }();
  return s;
}

/// jido's warm roadmap of the default scene (built once, cached on disk), pre-validated in the
/// start world as the daemon does.
std::shared_ptr<planning::Roadmap> Warm() {
  static const std::filesystem::path dir = std::filesystem::temp_directory_path() / "imap-world-bench";
  auto r = std::make_shared<planning::Roadmap>(Default(), 0, planning::RoadmapOptions{});
  planning::LoadOrBuildRoadmap(*r, dir);
  planning::PrevalidateRoadmap(*r);
  return r;
}

/// The default scene as the server holds it, its roadmaps following edits (no build of its own).
struct Server {
  Server() : pool(1, 16), state(server::ServerConfig{}, pool, dispatcher) {
    auto loaded = std::make_shared<server::LoadedScene>();
    loaded->name = Default()->name();
    loaded->model = Default();
    loaded->world = std::make_shared<const scene::SceneState>(*Default());
    server::RoadmapConfig none;
    none.enabled = false;
    loaded->roadmaps = std::make_shared<server::SceneRoadmaps>(Default(), none);
    current = loaded;
  }
  server::Dispatcher dispatcher;
  server::WorkerPool pool;
  server::ServerState state;
  std::shared_ptr<const server::LoadedScene> current;
};

protocol::SceneEdit Edit(int kind, int i) {
  protocol::SceneEdit e;
  const double x = 1.0 + 0.001 * (i % 500), y = 2.1;
  switch (kind) {
    case 0:  // move the glass on the living table
      e.op = protocol::SceneEdit::Op::kMoveObject;
      e.name = "glass";
      e.pose = protocol::Pose{{x, y, 0.75}, {}};
      break;
    case 1:  // one robot's configuration
      e.op = protocol::SceneEdit::Op::kSetConfiguration;
      e.robot = "jido";
      e.configuration = {{"base_x", 0.5 + 0.001 * (i % 500)}};
      break;
    default:  // a new box object (a new scene model; the roadmaps follow it)
      e.op = protocol::SceneEdit::Op::kAddObject;
      e.name = "box" + std::to_string(i);
      e.object = protocol::ObjectSpec{};
      e.object->kind = protocol::ObjectSpec::Kind::kShape;
      e.object->shape = "box";
      e.pose = protocol::Pose{{x, 1.8, 0.8}, {}};
      break;
  }
  return e;
}

/// ApplySceneEdits of one edit on the default scene, warnings of the whole world included.
void BM_UpdateSceneOneObject(benchmark::State& st) {
  Server s;
  const int kind = static_cast<int>(st.range(0));
  int i = 0;
  bool rebuild = false;
  std::vector<scene::WorldWarning> warnings;
  for (auto _ : st) {
    auto next = server::ApplySceneEdits(s.current, {Edit(kind, i++)}, s.state, {}, &rebuild, &warnings);
    benchmark::DoNotOptimize(next);
    if (kind == 2) {
      st.PauseTiming();
      next.reset();  // keep the scene at its size: each iteration adds one box to the original
      st.ResumeTiming();
    }
  }
  st.SetLabel(kind == 0 ? "move_object" : kind == 1 ? "set_configuration" : "add_object (box)");
}
BENCHMARK(BM_UpdateSceneOneObject)->Arg(0)->Arg(1)->Arg(2)->Unit(benchmark::kMicrosecond);

/// The world checks alone (CheckWorld over the default scene: 3 robots, 7 objects).
void BM_CheckWorld(benchmark::State& st) {
  const scene::SceneState world(*Default());
  for (auto _ : st) benchmark::DoNotOptimize(scene::CheckWorld(*Default(), world));
}
BENCHMARK(BM_CheckWorld)->Unit(benchmark::kMicrosecond);

/// Warm transit queries of jido (start pose to a base pose across the flat, in turn), in the
/// start world (arg 0) or after a move of the glass to a new place on the living table before
/// every query (arg 1: each query in a world the roadmap has not seen), or between two poses
/// (arg 2: worlds the roadmap has seen).
void BM_WarmPlanPathAfterMove(benchmark::State& st) {
  const bool move = st.range(0) == 1;
  const auto roadmap = Warm();
  const auto s = Default();
  const Eigen::VectorXd q0 = s->robots()[0].q_start;
  const double goals[][2] = {{6.0, 1.0}, {3.5, 1.0}, {4.0, 3.2}, {7.8, 2.2}};
  const int glass = s->GetObject("glass");
  std::size_t k = 0;
  std::vector<double> ms;
  int failures = 0;
  for (auto _ : st) {
    auto world = std::make_shared<scene::SceneState>(*s);
    if (move) world->X_WO[static_cast<std::size_t>(glass)].translation().x() = 1.0 + 0.0007 * static_cast<double>(k % 900);
    if (st.range(0) == 2) world->X_WO[static_cast<std::size_t>(glass)].translation().x() = k % 2 == 0 ? 1.1 : 1.2;
    planning::PathRequest r;
    r.scene = s;
    r.robot = 0;
    r.state = world;
    r.start = q0;
    r.goal = q0;
    r.goal[0] = goals[k % 4][0];
    r.goal[1] = goals[k % 4][1];
    r.planner = planning::PlannerType::kRoadmap;
    r.roadmap = roadmap;
    r.feed_back = false;
    r.seed = k;
    const planning::PathResult res = planning::PlanPath(r);
    failures += !res.ok();
    ms.push_back(1e3 * res.planning_time);
    ++k;
  }
  std::sort(ms.begin(), ms.end());
  st.counters["median_ms"] = ms.empty() ? 0.0 : ms[ms.size() / 2];
  st.counters["failures"] = failures;
  st.SetLabel(st.range(0) == 2 ? "glass between two poses" : move ? "glass moved before each query" : "unchanged world");
}
BENCHMARK(BM_WarmPlanPathAfterMove)->Arg(0)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->Iterations(200);

}  // namespace
