// Collision benchmarks in the default scene. Goal (issue 3): one full-robot check < 30 us.

#include <benchmark/benchmark.h>

#include <vector>

// test_support.h trips -Wrange-loop-construct on GCC 12 (reported to the lead).
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wrange-loop-construct"
#include "test_support.h"
#pragma GCC diagnostic pop

#include "core/common/rng.h"
#include "core/scene/collision_checker.h"
#include "core/scene/scene_file.h"

namespace {

using namespace imap::scene;

std::shared_ptr<const SceneModel> Default() {
  static const auto scene = [] {
    const std::filesystem::path src = imap::testing::SourceDir();
    return LoadScene(src / "deploy/scenes/default.json", src / "deploy/models");
  }();
  return scene;
}

/// Random jido configurations in the living room (about a third collide).
std::vector<Eigen::VectorXd> Configurations(const SceneModel& scene, int robot, int n) {
  const imap::robot::RobotModel& m = scene.robots()[static_cast<std::size_t>(robot)].model();
  imap::Rng rng(5);
  std::vector<Eigen::VectorXd> out;
  for (int k = 0; k < n; ++k) {
    Eigen::VectorXd q = scene.robots()[static_cast<std::size_t>(robot)].q_start;
    q[0] = rng.Uniform(0.5, 4.5);
    q[1] = rng.Uniform(0.5, 3.5);
    q[2] = rng.Uniform(-M_PI, M_PI);
    for (int i = 3; i < m.num_q(); ++i) q[i] = rng.Uniform(m.q_lower()[i], m.q_upper()[i]);
    out.push_back(q);
  }
  return out;
}

void BM_FullCollisionCheckJidoStart(benchmark::State& state) {
  const auto scene = Default();
  const SceneState s(*scene);
  CollisionData data(*scene);
  const int jido = scene->GetRobot("jido");
  const Eigen::VectorXd q = s.q[static_cast<std::size_t>(jido)];
  for (auto _ : state) benchmark::DoNotOptimize(IsInCollision(*scene, s, jido, q, data));
}
BENCHMARK(BM_FullCollisionCheckJidoStart);

void BM_FullCollisionCheckJidoRandom(benchmark::State& state) {
  const auto scene = Default();
  const SceneState s(*scene);
  CollisionData data(*scene);
  const int jido = scene->GetRobot("jido");
  const auto qs = Configurations(*scene, jido, 256);
  std::size_t i = 0;
  long hits = 0;
  for (auto _ : state) hits += IsInCollision(*scene, s, jido, qs[i++ & 255], data);
  state.counters["in_collision"] = benchmark::Counter(static_cast<double>(hits), benchmark::Counter::kAvgIterations);
}
BENCHMARK(BM_FullCollisionCheckJidoRandom);

void BM_ClearanceJidoStart(benchmark::State& state) {
  const auto scene = Default();
  const SceneState s(*scene);
  CollisionData data(*scene);
  const int jido = scene->GetRobot("jido");
  const Eigen::VectorXd q = s.q[static_cast<std::size_t>(jido)];
  for (auto _ : state) benchmark::DoNotOptimize(CalcClearance(*scene, s, jido, q, data).distance);
}
BENCHMARK(BM_ClearanceJidoStart);

}  // namespace
