#include "core/planning/roadmap.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <thread>

#include <unistd.h>

#include "core/common/rng.h"
#include "core/common/check.h"
#include "core/planning/roadmap_cache.h"
#include "planning_test_util.h"

namespace imap::planning {
namespace {

using ::testing::HasSubstr;
using testing::DefaultScene;
using testing::FirstInvalidSegment;
using testing::WithBase;

RoadmapOptions DefaultOptions() {
  RoadmapOptions o;
  o.kind = RoadmapKind::kVisibilityPrm;
  o.vis_prm.max_failures = 60;
  o.densify.nodes = 150;  // fewer than the default 600: the tests build several roadmaps
  o.seed = 3;
  return o;
}

PathRequest Transit(std::shared_ptr<Roadmap> roadmap) {
  PathRequest r;
  r.scene = DefaultScene();
  r.robot = r.scene->GetRobot("jido");
  r.start = r.scene->robots()[static_cast<std::size_t>(r.robot)].q_start;
  r.goal = WithBase(*r.scene, r.robot, 6.0, 1.0, 0.0);
  r.planner = PlannerType::kRoadmap;
  r.roadmap = std::move(roadmap);
  r.seed = 5;
  r.time_limit = 5.0 * imap::testing::kTimeScale;
  return r;
}

/// A directory of this test process only, removed when it exits: ctest runs the tests of this
/// binary as parallel processes, which must not remove or fill each other's caches.
std::filesystem::path ProcessDir(const std::string& name) {
  struct Cleanup {
    std::vector<std::filesystem::path> dirs;
    ~Cleanup() {
      std::error_code ec;
      for (const auto& d : dirs) std::filesystem::remove_all(d, ec);
    }
  };
  static Cleanup cleanup;
  auto dir = std::filesystem::temp_directory_path() /
             ("imap-planning-tests-" + name + "-" + std::to_string(::getpid()));
  if (std::find(cleanup.dirs.begin(), cleanup.dirs.end(), dir) == cleanup.dirs.end()) cleanup.dirs.push_back(dir);
  return dir;
}

/// A fresh copy of one Visibility-PRM roadmap of the default scene, built once per test process
/// and loaded from a cache (tests change roadmaps by feeding queries back).
std::shared_ptr<Roadmap> FreshDefaultRoadmap() {
  static const std::filesystem::path dir = [] {
    const auto d = ProcessDir("shared");
    std::filesystem::remove_all(d);
    Roadmap built(DefaultScene(), 0, DefaultOptions());
    EXPECT_EQ(LoadOrBuildRoadmap(built, d).status, CacheStatus::kBuilt);
    return d;
  }();
  auto roadmap = std::make_shared<Roadmap>(DefaultScene(), 0, DefaultOptions());
  EXPECT_EQ(LoadRoadmap(*roadmap, dir).status, CacheStatus::kLoaded);
  return roadmap;
}

std::filesystem::path FreshDir(const std::string& name) {
  const auto dir = ProcessDir(name);
  std::filesystem::remove_all(dir);
  return dir;
}

TEST(RoadmapTest, WarmQueryIsSoundAndRepeatingItRechecksNothing) {
  auto roadmap = std::make_shared<Roadmap>(DefaultScene(), 0, DefaultOptions());  // built here: progress
  int progress_calls = 0;
  const GrowStats st = roadmap->Build({}, [&](double f, const RoadmapGraph&) {
    EXPECT_GE(f, 0.0);
    EXPECT_LE(f, 1.0);
    ++progress_calls;
  });
  EXPECT_FALSE(st.stopped);
  EXPECT_GT(progress_calls, 0);
  const RoadmapStats built = roadmap->stats();
  EXPECT_GT(built.nodes, 2);
  EXPECT_GT(built.guards, 1);
  const PathRequest r = Transit(roadmap);
  const PathResult first = PlanPath(r);
  ASSERT_TRUE(first.ok()) << first.reason;
  EXPECT_EQ(first.waypoints.front(), r.start);
  EXPECT_EQ(first.waypoints.back(), r.goal);
  EXPECT_EQ(FirstInvalidSegment(r.scene, scene::SceneState(*r.scene), r.robot, first.waypoints, r.resolution / 10), -1);
  const PathResult second = PlanPath(r);
  ASSERT_TRUE(second.ok()) << second.reason;
  EXPECT_EQ(second.solved_by, PlannerType::kRoadmap);
  EXPECT_EQ(second.revalidated_edges, 0);  // every edge verdict memoised for this world
  const PathResult third = PlanPath(r);   // ... and the shortcuts of the second query too
  ASSERT_TRUE(third.ok()) << third.reason;
  EXPECT_EQ(third.waypoints, second.waypoints);
  EXPECT_LE(third.collision_checks, 2);  // start and goal validity only
  EXPECT_EQ(FirstInvalidSegment(r.scene, scene::SceneState(*r.scene), r.robot, second.waypoints, r.resolution / 10), -1);
  EXPECT_GE(roadmap->stats().nodes, built.nodes + 2);  // start and goal kept
}

// A query whose direct motion is free gets that motion as its path (the shortest there is; the
// first shortcut any roadmap path would be given), with shortcuts on; without them it gets the
// roadmap's path, no shorter. Both re-checked at 10x finer resolution.
TEST(RoadmapTest, FreeDirectMotionIsThePath) {
  PathRequest r = Transit(FreshDefaultRoadmap());
  r.goal = WithBase(*r.scene, r.robot, 2.3, 0.8, 0.3);
  const scene::SceneState world(*r.scene);
  ASSERT_EQ(FirstInvalidSegment(r.scene, world, r.robot, {r.start, r.goal}, r.resolution / 10), -1)
      << "the test's direct motion must be free";
  const PathResult direct = PlanPath(r);
  ASSERT_TRUE(direct.ok()) << direct.reason;
  EXPECT_EQ(direct.solved_by, PlannerType::kRoadmap);
  ASSERT_EQ(direct.waypoints.size(), 2u);
  EXPECT_EQ(direct.waypoints.front(), r.start);
  EXPECT_EQ(direct.waypoints.back(), r.goal);
  PathRequest raw = r;
  raw.roadmap = FreshDefaultRoadmap();
  raw.simplify = false;
  const PathResult graph = PlanPath(raw);
  ASSERT_TRUE(graph.ok()) << graph.reason;
  EXPECT_GE(graph.waypoints.size(), 3u);
  EXPECT_GT(graph.length, direct.length);
  EXPECT_EQ(FirstInvalidSegment(r.scene, world, r.robot, graph.waypoints, r.resolution / 10), -1);
}

// Start and goal verified by the caller (PlanPath) are not checked again: the same path, two
// collision queries fewer.
TEST(RoadmapTest, CallerVerifiedEndpointsAreNotCheckedAgain) {
  const auto scene = DefaultScene();
  const auto& ri = scene->robots()[0];
  const Eigen::VectorXd start = ri.q_start, goal = WithBase(*scene, 0, 1.0, 1.0, 1.57);
  std::vector<std::vector<double>> states[2];
  long checks[2] = {0, 0};
  for (const bool trusted : {false, true}) {
    auto roadmap = FreshDefaultRoadmap();
    RobotSpace space(ri.collision->robot, start, roadmap->options().space);
    RobotValidity validity(scene, scene::SceneState(*scene), 0, space, scene::CollisionFilter{},
                           roadmap->options().resolution);
    const auto si = MakeSpaceInformation(validity);
    RoadmapQueryOptions qo;
    qo.endpoints_valid = trusted;
    const RoadmapQuery q = roadmap->Query(si, space, validity, start, goal, qo);
    ASSERT_TRUE(q.found) << q.reason;
    checks[trusted] = validity.num_checks();
    for (std::size_t i = 0; i < q.path->getStateCount(); ++i) {
      std::vector<double> reals(static_cast<std::size_t>(space.dimension()));
      space.ToReals(q.path->getState(i), reals.data());
      states[trusted].push_back(reals);
    }
  }
  EXPECT_EQ(states[1], states[0]);
  EXPECT_EQ(checks[1], checks[0] - 2);
}

TEST(RoadmapTest, MovedObjectIsAvoidedByLazyRevalidationWithoutRebuild) {
  auto roadmap = FreshDefaultRoadmap();
  PathRequest r = Transit(roadmap);
  const PathResult before = PlanPath(r);
  ASSERT_TRUE(before.ok()) << before.reason;
  ASSERT_GE(before.waypoints.size(), 3u);
  // Put the box (a cracker box) on the path in the living room, away from the start and the
  // door (which it would close for the 0.6 m wide base).
  Eigen::Vector2d mid(-1, -1);
  for (std::size_t i = 0; i + 1 < before.waypoints.size() && mid.x() < 0; ++i) {
    for (double t = 0.1; t < 1.0; t += 0.1) {
      const Eigen::Vector2d p = ((1 - t) * before.waypoints[i] + t * before.waypoints[i + 1]).head<2>();
      if (p.x() < 4.2 && (p - r.start.head<2>()).norm() > 0.9) {
        mid = p;
        break;
      }
    }
  }
  ASSERT_GE(mid.x(), 0.0) << "no path point in the living room";
  auto moved = std::make_shared<scene::SceneState>(*r.scene);
  const int box = r.scene->GetObject("box");
  moved->X_WO[static_cast<std::size_t>(box)] = Eigen::Translation3d(mid.x(), mid.y(), 0.2) * Eigen::Isometry3d::Identity();
  ASSERT_NE(FirstInvalidSegment(r.scene, *moved, r.robot, before.waypoints, r.resolution), -1)
      << "the moved box must block the old path";
  const RoadmapStats stats_before = roadmap->stats();
  r.state = moved;
  const PathResult after = PlanPath(r);
  ASSERT_TRUE(after.ok()) << after.reason;
  EXPECT_GT(after.revalidated_edges, 0);
  EXPECT_GT(roadmap->stats().invalidated_edges, stats_before.invalidated_edges);
  EXPECT_GE(roadmap->stats().nodes, stats_before.nodes);  // grown by feedback, never rebuilt
  EXPECT_EQ(FirstInvalidSegment(r.scene, *moved, r.robot, after.waypoints, r.resolution / 10), -1);
}

// The swept-box pre-test skips the dynamic check of edge chunks whose link boxes miss every
// movable object: with the box put next to the path at random lateral offsets (near misses
// included), every answer of the same roadmap (its sweeps kept across worlds) is re-checked
// in its world at a tenth of the resolution.
TEST(RoadmapTest, SweptBoxPreTestKeepsPathsValidNearMovedObjects) {
  auto roadmap = FreshDefaultRoadmap();
  PathRequest r = Transit(roadmap);
  const PathResult base = PlanPath(r);
  ASSERT_TRUE(base.ok()) << base.reason;
  const int box = r.scene->GetObject("box");
  Rng rng(11);
  int answered = 0, near_misses = 0;
  for (int trial = 0; trial < 24; ++trial) {
    const std::size_t i = rng.UniformIndex(base.waypoints.size() - 1);
    const double t = rng.Uniform(0.0, 1.0);
    const Eigen::Vector2d p = ((1 - t) * base.waypoints[i] + t * base.waypoints[i + 1]).head<2>();
    const Eigen::Vector2d off(rng.Uniform(-0.7, 0.7), rng.Uniform(-0.7, 0.7));
    auto moved = std::make_shared<scene::SceneState>(*r.scene);
    moved->X_WO[static_cast<std::size_t>(box)] =
        Eigen::Translation3d(p.x() + off.x(), p.y() + off.y(), 0.106) * Eigen::Isometry3d::Identity();
    PathRequest q = r;
    q.state = moved;
    q.seed = static_cast<std::uint64_t>(trial);
    const PathResult res = PlanPath(q);
    if (!res.ok()) continue;  // start or goal blocked, or no way round: nothing to re-check
    ++answered;
    ASSERT_EQ(FirstInvalidSegment(r.scene, *moved, r.robot, res.waypoints, r.resolution / 10), -1)
        << "trial " << trial << ": path collides with the moved box";
    double closest = 1e9;
    for (const Eigen::VectorXd& w : res.waypoints)
      closest = std::min(closest, (w.head<2>() - (p + off)).norm());
    near_misses += closest < 1.0;
  }
  EXPECT_GE(answered, 12);
  EXPECT_GE(near_misses, 4);
}

// Pre-validation memoises the start world's verdicts: the first query checks less than on a
// roadmap just loaded, a query in another world (the box moved onto the path) is still sound,
// and back in the start world the memo is still there (a repeat checks start and goal only,
// as in WarmQueryIsSoundAndRepeatingItRechecksNothing).
TEST(RoadmapTest, PrevalidatedWorldIsRememberedAcrossOtherWorlds) {
  const PathResult cold = PlanPath(Transit(FreshDefaultRoadmap()));
  ASSERT_TRUE(cold.ok()) << cold.reason;
  auto roadmap = FreshDefaultRoadmap();
  const PrevalidationResult pre = PrevalidateRoadmap(*roadmap);
  EXPECT_GT(pre.revalidated_edges, 0);
  EXPECT_GT(pre.collision_checks, 0);
  const PathRequest r = Transit(roadmap);
  const PathResult first = PlanPath(r);
  ASSERT_TRUE(first.ok()) << first.reason;
  EXPECT_LT(first.collision_checks, cold.collision_checks);
  EXPECT_EQ(first.waypoints, cold.waypoints);  // the same verdicts, found earlier
  EXPECT_EQ(FirstInvalidSegment(r.scene, scene::SceneState(*r.scene), r.robot, first.waypoints, r.resolution / 10), -1);
  ASSERT_TRUE(PlanPath(r).ok());  // tries the shortcuts the first query's kept edges allow

  PathRequest other = r;
  auto moved = std::make_shared<scene::SceneState>(*r.scene);
  const Eigen::VectorXd& w = first.waypoints[first.waypoints.size() / 2];
  moved->X_WO[static_cast<std::size_t>(r.scene->GetObject("box"))] =
      Eigen::Translation3d(w[0], w[1], 0.106) * Eigen::Isometry3d::Identity();
  other.state = moved;
  other.goal = WithBase(*r.scene, r.robot, 5.9, 0.8, 0.2);
  other.feed_back = false;  // the graph stays as it is: the repeat below must find the same path
  const PathResult elsewhere = PlanPath(other);
  if (elsewhere.ok()) {
    EXPECT_EQ(FirstInvalidSegment(r.scene, *moved, r.robot, elsewhere.waypoints, r.resolution / 10), -1);
  }

  const PathResult again = PlanPath(r);
  ASSERT_TRUE(again.ok()) << again.reason;
  EXPECT_LE(again.collision_checks, 2);  // start and goal validity only
  EXPECT_EQ(again.revalidated_edges, 0);
}

TEST(RoadmapTest, PersistedRoadmapReloadsAndAnswersWithTheSamePath) {
  const auto dir = FreshDir("persist");
  auto built = std::make_shared<Roadmap>(DefaultScene(), 0, DefaultOptions());
  const CacheResult first = LoadOrBuildRoadmap(*built, dir);
  EXPECT_EQ(first.status, CacheStatus::kBuilt) << first.reason;
  ASSERT_TRUE(std::filesystem::exists(RoadmapCacheFile(*built, dir)));
  auto loaded = std::make_shared<Roadmap>(DefaultScene(), 0, DefaultOptions());
  const CacheResult second = LoadOrBuildRoadmap(*loaded, dir);
  ASSERT_EQ(second.status, CacheStatus::kLoaded) << second.reason;
  EXPECT_EQ(loaded->stats().nodes, built->stats().nodes);
  EXPECT_EQ(loaded->stats().edges, built->stats().edges);
  EXPECT_EQ(loaded->stats().guards, built->stats().guards);
  const PathResult a = PlanPath(Transit(built));
  const PathResult b = PlanPath(Transit(loaded));
  ASSERT_TRUE(a.ok() && b.ok()) << a.reason << " / " << b.reason;
  EXPECT_EQ(a.waypoints, b.waypoints);
  EXPECT_EQ(a.solved_by, b.solved_by);
  // Other construction options: another key, another file.
  RoadmapOptions other = DefaultOptions();
  other.seed = 4;
  Roadmap different(DefaultScene(), 0, other);
  EXPECT_NE(different.key(), built->key());
  const CacheResult mismatch = LoadRoadmapFile(different, RoadmapCacheFile(*built, dir));
  EXPECT_EQ(mismatch.status, CacheStatus::kRejected);
  EXPECT_THAT(mismatch.reason, HasSubstr("does not match"));
  EXPECT_EQ(different.stats().nodes, 0);
}

TEST(RoadmapTest, TruncatedOrCorruptCacheIsRejectedAndRebuilt) {
  const auto dir = FreshDir("corrupt");
  Roadmap roadmap(DefaultScene(), 0, DefaultOptions());
  roadmap.Build();
  ASSERT_EQ(SaveRoadmap(roadmap, dir).status, CacheStatus::kSaved);
  const auto file = RoadmapCacheFile(roadmap, dir);
  const auto size = std::filesystem::file_size(file);
  std::vector<char> bytes(size);
  std::ifstream(file, std::ios::binary).read(bytes.data(), static_cast<std::streamsize>(size));
  auto write = [&](const std::vector<char>& b) {
    std::ofstream(file, std::ios::binary | std::ios::trunc).write(b.data(), static_cast<std::streamsize>(b.size()));
  };
  Roadmap fresh(DefaultScene(), 0, DefaultOptions());
  write(std::vector<char>(bytes.begin(), bytes.begin() + static_cast<std::ptrdiff_t>(size / 2)));
  CacheResult res = LoadRoadmap(fresh, dir);
  EXPECT_EQ(res.status, CacheStatus::kRejected);
  EXPECT_THAT(res.reason, HasSubstr("truncated"));
  EXPECT_THAT(res.warning, HasSubstr("ignored roadmap cache"));
  EXPECT_EQ(fresh.stats().nodes, 0);
  std::vector<char> flipped = bytes;
  flipped[size / 2] ^= 0x10;
  write(flipped);
  res = LoadRoadmap(fresh, dir);
  EXPECT_EQ(res.status, CacheStatus::kRejected);
  EXPECT_THAT(res.reason, HasSubstr("checksum"));
  write({'n', 'o', 'p', 'e'});
  EXPECT_EQ(LoadRoadmap(fresh, dir).status, CacheStatus::kRejected);
  // LoadOrBuild ignores the bad file with a warning, rebuilds and replaces it.
  res = LoadOrBuildRoadmap(fresh, dir);
  EXPECT_EQ(res.status, CacheStatus::kBuilt);
  EXPECT_THAT(res.warning, HasSubstr("ignored roadmap cache"));
  EXPECT_EQ(fresh.stats().nodes, roadmap.stats().nodes);  // same seed, same roadmap
  Roadmap reloaded(DefaultScene(), 0, DefaultOptions());
  EXPECT_EQ(LoadRoadmap(reloaded, dir).status, CacheStatus::kLoaded);
}

TEST(RoadmapTest, BuildStopsWhenCancelled) {
  Roadmap roadmap(DefaultScene(), 0, DefaultOptions());
  StopSource source;
  int calls = 0;
  const GrowStats st = roadmap.Build(source.token(), [&](double, const RoadmapGraph&) {
    if (++calls == 3) source.RequestStop(StopReason::kCancelled);
  });
  EXPECT_TRUE(st.stopped);
  EXPECT_EQ(calls, 3);
}

TEST(RoadmapTest, ConcurrentQueriesAreSound) {
  auto roadmap = FreshDefaultRoadmap();
  std::vector<PathResult> results(4);
  std::vector<std::thread> threads;
  for (int k = 0; k < 4; ++k) {
    threads.emplace_back([&, k] {
      PathRequest r = Transit(roadmap);
      const double goals[4][3] = {{5.8, 1.0, 0.0}, {5.9, 0.7, 0.3}, {5.7, 1.2, -0.3}, {5.6, 0.6, 0.0}};
      const auto& g = goals[k];
      r.goal = WithBase(*r.scene, r.robot, g[0], g[1], g[2]);
      results[static_cast<std::size_t>(k)] = PlanPath(r);
    });
  }
  for (auto& t : threads) t.join();
  for (int k = 0; k < 4; ++k) {
    const PathResult& res = results[static_cast<std::size_t>(k)];
    ASSERT_TRUE(res.ok()) << res.reason;
    EXPECT_EQ(FirstInvalidSegment(DefaultScene(), scene::SceneState(*DefaultScene()), 0, res.waypoints, 0.002), -1);
  }
}

TEST(RoadmapTest, PrmRoadmapAlsoAnswers) {
  RoadmapOptions o = DefaultOptions();
  o.kind = RoadmapKind::kPrm;
  o.prm.max_nodes = 150;
  o.densify.nodes = 0;  // the PRM construction alone
  auto roadmap = std::make_shared<Roadmap>(DefaultScene(), 0, o);
  roadmap->Build();
  EXPECT_EQ(roadmap->stats().nodes, 150);
  EXPECT_EQ(roadmap->stats().guards, 0);
  const PathRequest r = Transit(roadmap);
  const PathResult res = PlanPath(r);
  ASSERT_TRUE(res.ok()) << res.reason;
  EXPECT_EQ(FirstInvalidSegment(r.scene, scene::SceneState(*r.scene), r.robot, res.waypoints, r.resolution / 10), -1);
}

// Worlds are the same for a robot's queries when the object poses, the other robots and the
// attachments are bit-identical; its own configuration in the state is not part of it.
TEST(RoadmapTest, SameQueryWorldComparesWhatAQueryReads) {
  const auto scene = DefaultScene();
  const scene::SceneState w(*scene);
  scene::SceneState own = w;
  own.q[0][0] += 1.0;
  EXPECT_TRUE(SameQueryWorld(w, w, 0));
  EXPECT_TRUE(SameQueryWorld(w, own, 0));
  ASSERT_FALSE(w.X_WO.empty());
  scene::SceneState moved = w;
  moved.X_WO[0].translation().x() = std::nextafter(moved.X_WO[0].translation().x(), 1e9);
  EXPECT_FALSE(SameQueryWorld(w, moved, 0));
  scene::SceneState held = w;
  scene::AttachInPlace(*scene, held, 0, 0, scene->robots()[0].model().links().back().name);
  EXPECT_FALSE(SameQueryWorld(w, held, 0));
  EXPECT_FALSE(SameQueryWorld(held, w, 0));
  if (scene->robots().size() > 1) {
    scene::SceneState other = w;
    other.q[1][0] += 0.5;
    EXPECT_FALSE(SameQueryWorld(w, other, 0));
    EXPECT_TRUE(SameQueryWorld(w, other, 1));
  }
}

// A roadmap keeps the query contexts (space, validity, SpaceInformation) given back: the same
// world and fixed entries get the same one back, another world or other fixed entries a new
// one, and at most kMaxContexts are kept.
TEST(RoadmapTest, QueryContextsAreReusedOnlyForTheirWorldAndFixedEntries) {
  auto roadmap = FreshDefaultRoadmap();
  const auto scene = DefaultScene();
  const scene::SceneState w(*scene);
  const Eigen::VectorXd q = scene->robots()[0].q_start;
  auto c1 = roadmap->TakeContext(q, w);
  const Roadmap::QueryContext* first = c1.get();
  EXPECT_TRUE(c1->space->MatchesTemplate(q));
  EXPECT_TRUE(SameQueryWorld(c1->validity->state(), w, 0));
  EXPECT_EQ(c1->validity->resolution(), roadmap->options().resolution);
  EXPECT_EQ(c1->space->hash(), roadmap->space().hash());
  EXPECT_EQ(roadmap->num_contexts(), 0u);
  roadmap->ReturnContext(std::move(c1));
  EXPECT_EQ(roadmap->num_contexts(), 1u);
  // Other planned values (the base) and another own configuration in the state: the same.
  scene::SceneState own = w;
  own.q[0] = WithBase(*scene, 0, 6.0, 1.0, 0.0);
  auto c2 = roadmap->TakeContext(WithBase(*scene, 0, 6.0, 1.0, 0.0), own);
  EXPECT_EQ(c2.get(), first);
  EXPECT_EQ(roadmap->num_contexts(), 0u);
  // Taken: a second request in the same world gets its own.
  auto c3 = roadmap->TakeContext(q, w);
  EXPECT_NE(c3.get(), first);
  roadmap->ReturnContext(std::move(c2));
  roadmap->ReturnContext(std::move(c3));
  EXPECT_EQ(roadmap->num_contexts(), 2u);
  // A moved object: the oldest kept context, moved into that world (Retarget).
  scene::SceneState moved = w;
  moved.X_WO[0].translation().y() += 0.25;
  auto c4 = roadmap->TakeContext(q, moved);
  EXPECT_EQ(c4.get(), first);
  EXPECT_EQ(roadmap->num_contexts(), 1u);
  EXPECT_TRUE(SameQueryWorld(c4->validity->state(), moved, 0));
  // Another attachment: not that one (its bounds depend on what the robot holds) but a new one.
  scene::SceneState holding = w;
  scene::AttachInPlace(*scene, holding, 0, 0, scene->robots()[0].model().description().tool.link);
  auto held = roadmap->TakeContext(q, holding);
  EXPECT_TRUE(SameQueryWorld(held->validity->state(), holding, 0));
  EXPECT_EQ(roadmap->num_contexts(), 1u);
  held.reset();
  // Another fixed entry: a new context.
  const std::vector<int>& planned = roadmap->space().planned();
  int fixed = -1;
  for (int i = 0; i < q.size() && fixed < 0; ++i)
    if (std::find(planned.begin(), planned.end(), i) == planned.end()) fixed = i;
  ASSERT_GE(fixed, 0);
  Eigen::VectorXd q_other = q;
  const robot::RobotModel& model = scene->robots()[0].model();
  q_other[fixed] = q[fixed] == model.q_lower()[fixed] ? model.q_upper()[fixed] : model.q_lower()[fixed];
  auto c5 = roadmap->TakeContext(q_other, w);
  EXPECT_TRUE(c5->space->MatchesTemplate(q_other));
  EXPECT_FALSE(c5->space->MatchesTemplate(q));
  EXPECT_EQ(roadmap->num_contexts(), 1u);
  roadmap->ReturnContext(std::move(c4));
  roadmap->ReturnContext(std::move(c5));
  roadmap->ReturnContext(nullptr);
  EXPECT_EQ(roadmap->num_contexts(), 3u);
  // Worlds in turn reuse the kept contexts: the pool does not grow ...
  for (int k = 0; k < 2 * static_cast<int>(Roadmap::kMaxContexts); ++k) {
    scene::SceneState elsewhere = w;
    elsewhere.X_WO[0].translation().z() += 0.01 * (k + 1);
    roadmap->ReturnContext(roadmap->TakeContext(q, elsewhere));
  }
  EXPECT_EQ(roadmap->num_contexts(), 3u);
  // ... and contexts taken at once are new ones, at most kMaxContexts kept.
  std::vector<std::unique_ptr<Roadmap::QueryContext>> taken;
  for (int k = 0; k < 2 * static_cast<int>(Roadmap::kMaxContexts); ++k) taken.push_back(roadmap->TakeContext(q, w));
  for (auto& c : taken) roadmap->ReturnContext(std::move(c));
  EXPECT_EQ(roadmap->num_contexts(), Roadmap::kMaxContexts);
}

// A context used by an earlier request answers as a fresh one: the same path as on a fresh
// copy of the roadmap, and its collision count is the request's own (no earlier checks).
TEST(RoadmapTest, ReusedQueryContextGivesTheFreshContextsAnswer) {
  auto fresh = FreshDefaultRoadmap();
  auto used = FreshDefaultRoadmap();
  PathRequest earlier = Transit(used);
  earlier.goal = WithBase(*earlier.scene, earlier.robot, 5.9, 0.8, 0.2);
  earlier.feed_back = false;  // the graph stays as loaded
  earlier.seed = 11;
  const PathResult e = PlanPath(earlier);
  ASSERT_TRUE(e.ok()) << e.reason;
  ASSERT_EQ(used->num_contexts(), 1u);
  const PathResult a = PlanPath(Transit(fresh));
  const PathResult b = PlanPath(Transit(used));
  ASSERT_TRUE(a.ok()) << a.reason;
  ASSERT_TRUE(b.ok()) << b.reason;
  EXPECT_EQ(used->num_contexts(), 1u);
  EXPECT_EQ(b.waypoints, a.waypoints);
  EXPECT_GT(b.collision_checks, 0);
  EXPECT_LE(b.collision_checks, a.collision_checks);  // verdicts the earlier query memoised
  // A context moved into another world (the glass on the way, Retarget) answers as a fresh
  // one made for it, on roadmaps of the same history (nothing fed back).
  auto moved = std::make_shared<scene::SceneState>(*earlier.scene);
  moved->X_WO[static_cast<std::size_t>(earlier.scene->GetObject("glass"))].translation() = Eigen::Vector3d(3.0, 1.0, 0.0);
  auto retargeted = FreshDefaultRoadmap();
  PathRequest before = Transit(retargeted);
  before.feed_back = false;
  ASSERT_TRUE(PlanPath(before).ok());
  ASSERT_EQ(retargeted->num_contexts(), 1u);
  PathRequest in_moved = Transit(retargeted);
  in_moved.state = moved;
  in_moved.feed_back = false;
  PathRequest in_moved_fresh = Transit(FreshDefaultRoadmap());
  in_moved_fresh.state = moved;
  in_moved_fresh.feed_back = false;
  const PathResult m = PlanPath(in_moved);
  const PathResult mf = PlanPath(in_moved_fresh);
  ASSERT_TRUE(m.ok() && mf.ok()) << m.reason << " / " << mf.reason;
  EXPECT_EQ(retargeted->num_contexts(), 1u);  // the one context, moved
  EXPECT_EQ(m.waypoints, mf.waypoints);
  // The moved world inherits the verdicts of the one before that the move cannot change.
  EXPECT_LE(m.collision_checks, mf.collision_checks);
  EXPECT_EQ(FirstInvalidSegment(earlier.scene, *moved, earlier.robot, m.waypoints, earlier.resolution / 10), -1);
  // A cold planner's answer (own context) and the roadmap's fallback seeds are unaffected too.
  PathRequest cold = Transit(nullptr);
  cold.planner = PlannerType::kRrtConnect;
  const PathResult c1 = PlanPath(cold);
  const PathResult c2 = PlanPath(cold);
  ASSERT_TRUE(c1.ok()) << c1.reason;
  EXPECT_EQ(c1.waypoints, c2.waypoints);
  EXPECT_EQ(c1.collision_checks, c2.collision_checks);
}

// A world first seen inherits the verdicts of the worlds before it that differ only by where
// movable objects are, where the moves cannot change them: a box walked along the path in
// steps (onto it, next to it, away), each world answered by one roadmap in turn (inheriting
// from the worlds before), by a fresh pre-validated copy (inheriting from the start world
// only) and by a fresh copy that saw no world (nothing to inherit). The answers are the same
// and sound at a tenth of the resolution; inheriting re-checks fewer edges than not.
TEST(RoadmapTest, VerdictsInheritedAcrossObjectMovesGiveTheFreshRoadmapsAnswer) {
  auto chained = FreshDefaultRoadmap();
  PrevalidateRoadmap(*chained);
  PathRequest r = Transit(chained);
  r.feed_back = false;  // the graphs stay as loaded: the answers must be equal
  const PathResult base = PlanPath(r);
  ASSERT_TRUE(base.ok()) << base.reason;
  const int box = r.scene->GetObject("box");
  const Eigen::VectorXd& w = base.waypoints[base.waypoints.size() / 2];
  int chained_checked = 0, fresh_checked = 0, cold_checked = 0, answered = 0, blocked_old_path = 0;
  for (int step = 0; step < 10; ++step) {
    // From 0.8 m beside the middle waypoint onto it and past it, 0.16 m per step.
    auto moved = std::make_shared<scene::SceneState>(*r.scene);
    moved->X_WO[static_cast<std::size_t>(box)] =
        Eigen::Translation3d(w[0], w[1] - 0.8 + 0.16 * step, 0.106) * Eigen::Isometry3d::Identity();
    blocked_old_path += FirstInvalidSegment(r.scene, *moved, r.robot, base.waypoints, r.resolution) != -1;
    PathRequest a = r;
    a.state = moved;
    auto fresh = FreshDefaultRoadmap();
    PrevalidateRoadmap(*fresh);
    PathRequest b = a;
    b.roadmap = fresh;
    PathRequest c = a;
    c.roadmap = FreshDefaultRoadmap();
    const PathResult ra = PlanPath(a);
    const PathResult rb = PlanPath(b);
    const PathResult rc = PlanPath(c);
    ASSERT_EQ(ra.ok(), rb.ok()) << "step " << step << ": " << ra.reason << " / " << rb.reason;
    ASSERT_EQ(ra.ok(), rc.ok()) << "step " << step << ": " << ra.reason << " / " << rc.reason;
    EXPECT_EQ(ra.waypoints, rb.waypoints) << "step " << step;
    EXPECT_EQ(ra.waypoints, rc.waypoints) << "step " << step;
    chained_checked += ra.revalidated_edges;
    fresh_checked += rb.revalidated_edges;
    cold_checked += rc.revalidated_edges;
    if (!ra.ok()) continue;
    ++answered;
    EXPECT_EQ(FirstInvalidSegment(r.scene, *moved, r.robot, ra.waypoints, r.resolution / 10), -1) << "step " << step;
  }
  EXPECT_GE(blocked_old_path, 2);  // some steps put the box on the first world's path
  EXPECT_GE(answered, 8);
  EXPECT_LE(chained_checked, fresh_checked);
  EXPECT_LT(2 * chained_checked, cold_checked);
}

}  // namespace
}  // namespace imap::planning

