#include "core/planning/roadmap_graph.h"

#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <limits>
#include <queue>

#include "core/common/check.h"

namespace imap::planning {

namespace ob = ompl::base;

RoadmapGraph::RoadmapGraph(const RobotSpace& space) : space_(space) {}

RoadmapGraph::~RoadmapGraph() { Clear(); }

void RoadmapGraph::Clear() {
  for (ob::State* s : states_) space_.space()->freeState(s);
  states_.clear();
  guard_.clear();
  edges_.clear();
  adjacency_.clear();
  parent_.clear();
  size_.clear();
  num_components_ = 0;
}

void RoadmapGraph::Truncate(int num_nodes, int num_edges) {
  IMAP_DEMAND(num_nodes >= 0 && num_nodes <= this->num_nodes() && num_edges >= 0 && num_edges <= this->num_edges());
  // Edges are appended to both endpoints' lists in index order: the removed ones are the tails.
  for (std::size_t e = edges_.size(); e-- > static_cast<std::size_t>(num_edges);) {
    const Edge& edge = edges_[e];
    for (const int v : {edge.a, edge.b}) {
      auto& list = adjacency_[static_cast<std::size_t>(v)];
      IMAP_DEMAND(!list.empty() && list.back().second == static_cast<int>(e));
      list.pop_back();
    }
  }
  edges_.resize(static_cast<std::size_t>(num_edges));
  for (std::size_t i = static_cast<std::size_t>(num_nodes); i < states_.size(); ++i) space_.space()->freeState(states_[i]);
  states_.resize(static_cast<std::size_t>(num_nodes));
  guard_.resize(static_cast<std::size_t>(num_nodes));
  adjacency_.resize(static_cast<std::size_t>(num_nodes));
  for (const Edge& e : edges_) IMAP_DEMAND(e.a < num_nodes && e.b < num_nodes);
  // Components from scratch (union-find over the kept edges; no allocation).
  parent_.resize(static_cast<std::size_t>(num_nodes));
  size_.assign(static_cast<std::size_t>(num_nodes), 1);
  for (int i = 0; i < num_nodes; ++i) parent_[static_cast<std::size_t>(i)] = i;
  num_components_ = num_nodes;
  for (const Edge& e : edges_) Union(e.a, e.b);
}

void RoadmapGraph::Union(int a, int b) {
  int ra = Component(a), rb = Component(b);
  if (ra == rb) return;
  if (size_[static_cast<std::size_t>(ra)] < size_[static_cast<std::size_t>(rb)]) std::swap(ra, rb);
  parent_[static_cast<std::size_t>(rb)] = ra;
  size_[static_cast<std::size_t>(ra)] += size_[static_cast<std::size_t>(rb)];
  --num_components_;
}

int RoadmapGraph::FindEdge(int a, int b) const {
  for (const auto& [v, e] : adjacency_[static_cast<std::size_t>(a)])
    if (v == b) return e;
  return -1;
}

int RoadmapGraph::AddNode(const ob::State* state, bool guard) {
  ob::State* s = space_.space()->allocState();
  space_.space()->copyState(s, state);
  states_.push_back(s);
  guard_.push_back(guard ? 1 : 0);
  adjacency_.emplace_back();
  parent_.push_back(num_nodes() - 1);
  size_.push_back(1);
  ++num_components_;
  return num_nodes() - 1;
}

int RoadmapGraph::AddEdge(int a, int b) {
  IMAP_DEMAND(a >= 0 && b >= 0 && a < num_nodes() && b < num_nodes() && a != b);
  const int e = num_edges();
  edges_.push_back({a, b, space_.space()->distance(state(a), state(b))});
  adjacency_[static_cast<std::size_t>(a)].emplace_back(b, e);
  adjacency_[static_cast<std::size_t>(b)].emplace_back(a, e);
  Union(a, b);
  return e;
}

int RoadmapGraph::Component(int i) const {
  while (parent_[static_cast<std::size_t>(i)] != i) i = parent_[static_cast<std::size_t>(i)];
  return i;
}

int RoadmapGraph::num_guards() const {
  return static_cast<int>(std::count(guard_.begin(), guard_.end(), 1));
}

void RoadmapGraph::FindNearest(const ob::State* s, int k, std::vector<int>& out,
                               std::vector<std::pair<double, int>>& scratch) const {
  scratch.clear();
  for (int i = 0; i < num_nodes(); ++i) scratch.emplace_back(space_.space()->distance(s, state(i)), i);
  const std::size_t m = std::min<std::size_t>(static_cast<std::size_t>(std::max(k, 0)), scratch.size());
  std::partial_sort(scratch.begin(), scratch.begin() + static_cast<std::ptrdiff_t>(m), scratch.end());
  out.clear();
  for (std::size_t j = 0; j < m; ++j) out.push_back(scratch[j].second);
}

namespace {

using Clock = std::chrono::steady_clock;

/// Samples until a valid state is found or `stop` fires; false when stopped.
bool SampleValid(ob::StateSampler& sampler, const RobotValidity& validity, ob::State* q, GrowStats& stats,
                 const StopTest& stop) {
  while (!(stop && stop())) {
    sampler.sampleUniform(q);
    ++stats.samples;
    if (validity.IsValid(q)) return true;
    ++stats.invalid_samples;
  }
  return false;
}

double Seconds(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

}  // namespace

GrowStats GrowPrm(RoadmapGraph& graph, const RobotValidity& validity, ob::StateSampler& sampler,
                  const PrmParams& params, const StopTest& stop, const ProgressCallback& progress) {
  IMAP_CHECK_ARG(params.max_nodes >= 1, fmt::format("PrmParams.max_nodes must be >= 1, got {}", params.max_nodes));
  IMAP_CHECK_ARG(params.k_neighbours >= 1,
                 fmt::format("PrmParams.k_neighbours must be >= 1, got {}", params.k_neighbours));
  const auto t0 = Clock::now();
  GrowStats stats;
  const ob::StateSpacePtr& space = graph.space().space();
  ob::State* q = space->allocState();
  std::vector<int> near;
  std::vector<std::pair<double, int>> scratch;
  const int start_nodes = graph.num_nodes();
  const int target = std::max(params.max_nodes, start_nodes);
  while (graph.num_nodes() < target) {
    if (!SampleValid(sampler, validity, q, stats, stop)) {
      stats.stopped = true;
      break;
    }
    graph.FindNearest(q, params.k_neighbours, near, scratch);
    const int n = graph.AddNode(q);
    for (int m : near) {
      if (!params.connect_same_component && graph.Component(m) == graph.Component(n)) continue;
      ++stats.motion_checks;
      if (validity.CheckMotion(graph.state(m), graph.state(n))) graph.AddEdge(m, n);
    }
    if (progress) progress(static_cast<double>(graph.num_nodes() - start_nodes) / (target - start_nodes), graph);
  }
  space->freeState(q);
  stats.seconds = Seconds(t0);
  return stats;
}

GrowStats GrowVisibilityPrm(RoadmapGraph& graph, const RobotValidity& validity, ob::StateSampler& sampler,
                            const VisPrmParams& params, const StopTest& stop, const ProgressCallback& progress) {
  IMAP_CHECK_ARG(params.max_failures >= 1,
                 fmt::format("VisPrmParams.max_failures must be >= 1, got {}", params.max_failures));
  IMAP_CHECK_ARG(params.max_nodes >= 1, fmt::format("VisPrmParams.max_nodes must be >= 1, got {}", params.max_nodes));
  const auto t0 = Clock::now();
  GrowStats stats;
  const ob::StateSpacePtr& space = graph.space().space();
  ob::State* q = space->allocState();
  std::vector<int> order;
  std::vector<std::pair<double, int>> scratch;
  // One visible guard per component: (component representative, guard).
  std::vector<std::pair<int, int>> visible;
  int ntry = 0;
  while (ntry < params.max_failures && graph.num_nodes() < params.max_nodes) {
    if (!SampleValid(sampler, validity, q, stats, stop)) {
      stats.stopped = true;
      break;
    }
    // Guards nearest first: the first visible guard of a component is found sooner.
    graph.FindNearest(q, graph.num_nodes(), order, scratch);
    visible.clear();
    for (int g : order) {
      if (!graph.is_guard(g)) continue;
      const int comp = graph.Component(g);
      if (std::any_of(visible.begin(), visible.end(), [comp](const auto& v) { return v.first == comp; })) continue;
      ++stats.motion_checks;
      if (validity.CheckMotion(q, graph.state(g))) visible.emplace_back(comp, g);
    }
    if (visible.empty()) {
      graph.AddNode(q, /*guard=*/true);  // q sees no guard: a new guard
      ntry = 0;
    } else if (visible.size() >= 2) {
      const int c = graph.AddNode(q, /*guard=*/false);  // connector: merges the components it sees
      for (const auto& v : visible) graph.AddEdge(c, v.second);
      ++ntry;
    } else {
      ++stats.rejected;  // seen by one component only: adds nothing to coverage or connectivity
      ++ntry;
    }
    if (progress) progress(static_cast<double>(ntry) / params.max_failures, graph);
  }
  // Useful cycles: direct edges between nearby nodes that see each other (never two guards:
  // they do not, by construction).
  const int nodes = graph.num_nodes();
  for (int a = 0; a < nodes && params.cycle_neighbours > 0 && !(stop && stop()); ++a) {
    graph.FindNearest(graph.state(a), params.cycle_neighbours + 1, order, scratch);
    for (int b : order) {
      if (b <= a || (graph.is_guard(a) && graph.is_guard(b)) || graph.FindEdge(a, b) >= 0) continue;
      ++stats.motion_checks;
      if (validity.CheckMotion(graph.state(a), graph.state(b))) graph.AddEdge(a, b);
    }
  }
  space->freeState(q);
  stats.seconds = Seconds(t0);
  return stats;
}

GrowStats DensifyRoadmap(RoadmapGraph& graph, const RobotValidity& validity, ob::StateSampler& sampler,
                         const DensifyParams& params, const StopTest& stop, const ProgressCallback& progress) {
  IMAP_CHECK_ARG(params.nodes >= 0, fmt::format("DensifyParams.nodes must be >= 0, got {}", params.nodes));
  IMAP_CHECK_ARG(params.k_neighbours >= 1,
                 fmt::format("DensifyParams.k_neighbours must be >= 1, got {}", params.k_neighbours));
  IMAP_CHECK_ARG(params.template_fraction >= 0.0 && params.template_fraction <= 1.0,
                 fmt::format("DensifyParams.template_fraction must be in [0, 1], got {}", params.template_fraction));
  const auto t0 = Clock::now();
  GrowStats stats;
  const RobotSpace& rs = graph.space();
  const ob::StateSpacePtr& space = rs.space();
  ob::State* q = space->allocState();
  ob::State* slice = space->allocState();
  // The template slice: the planned non-base entries at the template's values.
  const bool has_slice = rs.dimension() > 3 && rs.kinds()[0] == EntryKind::kBaseX;
  std::vector<double> reals(static_cast<std::size_t>(rs.dimension())), fixed(reals.size());
  rs.ToState(rs.q_template(), slice);
  rs.ToReals(slice, fixed.data());
  std::vector<int> near;
  std::vector<std::pair<double, int>> scratch;
  double owed = 0.0;  // template samples owed (deterministic interleaving)
  for (int added = 0; added < params.nodes;) {
    if (stop && stop()) {
      stats.stopped = true;
      break;
    }
    sampler.sampleUniform(q);
    ++stats.samples;
    owed += params.template_fraction;
    if (has_slice && owed >= 1.0) {
      owed -= 1.0;
      rs.ToReals(q, reals.data());
      std::copy(fixed.begin() + 3, fixed.end(), reals.begin() + 3);
      rs.FromReals(reals.data(), q);
    }
    if (!validity.IsValid(q)) {
      ++stats.invalid_samples;
      continue;
    }
    graph.FindNearest(q, params.k_neighbours, near, scratch);
    const int n = graph.AddNode(q);
    for (int m : near) {
      ++stats.motion_checks;
      if (validity.CheckMotion(graph.state(m), graph.state(n))) graph.AddEdge(m, n);
    }
    ++added;
    if (progress) progress(static_cast<double>(added) / params.nodes, graph);
  }
  space->freeState(slice);
  space->freeState(q);
  stats.seconds = Seconds(t0);
  return stats;
}

std::vector<int> FindGraphPath(const RoadmapGraph& graph, int from, int to, const std::vector<char>* blocked,
                               const std::vector<double>* cost_factor) {
  const int n = graph.num_nodes();
  IMAP_DEMAND(from >= 0 && from < n && to >= 0 && to < n);
  if (graph.Component(from) != graph.Component(to)) return {};
  GraphSearch search(graph, to, cost_factor);
  if (blocked != nullptr) return search.Find(from, *blocked);
  return search.Find(from, std::vector<char>(static_cast<std::size_t>(graph.num_edges()), 0));
}

GraphSearch::GraphSearch(const RoadmapGraph& graph, int to, const std::vector<double>* cost_factor)
    : graph_(graph), to_(to), num_edges_(graph.num_edges()) {
  const int n = graph.num_nodes();
  IMAP_DEMAND(to >= 0 && to < n);
  IMAP_DEMAND(cost_factor == nullptr || static_cast<int>(cost_factor->size()) == graph.num_edges());
  offsets_.resize(static_cast<std::size_t>(n) + 1);
  offsets_[0] = 0;
  for (int i = 0; i < n; ++i)
    offsets_[static_cast<std::size_t>(i) + 1] = offsets_[static_cast<std::size_t>(i)] + static_cast<int>(graph.neighbours(i).size());
  arcs_.reserve(static_cast<std::size_t>(offsets_.back()));
  for (int i = 0; i < n; ++i) {
    for (const auto& [v, e] : graph.neighbours(i)) {
      const double factor = cost_factor != nullptr ? (*cost_factor)[static_cast<std::size_t>(e)] : 1.0;
      arcs_.push_back({v, e, factor * graph.edge(e).length});
    }
  }
  h_.assign(static_cast<std::size_t>(n), -1.0);
  g_.resize(static_cast<std::size_t>(n));
  prev_.resize(static_cast<std::size_t>(n));
  closed_.resize(static_cast<std::size_t>(n));
}

std::vector<int> GraphSearch::Find(int from, const std::vector<char>& blocked) {
  const int n = static_cast<int>(h_.size());
  IMAP_DEMAND(from >= 0 && from < n && blocked.size() == static_cast<std::size_t>(num_edges_));
  if (graph_.Component(from) != graph_.Component(to_)) return {};
  const ob::StateSpacePtr& space = graph_.space().space();
  auto h = [&](int v) {
    double& x = h_[static_cast<std::size_t>(v)];
    if (x < 0.0) x = space->distance(graph_.state(v), graph_.state(to_));
    return x;
  };
  std::fill(g_.begin(), g_.end(), std::numeric_limits<double>::infinity());
  std::fill(prev_.begin(), prev_.end(), -1);
  std::fill(closed_.begin(), closed_.end(), 0);
  using Item = std::pair<double, int>;  // (f = g + h, node)
  std::priority_queue<Item, std::vector<Item>, std::greater<Item>> open;
  g_[static_cast<std::size_t>(from)] = 0.0;
  open.emplace(h(from), from);
  while (!open.empty()) {
    const int u = open.top().second;
    open.pop();
    if (closed_[static_cast<std::size_t>(u)]) continue;
    closed_[static_cast<std::size_t>(u)] = 1;
    if (u == to_) break;
    const double gu = g_[static_cast<std::size_t>(u)];
    const Arc* end = arcs_.data() + offsets_[static_cast<std::size_t>(u) + 1];
    for (const Arc* a = arcs_.data() + offsets_[static_cast<std::size_t>(u)]; a != end; ++a) {
      if (closed_[static_cast<std::size_t>(a->v)] || blocked[static_cast<std::size_t>(a->e)]) continue;
      const double gv = gu + a->cost;
      if (gv < g_[static_cast<std::size_t>(a->v)]) {
        g_[static_cast<std::size_t>(a->v)] = gv;
        prev_[static_cast<std::size_t>(a->v)] = u;
        open.emplace(gv + h(a->v), a->v);
      }
    }
  }
  if (!closed_[static_cast<std::size_t>(to_)]) return {};
  std::vector<int> path;
  for (int v = to_; v != -1; v = prev_[static_cast<std::size_t>(v)]) path.push_back(v);
  std::reverse(path.begin(), path.end());
  return path;
}

}  // namespace imap::planning
