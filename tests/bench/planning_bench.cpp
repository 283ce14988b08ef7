// Motion planning benchmarks in the default scene (issue 6): a warm-roadmap query vs a cold
// RRT-Connect solve on the same transit problems (jido, 9-D: base + arm, and base only), and
// roadmap build time and size for PRM vs Visibility-PRM. Goal: warm queries < 1 ms median,
// >= 10x faster. Three warm regimes: the first query on a roadmap just loaded (nothing of the
// world verified yet), a chain of new random queries on one roadmap (the daemon's steady
// state), and repeated queries (everything memoised).

#include <benchmark/benchmark.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <ompl/util/Console.h>
#include <vector>

// test_support.h trips -Wrange-loop-construct on GCC 12 (reported to the lead).
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wrange-loop-construct"
#include "test_support.h"
#pragma GCC diagnostic pop

#include "core/planning/motion_planner.h"
#include "core/planning/roadmap_cache.h"
#include "core/scene/collision_checker.h"
#include "core/scene/scene_file.h"

namespace {

using namespace imap::planning;
namespace scene = imap::scene;

std::shared_ptr<const scene::SceneModel> Default() {
  static const auto s = [] {
    ompl::msg::setLogLevel(ompl::msg::LOG_WARN);
    const std::filesystem::path src = imap::testing::SourceDir();
    return scene::LoadScene(src / "deploy/scenes/default.json", src / "deploy/models");
  }();
  return s;
}

/// Transit problems: from jido's start pose to base poses around the flat (valid ones only).
const std::vector<std::pair<Eigen::VectorXd, Eigen::VectorXd>>& Problems() {
  static const auto problems = [] {
    const auto s = Default();
    const Eigen::VectorXd q0 = s->robots()[0].q_start;
    const double goals[][3] = {{6.0, 1.0, 0.0}, {5.8, 0.7, 0.3}, {3.5, 1.0, 3.1}, {1.0, 1.0, 1.57},
                               {4.0, 3.2, 0.0}, {0.8, 3.0, -1.0}, {7.8, 2.2, 1.57}, {2.2, 0.6, 0.0}};
    scene::CollisionData data(*s);
    const scene::SceneState st(*s);
    std::vector<std::pair<Eigen::VectorXd, Eigen::VectorXd>> out;
    for (const auto& g : goals) {
      Eigen::VectorXd q = q0;
      q[0] = g[0];
      q[1] = g[1];
      q[2] = g[2];
      if (!scene::IsInCollision(*s, st, 0, q, data)) out.emplace_back(q0, q);
    }
    // Also between the goals, in both directions.
    const std::size_t n = out.size();
    for (std::size_t i = 0; i + 1 < n; ++i) out.emplace_back(out[i].second, out[i + 1].second);
    return out;
  }();
  return problems;
}

/// With IMAP_BENCH_VERBOSE set, one line per query on stderr (problem, ms, checks).
void Trace(const char* name, std::size_t k, const PathResult& res) {
  static const bool verbose = std::getenv("IMAP_BENCH_VERBOSE") != nullptr;
  if (verbose)
    std::fprintf(stderr, "%s k=%zu ms=%.4f checks=%ld length=%.3f\n", name, k, res.planning_time * 1e3,
                 res.collision_checks, res.length);
}

/// Median of per-query wall times [ms].
double MedianMs(std::vector<double> v) {
  if (v.empty()) return 0.0;
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2), v.end());
  return v[v.size() / 2] * 1e3;
}

/// The counters of a series of queries: failures, roadmap fallbacks, collision checks and path
/// length per query, median planning time; each query traced (Trace) as `name`.
struct QueryTally {
  QueryTally(const char* trace_name, bool report_fallbacks) : name(trace_name), roadmap(report_fallbacks) {}
  const char* name;
  bool roadmap;  // report the fallbacks to RRT-Connect
  int failures = 0, fallbacks = 0;
  double checks = 0, length = 0;
  std::vector<double> times;
  void Add(std::size_t k, const PathResult& res) {
    failures += !res.ok();
    fallbacks += res.ok() && res.solved_by != PlannerType::kRoadmap;
    checks += static_cast<double>(res.collision_checks);
    length += res.length;
    times.push_back(res.planning_time);
    Trace(name, k, res);
  }
  void Report(benchmark::State& state) const {
    const double n = static_cast<double>(std::max<std::size_t>(times.size(), 1));
    if (roadmap) state.counters["fallbacks"] = fallbacks;
    state.counters["failures"] = failures;
    state.counters["checks_per_query"] = checks / n;
    state.counters["mean_length"] = length / n;
    state.counters["median_ms"] = MedianMs(times);
  }
};