namespace imap::planning {
namespace {

using testing::DefaultScene;

/// The default scene with its movable objects and supports changed (`extra` appended): what a
/// scene edit of movable things makes. The static environment and the robots are the same.
std::shared_ptr<const scene::SceneModel> EditedDefaultScene(std::vector<scene::Body> extra, bool drop_first_object) {
  const scene::SceneModel& s = *DefaultScene();
  std::vector<scene::Body> objects = s.objects();
  if (drop_first_object) objects.erase(objects.begin());
  for (scene::Body& b : extra) objects.push_back(std::move(b));
  return std::make_shared<const scene::SceneModel>(s.name(), s.environment(), std::move(objects), s.supports(),
                                                   s.places(), s.robots());
}

TEST(RoadmapRebindTest, ARoadmapFollowsAnEditOfMovableObjectsWithItsGraph) {
  auto roadmap = FreshDefaultRoadmap();
  ASSERT_TRUE(PlanPath(Transit(roadmap)).ok());  // queries feed nodes back: they are kept too
  // A crate in jido's way at (4, 1.6) and the mug gone.
  scene::Body crate = DefaultScene()->objects()[1];
  crate.name = "crate";
  crate.X_WB.translation() = Eigen::Vector3d(4.0, 1.0, 0.0);
  const auto edited = EditedDefaultScene({crate}, true);
  const std::unique_ptr<Roadmap> rebound = roadmap->Rebind(edited);
  EXPECT_EQ(&rebound->scene(), edited.get());
  EXPECT_EQ(rebound->key(), roadmap->key());
  const RoadmapStats a = roadmap->stats(), b = rebound->stats();
  EXPECT_EQ(b.nodes, a.nodes);
  EXPECT_EQ(b.edges, a.edges);
  EXPECT_EQ(b.components, a.components);
  EXPECT_EQ(b.guards, a.guards);
  // Node for node, edge for edge.
  std::vector<double> ra(static_cast<std::size_t>(roadmap->space().dimension())), rb(ra.size());
  for (int i = 0; i < a.nodes; ++i) {
    roadmap->space().ToReals(roadmap->graph().state(i), ra.data());
    rebound->space().ToReals(rebound->graph().state(i), rb.data());
    ASSERT_EQ(ra, rb) << "node " << i;
    ASSERT_EQ(roadmap->graph().is_guard(i), rebound->graph().is_guard(i));
  }
  for (int e = 0; e < a.edges; ++e) {
    ASSERT_EQ(roadmap->graph().edge(e).a, rebound->graph().edge(e).a);
    ASSERT_EQ(roadmap->graph().edge(e).b, rebound->graph().edge(e).b);
    ASSERT_EQ(roadmap->graph().edge(e).length, rebound->graph().edge(e).length);
  }
  // It plans in the edited world, around the crate, checked at a tenth of its resolution.
  PathRequest r = Transit(nullptr);
  r.scene = edited;
  r.roadmap = std::shared_ptr<Roadmap>(rebound->Rebind(edited));
  const PathResult res = PlanPath(r);
  ASSERT_TRUE(res.ok()) << res.reason;
  EXPECT_EQ(res.solved_by, PlannerType::kRoadmap);
  EXPECT_EQ(testing::FirstInvalidSegment(edited, scene::SceneState(*edited), r.robot, res.waypoints, r.resolution / 10), -1);
}

TEST(RoadmapRebindTest, AnEditOfTheStaticEnvironmentCannotKeepTheRoadmap) {
  auto roadmap = FreshDefaultRoadmap();
  const scene::SceneModel& s = *DefaultScene();
  std::vector<scene::Body> env = s.environment();
  env.push_back(s.objects()[0]);
  env.back().name = "new_obstacle";
  const auto edited = std::make_shared<const scene::SceneModel>(s.name(), std::move(env), s.objects(), s.supports(),
                                                                s.places(), s.robots());
  EXPECT_THROW(roadmap->Rebind(edited), imap::InvalidArgument);
}

}  // namespace
}  // namespace imap::planning
