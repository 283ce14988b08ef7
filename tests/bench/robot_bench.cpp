// Kinematics benchmarks: FK of every link, analytic IK (all solutions), numeric IK.
// Goal (issue 3): analytic IK < 5 us.

#include <benchmark/benchmark.h>

#include <vector>

// test_support.h trips -Wrange-loop-construct on GCC 12 (reported to the lead).
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wrange-loop-construct"
#include "test_support.h"
#pragma GCC diagnostic pop

#include "core/common/rng.h"
#include "core/robot/ik_analytic.h"
#include "core/robot/ik_numeric.h"
#include "core/robot/kinematics.h"
#include "core/robot/robot_loader.h"

namespace {

using namespace imap::robot;

std::filesystem::path RobotsDir() { return imap::testing::SourceDir() / "deploy/models/robots"; }

std::shared_ptr<const RobotModel> Bundled(const std::string& name) {
  return LoadRobot(RobotsDir() / (name + ".json"), PackageMap{RobotsDir(), {}});
}

std::vector<Eigen::VectorXd> RandomConfigurations(const RobotModel& m, int n, std::uint64_t seed) {
  imap::Rng rng(seed);
  std::vector<Eigen::VectorXd> out;
  for (int k = 0; k < n; ++k) {
    Eigen::VectorXd q(m.num_q());
    for (int i = 0; i < m.num_q(); ++i) {
      const double lo = std::isfinite(m.q_lower()[i]) ? m.q_lower()[i] : -M_PI;
      const double hi = std::isfinite(m.q_upper()[i]) ? m.q_upper()[i] : M_PI;
      q[i] = rng.Uniform(lo, hi);
    }
    out.push_back(q);
  }
  return out;
}

void BM_ForwardKinematicsJido(benchmark::State& state) {
  const auto m = Bundled("jido");
  RobotData data(*m);
  const auto qs = RandomConfigurations(*m, 256, 1);
  std::size_t i = 0;
  for (auto _ : state) {
    CalcForwardKinematics(*m, qs[i++ & 255], data);
    benchmark::DoNotOptimize(data.X_WL.back());
  }
}
BENCHMARK(BM_ForwardKinematicsJido);

void BM_ForwardKinematicsHuman(benchmark::State& state) {
  const auto m = Bundled("human");
  RobotData data(*m);
  const auto qs = RandomConfigurations(*m, 256, 1);
  std::size_t i = 0;
  for (auto _ : state) {
    CalcForwardKinematics(*m, qs[i++ & 255], data);
    benchmark::DoNotOptimize(data.X_WL.back());
  }
}
BENCHMARK(BM_ForwardKinematicsHuman);

void BM_AnalyticIkAllSolutions(benchmark::State& state) {
  const auto m = Bundled("jido");
  const SphericalWristIk ik(*m);
  const auto qs = RandomConfigurations(*m, 256, 2);
  std::vector<Eigen::Isometry3d> poses;
  for (const auto& q : qs) {
    Vector6d a;
    for (int j = 0; j < 6; ++j) a[j] = q[ik.q_indices()[static_cast<std::size_t>(j)]];
    poses.push_back(ik.CalcToolPose(a));
  }
  IkSolutions sols;
  std::size_t i = 0;
  long total = 0;
  for (auto _ : state) {
    total += ik.Solve(poses[i++ & 255], sols);
    benchmark::DoNotOptimize(sols.q[0]);
  }
  state.counters["solutions"] = benchmark::Counter(static_cast<double>(total), benchmark::Counter::kAvgIterations);
}
BENCHMARK(BM_AnalyticIkAllSolutions);

void BM_NumericIkHumanArm(benchmark::State& state) {
  const auto m = Bundled("human");
  const IkChain chain = MakeArmChain(*m);
  RobotData data(*m);
  const auto qs = RandomConfigurations(*m, 64, 3);
  std::vector<Eigen::Isometry3d> targets;
  for (const auto& q : qs) {
    CalcForwardKinematics(*m, q, data);
    targets.push_back(CalcToolPose(*m, data));
  }
  imap::Rng rng(4);
  std::size_t i = 0;
  long solved = 0;
  for (auto _ : state) {
    // Seed: the target's own base and hand, the arm at mid-range.
    Eigen::VectorXd q = qs[i & 63];
    for (int k : chain.q_indices) q[k] = 0.5 * (m->q_lower()[k] + m->q_upper()[k]);
    solved += SolveIkNumeric(*m, chain, targets[i++ & 63], q, data, rng).solved;
  }
  state.counters["solved"] = benchmark::Counter(static_cast<double>(solved), benchmark::Counter::kAvgIterations);
}
BENCHMARK(BM_NumericIkHumanArm);

}  // namespace
