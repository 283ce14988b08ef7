#pragma once
/// @file
/// A roadmap graph over a RobotSpace and its two constructions (thesis 1.1.2):
///   - GrowPrm, algorithm 1 (basic PRM, Kavraki 96): every collision-free sample is a node,
///     connected to its k nearest neighbours lying in other components;
///   - GrowVisibilityPrm, algorithm 2 (Visibility-PRM, Nissoux 99 / Simeon 2000): only guards
///     (samples seeing no guard) and connectors (samples seeing guards of two or more
///     components) are kept; stops after M consecutive samples added no guard, so the
///     visibility regions of the guards cover probably more than 1 - 1/M of CS_free.
///   - DensifyRoadmap, for warm roadmaps (roadmap.h): extra nodes joined to their nearest
///     visible nodes whatever their component, so that query states connect by short local
///     paths and the graph has cycles (shorter paths; alternatives when an edge is blocked).
/// All are deterministic for a sampler seed (single-threaded, no time-based switching).

#include <functional>
#include <ompl/base/State.h>
#include <ompl/base/StateSampler.h>
#include <vector>

#include "core/planning/robot_space.h"
#include "core/planning/validity.h"

namespace imap::planning {

/// An undirected graph of states with connected components (union-find).
class RoadmapGraph {
 public:
  /// `space` must outlive the graph.
  explicit RoadmapGraph(const RobotSpace& space);
  ~RoadmapGraph();
  RoadmapGraph(const RoadmapGraph&) = delete;
  RoadmapGraph& operator=(const RoadmapGraph&) = delete;

  /// One edge; `length` in the space's metric.
  struct Edge {
    int a = -1;
    int b = -1;
    double length = 0.0;
  };

  const RobotSpace& space() const { return space_; }
  /// Adds a copy of `state`; `guard` marks Visibility-PRM guards. Returns its index.
  int AddNode(const ompl::base::State* state, bool guard = false);
  /// Adds the edge a - b (lengths from the space's distance) and merges the components.
  int AddEdge(int a, int b);
  /// Removes every node and edge.
  void Clear();
  /// The connected components at one moment (SaveComponents), to restore them cheaply when
  /// the nodes and edges added since are truncated.
  struct Components {
    int nodes = 0;
    int edges = 0;
    int count = 0;
    std::vector<int> parent, size;
  };
  /// Copies the current components into `out` (its buffers reused). O(V).
  void SaveComponents(Components& out) const;
  /// Removes the nodes >= num_nodes and edges >= num_edges added last (edges must not join a
  /// kept node to a removed one unless removed too); components are recomputed: from scratch,
  /// O(V + E), or, given `saved` (taken when the graph had at most num_nodes nodes and
  /// num_edges edges, none removed since), from it and the edges added after it. No allocation
  /// beyond the kept sizes.
  void Truncate(int num_nodes, int num_edges, const Components* saved = nullptr);
  /// Index of the edge joining a and b, or -1 (scans a's neighbours).
  int FindEdge(int a, int b) const;

  int num_nodes() const { return static_cast<int>(states_.size()); }
  int num_edges() const { return static_cast<int>(edges_.size()); }
  int num_components() const { return num_components_; }
  int num_guards() const;
  const ompl::base::State* state(int i) const { return states_[static_cast<std::size_t>(i)]; }
  /// Node i's planned entries as a flat vector (RobotSpace::ToReals), for RealsDistance scans.
  const double* reals(int i) const { return reals_.data() + static_cast<std::size_t>(i) * dim_; }
  bool is_guard(int i) const { return guard_[static_cast<std::size_t>(i)] != 0; }
  const Edge& edge(int e) const { return edges_[static_cast<std::size_t>(e)]; }
  /// (neighbour, edge index) pairs of node i.
  const std::vector<std::pair<int, int>>& neighbours(int i) const { return adjacency_[static_cast<std::size_t>(i)]; }
  /// Representative of i's component (no path compression: safe for concurrent readers).
  int Component(int i) const;
  /// Up to k node indices nearest to `s` in the space's metric, nearest first, ties by index
  /// (the k smallest (distance, index) pairs). With the base planned the nodes are binned in a
  /// grid over the base region's xy and the cells are visited in rings about s's, until a ring
  /// lies farther in x or y than the k-th nearest so far (a node's distance is at least its xy
  /// distance); nodes farther than that are skipped unmeasured. Without the base, a linear scan
  /// over the flat node vectors. `scratch` receives their (distance, index) pairs in order.
  void FindNearest(const ompl::base::State* s, int k, std::vector<int>& out,
                   std::vector<std::pair<double, int>>& scratch) const;