/// arg 0: whole-robot roadmap (base + arm, 9-D); arg 1: base-only roadmap with the arm in its
/// travel pose (the start configuration's), for transit between travel poses.
RoadmapOptions WarmOptions(int which = 0) {
  RoadmapOptions o;
  o.space.plan_arm = which == 0;
  o.kind = RoadmapKind::kVisibilityPrm;
  o.vis_prm.max_failures = 100;
  o.seed = 1;
  return o;
}

/// The warm roadmap, built once and cached on disk; each call returns a fresh copy.
std::shared_ptr<Roadmap> LoadWarm(int which) {
  static const std::filesystem::path dir = std::filesystem::temp_directory_path() / "imap-planning-bench";
  auto r = std::make_shared<Roadmap>(Default(), 0, WarmOptions(which));
  LoadOrBuildRoadmap(*r, dir);
  return r;
}

PathRequest Request(const std::pair<Eigen::VectorXd, Eigen::VectorXd>& p, PlannerType type, std::uint64_t seed,
                    int which = 0) {
  PathRequest r;
  r.space.plan_arm = which == 0;
  r.scene = Default();
  r.robot = 0;
  r.start = p.first;
  r.goal = p.second;
  r.planner = type;
  r.seed = seed;
  r.time_limit = 10.0;
  return r;
}

void BM_ColdRrtConnect(benchmark::State& state) {
  const auto& problems = Problems();
  const int which = static_cast<int>(state.range(0));
  std::size_t k = 0;
  QueryTally tally("cold", false);
  for (auto _ : state) {
    tally.Add(k % problems.size(), PlanPath(Request(problems[k % problems.size()], PlannerType::kRrtConnect, k, which)));
    ++k;
  }
  tally.Report(state);
  state.counters["problems"] = static_cast<double>(problems.size());
  state.SetLabel(which == 0 ? "base+arm" : "base only");
}
BENCHMARK(BM_ColdRrtConnect)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond)->Iterations(30);

/// Each problem asked once on a fresh copy of the warm roadmap: connecting start and goal and
/// re-validating edges against the movable objects and other robots is all paid.
/// arg 0 as WarmOptions; arg 1: 1 = the default 40 shortcut attempts, 0 = no shortcutting
/// (the roadmap path as found by the lazy search); arg 2: 1 = the roadmap pre-validated against
/// the scene's start world first (PrevalidateRoadmap, what the daemon does in the background
/// after a load), so the query only connects its start and goal and shortcuts.
void BM_WarmRoadmapFirstQuery(benchmark::State& state) {
  const auto& problems = Problems();
  const int which = static_cast<int>(state.range(0));
  const bool simplify = state.range(1) != 0;
  const bool prevalidate = state.range(2) != 0;
  std::size_t k = 0;
  double pre_ms = 0;
  QueryTally tally("warm", true);
  for (auto _ : state) {
    state.PauseTiming();
    PathRequest r = Request(problems[k % problems.size()], PlannerType::kRoadmap, k, which);
    r.roadmap = LoadWarm(which);
    r.simplify = simplify;
    if (prevalidate) pre_ms += PrevalidateRoadmap(*r.roadmap).seconds * 1e3;
    state.ResumeTiming();
    tally.Add(k % problems.size(), PlanPath(r));
    ++k;
  }
  tally.Report(state);
  if (prevalidate) state.counters["prevalidation_ms"] = pre_ms / static_cast<double>(k);
  state.SetLabel(std::string(which == 0 ? "base+arm" : "base only") + (simplify ? "" : ", no shortcuts") +
                 (prevalidate ? ", pre-validated" : ""));
}
BENCHMARK(BM_WarmRoadmapFirstQuery)
    ->ArgsProduct({{0, 1}, {1, 0}, {0, 1}})
    ->Unit(benchmark::kMillisecond)
    ->Iterations(30);

