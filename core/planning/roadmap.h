#pragma once
/// @file
/// Warm roadmaps (thesis 2.1.6: "with the same graph we can plan several robot paths").
/// A Roadmap is built once per scene robot against the *static* environment (self and
/// environment collisions only; StaticFilter), by PRM (alg. 1) or Visibility-PRM (alg. 2),
/// then densified (RoadmapOptions::densify, DensifyRoadmap: extra nodes, half of them on the
/// travel-pose slice, joined to their nearest visible nodes) so that query states are close
/// to nodes and the graph has cycles; optionally given useful cycles (RoadmapOptions::cycles,
/// AddUsefulCycles: a direct edge wherever the graph detour between visible neighbours exceeds
/// a stretch times their distance) so that graph paths are nearly straight. The build is paid
/// once, in the background, and cached.
///
/// A query is Lazy PRM (Bohlin & Kavraki 2000): start and goal become nodes with *unchecked*
/// candidate edges to their connect_k nearest nodes (and to each other); A* searches the graph
/// (an unchecked candidate costs 1.5 max(1, D / length) times its length, D the displacement
/// bound of validity.h, so known edges and cheap checks are preferred); only the nodes and
/// edges of the path found are checked — nodes first, then edges cheapest first (roadmap
/// edges whose swept robot stays out of the vertical cylinders bounding the movable objects
/// and the other robots are free, other roadmap edges are checked against what the roadmap
/// did not see — movable objects, other robots, attached objects — and candidates fully); a
/// node in collision blocks all its edges, a bad edge is blocked, and the search runs again.
/// Moving an object therefore never forces a rebuild. Roadmap edges are pre-tested against
/// the movable objects and other robots with swept link boxes (per chunk of the local path;
/// only chunks whose boxes meet theirs are checked), computed for every edge by pre-validation
/// (validate_all); a query's edge whose sweep is not computed yet is checked whole against
/// them instead (one certified check, cheaper than its sweep). The path is then shortcut on
/// its nodes, the largest length saving first; a candidate motion proven blocked by the
/// environment without a collision query (RobotValidity::ProvesBlocked) is not checked. The
/// largest saving is always the direct start-goal motion, so when the path is to be shortcut
/// that motion is checked before the search: free, it is the path (no search, connection or
/// shortcut), blocked, its memoised verdict keeps the search and the shortcuts off it. The
/// searches after a blocked edge are guided by exact costs to the goal (GraphSearch).
///
/// Every local path a query uses — connections, re-validated edges, shortcuts — is checked
/// at the roadmap's resolution in the query's world (RobotValidity::CheckMotionCertified: the
/// states a clearance certificate proves free are skipped, the verdict is the plain check's)
/// and its verdict memoised for that world
/// (a hash of object poses, other robots, attachments and the robot's fixed entries; the
/// memos of the 8 worlds used last are kept); when the
/// robot is the roadmap's (same fixed entries, nothing attached) the start, the goal and the
/// connections and shortcuts verified valid are also kept as roadmap nodes and edges (they are
/// valid against the static environment too; unchecked candidates are dropped), except after
/// a free direct motion, whose new ends would be joined to the roadmap only through each other
/// (nothing of such a query is kept: asked again, it checks its direct motion again). Repeated
/// queries in an unchanged world so re-check nothing else, and the path of a query is made of
/// motions verified in its world.
///
/// Thread safety: all members may be called from several threads; queries on one roadmap are
/// serialised (they update the graph and the memo), stats() and SaveRoadmap take a shared lock.

#include <Eigen/Core>
#include <cstdint>
#include <memory>
#include <mutex>
#include <ompl/geometric/PathGeometric.h>
#include <shared_mutex>
#include <unordered_map>
#include <vector>

#include "core/common/stop_token.h"
#include "core/planning/roadmap_graph.h"
#include "core/planning/robot_space.h"
#include "core/planning/validity.h"
#include "core/scene/scene_model.h"

