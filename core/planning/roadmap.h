#pragma once
/// @file
/// Warm roadmaps (thesis 2.1.6: "with the same graph we can plan several robot paths").
/// A Roadmap is built once per scene robot against the *static* environment (self and
/// environment collisions only; StaticFilter), by PRM (alg. 1) or Visibility-PRM (alg. 2).
/// A query connects start and goal to nearby nodes (full check in the query's SceneState),
/// searches the graph (A*) and lazily re-validates only the edges the candidate path uses
/// against what the roadmap did not see — movable objects, other robots, attached objects —
/// blocking invalid edges and searching again (Bohlin & Kavraki 2000, Lazy PRM). Moving an
/// object therefore never forces a rebuild. The path is then shortcut on the roadmap's nodes.
///
/// Every local path a query checks — connections, re-validated edges, shortcuts — is checked
/// at the roadmap's resolution in the query's world and its verdict memoised for that world
/// (a hash of object poses, other robots, attachments and the robot's fixed entries); when the
/// robot is the roadmap's (same fixed entries, nothing attached) the start, the goal and the
/// valid connections and shortcuts are also kept as roadmap nodes and edges (they are valid
/// against the static environment too). Repeated queries in an unchanged world so re-check
/// nothing, and the path of a query is made of motions verified in its world.
///
/// Thread safety: all members may be called from several threads; queries on one roadmap are
/// serialised (they update the graph and the memo; a warm query takes about a millisecond),
/// stats() and SaveRoadmap take a shared lock.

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
  SpaceOptions space;        ///< base region defaults to the environment's bounding box
  double resolution = 0.02;  ///< motion check resolution [m] (validity.h)
  std::uint64_t seed = 1;
  int connect_k = 12;        ///< nearest nodes tried when connecting a query state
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
  int shortcut_attempts = 40;  ///< random shortcuts tried on the node path
  std::uint64_t seed = 1;      ///< for the shortcut draws
  bool feed_back = true;       ///< keep start, goal, connections and shortcuts in the roadmap
};

/// Outcome of a roadmap query (the path is in the roadmap's space, start and goal included).
struct RoadmapQuery {
  bool found = false;
  std::string reason;
  std::unique_ptr<ompl::geometric::PathGeometric> path;
  int revalidated_edges = 0;  ///< this query
  int invalidated_edges = 0;  ///< this query
  bool start_connected = false;
  bool goal_connected = false;
};

class Roadmap {
 public:
  /// An empty roadmap for scene robot `robot` (non-planned entries and other robots at the
  /// scene's start values). Throws imap::InvalidArgument for a bad robot index or options.
  Roadmap(std::shared_ptr<const scene::SceneModel> scene, int robot, const RoadmapOptions& options = {});
  ~Roadmap();
  Roadmap(const Roadmap&) = delete;
  Roadmap& operator=(const Roadmap&) = delete;

  /// (Re)builds the graph; deterministic for options.seed unless `stop` fires. Progress is
  /// reported per sample.
  GrowStats Build(const StopToken& stop = {}, const ProgressCallback& progress = {});

  /// Connects start and goal (full configurations of the robot, valid in `state`) and searches
  /// with lazy re-validation in `state`. `query_space`/`validity` are the query's (PlanPath
  /// builds them, `si` from MakeSpaceInformation(validity)): same planned entries as the
  /// roadmap, full collision filter. The returned path lives in `si`.
  RoadmapQuery Query(const ompl::base::SpaceInformationPtr& si, const RobotSpace& query_space,
                     const RobotValidity& validity, const Eigen::VectorXd& q_start, const Eigen::VectorXd& q_goal,
                     const RoadmapQueryOptions& options = {}, const StopToken& stop = {});

  /// Feeds a valid path (states of a query space with the same planned entries) back: its
  /// states become nodes chained by edges, each end joined to its nearest statically visible
  /// older node (the query's start / goal node when they were kept). Only call with paths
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
  int robot() const { return robot_; }
  RoadmapStats stats() const;
  /// The graph; hold lock() (shared) while reading it if other threads may write.
  const RoadmapGraph& graph() const { return *graph_; }
  std::shared_mutex& mutex() const { return mutex_; }

  /// Replaces the graph (roadmap_cache.h). Takes the exclusive lock.
  void ReplaceGraph(std::unique_ptr<RoadmapGraph> graph);

 private:
  std::shared_ptr<const scene::SceneModel> scene_;
  int robot_;
  RoadmapOptions options_;
  std::unique_ptr<RobotSpace> space_;
  std::unique_ptr<RobotValidity> static_validity_;
  std::unique_ptr<RoadmapGraph> graph_;
  std::uint64_t key_ = 0;
  mutable std::shared_mutex mutex_;
  // Verdicts of local paths between node pairs (a < b, key a << 32 | b) in the world of
  // memo_signature_: 1 valid, 2 blocked. Guarded by mutex_ (exclusive).
  std::uint64_t memo_signature_ = 0;
  std::unordered_map<std::uint64_t, char> memo_;
  long revalidated_ = 0;
  long invalidated_ = 0;
  int added_nodes_ = 0;
  // Bounding radii for the far-from-everything test of a re-validated edge [m].
  std::vector<double> robot_radius_;   // per scene robot, about its root origin
  std::vector<double> object_radius_;  // per movable object, about its frame origin (inf: unknown)
};

/// The axis-aligned bounding box of the environment bodies in the xy plane [m].
Eigen::AlignedBox2d CalcEnvironmentRegion(const scene::SceneModel& scene);

}  // namespace imap::planning