/// The same problems again on one warm roadmap that has answered them before (the daemon's
/// steady state in an unchanged world): verdicts memoised, start and goal kept as nodes.
void BM_WarmRoadmapRepeatQuery(benchmark::State& state) {
  const auto& problems = Problems();
  const int which = static_cast<int>(state.range(0));
  const auto roadmap = LoadWarm(which);
  for (std::size_t k = 0; k < problems.size(); ++k) {
    PathRequest r = Request(problems[k], PlannerType::kRoadmap, 1, which);
    r.roadmap = roadmap;
    for (int pass = 0; pass < 2; ++pass) PlanPath(r);
  }
  std::size_t k = 0;
  int fallbacks = 0;
  double checks = 0;
  std::vector<double> times;
  for (auto _ : state) {
    PathRequest r = Request(problems[k % problems.size()], PlannerType::kRoadmap, 1, which);
    r.roadmap = roadmap;
    const PathResult res = PlanPath(r);
    times.push_back(res.planning_time);
    fallbacks += res.solved_by != PlannerType::kRoadmap;
    checks += static_cast<double>(res.collision_checks);
    ++k;
  }
  state.counters["fallbacks"] = fallbacks;
  state.counters["checks_per_query"] = checks / static_cast<double>(k);
  state.counters["nodes"] = roadmap->stats().nodes;
  state.counters["median_ms"] = MedianMs(times);
  state.SetLabel(which == 0 ? "base+arm" : "base only");
}
BENCHMARK(BM_WarmRoadmapRepeatQuery)->Arg(0)->Arg(1)->Unit(benchmark::kMicrosecond)->Iterations(150);

/// The daemon's steady state on the transit problems: one warm roadmap, pre-validated in the
/// scene's start world (as the daemon does before it serves it), asked each problem in turn
/// without feeding anything back (feed_back = false: no query leaves nodes, edges or
/// verdicts for the next, so each pays its own connections, search and shortcuts; a problem
/// asked again is not memoised). The queries run one after another on a roadmap in memory, as
/// in a daemon that serves them, where BM_WarmRoadmapFirstQuery loads a fresh copy per query.
void BM_WarmRoadmapTransit(benchmark::State& state) {
  const auto& problems = Problems();
  const int which = static_cast<int>(state.range(0));
  const auto roadmap = LoadWarm(which);
  PrevalidateRoadmap(*roadmap);
  std::size_t k = 0;
  QueryTally tally("transit", true);
  for (auto _ : state) {
    PathRequest r = Request(problems[k % problems.size()], PlannerType::kRoadmap, k, which);
    r.roadmap = roadmap;
    r.feed_back = false;
    tally.Add(k % problems.size(), PlanPath(r));
    ++k;
  }
  tally.Report(state);
  state.counters["nodes"] = roadmap->stats().nodes;
  state.SetLabel(which == 0 ? "base+arm" : "base only");
}
BENCHMARK(BM_WarmRoadmapTransit)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond)->Iterations(150);

/// Random valid configurations of jido in the default scene (base uniform over the flat,
/// planned arm uniform within limits, or at the travel pose for arg 1), for chained queries.
std::vector<Eigen::VectorXd> RandomGoals(int which, int count) {
  const auto s = Default();
  const auto roadmap = LoadWarm(which);
  SeededStateSampler sampler(roadmap->space(), 77);
  scene::CollisionData data(*s);
  const scene::SceneState st(*s);
  ompl::base::State* x = roadmap->space().space()->allocState();
  std::vector<Eigen::VectorXd> out;
  Eigen::VectorXd q = s->robots()[0].q_start;
  while (static_cast<int>(out.size()) < count) {
    sampler.sampleUniform(x);
    roadmap->space().FromState(x, q);
    if (!scene::IsInCollision(*s, st, 0, q, data)) out.push_back(q);
  }
  roadmap->space().space()->freeState(x);
  return out;
}