namespace imap::planning {

/// Roadmap construction method.
enum class RoadmapKind { kPrm = 0, kVisibilityPrm = 1 };

/// Name ("prm", "visibility_prm").
const char* RoadmapKindName(RoadmapKind kind);

/// How a roadmap is built.
struct RoadmapOptions {
  RoadmapKind kind = RoadmapKind::kVisibilityPrm;
  PrmParams prm;
  VisPrmParams vis_prm;
  /// Densification after the construction (either kind): short query connections and cycles.
  /// The build cost is paid once, in the background, and cached; PRM / Visibility-PRM node
  /// counts of the construction itself are compared by GrowPrm / GrowVisibilityPrm alone.
  DensifyParams densify = {.nodes = 600, .k_neighbours = 10, .template_fraction = 0.5};
  /// Useful cycles after the densification (AddUsefulCycles), off by default: with k = 20 and
  /// stretch 1.15 graph paths are 2-12% shorter (planning_bench), for 23% more build time.
  CycleParams cycles = {.k_neighbours = 0, .stretch = 1.15};
  SpaceOptions space;        ///< base region defaults to the environment's bounding box
  double resolution = 0.02;  ///< motion check resolution [m] (validity.h)
  std::uint64_t seed = 1;
  int connect_k = 12;        ///< nearest nodes a query state gets (lazy) candidate edges to
};

/// Size of a roadmap and what queries did to it.
struct RoadmapStats {
  int nodes = 0;
  int edges = 0;
  int components = 0;
  int guards = 0;               ///< Visibility-PRM guards (0 for PRM)
  long revalidated_edges = 0;   ///< edges re-checked by queries (total since build/load)
  long invalidated_edges = 0;   ///< of those, found blocked
  int added_nodes = 0;          ///< nodes fed back from fallback solutions
};

/// Settings of one roadmap query.
struct RoadmapQueryOptions {
  /// Shortcuts tried on the node path, the largest length saving first (deterministic); fewer
  /// when no untried pair would save 1% of the path's length.
  int shortcut_attempts = 40;
  bool feed_back = true;       ///< keep start, goal, connections and shortcuts in the roadmap
  /// Before searching, verify every roadmap node and edge against what the roadmap did not
  /// see in this world (only when the query's robot is the roadmap's: same fixed entries,
  /// nothing attached), memoising the verdicts: later queries in the same world then check
  /// only their own connections and shortcuts (PrevalidateRoadmap).
  bool validate_all = false;
  /// The caller verified start and goal valid in the query's world (full filter; PlanPath
  /// does): within the space's bounds they are not checked again.
  bool endpoints_valid = false;
};

/// Outcome of a roadmap query (the path is in the roadmap's space, start and goal included).
struct RoadmapQuery {
  bool found = false;
  std::string reason;
  std::unique_ptr<ompl::geometric::PathGeometric> path;
  int revalidated_edges = 0;  ///< this query
  int invalidated_edges = 0;  ///< this query
  bool start_connected = false;  ///< a start edge was verified valid (or the start is a node)
  bool goal_connected = false;   ///< likewise for the goal
};

class Roadmap {
 public:
  /// What a query in one world needs (PlanPath, PrevalidateRoadmap): the query's space (the
  /// roadmap's space options, the fixed entries of its template), its validity in the world
  /// (full collision filter, the roadmap's resolution) and the SpaceInformation over them
  /// (MakeSpaceInformation). Building one costs about as much as a warm query's search (two
  /// OMPL space setups, the certificates' obstacle boxes and other robots' FK, per-thread
  /// collision scratch), so the roadmap keeps the kMaxContexts given back last for reuse.
  struct QueryContext {
    std::unique_ptr<RobotSpace> space;
    std::unique_ptr<RobotValidity> validity;
    ompl::base::SpaceInformationPtr si;
  };
  /// Maximum number of contexts kept (the worlds used last).
  static constexpr std::size_t kMaxContexts = 8;
  /// A context for configuration `q` (full, size num_q: its non-planned entries are the space's
  /// fixed entries) in world `state`: a kept one whose space has bit-identical fixed entries and
  /// whose world is the same (SameQueryWorld), taken out of the pool; else the oldest kept one
  /// with those fixed entries and the same attachments, moved into `state`
  /// (RobotValidity::Retarget); else a new one. The caller
  /// has it alone until ReturnContext (num_checks() then continues from earlier uses). Throws
  /// as RobotSpace / RobotValidity for a bad q or state.
  std::unique_ptr<QueryContext> TakeContext(const Eigen::VectorXd& q, const scene::SceneState& state);
  /// Gives a context back (made by TakeContext of this roadmap); the oldest beyond
  /// kMaxContexts is dropped. Null is ignored.
  void ReturnContext(std::unique_ptr<QueryContext> context);
  /// Number of contexts kept now.
  std::size_t num_contexts() const;

  /// An empty roadmap for scene robot `robot` (non-planned entries and other robots at the
  /// scene's start values). Throws imap::InvalidArgument for a bad robot index or options.
  Roadmap(std::shared_ptr<const scene::SceneModel> scene, int robot, const RoadmapOptions& options = {});
  ~Roadmap();
  Roadmap(const Roadmap&) = delete;
  Roadmap& operator=(const Roadmap&) = delete;

