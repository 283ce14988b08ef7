#include "core/planning/roadmap.h"

#include <fmt/format.h>

#include <algorithm>
#include <limits>
#include <queue>

#include "core/common/check.h"
#include "core/planning/hash.h"
#include "core/robot/kinematics.h"

namespace imap::planning {

namespace ob = ompl::base;
namespace og = ompl::geometric;

const char* RoadmapKindName(RoadmapKind kind) {
  return kind == RoadmapKind::kPrm ? "prm" : "visibility_prm";
}

Eigen::AlignedBox2d CalcEnvironmentRegion(const scene::SceneModel& scene) {
  Eigen::AlignedBox2d box;
  for (const scene::Body& body : scene.environment()) {
    if (!body.mesh) continue;
    for (const Eigen::Vector3d& v : body.mesh->vertices) box.extend((body.X_WB * v).head<2>());
  }
  return box;
}

namespace {

std::uint64_t HashStaticScene(const scene::SceneModel& scene, int robot) {
  Fnv1a h;
  for (const scene::Body& body : scene.environment()) {
    h.Str(body.name);
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 4; ++c) h.Dbl(body.X_WB.matrix()(r, c));
    if (body.mesh) {
      h.U64(body.mesh->vertices.size());
      for (const Eigen::Vector3d& v : body.mesh->vertices)
        for (int i = 0; i < 3; ++i) h.Dbl(v[i]);
      h.U64(body.mesh->triangles.size());
    }
  }
  const scene::RobotInstance& ri = scene.robots()[static_cast<std::size_t>(robot)];
  h.Str(ri.name);
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 4; ++c) h.Dbl(ri.X_WM.matrix()(r, c));
  h.U64(ri.collision->self_pairs.size());
  for (const auto& [a, b] : ri.collision->self_pairs) {
    h.I64(a);
    h.I64(b);
  }
  return h.value();
}

std::uint64_t HashOptions(const RoadmapOptions& o) {
  Fnv1a h;
  h.I64(static_cast<int>(o.kind));
  if (o.kind == RoadmapKind::kPrm) {
    h.I64(o.prm.max_nodes);
    h.I64(o.prm.k_neighbours);
    h.I64(o.prm.connect_same_component);
  } else {
    h.I64(o.vis_prm.max_failures);
    h.I64(o.vis_prm.max_nodes);
    h.I64(o.vis_prm.cycle_neighbours);
  }
  h.Dbl(o.resolution);
  h.U64(o.seed);
  return h.value();
}

/// What the roadmap did not check: a hash of the query's world.
std::uint64_t HashQueryWorld(const RobotValidity& v, int robot) {
  Fnv1a h;
  const scene::SceneState& st = v.state();
  for (const Eigen::Isometry3d& X : st.X_WO)
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 4; ++c) h.Dbl(X.matrix()(r, c));
  for (std::size_t r = 0; r < st.q.size(); ++r) {
    if (static_cast<int>(r) == robot) continue;
    for (int i = 0; i < st.q[r].size(); ++i) h.Dbl(st.q[r][i]);
  }
  for (const scene::Attachment& a : st.attachments) {
    h.I64(a.object);
    h.I64(a.robot);
    h.I64(a.link);
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 4; ++c) h.Dbl(a.X_LO.matrix()(r, c));
  }
  // The robot's fixed (non-planned) entries; the planned ones are the query's start.
  const std::vector<int>& planned = v.space().planned();
  for (int i = 0; i < v.space().q_template().size(); ++i)
    if (std::find(planned.begin(), planned.end(), i) == planned.end()) h.Dbl(v.space().q_template()[i]);
  const scene::CollisionFilter& f = v.filter();
  h.I64(f.self + 2 * f.environment + 4 * f.objects + 8 * f.other_robots + 16 * f.attached);
  h.Dbl(v.resolution());
  for (int i : planned) h.I64(i);
  return h.value();
}

}  // namespace

