#include "core/planning/roadmap_graph.h"

#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <queue>
#include <ompl/base/spaces/SE2StateSpace.h>

#include "core/common/check.h"

namespace imap::planning {

namespace ob = ompl::base;

namespace {
constexpr std::size_t kMaxDim = 64;  // planned entries (as RobotValidity's bound)
}  // namespace

RoadmapGraph::RoadmapGraph(const RobotSpace& space)
    : space_(space), dim_(static_cast<std::size_t>(space.dimension())) {
  IMAP_DEMAND(dim_ <= kMaxDim);
  if (!space.kinds().empty() && space.kinds()[0] == EntryKind::kBaseX) {
    const auto& b = space.space()->as<ob::CompoundStateSpace>()->getSubspace(0)->as<ob::SE2StateSpace>()->getBounds();
    const double w = b.high[0] - b.low[0], h = b.high[1] - b.low[1];
    if (std::isfinite(w) && std::isfinite(h) && w > 0.0 && h > 0.0) {
      // About 32 cells along the longer side: a few nodes per cell for roadmaps of hundreds.
      grid_ = true;
      grid_x0_ = b.low[0];
      grid_y0_ = b.low[1];
      grid_cell_ = std::max(w, h) / 32.0;
      grid_nx_ = std::max(1, static_cast<int>(std::ceil(w / grid_cell_)));
      grid_ny_ = std::max(1, static_cast<int>(std::ceil(h / grid_cell_)));
      cells_.resize(static_cast<std::size_t>(grid_nx_) * static_cast<std::size_t>(grid_ny_));
    }
  }
}

int RoadmapGraph::CellOf(const double* reals) const {
  const int x = std::clamp(static_cast<int>(std::floor((reals[0] - grid_x0_) / grid_cell_)), 0, grid_nx_ - 1);
  const int y = std::clamp(static_cast<int>(std::floor((reals[1] - grid_y0_) / grid_cell_)), 0, grid_ny_ - 1);
  return y * grid_nx_ + x;
}

RoadmapGraph::~RoadmapGraph() { Clear(); }

void RoadmapGraph::Clear() {
  for (ob::State* s : states_) space_.space()->freeState(s);
  for (std::vector<int>& cell : cells_) cell.clear();
  states_.clear();
  reals_.clear();
  guard_.clear();
  edges_.clear();
  adjacency_.clear();
  parent_.clear();
  size_.clear();
  num_components_ = 0;
}

void RoadmapGraph::SaveComponents(Components& out) const {
  out.nodes = num_nodes();
  out.edges = num_edges();
  out.count = num_components_;
  out.parent.assign(parent_.begin(), parent_.end());
  out.size.assign(size_.begin(), size_.end());
}

void RoadmapGraph::Truncate(int num_nodes, int num_edges, const Components* saved) {
  IMAP_DEMAND(num_nodes >= 0 && num_nodes <= this->num_nodes() && num_edges >= 0 && num_edges <= this->num_edges());
  IMAP_DEMAND(saved == nullptr || (saved->nodes <= num_nodes && saved->edges <= num_edges &&
                                   saved->parent.size() == static_cast<std::size_t>(saved->nodes)));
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
  // Cells list their nodes in index order: the removed ones are the tails, last first.
  if (grid_) {
    for (int i = this->num_nodes(); i-- > num_nodes;) {
      std::vector<int>& cell = cells_[static_cast<std::size_t>(CellOf(reals(i)))];
      IMAP_DEMAND(!cell.empty() && cell.back() == i);
      cell.pop_back();
    }
  }
  for (std::size_t i = static_cast<std::size_t>(num_nodes); i < states_.size(); ++i) space_.space()->freeState(states_[i]);
  states_.resize(static_cast<std::size_t>(num_nodes));
  reals_.resize(static_cast<std::size_t>(num_nodes) * dim_);
  guard_.resize(static_cast<std::size_t>(num_nodes));
  adjacency_.resize(static_cast<std::size_t>(num_nodes));
  // Edges older than `saved` join nodes older than it (< saved->nodes <= num_nodes).
  const std::size_t first = saved != nullptr ? static_cast<std::size_t>(saved->edges) : 0;
  for (std::size_t e = first; e < edges_.size(); ++e) IMAP_DEMAND(edges_[e].a < num_nodes && edges_[e].b < num_nodes);
  // Components: the saved ones (or singletons) and the union of the edges after them.
  parent_.resize(static_cast<std::size_t>(num_nodes));
  size_.resize(static_cast<std::size_t>(num_nodes));
  int from = 0;
  if (saved != nullptr) {
    std::copy(saved->parent.begin(), saved->parent.end(), parent_.begin());
    std::copy(saved->size.begin(), saved->size.end(), size_.begin());
    from = saved->nodes;
  }
  for (int i = from; i < num_nodes; ++i) {
    parent_[static_cast<std::size_t>(i)] = i;
    size_[static_cast<std::size_t>(i)] = 1;
  }
  num_components_ = (saved != nullptr ? saved->count : 0) + (num_nodes - from);
  for (std::size_t e = first; e < edges_.size(); ++e) Union(edges_[e].a, edges_[e].b);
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
  reals_.resize(reals_.size() + dim_);
  space_.ToReals(s, reals_.data() + reals_.size() - dim_);
  if (grid_) cells_[static_cast<std::size_t>(CellOf(reals_.data() + reals_.size() - dim_))].push_back(num_nodes() - 1);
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
  out.clear();
  double q[kMaxDim];
  space_.ToReals(s, q);
  const std::size_t m = std::min<std::size_t>(static_cast<std::size_t>(std::max(k, 0)), states_.size());
  if (m == 0) return;
  // The m smallest (distance, index) pairs so far, as a max-heap (lexicographic: the result
  // does not depend on the order nodes are visited in). With the base planned, a node's
  // distance is at least max(|dx|, |dy|) (RealsDistance's first term is the xy distance, the
  // others are >= 0): a node whose bound exceeds the m-th distance, beyond rounding, cannot
  // enter and its distance is not computed; nor is the rest of its sum once it exceeds it.
  const bool base = !space_.kinds().empty() && space_.kinds()[0] == EntryKind::kBaseX;
  auto consider = [&](int i) {
    const double* r = reals(i);
    if (scratch.size() < m) {
      scratch.emplace_back(space_.RealsDistance(q, r), i);
      std::push_heap(scratch.begin(), scratch.end());
      return;
    }
    const auto [worst, worst_i] = scratch.front();
    if (base && std::max(std::abs(q[0] - r[0]), std::abs(q[1] - r[1])) * (1.0 - 1e-12) > worst) return;
    const double d = space_.RealsDistanceBelow(q, r, std::nextafter(worst, std::numeric_limits<double>::infinity()));
    if (d < worst || (d == worst && i < worst_i)) {
      std::pop_heap(scratch.begin(), scratch.end());
      scratch.back() = {d, i};
      std::push_heap(scratch.begin(), scratch.end());
    }
  };
  if (!grid_) {
    for (int i = 0; i < num_nodes(); ++i) consider(i);
  } else {
    // Rings of cells about q's: a node in ring r is more than (r - 1) cells away in x or y.
    const int c = CellOf(q);
    const int cx = c % grid_nx_, cy = c / grid_nx_;
    const int last = std::max(std::max(cx, grid_nx_ - 1 - cx), std::max(cy, grid_ny_ - 1 - cy));
    auto visit = [&](int x, int y) {
      if (x < 0 || y < 0 || x >= grid_nx_ || y >= grid_ny_) return;
      for (const int i : cells_[static_cast<std::size_t>(y * grid_nx_ + x)]) consider(i);
    };
    for (int r = 0; r <= last; ++r) {
      if (scratch.size() == m && (r - 1) * grid_cell_ * (1.0 - 1e-12) > scratch.front().first) break;
      if (r == 0) {
        visit(cx, cy);
        continue;
      }
      for (int x = cx - r; x <= cx + r; ++x) {
        visit(x, cy - r);
        visit(x, cy + r);
      }
      for (int y = cy - r + 1; y <= cy + r - 1; ++y) {
        visit(cx - r, y);
        visit(cx + r, y);
      }
    }
  }
  std::sort_heap(scratch.begin(), scratch.end());
  for (const auto& [d, i] : scratch) out.push_back(i);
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

GrowStats AddUsefulCycles(RoadmapGraph& graph, const RobotValidity& validity, const CycleParams& params,
                          const StopTest& stop) {
  IMAP_CHECK_ARG(params.k_neighbours >= 0,
                 fmt::format("CycleParams.k_neighbours must be >= 0, got {}", params.k_neighbours));
  IMAP_CHECK_ARG(params.stretch > 1.0 && std::isfinite(params.stretch),
                 fmt::format("CycleParams.stretch must be > 1, got {}", params.stretch));
  const auto t0 = Clock::now();
  GrowStats stats;
  const int n = graph.num_nodes();
  std::vector<int> near;
  std::vector<std::pair<double, int>> scratch;
  std::vector<double> dist(static_cast<std::size_t>(n), std::numeric_limits<double>::infinity());
  std::vector<int> touched;
  using Item = std::pair<double, int>;
  std::vector<Item> heap;
  for (int a = 0; a < n && params.k_neighbours > 0; ++a) {
    if (stop && stop()) {
      stats.stopped = true;
      break;
    }
    graph.FindNearest(graph.state(a), params.k_neighbours + 1, near, scratch);
    // FindNearest leaves the k nearest, nearest first, in scratch's head.
    double radius = 0.0;
    for (std::size_t j = 0; j < near.size(); ++j) radius = std::max(radius, scratch[j].first);
    // Graph distances from a, up to stretch * radius (Dijkstra; the edges added below for a
    // are not used for a's other candidates: a few more edges, never a wrong one).
    const double bound = params.stretch * radius;
    for (int v : touched) dist[static_cast<std::size_t>(v)] = std::numeric_limits<double>::infinity();
    touched.clear();
    heap.clear();
    dist[static_cast<std::size_t>(a)] = 0.0;
    touched.push_back(a);
    heap.emplace_back(0.0, a);
    while (!heap.empty()) {
      std::pop_heap(heap.begin(), heap.end(), std::greater<Item>());
      const auto [du, u] = heap.back();
      heap.pop_back();
      if (du > dist[static_cast<std::size_t>(u)]) continue;
      for (const auto& [v, e] : graph.neighbours(u)) {
        const double dv = du + graph.edge(e).length;
        if (dv > bound || dv >= dist[static_cast<std::size_t>(v)]) continue;
        if (std::isinf(dist[static_cast<std::size_t>(v)])) touched.push_back(v);
        dist[static_cast<std::size_t>(v)] = dv;
        heap.emplace_back(dv, v);
        std::push_heap(heap.begin(), heap.end(), std::greater<Item>());
      }
    }
    for (std::size_t j = 0; j < near.size(); ++j) {
      const int b = near[j];
      const double d = scratch[j].first;
      if (b == a || d <= 0.0 || dist[static_cast<std::size_t>(b)] <= params.stretch * d) continue;
      if (graph.FindEdge(a, b) >= 0) continue;
      ++stats.motion_checks;
      if (validity.CheckMotion(graph.state(a), graph.state(b))) graph.AddEdge(a, b);
    }
  }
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

GraphSearch::GraphSearch(const RoadmapGraph& graph, int to, const std::vector<double>* cost_factor,
                         int first_factor_edge)
    : graph_(graph), to_(to), num_edges_(graph.num_edges()), factor_(cost_factor), first_factor_edge_(first_factor_edge) {
  const int n = graph.num_nodes();
  IMAP_DEMAND(to >= 0 && to < n);
  IMAP_DEMAND(first_factor_edge >= 0 && first_factor_edge <= num_edges_);
  IMAP_DEMAND(cost_factor == nullptr || static_cast<int>(cost_factor->size()) == num_edges_ - first_factor_edge);
  h_.assign(static_cast<std::size_t>(n), -1.0);
  g_.resize(static_cast<std::size_t>(n));
  prev_.resize(static_cast<std::size_t>(n));
  closed_.resize(static_cast<std::size_t>(n));
}

std::vector<int> GraphSearch::Find(int from, const std::vector<char>& blocked) {
  const int n = static_cast<int>(h_.size());
  IMAP_DEMAND(from >= 0 && from < n && blocked.size() == static_cast<std::size_t>(num_edges_));
  if (graph_.Component(from) != graph_.Component(to_)) return {};
  // The searches before the third keep the distance heuristic: one blocked edge (two
  // searches) does not pay for the backward Dijkstra.
  constexpr int kSettleAtSearch = 3;
  if (++searches_ == kSettleAtSearch) SettleTowardsGoal(from, blocked.data());
  const RobotSpace& space = graph_.space();
  const double* goal = graph_.reals(to_);
  const double radius = radius_;
  auto h = [&](int v) {
    double& x = h_[static_cast<std::size_t>(v)];
    if (x < 0.0) x = std::max(radius, space.RealsDistance(graph_.reals(v), goal));
    return x;
  };
  std::fill(g_.begin(), g_.end(), std::numeric_limits<double>::infinity());
  std::fill(prev_.begin(), prev_.end(), -1);
  std::fill(closed_.begin(), closed_.end(), 0);
  using Item = std::pair<double, int>;  // (f = g + h, node); min-heap on (f, node)
  open_.clear();
  auto push = [&](double f, int v) {
    open_.emplace_back(f, v);
    std::push_heap(open_.begin(), open_.end(), std::greater<Item>());
  };
  g_[static_cast<std::size_t>(from)] = 0.0;
  push(h(from), from);
  // The loop's arrays and bounds in locals: the heap's writes could otherwise alias them, and
  // every neighbour would reload them.
  double* const g = g_.data();
  int* const prev = prev_.data();
  char* const closed = closed_.data();
  const char* const is_blocked = blocked.data();
  const int num_edges = num_edges_;
  const int first_factor = factor_ != nullptr ? first_factor_edge_ : num_edges;
  const double* const factor = factor_ != nullptr ? factor_->data() : nullptr;
  while (!open_.empty()) {
    std::pop_heap(open_.begin(), open_.end(), std::greater<Item>());
    const int u = open_.back().second;
    open_.pop_back();
    if (closed[u]) continue;
    closed[u] = 1;
    ++expanded_;
    if (u == to_) break;
    const double gu = g[u];
    for (const auto& [v, e] : graph_.neighbours(u)) {
      if (e >= num_edges || closed[v] || is_blocked[e]) continue;
      double cost = graph_.edge(e).length;
      if (e >= first_factor) cost *= factor[e - first_factor];
      const double gv = gu + cost;
      if (gv < g[v]) {
        g[v] = gv;
        prev[v] = u;
        push(gv + h(v), v);
      }
    }
  }
  if (!closed_[static_cast<std::size_t>(to_)]) return {};
  std::vector<int> path;
  for (int v = to_; v != -1; v = prev_[static_cast<std::size_t>(v)]) path.push_back(v);
  std::reverse(path.begin(), path.end());
  return path;
}

void GraphSearch::SettleTowardsGoal(int from, const char* is_blocked) {
  // Dijkstra from the goal over the edges not blocked now, with the searches' costs, until
  // `from` is settled: every node settled has its exact cost to the goal, every other one a
  // cost of at least the last settled (the radius).
  std::fill(g_.begin(), g_.end(), std::numeric_limits<double>::infinity());
  std::fill(closed_.begin(), closed_.end(), 0);
  std::fill(h_.begin(), h_.end(), -1.0);
  using Item = std::pair<double, int>;
  open_.clear();
  double* const g = g_.data();
  char* const closed = closed_.data();
  const int num_edges = num_edges_;
  const int first_factor = factor_ != nullptr ? first_factor_edge_ : num_edges;
  const double* const factor = factor_ != nullptr ? factor_->data() : nullptr;
  g[to_] = 0.0;
  open_.emplace_back(0.0, to_);
  double radius = 0.0;
  while (!open_.empty()) {
    std::pop_heap(open_.begin(), open_.end(), std::greater<Item>());
    const auto [d, u] = open_.back();
    open_.pop_back();
    if (closed[u]) continue;
    closed[u] = 1;
    ++expanded_;
    h_[static_cast<std::size_t>(u)] = d;
    radius = d;
    if (u == from) break;
    for (const auto& [v, e] : graph_.neighbours(u)) {
      if (e >= num_edges || closed[v] || is_blocked[e]) continue;
      double cost = graph_.edge(e).length;
      if (e >= first_factor) cost *= factor[e - first_factor];
      const double gv = d + cost;
      if (gv < g[v]) {
        g[v] = gv;
        open_.emplace_back(gv, v);
        std::push_heap(open_.begin(), open_.end(), std::greater<Item>());
      }
    }
  }
  radius_ = radius;
}

}  // namespace imap::planning