/// The daemon's steady state in an unchanged world: one warm roadmap answers a chain of
/// distinct queries (each from the previous goal to a new random valid configuration, asked
/// once), keeping what earlier queries verified. Every query connects a new goal; the first
/// ones also pay the re-validation of the roadmap edges near the movable objects and other
/// robots, later ones mostly reuse those verdicts. arg 0 as WarmOptions; args 1 and 2 as in
/// BM_WarmRoadmapFirstQuery (shortcuts or not; pre-validated first, as the daemon does before
/// it serves a roadmap, or not).
void BM_WarmRoadmapNewQueries(benchmark::State& state) {
  const int which = static_cast<int>(state.range(0));
  const bool simplify = state.range(1) != 0;
  constexpr int kQueries = 200;
  static std::vector<Eigen::VectorXd> goals[2] = {RandomGoals(0, kQueries + 1), RandomGoals(1, kQueries + 1)};
  const auto roadmap = LoadWarm(which);
  const bool prevalidate = state.range(2) != 0;
  if (prevalidate) PrevalidateRoadmap(*roadmap);
  std::size_t k = 0;
  QueryTally tally("chain", true);
  for (auto _ : state) {
    const std::vector<Eigen::VectorXd>& gq = goals[which];
    PathRequest r = Request({gq[k % kQueries], gq[k % kQueries + 1]}, PlannerType::kRoadmap, k, which);
    r.roadmap = roadmap;
    r.simplify = simplify;
    tally.Add(k, PlanPath(r));
    ++k;
  }
  tally.Report(state);
  std::vector<double> times = tally.times;
  std::sort(times.begin(), times.end());
  state.counters["p90_ms"] = times[times.size() * 9 / 10] * 1e3;
  state.SetLabel(std::string(which == 0 ? "base+arm" : "base only") + (simplify ? "" : ", no shortcuts") +
                 (prevalidate ? ", pre-validated" : ""));
}
BENCHMARK(BM_WarmRoadmapNewQueries)
    ->Args({0, 1, 0})
    ->Args({1, 1, 0})
    ->Args({0, 0, 0})
    ->Args({1, 0, 0})
    ->Args({0, 1, 1})
    ->Args({1, 1, 1})
    ->Unit(benchmark::kMillisecond)
    ->Iterations(200);

/// The cold side of BM_WarmRoadmapNewQueries: RRT-Connect (with its shortcuts) on the same
/// chain of random queries, each solved from scratch. arg 0 as WarmOptions.
void BM_ColdRrtConnectNewQueries(benchmark::State& state) {
  const int which = static_cast<int>(state.range(0));
  constexpr int kQueries = 200;
  static std::vector<Eigen::VectorXd> goals[2] = {RandomGoals(0, kQueries + 1), RandomGoals(1, kQueries + 1)};
  std::size_t k = 0;
  QueryTally tally("cold chain", false);
  for (auto _ : state) {
    const std::vector<Eigen::VectorXd>& gq = goals[which];
    tally.Add(k, PlanPath(Request({gq[k % kQueries], gq[k % kQueries + 1]}, PlannerType::kRrtConnect, k, which)));
    ++k;
  }
  tally.Report(state);
  state.SetLabel(which == 0 ? "base+arm" : "base only");
}
BENCHMARK(BM_ColdRrtConnectNewQueries)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond)->Iterations(200);

/// Roadmap construction in the default scene: arg 0 = PRM (300 nodes), 1 = Visibility-PRM (M = 100).
void BM_BuildRoadmap(benchmark::State& state) {
  RoadmapOptions o = WarmOptions();
  o.kind = state.range(0) == 0 ? RoadmapKind::kPrm : RoadmapKind::kVisibilityPrm;
  o.prm.max_nodes = 300;
  RoadmapStats s;
  GrowStats g;
  for (auto _ : state) {
    Roadmap r(Default(), 0, o);
    g = r.Build();
    s = r.stats();
  }
  state.counters["nodes"] = s.nodes;
  state.counters["edges"] = s.edges;
  state.counters["components"] = s.components;
  state.counters["samples"] = g.samples;
  state.counters["motion_checks"] = g.motion_checks;
  state.SetLabel(RoadmapKindName(o.kind));
}
BENCHMARK(BM_BuildRoadmap)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond)->Iterations(1);

}  // namespace