Roadmap::Roadmap(std::shared_ptr<const scene::SceneModel> scene, int robot, const RoadmapOptions& options)
    : scene_(std::move(scene)), robot_(robot), options_(options) {
  IMAP_CHECK_ARG(scene_ != nullptr, "Roadmap: scene is null");
  IMAP_CHECK_ARG(robot >= 0 && robot < static_cast<int>(scene_->robots().size()),
                 fmt::format("Roadmap: robot index {} out of range [0, {})", robot, scene_->robots().size()));
  IMAP_CHECK_ARG(options.connect_k >= 1, fmt::format("RoadmapOptions.connect_k must be >= 1, got {}", options.connect_k));
  const scene::RobotInstance& ri = scene_->robots()[static_cast<std::size_t>(robot)];
  if (options_.space.base_region.isEmpty()) options_.space.base_region = CalcEnvironmentRegion(*scene_);
  space_ = std::make_unique<RobotSpace>(ri.collision->robot, ri.q_start, options_.space);
  static_validity_ = std::make_unique<RobotValidity>(scene_, scene::SceneState(*scene_), robot, *space_,
                                                     StaticFilter(), options_.resolution);
  graph_ = std::make_unique<RoadmapGraph>(*space_);
  for (const scene::RobotInstance& other : scene_->robots()) robot_radius_.push_back(CalcRobotRadius(other.model()));
  for (const scene::Body& body : scene_->objects())
    object_radius_.push_back(body.mesh ? CalcMeshRadius(body.mesh.get()) : std::numeric_limits<double>::infinity());
  Fnv1a h;
  h.U64(space_->hash());
  h.U64(HashStaticScene(*scene_, robot));
  h.U64(HashOptions(options_));
  key_ = h.value();
}

Roadmap::~Roadmap() = default;

GrowStats Roadmap::Build(const StopToken& stop, const ProgressCallback& progress) {
  std::unique_lock lock(mutex_);
  graph_->Clear();
  memo_.clear();
  memo_signature_ = 0;
  added_nodes_ = 0;
  SeededStateSampler sampler(*space_, options_.seed);
  const StopTest test = [&stop] { return stop.stop_requested(); };
  if (options_.kind == RoadmapKind::kPrm) return GrowPrm(*graph_, *static_validity_, sampler, options_.prm, test, progress);
  return GrowVisibilityPrm(*graph_, *static_validity_, sampler, options_.vis_prm, test, progress);
}

void Roadmap::ReplaceGraph(std::unique_ptr<RoadmapGraph> graph) {
  IMAP_DEMAND(graph && &graph->space() == space_.get());
  std::unique_lock lock(mutex_);
  graph_ = std::move(graph);
  memo_.clear();
  memo_signature_ = 0;
}

void Roadmap::AddPath(const og::PathGeometric& path, const RobotValidity* world) {
  if (path.getStateCount() == 0) return;
  std::unique_lock lock(mutex_);
  RoadmapGraph& g = *graph_;
  const int n0 = g.num_nodes();
  const bool memo = world != nullptr && HashQueryWorld(*world, robot_) == memo_signature_;
  std::vector<int> near;
  std::vector<std::pair<double, int>> scratch;
  std::vector<double> ra(static_cast<std::size_t>(space_->dimension())), rb(ra.size());
  // An existing node bit-identical to `s` (the kept start / goal of the query), or -1.
  auto existing = [&](const ob::State* s) {
    g.FindNearest(s, 1, near, scratch);
    if (near.empty() || scratch.front().first != 0.0) return -1;
    space_->ToReals(s, ra.data());
    space_->ToReals(g.state(near[0]), rb.data());
    return ra == rb ? near[0] : -1;
  };
  const std::size_t n = path.getStateCount();
  int prev = -1;
  bool joined_first = false, joined_last = false;
  for (std::size_t i = 0; i < n; ++i) {
    int v = (i == 0 || i + 1 == n) && n0 > 0 ? existing(path.getState(i)) : -1;
    if (v >= 0) {
      (i == 0 ? joined_first : joined_last) = true;
    } else {
      v = g.AddNode(path.getState(i));
    }
    if (prev >= 0 && prev != v && g.FindEdge(prev, v) < 0) {
      g.AddEdge(prev, v);
      if (memo) memo_[(static_cast<std::uint64_t>(std::min(prev, v)) << 32) | static_cast<std::uint32_t>(std::max(prev, v))] = 1;
    }
    prev = v;
  }
  added_nodes_ += g.num_nodes() - n0;
  // Ends that are new nodes: join them to their nearest statically visible older node.
  for (const auto& [end, joined] : {std::pair{n0, joined_first}, std::pair{g.num_nodes() - 1, joined_last}}) {
    if (joined || end < n0 || end >= g.num_nodes()) continue;
    g.FindNearest(g.state(end), options_.connect_k + (g.num_nodes() - n0), near, scratch);
    for (int m : near) {
      if (m >= n0) continue;
      if (static_validity_->CheckMotion(g.state(end), g.state(m))) {
        g.AddEdge(end, m);
        break;
      }
    }
  }
}