  /// (Re)builds the graph (construction, densification, useful cycles); deterministic for the seed
  /// unless `stop` fires. Progress is reported per sample: the construction in [0, 0.5], the
  /// densification in [0.5, 1] (the construction in [0, 1] without densification).
  GrowStats Build(const StopToken& stop = {}, const ProgressCallback& progress = {});

  /// Connects start and goal (full configurations of the robot, valid in `state`) lazily and
  /// searches with lazy validation in `state` (file comment). `query_space`/`validity` are the query's (PlanPath
  /// builds them, `si` from MakeSpaceInformation(validity)): same planned entries as the
  /// roadmap, full collision filter. The returned path lives in `si`.
  RoadmapQuery Query(const ompl::base::SpaceInformationPtr& si, const RobotSpace& query_space,
                     const RobotValidity& validity, const Eigen::VectorXd& q_start, const Eigen::VectorXd& q_goal,
                     const RoadmapQueryOptions& options = {}, const StopToken& stop = {});

  /// Feeds a valid path (states of a query space with the same planned entries) back: its
  /// states become nodes chained by edges; an end bit-identical to a kept query start / goal
  /// node is that node, and an end that is new or such a node without other edges is joined
  /// to its nearest statically visible older node. Only call with paths
  /// valid against the static environment for the roadmap's fixed entries. When `world` is
  /// given (the validity the path was verified with), its segments are also recorded as valid
  /// in that world's memo.
  void AddPath(const ompl::geometric::PathGeometric& path, const RobotValidity* world = nullptr);

  /// Cache key: hash of the robot model and space, the static scene geometry (environment
  /// bodies, the robot's mount and self-collision pairs) and the construction options.
  std::uint64_t key() const { return key_; }
  const RoadmapOptions& options() const { return options_; }
  const RobotSpace& space() const { return *space_; }
  const scene::SceneModel& scene() const { return *scene_; }
  const std::shared_ptr<const scene::SceneModel>& scene_ptr() const { return scene_; }
  int robot() const { return robot_; }
  RoadmapStats stats() const;
  /// The graph; hold lock() (shared) while reading it if other threads may write.
  const RoadmapGraph& graph() const { return *graph_; }
  std::shared_mutex& mutex() const { return mutex_; }

  /// Replaces the graph (roadmap_cache.h). Takes the exclusive lock.
  void ReplaceGraph(std::unique_ptr<RoadmapGraph> graph);

  /// A roadmap of the same robot for `scene`, an edit of this roadmap's scene that kept its
  /// static environment, robots and mounts (movable objects or supports added, removed or
  /// moved), holding a copy of this graph: its nodes, guards and edges stay valid against the
  /// static environment, which is all they were checked against. Query memos and swept boxes
  /// start empty. O(nodes + edges); takes the shared lock. Throws imap::InvalidArgument when
  /// the new scene's key differs (its static environment changed: build a new roadmap).
  std::unique_ptr<Roadmap> Rebind(std::shared_ptr<const scene::SceneModel> scene) const;

