// Controller building blocks (thesis ch. 2) in the default scene: stable placements (also of
// the YCB scans in ../shared/data), compatibility, regrasp search and closed-chain exchange
// configurations (jido + jido2).
#include <benchmark/benchmark.h>

#include <filesystem>

#include "core/geometry/mesh_io.h"
#include "core/grasp/robot_grasp.h"
#include "core/scene/scene_file.h"
#include "core/tasks/compatibility.h"
#include "core/tasks/loop_generator.h"
#include "core/tasks/regrasp.h"
#include "core/tasks/stable_placements.h"
#include "test_support.h"

namespace imap::tasks {
namespace {

using Eigen::Isometry3d;
using Eigen::Vector3d;

const scene::SceneModel& Scene() {
  static const std::shared_ptr<const scene::SceneModel> scene = [] {
    scene::SceneLoadOptions o;
    o.acm.samples = 3000;
    o.acm.seed = 1;
    o.acm.cache_dir = std::filesystem::temp_directory_path() / "imap-tasks-bench-acm";
    return scene::LoadScene(std::filesystem::path(IMAP_SOURCE_DIR) / "deploy/scenes/default.json",
                            std::filesystem::path(IMAP_SOURCE_DIR) / "deploy/models", o);
  }();
  return *scene;
}

std::vector<HeldGrasp> Grasps(int robot, int object, int n) {
  const scene::SceneState state(Scene());
  grasp::GraspPlannerOptions opt;
  opt.max_grasps = n;
  const auto res = grasp::PlanRobotGrasps(Scene(), state, robot, object, opt);
  std::vector<HeldGrasp> out;
  for (std::size_t i = 0; i < res.grasps.size(); ++i) {
    out.push_back(MakeHeldGrasp(Scene().robots()[static_cast<std::size_t>(robot)].model(),
                                state.X_WO[static_cast<std::size_t>(object)], res.grasps[i], static_cast<int>(i)));
  }
  return out;
}

void BM_RestingPosesGlass(benchmark::State& st) {
  const auto& mesh = *Scene().objects()[static_cast<std::size_t>(Scene().GetObject("glass"))].mesh;
  for (auto _ : st) benchmark::DoNotOptimize(CalcRestingPoses(mesh));
}
BENCHMARK(BM_RestingPosesGlass)->Unit(benchmark::kMillisecond);

/// CalcRestingPoses on the YCB scan ../shared/data/objects/<name>/nontextured.stl (16k
/// triangles); counters: the scan's triangles and the resting poses found.
void RestingPosesYcb(benchmark::State& st, const char* name) {
  const auto data = ::imap::testing::SharedDataDir();
  const std::filesystem::path file =
      data ? *data / "objects" / name / "nontextured.stl" : std::filesystem::path();
  if (file.empty() || !std::filesystem::is_regular_file(file)) {
    st.SkipWithError("../shared/data not found");
    return;
  }
  const geometry::Mesh mesh = geometry::LoadMesh(file);
  std::size_t poses = 0;
  for (auto _ : st) {
    const std::vector<RestingPose> r = CalcRestingPoses(mesh);
    poses = r.size();
    benchmark::DoNotOptimize(r.data());
  }
  st.counters["triangles"] = static_cast<double>(mesh.triangles.size());
  st.counters["poses"] = static_cast<double>(poses);
}
void BM_RestingPosesYcbCrackerBox(benchmark::State& st) { RestingPosesYcb(st, "ycb_003_cracker_box"); }
BENCHMARK(BM_RestingPosesYcbCrackerBox)->Unit(benchmark::kMillisecond);
void BM_RestingPosesYcbMustardBottle(benchmark::State& st) { RestingPosesYcb(st, "ycb_006_mustard_bottle"); }
BENCHMARK(BM_RestingPosesYcbMustardBottle)->Unit(benchmark::kMillisecond);

void BM_SamplePlacementsGlassKitchenTable(benchmark::State& st) {
  const int o = Scene().GetObject("glass");
  const auto poses = CalcRestingPoses(*Scene().objects()[static_cast<std::size_t>(o)].mesh);
  const scene::SceneState state(Scene());
  scene::CollisionData cd(Scene());
  PlacementOptions opt;
  opt.count = 8;
  for (auto _ : st) {
    benchmark::DoNotOptimize(
        SamplePlacements(Scene(), state, o, *Scene().FindSupport("kitchen_table"), poses, opt, cd));
  }
}
BENCHMARK(BM_SamplePlacementsGlassKitchenTable)->Unit(benchmark::kMillisecond);

void BM_CompatibilityGlass(benchmark::State& st) {
  const int r = Scene().GetRobot("jido");
  const int o = Scene().GetObject("glass");
  const scene::SceneState state(Scene());
  const HeldGrasp g = Grasps(r, o, 1).at(0);
  const auto poses = CalcRestingPoses(*Scene().objects()[static_cast<std::size_t>(o)].mesh);
  const int kitchen = *Scene().FindSupport("kitchen_table");
  int upright = 0;
  for (std::size_t i = 0; i < poses.size(); ++i) {
    if ((poses[i].n_O + Vector3d::UnitZ()).norm() < 1e-9) upright = static_cast<int>(i);
  }
  const ObjectPose pick{state.X_WO[static_cast<std::size_t>(o)], *Scene().FindSupport("living_table")};
  const ObjectPose place{CalcPlacementPose(poses[static_cast<std::size_t>(upright)],
                                           Scene().supports()[static_cast<std::size_t>(kitchen)], 7.2, 1.3, 0.0),
                         kitchen};
  HoldingData data(Scene(), r);
  std::uint64_t seed = 1;
  for (auto _ : st) {
    CompatibilityOptions opt;
    opt.seed = seed++;
    benchmark::DoNotOptimize(CheckCompatibility(Scene(), state, o, g, pick, place, data, opt));
  }
}
BENCHMARK(BM_CompatibilityGlass)->Unit(benchmark::kMillisecond);

/// The regrasp case of the tests: box against the counter's wall, top grasp at the pick only,
/// side grasp at the place only, 4 intermediate placements on the kitchen table.
void BM_RegraspBoxCounter(benchmark::State& st) {
  const int r = Scene().GetRobot("jido");
  const int o = Scene().GetObject("box");
  const scene::SceneState state(Scene());
  const auto poses = CalcRestingPoses(*Scene().objects()[static_cast<std::size_t>(o)].mesh);
  int upright = 0, lying = 0;
  for (std::size_t i = 0; i < poses.size(); ++i) {
    if ((poses[i].n_O + Vector3d::UnitZ()).norm() < 1e-9) upright = static_cast<int>(i);
    if ((poses[i].n_O + Vector3d::UnitX()).norm() < 1e-9) lying = static_cast<int>(i);
  }
  auto box_grasp = [&](const Vector3d& z, const Vector3d& p, int id) {
    HeldGrasp g;
    g.X_OT.linear().col(0) = Vector3d::UnitY().cross(z);
    g.X_OT.linear().col(1) = Vector3d::UnitY();
    g.X_OT.linear().col(2) = z;
    g.X_OT.translation() = p;
    g.id = id;
    g.hand_q.emplace_back(*Scene().robots()[static_cast<std::size_t>(r)].model().FindQ("gripper_joint"), 0.04);
    return g;
  };
  const int counter = *Scene().FindSupport("counter");
  const int kitchen = *Scene().FindSupport("kitchen_table");
  const auto& c = Scene().supports()[static_cast<std::size_t>(counter)];
  RegraspProblem problem;
  problem.object = o;
  problem.grasps = {box_grasp(-Vector3d::UnitZ(), Vector3d(0, 0, 0.075), 0),
                    box_grasp(-Vector3d::UnitX(), Vector3d(0.05, 0, 0), 1)};
  problem.pick = {CalcPlacementPose(poses[static_cast<std::size_t>(upright)], c, 8.90, 2.7, 0.0), counter};
  problem.place = {CalcPlacementPose(poses[static_cast<std::size_t>(lying)], c, 8.885, 3.2, M_PI), counter};
  scene::CollisionData cd(Scene());
  PlacementOptions popt;
  popt.count = 4;
  popt.resting = {upright};
  problem.intermediate = SamplePlacements(Scene(), state, o, kitchen, poses, popt, cd).placements;
  HoldingData data(Scene(), r);
  RegraspOptions opt;
  opt.holding.reach.max_base_samples = 2000;
  int steps = 0;
  for (auto _ : st) {
    const RegraspResult res = PlanRegrasp(Scene(), state, problem, data, opt);
    steps = static_cast<int>(res.steps.size());
    benchmark::DoNotOptimize(res);
  }
  st.counters["steps"] = steps;
}
BENCHMARK(BM_RegraspBoxCounter)->Unit(benchmark::kMillisecond);

void BM_ExchangeConfigurationsJidoJido2(benchmark::State& st) {
  const scene::SceneState state(Scene());
  const int o = Scene().GetObject("box");
  LoopProblem p;
  p.object = o;
  p.robot_a = Scene().GetRobot("jido");
  p.robot_b = Scene().GetRobot("jido2");
  const auto ga = Grasps(p.robot_a, o, 6);
  const auto gb = Grasps(p.robot_b, o, 6);
  double best = -1;
  for (const auto& a : ga) {
    for (const auto& b : gb) {
      const double d = (a.X_OT.translation() - b.X_OT.translation()).norm();
      if (d > best) {
        best = d;
        p.grasp_a = a;
        p.grasp_b = b;
      }
    }
  }
  p.xy_lower = {2.0, 1.2};
  p.xy_upper = {4.5, 2.8};
  p.R_upright = state.X_WO[static_cast<std::size_t>(o)].linear();
  HoldingData da(Scene(), p.robot_a), db(Scene(), p.robot_b);
  LoopOptions opt;
  opt.count = static_cast<int>(st.range(0));
  std::uint64_t seed = 1;
  for (auto _ : st) {
    opt.seed = seed++;
    benchmark::DoNotOptimize(SampleExchangeConfigurations(Scene(), state, p, da, db, opt));
  }
}
BENCHMARK(BM_ExchangeConfigurationsJidoJido2)->Arg(1)->Arg(8)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace imap::tasks