 private:
  void Union(int a, int b);
  int CellOf(const double* reals) const;  // grid cell of a node's base xy (clamped)

  const RobotSpace& space_;
  std::vector<ompl::base::State*> states_;
  std::size_t dim_;
  std::vector<double> reals_;  // dim_ per node
  std::vector<char> guard_;
  std::vector<Edge> edges_;
  std::vector<std::vector<std::pair<int, int>>> adjacency_;
  std::vector<int> parent_;
  std::vector<int> size_;
  int num_components_ = 0;
  // Grid over the base region's xy (the base planned only): cells_[y * grid_nx_ + x] lists
  // its nodes in index order.
  bool grid_ = false;
  double grid_x0_ = 0.0, grid_y0_ = 0.0, grid_cell_ = 1.0;
  int grid_nx_ = 1, grid_ny_ = 1;
  std::vector<std::vector<int>> cells_;
};

/// Basic PRM parameters (algorithm 1).
struct PrmParams {
  int max_nodes = 300;      ///< stop condition nb_nodes < Max_nodes
  int k_neighbours = 10;    ///< candidate neighbours N_q
  /// Also connect neighbours already in q's component (cycles: shorter paths, slower build).
  bool connect_same_component = false;
};

/// Visibility-PRM parameters (algorithm 2).
struct VisPrmParams {
  int max_failures = 100;  ///< M: consecutive samples that added no guard before stopping
  int max_nodes = 2000;    ///< safety bound on guards + connectors
  /// After the loop, each node tries direct edges to this many nearest nodes (the roadmap of
  /// algorithm 2 is a forest; cycles give lazy re-validation alternatives when a movable
  /// object blocks an edge — Nieuwenhuisen & Overmars 2004, "Useful cycles"). 0: pure alg. 2.
  int cycle_neighbours = 6;
};

/// Densification of a roadmap (DensifyRoadmap).
struct DensifyParams {
  int nodes = 0;         ///< extra valid samples added as nodes (0: none)
  int k_neighbours = 8;  ///< nearest nodes each new node tries a direct edge to (any component)
  /// Fraction of the samples drawn on the template slice: base pose uniform, the other planned
  /// entries at the space's template values (the robot's travel pose). Queries between travel
  /// poses then connect by pure base motions. Only used when the base and other entries are
  /// planned (otherwise every sample is uniform).
  double template_fraction = 0.5;
};

/// Useful cycles after densification (Nieuwenhuisen & Overmars 2004): an edge a - b between
/// nearby nodes is added when the graph's shortest path between them is more than `stretch`
/// times their distance and the direct local path is valid, so that graph paths are close to
/// straight where the free space allows and queries need few shortcuts.
struct CycleParams {
  int k_neighbours = 0;  ///< nearest nodes each node considers (0: none)
  double stretch = 1.2;  ///< graph distance / direct distance above which an edge is tried, > 1
};

/// Polled once per sample; true stops a construction.
using StopTest = std::function<bool()>;

/// Progress of a construction: fraction in [0, 1] and the graph so far.
using ProgressCallback = std::function<void(double fraction, const RoadmapGraph& graph)>;

/// What a construction did.
struct GrowStats {
  int samples = 0;          ///< sampled configurations
  int invalid_samples = 0;  ///< in collision
  int rejected = 0;         ///< Visibility-PRM: valid samples neither guard nor connector
  int motion_checks = 0;    ///< local paths checked
  bool stopped = false;     ///< the stop token fired before the stop condition
  double seconds = 0.0;
};

/// Grows `graph` by algorithm 1 until it has params.max_nodes nodes or `stop` fires.
GrowStats GrowPrm(RoadmapGraph& graph, const RobotValidity& validity, ompl::base::StateSampler& sampler,
                  const PrmParams& params, const StopTest& stop, const ProgressCallback& progress = {});

/// Grows `graph` by algorithm 2 until M consecutive failures, max_nodes or `stop`.
GrowStats GrowVisibilityPrm(RoadmapGraph& graph, const RobotValidity& validity, ompl::base::StateSampler& sampler,
                            const VisPrmParams& params, const StopTest& stop,
                            const ProgressCallback& progress = {});

/// Adds params.nodes valid samples to `graph`, each joined to its params.k_neighbours nearest
/// nodes it sees (at the validity's resolution), or stops when `stop` fires. Samples alternate
/// deterministically between the template slice and uniform draws (template_fraction).
/// Throws imap::InvalidArgument for nodes < 0, k_neighbours < 1 or a fraction outside [0, 1].
GrowStats DensifyRoadmap(RoadmapGraph& graph, const RobotValidity& validity, ompl::base::StateSampler& sampler,
                         const DensifyParams& params, const StopTest& stop, const ProgressCallback& progress = {});

/// Adds the useful-cycle edges of `params` to `graph` (nodes in index order, each against its
/// k nearest, graph distances from a Dijkstra bounded by stretch times the farthest candidate's
/// distance); deterministic; stops when `stop` fires. Throws imap::InvalidArgument for
/// k_neighbours < 0 or stretch <= 1.
GrowStats AddUsefulCycles(RoadmapGraph& graph, const RobotValidity& validity, const CycleParams& params,
                          const StopTest& stop);

/// A* over `graph` from node `from` to node `to` (edge costs = lengths, heuristic = distance
/// to `to`, admissible for a metric). Edges with (*blocked)[e] != 0 are skipped; an edge's cost
/// is its length times (*cost_factor)[e] when given (factors >= 1 keep the heuristic
/// admissible; Lazy PRM uses them to prefer edges known to be valid). Returns the node
/// sequence from..to, or empty when not connected. Cost O((V + E) log V); a GraphSearch.
std::vector<int> FindGraphPath(const RoadmapGraph& graph, int from, int to, const std::vector<char>* blocked = nullptr,
                               const std::vector<double>* cost_factor = nullptr);

/// Repeated A* searches over one graph whose edges do not change between the searches, only
/// which are blocked, and only more of them from one search to the next (Lazy PRM's search /
/// check / block loop). The first search's heuristic is the distance to the goal node (on the
/// flat node vectors, computed once per node for all searches), and so is the second's (a
/// query whose first path had one bad edge searches twice: too few searches to pay for more).
/// From the third search on it is the exact cost to the goal over the edges not blocked at that
/// search for the nodes a backward Dijkstra from the goal settles before it reaches the start
/// node, and the larger of that Dijkstra's radius and the distance for the others: a lower
/// bound of the cost in every later search (blocking only raises costs) and consistent (each
/// term is, and so is their mix: a settled node's cost is at most the radius, an unsettled
/// one's at least), so a search after a blocked edge expands little beyond the detour it
/// finds. Reads the graph's adjacency directly (no copy).
class GraphSearch {
 public:
  /// Searches of `graph` towards node `to`. `cost_factor` (null: 1): the factor of edge e is
  /// (*cost_factor)[e - first_factor_edge] for e >= first_factor_edge, 1 below (factors >= 1).
  GraphSearch(const RoadmapGraph& graph, int to, const std::vector<double>* cost_factor, int first_factor_edge = 0);
  /// A* from `from` to the goal skipping edges with blocked[e] != 0 (size num_edges() at
  /// construction; an edge blocked in a search stays blocked in the later ones of this
  /// GraphSearch, and `from` is the same in all). Returns from..to or empty when not connected.
  std::vector<int> Find(int from, const std::vector<char>& blocked);
  /// Nodes popped (expanded) by the searches so far, the backward Dijkstra's included.
  long expanded() const { return expanded_; }

 private:
  const RoadmapGraph& graph_;
  int to_;
  int num_edges_;
  const std::vector<double>* factor_;
  int first_factor_edge_;
  // The backward Dijkstra from the goal (second search on): settles nodes into h_ exactly, the
  // others get max(radius_, distance) lazily.
  void SettleTowardsGoal(int from, const char* is_blocked);
  std::vector<double> h_;     // heuristic, < 0 until computed
  double radius_ = 0.0;       // the backward Dijkstra's radius (0 before it)
  int searches_ = 0;
  long expanded_ = 0;
  std::vector<double> g_;
  std::vector<int> prev_;
  std::vector<char> closed_;
  std::vector<std::pair<double, int>> open_;  // binary heap storage
};

}  // namespace imap::planning