 private:
  std::shared_ptr<const scene::SceneModel> scene_;
  int robot_;
  RoadmapOptions options_;
  std::unique_ptr<RobotSpace> space_;
  std::unique_ptr<RobotValidity> static_validity_;
  std::unique_ptr<RoadmapGraph> graph_;
  std::uint64_t key_ = 0;
  mutable std::shared_mutex mutex_;
  mutable std::mutex contexts_mutex_;  // guards contexts_ (oldest first)
  std::vector<std::unique_ptr<QueryContext>> contexts_;
  // Verdicts of local paths between node pairs (a < b, key a << 32 | b; a == b: node a) per
  // query world (HashQueryWorld): 1 valid, 2 blocked; `blocked_nodes` and `blocked_edges`
  // list the blocked nodes and roadmap edges (edge ids older than the query that found them,
  // which never change) for seeding a query's search. The kMaxWorlds worlds used last are kept
  // (the start world pre-validated by the daemon, the worlds a task alternates between), each
  // with what the static roadmap did not see, as the pre-tests use it (computed once per
  // world): vertical cylinders and boxes bounding the movable objects that are not attached
  // and the other robots. A query whose robot is the roadmap's (same_robot in Query) inherits,
  // lazily, the verdicts of the kept worlds that differ from its world only by where movable
  // objects are (same `base` signature), the most recently used first: a verdict about a
  // roadmap node or an edge with a swept box holds in both worlds when no box of the sweep
  // meets either world's box of an object placed differently. The world with the most
  // verdicts (the pre-validated one, mostly) is never the one evicted. Guarded by mutex_
  // (exclusive).
  static constexpr std::size_t kMaxWorlds = 8;
  struct DynamicCylinder {
    Eigen::Vector2d c;  // axis position in the xy plane [m]
    double r = 0.0;     // radius [m]
  };
  struct WorldMemo {
    std::uint64_t signature = 0;
    std::uint64_t base = 0;  // HashQueryWorld without the movable objects' poses
    std::uint64_t last_used = 0;
    std::unordered_map<std::uint64_t, char> verdicts;
    std::vector<int> blocked_nodes;
    std::vector<int> blocked_edges;
    bool dynamic_ready = false;
    std::vector<DynamicCylinder> cylinders;
    std::vector<Eigen::AlignedBox3d> boxes;
    std::vector<Eigen::Isometry3d, Eigen::aligned_allocator<Eigen::Isometry3d>> X_WO;  // movable objects' poses
    std::vector<Eigen::AlignedBox3d> object_boxes;  // per movable object, as in `boxes` (empty: attached)
  };
  // Found or made (the least recently used evicted); `made` tells which.
  WorldMemo& WorldFor(std::uint64_t signature, bool* made = nullptr);
  std::vector<WorldMemo> worlds_;
  RoadmapGraph::Components saved_components_;  // a query's scratch (its start's components)
  std::uint64_t use_clock_ = 0;
  long revalidated_ = 0;
  long invalidated_ = 0;
  int added_nodes_ = 0;
  // Swept link boxes for the dynamic pre-test of roadmap nodes and edges (static: they depend
  // on the graph only, so they outlive worlds; computed lazily, guarded by mutex_). An edge's
  // local path, discretised as the static check did (CalcSteps at the resolution), is cut
  // into chunks of kSweepChunk intervals; per chunk: the whole robot's box, then one box per
  // link with collision shapes, each the union over the chunk's states of the shapes' bounding
  // spheres (FCL's AABB centre and radius) inflated by the resolution, so that they contain
  // the robot's continuous motion. A node has the boxes of its single state.
  static constexpr int kSweepChunk = 8;
  struct SweepShape {
    int link = 0;             // link index in the model
    int slot = 0;             // box index within a chunk (1 + link slot; 0 is the whole robot)
    Eigen::Vector3d c_L;      // sphere centre in the link frame
    double r = 0.0;           // sphere radius [m]
  };
  struct Sweep {
    std::vector<Eigen::AlignedBox3d> boxes;  // chunks x (1 + sweep_links_)
    std::vector<double> t;                   // chunk c spans [t[c], t[c + 1]] of the local path
  };
  void ComputeSweep(const ompl::base::State* a, const ompl::base::State* b, Sweep& out) const;
  const Sweep& EdgeSweep(int e);
  const Sweep& NodeSweep(int v);
  // True when no box of `sw` meets a box of `moved` (whole robot first, then per link).
  bool SweepClear(const Sweep& sw, const std::vector<Eigen::AlignedBox3d>& moved) const;
  std::vector<SweepShape> sweep_shapes_;
  int sweep_links_ = 0;
  std::vector<Sweep> edge_sweeps_;  // per edge (empty boxes: not computed yet)
  std::vector<Sweep> node_sweeps_;  // per node
  mutable std::unique_ptr<robot::RobotData> sweep_data_;  // ComputeSweep's FK scratch (under mutex_)
  mutable Eigen::VectorXd sweep_q_;                       // and its configuration
  // Per node: the robot's horizontal extent there (CalcRobotExtent at the roadmap's fixed
  // entries) for the far-from-dynamic test; < 0 until computed (lazily, guarded by mutex_).
  std::vector<double> node_extents_;
  // Bounds for the far-from-everything test of a re-validated edge [m].
  std::vector<double> robot_radius_;   // per scene robot, about its root origin
  std::vector<std::vector<double>> shape_radii_;  // per scene robot, CalcShapeRadii
  std::vector<double> object_radius_;  // per movable object, about its frame origin (inf: unknown)
  // Per movable object: the box of its mesh's vertices in its own frame (empty: no mesh). A
  // world's box of the object is this box's, posed (WorldMemo::boxes): a bound without a pass
  // over the vertices per world.
  std::vector<Eigen::AlignedBox3d> object_local_box_;
};

/// True when worlds `a` and `b` give robot `robot` the same collision verdicts because they are
/// bit-identical where a query of that robot reads them: movable object poses, the other
/// robots' configurations and the attachments (the robot's own configuration is the query's,
/// not the world's, so state.q[robot] is not compared).
bool SameQueryWorld(const scene::SceneState& a, const scene::SceneState& b, int robot);

/// The axis-aligned bounding box of the environment bodies in the xy plane [m].
Eigen::AlignedBox2d CalcEnvironmentRegion(const scene::SceneModel& scene);

}  // namespace imap::planning