RoadmapStats Roadmap::stats() const {
  std::shared_lock lock(mutex_);
  RoadmapStats s;
  s.nodes = graph_->num_nodes();
  s.edges = graph_->num_edges();
  s.components = graph_->num_components();
  s.guards = options_.kind == RoadmapKind::kVisibilityPrm ? graph_->num_guards() : 0;
  s.revalidated_edges = revalidated_;
  s.invalidated_edges = invalidated_;
  s.added_nodes = added_nodes_;
  return s;
}

RoadmapQuery Roadmap::Query(const ob::SpaceInformationPtr& si, const RobotSpace& query_space,
                            const RobotValidity& validity, const Eigen::VectorXd& q_start,
                            const Eigen::VectorXd& q_goal, const RoadmapQueryOptions& options,
                            const StopToken& stop) {
  IMAP_CHECK_ARG(query_space.planned() == space_->planned(),
                 "Roadmap::Query: the query space plans other entries than the roadmap");
  IMAP_CHECK_ARG(options.shortcut_attempts >= 0,
                 fmt::format("RoadmapQueryOptions.shortcut_attempts must be >= 0, got {}", options.shortcut_attempts));
  std::unique_lock lock(mutex_);
  RoadmapGraph& g = *graph_;
  const ob::StateSpacePtr& space = space_->space();
  RoadmapQuery out;

  // With the roadmap's fixed entries and nothing attached, a roadmap edge is already valid
  // against self and environment: only objects and other robots remain. Otherwise every
  // verdict is a full check.
  const bool same_robot = query_space.MatchesTemplate(space_->q_template()) && validity.state().attachments.empty();
  const bool keep = same_robot && options.feed_back;
  const std::uint64_t signature = HashQueryWorld(validity, robot_);
  if (signature != memo_signature_) {
    memo_.clear();
    memo_signature_ = signature;
  }
  const int mark_nodes = g.num_nodes(), mark_edges = g.num_edges();

  // Spheres bounding what the static roadmap did not see: movable objects that are not
  // attached, and the other robots over all their configurations. A roadmap edge whose swept
  // robot (within robot_radius_ of the root origin, which moves on the segment between the
  // endpoints' base positions) stays clear of all of them needs no check.
  struct Sphere {
    Eigen::Vector3d c;
    double r;
  };
  std::vector<Sphere> dynamic;
  const scene::SceneState& world = validity.state();
  for (std::size_t o = 0; o < scene_->objects().size(); ++o) {
    const bool attached = std::any_of(world.attachments.begin(), world.attachments.end(),
                                      [o](const scene::Attachment& at) { return at.object == static_cast<int>(o); });
    if (!attached) dynamic.push_back({world.X_WO[o].translation(), object_radius_[o]});
  }
  for (std::size_t k = 0; k < scene_->robots().size(); ++k) {
    if (static_cast<int>(k) == robot_) continue;
    const scene::RobotInstance& other = scene_->robots()[k];
    Eigen::Isometry3d X_WR = other.X_WM;
    if (other.model().num_base_q() == 3)
      X_WR = X_WR * robot::PlanarPose(world.q[k][0], world.q[k][1], world.q[k][2]);
    dynamic.push_back({X_WR.translation(), robot_radius_[k]});
  }
  const scene::RobotInstance& self = scene_->robots()[static_cast<std::size_t>(robot_)];
  const bool base_planned = !space_->kinds().empty() && space_->kinds()[0] == EntryKind::kBaseX;
  auto root_origin = [&](const ob::State* st) {
    Eigen::Isometry3d X_WR = self.X_WM;
    if (self.model().num_base_q() == 3) {
      Eigen::VectorXd q = space_->q_template();
      space_->FromState(st, q);
      X_WR = X_WR * robot::PlanarPose(q[0], q[1], q[2]);
    }
    return Eigen::Vector3d(X_WR.translation());
  };
  auto far_from_dynamic = [&](int a, int b) {
    const Eigen::Vector3d p = root_origin(g.state(a));
    const Eigen::Vector3d d = base_planned ? Eigen::Vector3d(root_origin(g.state(b)) - p) : Eigen::Vector3d::Zero();
    const double len2 = d.squaredNorm();
    for (const Sphere& sph : dynamic) {
      const double t = len2 > 0.0 ? std::clamp((sph.c - p).dot(d) / len2, 0.0, 1.0) : 0.0;
      if ((p + t * d - sph.c).norm() <= robot_radius_[static_cast<std::size_t>(robot_)] + sph.r + 0.01) return false;
    }
    return true;
  };

  auto key = [](int a, int b) {
    if (a > b) std::swap(a, b);
    return (static_cast<std::uint64_t>(a) << 32) | static_cast<std::uint32_t>(b);
  };
  // Verdict of the local path a -> b in this world (memoised). Node states are checked too,
  // so a verdict does not depend on the direction it was first asked in.
  auto motion_ok = [&](int a, int b, bool* checked) {
    const auto it = memo_.find(key(a, b));
    if (it != memo_.end()) return it->second == 1;
    if (checked) *checked = true;
    const int e = g.FindEdge(a, b);
    bool ok;
    if (e >= 0 && same_robot && far_from_dynamic(a, b)) {
      ok = true;  // statically valid and nothing dynamic within reach
    } else if (e >= 0 && same_robot) {
      const scene::CollisionFilter dyn = DynamicFilter();
      ok = validity.IsValidWith(g.state(a), dyn) && validity.IsValidWith(g.state(b), dyn) &&
           validity.CheckMotionWith(g.state(a), g.state(b), dyn);
    } else {
      ok = validity.IsValid(g.state(a)) && validity.CheckMotion(g.state(a), g.state(b));
    }
    memo_[key(a, b)] = ok ? 1 : 2;
    return ok;
  };

  // Start and goal as nodes: an existing node when bit-identical, else a new node joined to
  // up to connect_k nearest nodes (at most two per component).
  std::vector<int> near;
  std::vector<std::pair<double, int>> scratch;
  std::vector<double> ra(static_cast<std::size_t>(space_->dimension())), rb(ra.size());
  ob::State* tmp = space->allocState();
  auto insert = [&](const Eigen::VectorXd& q, bool* connected) {
    query_space.ToState(q, tmp);
    g.FindNearest(tmp, 1, near, scratch);
    if (!near.empty() && scratch.front().first == 0.0) {
      space_->ToReals(tmp, ra.data());
      space_->ToReals(g.state(near[0]), rb.data());
      if (ra == rb) {
        *connected = true;
        return near[0];
      }
    }
    g.FindNearest(tmp, options_.connect_k, near, scratch);
    const int v = g.AddNode(tmp);
    std::vector<int> components;
    for (int n : near) {
      if (stop.stop_requested()) break;
      const int c = g.Component(n);
      if (std::count(components.begin(), components.end(), c) >= 2) continue;
      if (motion_ok(v, n, nullptr)) {
        g.AddEdge(v, n);
        components.push_back(c);
        *connected = true;
      }
    }
    return v;
  };
  const int s = insert(q_start, &out.start_connected);
  const int t = insert(q_goal, &out.goal_connected);
  space->freeState(tmp);

  std::vector<int> nodes;
  if (s == t) {
    nodes = {s, s};
  } else if (motion_ok(s, t, nullptr)) {
    if (g.FindEdge(s, t) < 0) g.AddEdge(s, t);
    nodes = {s, t};
  }
  // Lazy search: the shortest path over edges not known to be blocked; check its unknown
  // edges in order; block the first bad one and search again.
  std::vector<char> blocked(static_cast<std::size_t>(g.num_edges()), 0);
  for (int e = 0; e < g.num_edges(); ++e) {
    const auto it = memo_.find(key(g.edge(e).a, g.edge(e).b));
    if (it != memo_.end() && it->second == 2) blocked[static_cast<std::size_t>(e)] = 1;
  }
  while (nodes.empty() && !stop.stop_requested()) {
    std::vector<int> candidate = FindGraphPath(g, s, t, &blocked);
    if (candidate.empty()) break;
    bool all_valid = true;
    for (std::size_t i = 0; i + 1 < candidate.size(); ++i) {
      bool checked = false;
      const bool ok = motion_ok(candidate[i], candidate[i + 1], &checked);
      out.revalidated_edges += checked ? 1 : 0;
      if (!ok) {
        out.invalidated_edges += checked ? 1 : 0;
        blocked[static_cast<std::size_t>(g.FindEdge(candidate[i], candidate[i + 1]))] = 1;
        all_valid = false;
        break;
      }
    }
    if (all_valid) nodes = std::move(candidate);
  }

  if (!nodes.empty()) {
    // Shortcuts between path nodes (Geraerts & Overmars 2007), verdicts memoised; kept as edges.
    Rng rng(options.seed);
    for (int k = 0; k < options.shortcut_attempts && nodes.size() > 2 && !stop.stop_requested(); ++k) {
      std::size_t i = rng.UniformIndex(nodes.size()), j = rng.UniformIndex(nodes.size());
      if (i > j) std::swap(i, j);
      if (j < i + 2) continue;
      if (motion_ok(nodes[i], nodes[j], nullptr)) {
        if (g.FindEdge(nodes[i], nodes[j]) < 0) g.AddEdge(nodes[i], nodes[j]);
        nodes.erase(nodes.begin() + static_cast<std::ptrdiff_t>(i + 1), nodes.begin() + static_cast<std::ptrdiff_t>(j));
      }
    }
    out.found = true;
    out.path = std::make_unique<og::PathGeometric>(si);
    for (int v : nodes) out.path->append(g.state(v));
    // Exact endpoints (a matched node is bit-identical anyway).
    query_space.ToState(q_start, out.path->getState(0));
    query_space.ToState(q_goal, out.path->getState(out.path->getStateCount() - 1));
  } else {
    out.reason = stop.stop_requested()   ? "stopped while searching the roadmap"
                 : !out.start_connected  ? "the start could not be connected to the roadmap"
                 : !out.goal_connected   ? "the goal could not be connected to the roadmap"
                 : g.Component(s) == g.Component(t)
                     ? "every roadmap path between start and goal is blocked (movable objects, other robots, "
                       "attached objects)"
                     : "start and goal are not connected in the roadmap";
  }
  if (!keep) {
    // Not valid against the static roadmap world: forget the query's nodes and their verdicts.
    g.Truncate(mark_nodes, mark_edges);
    for (auto it = memo_.begin(); it != memo_.end();) {
      const int hi = static_cast<int>(it->first & 0xffffffffu);
      it = hi >= mark_nodes ? memo_.erase(it) : std::next(it);
    }
  } else {
    added_nodes_ += g.num_nodes() - mark_nodes;
  }
  revalidated_ += out.revalidated_edges;
  invalidated_ += out.invalidated_edges;
  return out;
}

}  // namespace imap::planning
