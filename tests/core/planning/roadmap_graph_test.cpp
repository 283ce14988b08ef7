#include "core/planning/roadmap_graph.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <ompl/base/ScopedState.h>

#include "core/common/check.h"
#include "core/common/rng.h"
#include "planning_test_util.h"

namespace imap::planning {
namespace {

using ::testing::HasSubstr;
using testing::NarrowPassageScene;
using testing::SceneFromText;
using testing::WithBase;

struct Problem {
  std::shared_ptr<const scene::SceneModel> scene;
  std::unique_ptr<RobotSpace> space;
  std::unique_ptr<RobotValidity> validity;
  Eigen::VectorXd start, goal;
};

Problem MakeProblem(double gap) {
  Problem p;
  p.scene = SceneFromText(NarrowPassageScene(gap));
  const auto& ri = p.scene->robots()[0];
  SpaceOptions o;
  o.plan_arm = false;
  o.base_region = Eigen::AlignedBox2d(Eigen::Vector2d(0, 0), Eigen::Vector2d(10, 4));
  p.space = std::make_unique<RobotSpace>(ri.collision->robot, ri.q_start, o);
  p.validity = std::make_unique<RobotValidity>(p.scene, scene::SceneState(*p.scene), 0, *p.space,
                                               scene::CollisionFilter{}, 0.02);
  p.start = WithBase(*p.scene, 0, 2.0, 0.8, 0.0);
  p.goal = WithBase(*p.scene, 0, 8.0, 3.2, M_PI / 2);
  return p;
}

/// Adds `count` uniform samples of the graph's space (seeded) as nodes, each `tie_every`-th
/// (> 0) twice.
void AddRandomNodes(RoadmapGraph& g, std::uint64_t seed, int count, int tie_every) {
  SeededStateSampler sampler(g.space(), seed);
  ompl::base::ScopedState<> x(g.space().space());
  for (int i = 0; i < count; ++i) {
    sampler.sampleUniform(x.get());
    g.AddNode(x.get());
    if (tie_every > 0 && i % tie_every == 0) g.AddNode(x.get());
  }
}

// FindNearest is the k smallest (distance, index) pairs of a full scan, nearest first, ties by
// index, with or without the arm planned (the base grid's rings and its x / y bound skip nodes
// unmeasured): checked against a brute-force sort on random nodes, duplicated nodes (exact
// ties) and a node equal to the query (distance 0), for k from 1 to more than the nodes, before
// and after truncating the graph; and on an arm-only space (the linear scan).
TEST(RoadmapGraphTest, FindNearestIsTheBruteForceKNearestWithTiesByIndex) {
  const auto scene = SceneFromText(NarrowPassageScene(1.0));
  const auto& ri = scene->robots()[0];
  for (const int variant : {0, 1, 2}) {  // base only, base + arm, arm only
    const bool arm = variant != 0;
    SpaceOptions o;
    o.plan_arm = arm;
    o.plan_base = variant != 2;
    o.base_region = Eigen::AlignedBox2d(Eigen::Vector2d(0, 0), Eigen::Vector2d(10, 4));
    RobotSpace space(ri.collision->robot, ri.q_start, o);
    RoadmapGraph g(space);
    AddRandomNodes(g, 21, 300, 7);  // every 7th twice: exact ties
    ompl::base::ScopedState<> x(space.space());
    SeededStateSampler sampler(space, 22);
    std::vector<int> near;
    std::vector<std::pair<double, int>> scratch;
    std::vector<double> q(static_cast<std::size_t>(space.dimension()));
    for (int trial = 0; trial < 80; ++trial) {
      // The second half after truncating a third of the nodes (the grid's cells drop them).
      if (trial == 40) g.Truncate(g.num_nodes() * 2 / 3, 0);
      if (trial % 4 == 0) {
        space.FromReals(g.reals(trial), x.get());  // a node itself: distance 0 first
      } else {
        sampler.sampleUniform(x.get());
      }
      space.ToReals(x.get(), q.data());
      std::vector<std::pair<double, int>> all;
      for (int i = 0; i < g.num_nodes(); ++i) all.emplace_back(space.RealsDistance(q.data(), g.reals(i)), i);
      std::sort(all.begin(), all.end());
      for (const int k : {1, 5, 12, 50, g.num_nodes() + 3}) {
        g.FindNearest(x.get(), k, near, scratch);
        const std::size_t m = std::min<std::size_t>(static_cast<std::size_t>(k), all.size());
        ASSERT_EQ(near.size(), m) << arm << " k " << k;
        ASSERT_EQ(scratch.size(), m) << arm << " k " << k;
        for (std::size_t j = 0; j < m; ++j) {
          ASSERT_EQ(near[j], all[j].second) << arm << " trial " << trial << " k " << k << " rank " << j;
          ASSERT_EQ(scratch[j], all[j]) << arm << " trial " << trial << " k " << k << " rank " << j;
        }
      }
      if (trial % 4 == 0) {
        EXPECT_EQ(scratch.front().first, 0.0);
      }
    }
  }
}

/// Grows a roadmap holding start (node 0) and goal (node 1) until they are connected.
/// Returns the number of nodes then, or -1 when the construction ended first.
int NodesToConnect(const Problem& p, RoadmapKind kind, std::uint64_t seed) {
  RoadmapGraph g(*p.space);
  ompl::base::ScopedState<> s(p.space->space()), t(p.space->space());
  p.space->ToState(p.start, s.get());
  p.space->ToState(p.goal, t.get());
  g.AddNode(s.get(), true);
  g.AddNode(t.get(), true);
  SeededStateSampler sampler(*p.space, seed);
  const StopTest connected = [&g] { return g.Component(0) == g.Component(1); };
  if (kind == RoadmapKind::kPrm) {
    PrmParams prm;
    prm.max_nodes = 4000;
    GrowPrm(g, *p.validity, sampler, prm, connected);
  } else {
    VisPrmParams vis;
    vis.max_failures = 5000;
    vis.cycle_neighbours = 0;
    GrowVisibilityPrm(g, *p.validity, sampler, vis, connected);
  }
  if (g.Component(0) != g.Component(1)) return -1;
  const std::vector<int> path = FindGraphPath(g, 0, 1);
  EXPECT_GE(path.size(), 2u);
  EXPECT_EQ(path.front(), 0);
  EXPECT_EQ(path.back(), 1);
  for (std::size_t i = 0; i + 1 < path.size(); ++i)
    EXPECT_TRUE(p.validity->CheckMotion(g.state(path[i]), g.state(path[i + 1]), 0.002));
  return g.num_nodes();
}

// Lazy PRM's loop on one GraphSearch (search, block an edge of the path, search again): every
// path is a shortest one over the edges not blocked, as an independent Dijkstra (a plain O(V^2)
// scan) computes it, with the same costs (lengths times random factors >= 1 on the later
// edges); and the searches after the first (from the third on guided by the backward
// Dijkstra's exact costs) expand far fewer nodes than as many plain A* searches.
TEST(RoadmapGraphTest, RepeatedSearchesAreShortestPathsAndExpandLess) {
  const auto scene = SceneFromText(NarrowPassageScene(1.0));
  const auto& ri = scene->robots()[0];
  SpaceOptions o;
  o.plan_arm = false;
  o.base_region = Eigen::AlignedBox2d(Eigen::Vector2d(0, 0), Eigen::Vector2d(10, 4));
  RobotSpace space(ri.collision->robot, ri.q_start, o);
  RoadmapGraph g(space);
  AddRandomNodes(g, 5, 400, 0);
  std::vector<int> near;
  std::vector<std::pair<double, int>> scratch;
  for (int i = 0; i < g.num_nodes(); ++i) {
    g.FindNearest(g.state(i), 7, near, scratch);
    for (int n : near)
      if (n != i && g.FindEdge(i, n) < 0) g.AddEdge(i, n);
  }
  const int first_factor = g.num_edges() / 2;
  std::vector<double> factor(static_cast<std::size_t>(g.num_edges() - first_factor));
  Rng rng(9);
  for (double& f : factor) f = rng.Uniform(1.0, 3.0);
  auto cost = [&](int e) { return g.edge(e).length * (e >= first_factor ? factor[static_cast<std::size_t>(e - first_factor)] : 1.0); };
  auto dijkstra = [&](int from, int to, const std::vector<char>& blocked) {
    const int n = g.num_nodes();
    std::vector<double> d(static_cast<std::size_t>(n), std::numeric_limits<double>::infinity());
    std::vector<char> done(static_cast<std::size_t>(n), 0);
    d[static_cast<std::size_t>(from)] = 0.0;
    for (;;) {
      int u = -1;
      for (int v = 0; v < n; ++v)
        if (!done[static_cast<std::size_t>(v)] && std::isfinite(d[static_cast<std::size_t>(v)]) &&
            (u < 0 || d[static_cast<std::size_t>(v)] < d[static_cast<std::size_t>(u)]))
          u = v;
      if (u < 0 || u == to) break;
      done[static_cast<std::size_t>(u)] = 1;
      for (const auto& [v, e] : g.neighbours(u))
        if (!blocked[static_cast<std::size_t>(e)])
          d[static_cast<std::size_t>(v)] = std::min(d[static_cast<std::size_t>(v)], d[static_cast<std::size_t>(u)] + cost(e));
    }
    return d[static_cast<std::size_t>(to)];
  };
  int pairs = 0;
  long focused = 0, plain = 0;
  for (const auto& [s, t] : {std::pair{3, 250}, std::pair{17, 321}, std::pair{40, 99}}) {
    std::vector<char> blocked(static_cast<std::size_t>(g.num_edges()), 0);
    GraphSearch search(g, t, &factor, first_factor);
    for (int k = 0; k < 25; ++k) {
      const std::vector<int> path = search.Find(s, blocked);
      GraphSearch fresh(g, t, &factor, first_factor);
      const std::vector<int> reference = fresh.Find(s, blocked);
      const double best = dijkstra(s, t, blocked);
      if (!std::isfinite(best)) {
        EXPECT_TRUE(path.empty());
        break;
      }
      ASSERT_GE(path.size(), 2u);
      EXPECT_EQ(path.front(), s);
      EXPECT_EQ(path.back(), t);
      double length = 0.0;
      std::vector<int> edges;
      for (std::size_t i = 0; i + 1 < path.size(); ++i) {
        const int e = g.FindEdge(path[i], path[i + 1]);
        ASSERT_GE(e, 0);
        EXPECT_FALSE(blocked[static_cast<std::size_t>(e)]);
        length += cost(e);
        edges.push_back(e);
      }
      EXPECT_NEAR(length, best, 1e-9 * best) << "search " << k;
      if (k > 0) plain += fresh.expanded();
      ++pairs;
      blocked[static_cast<std::size_t>(edges[edges.size() / 2])] = 1;
      if (k == 0) focused -= search.expanded();  // count the searches after the first
    }
    focused += search.expanded();
  }
  EXPECT_GE(pairs, 40);
  // The later searches, the backward Dijkstra included, against as many plain A* searches.
  EXPECT_LT(focused, plain / 2) << "focused " << focused << " plain " << plain;
}

TEST(RoadmapGraphTest, VisibilityPrmNeedsFarFewerNodesThanPrmForTheSameSuccess) {
  const Problem p = MakeProblem(0.9);  // 0.6 m wide base: 15 cm clearance each side
  double prm_nodes = 0, vis_nodes = 0;
  const int kSeeds = 4;
  for (int seed = 1; seed <= kSeeds; ++seed) {
    const int a = NodesToConnect(p, RoadmapKind::kPrm, seed);
    const int b = NodesToConnect(p, RoadmapKind::kVisibilityPrm, seed);
    ASSERT_GT(a, 0) << "PRM seed " << seed;  // both succeed on every seed
    ASSERT_GT(b, 0) << "Visibility-PRM seed " << seed;
    prm_nodes += a;
    vis_nodes += b;
  }
  std::printf("nodes to connect: PRM %.1f, Visibility-PRM %.1f (mean of %d seeds)\n", prm_nodes / kSeeds,
              vis_nodes / kSeeds, kSeeds);
  EXPECT_LT(vis_nodes, 0.25 * prm_nodes);
}

TEST(RoadmapGraphTest, VisibilityPrmGuardsDoNotSeeEachOther) {
  const Problem p = MakeProblem(1.2);
  RoadmapGraph g(*p.space);
  SeededStateSampler sampler(*p.space, 4);
  VisPrmParams vis;
  vis.max_failures = 50;
  vis.cycle_neighbours = 0;  // pure algorithm 2
  const GrowStats st = GrowVisibilityPrm(g, *p.validity, sampler, vis, {});
  EXPECT_FALSE(st.stopped);
  ASSERT_GE(g.num_guards(), 2);
  for (int a = 0; a < g.num_nodes(); ++a) {
    for (int b = a + 1; b < g.num_nodes(); ++b) {
      if (g.is_guard(a) && g.is_guard(b)) {
        EXPECT_FALSE(p.validity->CheckMotion(g.state(a), g.state(b)));
      }
    }
  }
  // Connectors join guards of different components: every edge has exactly one guard end.
  for (int e = 0; e < g.num_edges(); ++e) EXPECT_NE(g.is_guard(g.edge(e).a), g.is_guard(g.edge(e).b));
  EXPECT_EQ(g.num_edges(), g.num_nodes() - g.num_components());  // a forest
}

TEST(RoadmapGraphTest, TruncateRestoresComponents) {
  const Problem p = MakeProblem(1.2);
  RoadmapGraph g(*p.space);
  ompl::base::ScopedState<> s(p.space->space());
  p.space->ToState(p.start, s.get());
  for (int i = 0; i < 4; ++i) g.AddNode(s.get());
  g.AddEdge(0, 1);
  g.AddEdge(2, 3);
  EXPECT_EQ(g.num_components(), 2);
  g.AddEdge(1, 2);
  EXPECT_EQ(g.num_components(), 1);
  g.Truncate(4, 2);
  EXPECT_EQ(g.num_components(), 2);
  EXPECT_EQ(g.FindEdge(1, 2), -1);
  EXPECT_EQ(g.FindEdge(3, 2), 1);
  EXPECT_TRUE(FindGraphPath(g, 0, 3).empty());
}

TEST(RoadmapGraphTest, DensifyAddsNodesWithValidEdgesAndCycles) {
  const Problem p = MakeProblem(1.2);
  RoadmapGraph g(*p.space);
  SeededStateSampler sampler(*p.space, 2);
  VisPrmParams vis;
  vis.max_failures = 30;
  vis.cycle_neighbours = 0;
  GrowVisibilityPrm(g, *p.validity, sampler, vis, {});
  const int nodes = g.num_nodes(), edges = g.num_edges();
  DensifyParams dense;
  dense.nodes = 60;
  dense.k_neighbours = 6;
  const GrowStats st = DensifyRoadmap(g, *p.validity, sampler, dense, {});
  EXPECT_FALSE(st.stopped);
  EXPECT_EQ(g.num_nodes(), nodes + 60);
  EXPECT_GT(g.num_edges() - edges, 60);  // several edges per new node: cycles
  EXPECT_GT(g.num_edges(), g.num_nodes() - g.num_components());
  for (int e = edges; e < g.num_edges(); ++e) {
    EXPECT_TRUE(p.validity->IsValid(g.state(g.edge(e).a)));
    EXPECT_TRUE(p.validity->CheckMotion(g.state(g.edge(e).a), g.state(g.edge(e).b), 0.002)) << "edge " << e;
  }
}

// Truncating with the components saved before the additions gives the components of a
// recomputation from scratch.
TEST(RoadmapGraphTest, TruncateFromSavedComponentsMatchesARecomputation) {
  const Problem p = MakeProblem(1.2);
  RoadmapGraph g(*p.space), h(*p.space);
  ompl::base::ScopedState<> s(p.space->space());
  p.space->ToState(p.start, s.get());
  for (int i = 0; i < 12; ++i) {
    g.AddNode(s.get());
    h.AddNode(s.get());
  }
  const std::pair<int, int> before[] = {{0, 1}, {2, 3}, {3, 4}, {6, 7}};
  const std::pair<int, int> after[] = {{1, 2}, {5, 6}, {8, 9}, {10, 11}, {4, 8}};
  for (const auto& [a, b] : before) {
    g.AddEdge(a, b);
    h.AddEdge(a, b);
  }
  RoadmapGraph::Components saved;
  g.SaveComponents(saved);
  for (RoadmapGraph* x : {&g, &h}) {
    x->AddNode(s.get());
    for (const auto& [a, b] : after) x->AddEdge(a, b);
    x->AddEdge(12, 0);
  }
  ASSERT_EQ(g.num_components(), 3);  // {0..4, 8, 9, 12}, {5, 6, 7}, {10, 11}: not what was saved
  // Keep two of the later edges (not the new node): components from the saved ones.
  g.Truncate(12, static_cast<int>(std::size(before)) + 2, &saved);
  h.Truncate(12, static_cast<int>(std::size(before)) + 2);
  EXPECT_EQ(g.num_components(), h.num_components());
  EXPECT_EQ(g.num_components(), 12 - 6);
  for (int a = 0; a < 12; ++a)
    for (int b = 0; b < 12; ++b) EXPECT_EQ(g.Component(a) == g.Component(b), h.Component(a) == h.Component(b));
}

double GraphDistance(const RoadmapGraph& g, int a, int b) {
  const std::vector<int> path = FindGraphPath(g, a, b);
  if (path.empty()) return std::numeric_limits<double>::infinity();
  double d = 0.0;
  for (std::size_t i = 0; i + 1 < path.size(); ++i) d += g.edge(g.FindEdge(path[i], path[i + 1])).length;
  return d;
}

// After AddUsefulCycles every node is within `stretch` times the direct distance, through the
// graph, of each of its k nearest nodes it sees directly; the edges it adds are valid at a
// tenth of the resolution. Without it the bound does not hold on this roadmap.
TEST(RoadmapGraphTest, UsefulCyclesBoundTheStretchToVisibleNeighbours) {
  const Problem p = MakeProblem(1.2);
  RoadmapGraph g(*p.space);
  SeededStateSampler sampler(*p.space, 2);
  VisPrmParams vis;
  vis.max_failures = 30;
  GrowVisibilityPrm(g, *p.validity, sampler, vis, {});
  DensifyParams dense;
  dense.nodes = 60;
  dense.k_neighbours = 4;
  DensifyRoadmap(g, *p.validity, sampler, dense, {});
  const CycleParams cycles{.k_neighbours = 8, .stretch = 1.2};
  auto violations = [&] {
    int bad = 0;
    std::vector<int> near;
    std::vector<std::pair<double, int>> scratch;
    for (int a = 0; a < g.num_nodes(); ++a) {
      g.FindNearest(g.state(a), cycles.k_neighbours + 1, near, scratch);
      for (std::size_t j = 0; j < near.size(); ++j) {
        const int b = near[j];
        if (b == a || scratch[j].first <= 0.0 || !p.validity->CheckMotion(g.state(a), g.state(b))) continue;
        if (GraphDistance(g, a, b) > cycles.stretch * scratch[j].first * (1 + 1e-12)) ++bad;
      }
    }
    return bad;
  };
  ASSERT_GT(violations(), 0);
  const int edges = g.num_edges();
  const GrowStats st = AddUsefulCycles(g, *p.validity, cycles, {});
  EXPECT_FALSE(st.stopped);
  EXPECT_GT(g.num_edges(), edges);
  EXPECT_GE(st.motion_checks, g.num_edges() - edges);
  EXPECT_EQ(violations(), 0);
  for (int e = edges; e < g.num_edges(); ++e)
    EXPECT_TRUE(p.validity->CheckMotion(g.state(g.edge(e).a), g.state(g.edge(e).b), 0.002)) << "edge " << e;
  EXPECT_THAT([&] { AddUsefulCycles(g, *p.validity, {.k_neighbours = 4, .stretch = 1.0}, {}); },
              ::testing::ThrowsMessage<InvalidArgument>(HasSubstr("CycleParams.stretch must be > 1, got 1")));
  EXPECT_THAT([&] { AddUsefulCycles(g, *p.validity, {.k_neighbours = -1, .stretch = 1.2}, {}); },
              ::testing::ThrowsMessage<InvalidArgument>(HasSubstr("CycleParams.k_neighbours must be >= 0, got -1")));
}

TEST(RoadmapGraphTest, RejectsBadParameters) {
  const Problem p = MakeProblem(1.2);
  RoadmapGraph g(*p.space);
  SeededStateSampler sampler(*p.space, 1);
  PrmParams prm;
  prm.k_neighbours = 0;
  EXPECT_THAT([&] { GrowPrm(g, *p.validity, sampler, prm, {}); },
              ::testing::ThrowsMessage<InvalidArgument>(HasSubstr("k_neighbours must be >= 1, got 0")));
  VisPrmParams vis;
  vis.max_failures = 0;
  EXPECT_THAT([&] { GrowVisibilityPrm(g, *p.validity, sampler, vis, {}); },
              ::testing::ThrowsMessage<InvalidArgument>(HasSubstr("max_failures must be >= 1, got 0")));
  DensifyParams dense;
  dense.k_neighbours = 0;
  EXPECT_THAT([&] { DensifyRoadmap(g, *p.validity, sampler, dense, {}); },
              ::testing::ThrowsMessage<InvalidArgument>(HasSubstr("DensifyParams.k_neighbours must be >= 1, got 0")));
  dense = {};
  dense.template_fraction = 1.5;
  EXPECT_THAT([&] { DensifyRoadmap(g, *p.validity, sampler, dense, {}); },
              ::testing::ThrowsMessage<InvalidArgument>(HasSubstr("template_fraction must be in [0, 1], got 1.5")));
  dense = {};
  dense.nodes = -1;
  EXPECT_THAT([&] { DensifyRoadmap(g, *p.validity, sampler, dense, {}); },
              ::testing::ThrowsMessage<InvalidArgument>(HasSubstr("DensifyParams.nodes must be >= 0, got -1")));
}

}  // namespace
}  // namespace imap::planning
