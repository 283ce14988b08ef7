#include "core/planning/roadmap.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>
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

/// Search cost factor of a query's unchecked candidate motions (connections, the direct motion).
constexpr double kUncheckedCostFactor = 1.5;
/// A shortcut saving less than this fraction of the path's length is not tried.
constexpr double kMinShortcutSaving = 0.01;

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
  h.I64(o.densify.nodes);
  if (o.densify.nodes > 0) {
    h.I64(o.densify.k_neighbours);
    h.Dbl(o.densify.template_fraction);
  }
  h.I64(o.cycles.k_neighbours);
  if (o.cycles.k_neighbours > 0) h.Dbl(o.cycles.stretch);
  h.Dbl(o.resolution);
  h.U64(o.seed);
  return h.value();
}

/// What the roadmap did not check: a hash of the query's world, with the movable objects'
/// poses (`with_poses`) or without them (the part two worlds that differ only by where objects
/// are share; Roadmap::Query inherits verdicts between such worlds).
std::uint64_t HashQueryWorld(const RobotValidity& v, int robot, bool with_poses = true) {
  Fnv1a h;
  const scene::SceneState& st = v.state();
  h.U64(st.X_WO.size());
  if (with_poses)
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

/// A sphere bounding collision shape `s` in its link's frame: centre and radius [m].
std::pair<Eigen::Vector3d, double> ShapeSphere(const robot::CollisionShape& s) {
  switch (s.type) {
    case robot::ShapeType::kBox: return {s.X_LG.translation(), 0.5 * s.size.norm()};
    case robot::ShapeType::kCylinder: return {s.X_LG.translation(), std::hypot(s.size[0], 0.5 * s.size[1])};
    case robot::ShapeType::kSphere: return {s.X_LG.translation(), s.size[0]};
    case robot::ShapeType::kMesh: break;
  }
  if (!s.mesh || s.mesh->vertices.empty()) return {s.X_LG.translation(), 0.0};
  Eigen::AlignedBox3d box;
  for (const Eigen::Vector3d& v : s.mesh->vertices) box.extend(v);
  const Eigen::Vector3d c = box.center();
  double r = 0.0;
  for (const Eigen::Vector3d& v : s.mesh->vertices) r = std::max(r, (v - c).norm());
  return {s.X_LG * c, r};
}

/// The world box of every link with collision shapes of a robot at its FK `X_WL` (spheres).
void ExtendLinkBoxes(const robot::RobotModel& model, const std::vector<Eigen::Isometry3d>& X_WL,
                     std::vector<Eigen::AlignedBox3d>& out) {
  for (int l = 0; l < model.num_links(); ++l) {
    Eigen::AlignedBox3d box;
    for (const robot::CollisionShape& shape : model.links()[static_cast<std::size_t>(l)].collisions) {
      const auto [c, r] = ShapeSphere(shape);
      const Eigen::Vector3d p = X_WL[static_cast<std::size_t>(l)] * c;
      box.extend(Eigen::AlignedBox3d(p.array() - r, p.array() + r));
    }
    if (!box.isEmpty()) out.push_back(box);
  }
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
  for (const scene::RobotInstance& other : scene_->robots()) {
    robot_radius_.push_back(CalcRobotRadius(other.model()));
    shape_radii_.push_back(CalcShapeRadii(other.model()));
  }
  std::vector<int> slot(static_cast<std::size_t>(ri.model().num_links()), -1);
  for (int l = 0; l < ri.model().num_links(); ++l) {
    for (const robot::CollisionShape& shape : ri.model().links()[static_cast<std::size_t>(l)].collisions) {
      if (slot[static_cast<std::size_t>(l)] < 0) slot[static_cast<std::size_t>(l)] = 1 + sweep_links_++;
      const auto [c, r] = ShapeSphere(shape);
      sweep_shapes_.push_back({l, slot[static_cast<std::size_t>(l)], c, r});
    }
  }
  for (const scene::Body& body : scene_->objects()) {
    object_radius_.push_back(body.mesh ? CalcMeshRadius(body.mesh.get()) : std::numeric_limits<double>::infinity());
    Eigen::AlignedBox3d box;
    if (body.mesh)
      for (const Eigen::Vector3d& v : body.mesh->vertices) box.extend(v);
    object_local_box_.push_back(box);
  }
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
  edge_sweeps_.clear();
  node_sweeps_.clear();
  node_extents_.clear();
  worlds_.clear();
  added_nodes_ = 0;
  SeededStateSampler sampler(*space_, options_.seed);
  const StopTest test = [&stop] { return stop.stop_requested(); };
  // Progress: the construction in [0, share], the densification in [share, 1].
  const double share = options_.densify.nodes > 0 ? 0.5 : 1.0;
  ProgressCallback grow_progress, densify_progress;
  if (progress) {
    grow_progress = [&](double f, const RoadmapGraph& g) { progress(share * f, g); };
    densify_progress = [&](double f, const RoadmapGraph& g) { progress(share + (1.0 - share) * f, g); };
  }
  GrowStats stats = options_.kind == RoadmapKind::kPrm
                        ? GrowPrm(*graph_, *static_validity_, sampler, options_.prm, test, grow_progress)
                        : GrowVisibilityPrm(*graph_, *static_validity_, sampler, options_.vis_prm, test, grow_progress);
  if (stats.stopped || options_.densify.nodes == 0) return stats;
  const GrowStats dense = DensifyRoadmap(*graph_, *static_validity_, sampler, options_.densify, test, densify_progress);
  stats.samples += dense.samples;
  stats.invalid_samples += dense.invalid_samples;
  stats.motion_checks += dense.motion_checks;
  stats.stopped = dense.stopped;
  stats.seconds += dense.seconds;
  if (stats.stopped || options_.cycles.k_neighbours == 0) return stats;
  const GrowStats cycles = AddUsefulCycles(*graph_, *static_validity_, options_.cycles, test);
  stats.motion_checks += cycles.motion_checks;
  stats.stopped = cycles.stopped;
  stats.seconds += cycles.seconds;
  return stats;
}

void Roadmap::ReplaceGraph(std::unique_ptr<RoadmapGraph> graph) {
  IMAP_DEMAND(graph && &graph->space() == space_.get());
  std::unique_lock lock(mutex_);
  graph_ = std::move(graph);
  edge_sweeps_.clear();
  node_sweeps_.clear();
  node_extents_.clear();
  worlds_.clear();
}

void Roadmap::AddPath(const og::PathGeometric& path, const RobotValidity* world) {
  if (path.getStateCount() == 0) return;
  std::unique_lock lock(mutex_);
  RoadmapGraph& g = *graph_;
  const int n0 = g.num_nodes();
  WorldMemo* memo = nullptr;
  if (world != nullptr) {
    const std::uint64_t signature = HashQueryWorld(*world, robot_);
    for (WorldMemo& w : worlds_)
      if (w.signature == signature) memo = &w;
  }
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
  int prev = -1, first = -1;
  for (std::size_t i = 0; i < n; ++i) {
    int v = (i == 0 || i + 1 == n) && n0 > 0 ? existing(path.getState(i)) : -1;
    if (v < 0) v = g.AddNode(path.getState(i));
    if (i == 0) first = v;
    if (prev >= 0 && prev != v && g.FindEdge(prev, v) < 0) {
      g.AddEdge(prev, v);
      if (memo) memo->verdicts[(static_cast<std::uint64_t>(std::min(prev, v)) << 32) | static_cast<std::uint32_t>(std::max(prev, v))] = 1;
    }
    prev = v;
  }
  added_nodes_ += g.num_nodes() - n0;
  // Ends that are new nodes, or kept query nodes the lazy query never connected (their
  // candidate edges were unchecked): join them to their nearest statically visible older node.
  for (const int end : {first, prev}) {
    if (end < n0 && g.neighbours(end).size() > (n > 1 ? 1u : 0u)) continue;
    g.FindNearest(g.state(end), options_.connect_k + (g.num_nodes() - n0), near, scratch);
    for (int m : near) {
      if (m >= n0 || m == end || g.FindEdge(end, m) >= 0) continue;
      if (static_validity_->CheckMotion(g.state(end), g.state(m))) {
        g.AddEdge(end, m);
        break;
      }
    }
  }
}

void Roadmap::ComputeSweep(const ob::State* a, const ob::State* b, Sweep& out) const {
  const scene::RobotInstance& ri = scene_->robots()[static_cast<std::size_t>(robot_)];
  const int n = a == b ? 0 : static_validity_->CalcSteps(a, b, options_.resolution);
  const int chunks = std::max(1, (n + kSweepChunk - 1) / kSweepChunk);
  const std::size_t per_chunk = static_cast<std::size_t>(1 + sweep_links_);
  out.boxes.assign(static_cast<std::size_t>(chunks) * per_chunk, Eigen::AlignedBox3d());
  out.t.resize(static_cast<std::size_t>(chunks) + 1);
  for (int c = 0; c <= chunks; ++c) out.t[static_cast<std::size_t>(c)] = n == 0 ? 0.0 : std::min(1.0, static_cast<double>(c * kSweepChunk) / n);
  out.t.back() = n == 0 ? 0.0 : 1.0;
  // A node's sweep is its own state (no interpolated states to allocate); the FK scratch is
  // kept across calls (callers hold mutex_ exclusively).
  ob::State* s = n == 0 ? nullptr : space_->space()->allocState();
  if (!sweep_data_) sweep_data_ = std::make_unique<robot::RobotData>(ri.model());
  robot::RobotData& data = *sweep_data_;
  Eigen::VectorXd& q = sweep_q_;
  q = space_->q_template();
  for (int i = 0; i <= n; ++i) {
    if (n == 0) {
      space_->FromState(a, q);
    } else {
      space_->space()->interpolate(a, b, static_cast<double>(i) / n, s);
      space_->FromState(s, q);
    }
    robot::CalcForwardKinematics(ri.model(), q, data, ri.X_WM);
    // State i belongs to chunk i / K and, on a boundary, to the chunk before too; the last
    // state of a path of exactly chunks * K intervals belongs to the last chunk only (it used
    // to be given to chunk -1 for a one-chunk path of K intervals: a write before the array).
    const int c1 = std::min(i / kSweepChunk, chunks - 1);
    const int c0 = std::min(i % kSweepChunk == 0 && i > 0 ? i / kSweepChunk - 1 : c1, c1);
    IMAP_DEMAND(c0 >= 0);
    for (const SweepShape& sh : sweep_shapes_) {
      const Eigen::Vector3d p = data.X_WL[static_cast<std::size_t>(sh.link)] * sh.c_L;
      const Eigen::AlignedBox3d box(p.array() - sh.r, p.array() + sh.r);
      for (int c = c0; c <= c1; ++c) {
        out.boxes[static_cast<std::size_t>(c) * per_chunk].extend(box);
        out.boxes[static_cast<std::size_t>(c) * per_chunk + static_cast<std::size_t>(sh.slot)].extend(box);
      }
    }
  }
  if (s != nullptr) space_->space()->freeState(s);
  // Between two checked states no robot point moves more than the resolution (validity.h).
  for (Eigen::AlignedBox3d& box : out.boxes) {
    if (box.isEmpty()) continue;
    box.min().array() -= options_.resolution;
    box.max().array() += options_.resolution;
  }
}

const Roadmap::Sweep& Roadmap::EdgeSweep(int e) {
  if (edge_sweeps_.size() < static_cast<std::size_t>(graph_->num_edges())) edge_sweeps_.resize(static_cast<std::size_t>(graph_->num_edges()));
  Sweep& sw = edge_sweeps_[static_cast<std::size_t>(e)];
  if (sw.boxes.empty()) ComputeSweep(graph_->state(graph_->edge(e).a), graph_->state(graph_->edge(e).b), sw);
  return sw;
}

const Roadmap::Sweep& Roadmap::NodeSweep(int v) {
  if (node_sweeps_.size() < static_cast<std::size_t>(graph_->num_nodes())) node_sweeps_.resize(static_cast<std::size_t>(graph_->num_nodes()));
  Sweep& sw = node_sweeps_[static_cast<std::size_t>(v)];
  if (sw.boxes.empty()) ComputeSweep(graph_->state(v), graph_->state(v), sw);
  return sw;
}

Roadmap::WorldMemo& Roadmap::WorldFor(std::uint64_t signature, bool* made) {
  ++use_clock_;
  if (made) *made = false;
  for (WorldMemo& w : worlds_) {
    if (w.signature != signature) continue;
    w.last_used = use_clock_;
    return w;
  }
  if (made) *made = true;
  if (worlds_.size() >= kMaxWorlds) {
    // The least recently used, but never the one with the most verdicts (the best donor).
    const auto richest = std::max_element(worlds_.begin(), worlds_.end(), [](const WorldMemo& a, const WorldMemo& b) {
      return a.verdicts.size() < b.verdicts.size();
    });
    auto oldest = worlds_.end();
    for (auto it = worlds_.begin(); it != worlds_.end(); ++it)
      if (it != richest && (oldest == worlds_.end() || it->last_used < oldest->last_used)) oldest = it;
    worlds_.erase(oldest);
  }
  WorldMemo& w = worlds_.emplace_back();
  w.signature = signature;
  w.last_used = use_clock_;
  return w;
}

bool Roadmap::SweepClear(const Sweep& sw, const std::vector<Eigen::AlignedBox3d>& moved) const {
  const std::size_t per_chunk = static_cast<std::size_t>(1 + sweep_links_);
  for (std::size_t c = 0; c * per_chunk < sw.boxes.size(); ++c) {
    const Eigen::AlignedBox3d* boxes = sw.boxes.data() + c * per_chunk;
    for (const Eigen::AlignedBox3d& d : moved) {
      if (!boxes[0].intersects(d)) continue;
      for (std::size_t l = 1; l < per_chunk; ++l)
        if (!boxes[l].isEmpty() && boxes[l].intersects(d)) return false;
    }
  }
  return true;
}

bool SameQueryWorld(const scene::SceneState& a, const scene::SceneState& b, int robot) {
  auto same_pose = [](const Eigen::Isometry3d& x, const Eigen::Isometry3d& y) { return x.matrix() == y.matrix(); };
  if (a.X_WO.size() != b.X_WO.size() || a.q.size() != b.q.size() || a.attachments.size() != b.attachments.size())
    return false;
  for (std::size_t o = 0; o < a.X_WO.size(); ++o)
    if (!same_pose(a.X_WO[o], b.X_WO[o])) return false;
  for (std::size_t r = 0; r < a.q.size(); ++r) {
    if (static_cast<int>(r) == robot) continue;
    if (a.q[r].size() != b.q[r].size() || a.q[r] != b.q[r]) return false;
  }
  for (std::size_t i = 0; i < a.attachments.size(); ++i) {
    const scene::Attachment& x = a.attachments[i];
    const scene::Attachment& y = b.attachments[i];
    if (x.object != y.object || x.robot != y.robot || x.link != y.link || !same_pose(x.X_LO, y.X_LO)) return false;
  }
  return true;
}

std::unique_ptr<Roadmap::QueryContext> Roadmap::TakeContext(const Eigen::VectorXd& q, const scene::SceneState& state) {
  {
    std::lock_guard<std::mutex> lock(contexts_mutex_);
    for (auto it = contexts_.end(); it != contexts_.begin();) {
      --it;  // the latest first
      if (!(*it)->space->MatchesTemplate(q) || !SameQueryWorld((*it)->validity->state(), state, robot_)) continue;
      std::unique_ptr<QueryContext> out = std::move(*it);
      contexts_.erase(it);
      return out;
    }
  }
  // None for this world: the oldest kept one for the same fixed entries and attachments,
  // moved into it (what a new context costs is its set-up, not its world).
  std::unique_ptr<QueryContext> reused;
  {
    std::lock_guard<std::mutex> lock(contexts_mutex_);
    for (auto it = contexts_.begin(); it != contexts_.end(); ++it) {
      if (!(*it)->space->MatchesTemplate(q)) continue;
      reused = std::move(*it);
      contexts_.erase(it);
      break;
    }
  }
  if (reused && reused->validity->Retarget(state)) return reused;
  if (reused) ReturnContext(std::move(reused));
  const scene::RobotInstance& ri = scene_->robots()[static_cast<std::size_t>(robot_)];
  auto out = std::make_unique<QueryContext>();
  out->space = std::make_unique<RobotSpace>(ri.collision->robot, q, options_.space);
  out->validity = std::make_unique<RobotValidity>(scene_, state, robot_, *out->space, scene::CollisionFilter{},
                                                  options_.resolution);
  out->si = MakeSpaceInformation(*out->validity);
  return out;
}

void Roadmap::ReturnContext(std::unique_ptr<QueryContext> context) {
  if (!context) return;
  IMAP_DEMAND(context->space && context->validity && context->si && &context->space->robot() == &space_->robot());
  std::unique_ptr<QueryContext> dropped;  // destroyed outside the lock
  std::lock_guard<std::mutex> lock(contexts_mutex_);
  contexts_.push_back(std::move(context));
  if (contexts_.size() > kMaxContexts) {
    dropped = std::move(contexts_.front());
    contexts_.erase(contexts_.begin());
  }
}

std::size_t Roadmap::num_contexts() const {
  std::lock_guard<std::mutex> lock(contexts_mutex_);
  return contexts_.size();
}

std::unique_ptr<Roadmap> Roadmap::Rebind(std::shared_ptr<const scene::SceneModel> scene) const {
  auto out = std::make_unique<Roadmap>(std::move(scene), robot_, options_);
  IMAP_CHECK_ARG(out->key_ == key_,
                 "Roadmap::Rebind: the scene's static environment, robot or mount differ from the roadmap's");
  auto graph = std::make_unique<RoadmapGraph>(*out->space_);
  std::shared_lock lock(mutex_);
  const RoadmapGraph& g = *graph_;
  for (int i = 0; i < g.num_nodes(); ++i) graph->AddNode(g.state(i), g.is_guard(i));
  for (int e = 0; e < g.num_edges(); ++e) graph->AddEdge(g.edge(e).a, g.edge(e).b);
  out->graph_ = std::move(graph);
  out->added_nodes_ = added_nodes_;
  return out;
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
  // The world used last before this one (a parent candidate for a world first seen).
  const WorldMemo* last = nullptr;
  for (const WorldMemo& w : worlds_)
    if (last == nullptr || w.last_used > last->last_used) last = &w;
  const std::uint64_t last_signature = last != nullptr ? last->signature : 0;
  bool made = false;
  WorldMemo& memo = WorldFor(signature, &made);
  const int mark_nodes = g.num_nodes(), mark_edges = g.num_edges();
  g.SaveComponents(saved_components_);

  // Vertical cylinders bounding what the static roadmap did not see: movable objects that
  // are not attached (with attachments the robot is not the roadmap's and every check is
  // full), and the other robots at their configurations in this world. A roadmap edge whose
  // swept robot stays clear of all of them in the xy plane needs no check: the root origin
  // moves on the segment between the endpoints' base positions, the base turns about the
  // vertical, and every robot point stays within
  //   min(R_all, rho(q_a) + sum over non-base entries of r_k |dq_k|)
  // of the vertical through the root origin (R_all: CalcRobotRadius over all configurations;
  // rho(q_a): CalcRobotExtent's horizontal radius at the edge's first node; r_k: validity.h).
  const scene::SceneState& world = validity.state();
  if (!memo.dynamic_ready) {
    memo.dynamic_ready = true;
    memo.base = HashQueryWorld(validity, robot_, /*with_poses=*/false);
    memo.X_WO.assign(world.X_WO.begin(), world.X_WO.end());
    memo.object_boxes.assign(scene_->objects().size(), Eigen::AlignedBox3d());
    for (std::size_t o = 0; o < scene_->objects().size(); ++o) {
      const bool attached = std::any_of(world.attachments.begin(), world.attachments.end(),
                                        [o](const scene::Attachment& at) { return at.object == static_cast<int>(o); });
      if (!attached) memo.cylinders.push_back({world.X_WO[o].translation().head<2>(), object_radius_[o]});
    }
    for (std::size_t k = 0; k < scene_->robots().size(); ++k) {
      if (static_cast<int>(k) == robot_) continue;
      const scene::RobotInstance& other = scene_->robots()[k];
      robot::RobotData other_data(other.model());
      const RobotExtent extent =
          CalcRobotExtent(other.model(), shape_radii_[k], world.q[k], other.X_WM, other_data);
      const Eigen::Vector2d c = other_data.X_WL.empty() ? Eigen::Vector2d(other.X_WM.translation().head<2>())
                                                        : Eigen::Vector2d(other_data.X_WL[0].translation().head<2>());
      memo.cylinders.push_back({c, std::min(robot_radius_[k], extent.horizontal_radius)});
    }
    // The same, as 3-D boxes for the swept link boxes (Sweep): objects' mesh boxes (the world
    // box of the local one: it contains every posed vertex), other robots' link boxes, with the
    // cylinders' 1 cm margin.
    for (std::size_t o = 0; o < scene_->objects().size(); ++o) {
      const bool attached = std::any_of(world.attachments.begin(), world.attachments.end(),
                                        [o](const scene::Attachment& at) { return at.object == static_cast<int>(o); });
      if (attached) continue;
      const Eigen::AlignedBox3d& local = object_local_box_[o];
      Eigen::AlignedBox3d box;
      if (scene_->objects()[o].mesh == nullptr) {
        box = Eigen::AlignedBox3d(Eigen::Vector3d::Constant(-std::numeric_limits<double>::infinity()),
                                  Eigen::Vector3d::Constant(std::numeric_limits<double>::infinity()));
      } else if (!local.isEmpty()) {
        const Eigen::Vector3d c = world.X_WO[o] * local.center();
        const Eigen::Vector3d e = world.X_WO[o].linear().cwiseAbs() * (0.5 * local.sizes());
        box = Eigen::AlignedBox3d(c - e, c + e);
      }
      memo.boxes.push_back(box);
      if (!box.isEmpty()) {
        memo.object_boxes[o] = box;
        memo.object_boxes[o].min().array() -= 0.01;
        memo.object_boxes[o].max().array() += 0.01;
      }
    }
    for (std::size_t k = 0; k < scene_->robots().size(); ++k) {
      if (static_cast<int>(k) == robot_) continue;
      const scene::RobotInstance& other = scene_->robots()[k];
      robot::RobotData other_data(other.model());
      robot::CalcForwardKinematics(other.model(), world.q[k], other_data, other.X_WM);
      ExtendLinkBoxes(other.model(), other_data.X_WL, memo.boxes);
    }
    for (Eigen::AlignedBox3d& box : memo.boxes) {
      box.min().array() -= 0.01;
      box.max().array() += 0.01;
    }
  }
  // The kept worlds this one can inherit verdicts from, the most recently used first, each
  // with the boxes (in it and in this world) of the objects placed differently. Stable:
  // worlds_ does not change during the query.
  struct Donor {
    const WorldMemo* memo;
    std::vector<Eigen::AlignedBox3d> moved;
  };
  std::vector<Donor> donors;
  if (same_robot) {
    for (const WorldMemo& w : worlds_) {
      if (&w == &memo || !w.dynamic_ready || w.base != memo.base || w.X_WO.size() != memo.X_WO.size() ||
          w.object_boxes.size() != memo.object_boxes.size())
        continue;
      Donor d{&w, {}};
      for (std::size_t o = 0; o < memo.X_WO.size(); ++o) {
        if (w.X_WO[o].matrix() == memo.X_WO[o].matrix()) continue;
        d.moved.push_back(w.object_boxes[o]);
        d.moved.push_back(memo.object_boxes[o]);
      }
      donors.push_back(std::move(d));
    }
    std::sort(donors.begin(), donors.end(),
              [](const Donor& a, const Donor& b) { return a.memo->last_used > b.memo->last_used; });
  }
  // A world first seen takes the blocked nodes and edges of the world used last that the moves
  // cannot have freed, for seeding the search.
  if (made && !donors.empty() && donors.front().memo->signature == last_signature) {
    const Donor& d = donors.front();
    for (const int v : d.memo->blocked_nodes) {
      if (v >= g.num_nodes() || !SweepClear(NodeSweep(v), d.moved)) continue;
      memo.verdicts[(static_cast<std::uint64_t>(v) << 32) | static_cast<std::uint32_t>(v)] = 2;
      memo.blocked_nodes.push_back(v);
    }
    for (const int e : d.memo->blocked_edges) {
      if (e >= mark_edges || static_cast<std::size_t>(e) >= edge_sweeps_.size() ||
          edge_sweeps_[static_cast<std::size_t>(e)].boxes.empty() ||
          !SweepClear(edge_sweeps_[static_cast<std::size_t>(e)], d.moved))
        continue;
      const int a = std::min(g.edge(e).a, g.edge(e).b), b = std::max(g.edge(e).a, g.edge(e).b);
      memo.verdicts[(static_cast<std::uint64_t>(a) << 32) | static_cast<std::uint32_t>(b)] = 2;
      memo.blocked_edges.push_back(e);
    }
  }
  const std::vector<DynamicCylinder>& dynamic = memo.cylinders;
  const std::vector<Eigen::AlignedBox3d>& dynamic_boxes = memo.boxes;
  const std::size_t per_chunk = static_cast<std::size_t>(1 + sweep_links_);
  // True when chunk c of `sw` is clear of every dynamic box (whole robot first, then per link).
  auto chunk_clear = [&](const Sweep& sw, std::size_t c) {
    const Eigen::AlignedBox3d* boxes = sw.boxes.data() + c * per_chunk;
    for (const Eigen::AlignedBox3d& d : dynamic_boxes) {
      if (!boxes[0].intersects(d)) continue;
      for (std::size_t l = 1; l < per_chunk; ++l)
        if (!boxes[l].isEmpty() && boxes[l].intersects(d)) return false;
    }
    return true;
  };

  const scene::RobotInstance& self = scene_->robots()[static_cast<std::size_t>(robot_)];
  const bool base_planned = !space_->kinds().empty() && space_->kinds()[0] == EntryKind::kBaseX;
  const int first_joint = base_planned ? 3 : 0;
  std::vector<double> reals_a(static_cast<std::size_t>(space_->dimension())), reals_b(reals_a.size());
  Eigen::VectorXd q_a = space_->q_template();
  std::optional<robot::RobotData> self_data;  // CalcRobotExtent's FK scratch, made when first needed
  auto root_origin = [&](const double* reals) {
    Eigen::Isometry3d X_WR = self.X_WM;
    if (self.model().num_base_q() == 3) {
      const Eigen::VectorXd& tq = space_->q_template();
      X_WR = X_WR * (base_planned ? robot::PlanarPose(reals[0], reals[1], reals[2])
                                  : robot::PlanarPose(tq[0], tq[1], tq[2]));
    }
    return Eigen::Vector2d(X_WR.translation().head<2>());
  };
  double base_only_rho = -1.0;  // the robot's extent when only the base is planned (< 0: unknown)
  auto far_from_dynamic = [&](int a, int b) {
    if (dynamic.empty()) return true;
    space_->ToReals(g.state(a), reals_a.data());
    space_->ToReals(g.state(b), reals_b.data());
    const Eigen::Vector2d p = root_origin(reals_a.data());
    const Eigen::Vector2d d = base_planned ? Eigen::Vector2d(root_origin(reals_b.data()) - p) : Eigen::Vector2d::Zero();
    double swept = 0.0;
    for (int k = first_joint; k < space_->dimension(); ++k) {
      const double delta = reals_b[static_cast<std::size_t>(k)] - reals_a[static_cast<std::size_t>(k)];
      swept += validity.radii()[static_cast<std::size_t>(k)] *
               std::abs(space_->kinds()[static_cast<std::size_t>(k)] == EntryKind::kContinuous
                            ? std::remainder(delta, 2.0 * M_PI)
                            : delta);
    }
    // The extent at node a, computed once per node (it depends on the node alone); with only
    // the base planned the robot is rigid and it is the same at every node (a rigid motion in
    // the mount's plane): computed once per query.
    if (node_extents_.size() < static_cast<std::size_t>(g.num_nodes()))
      node_extents_.resize(static_cast<std::size_t>(g.num_nodes()), -1.0);
    double& extent = first_joint == space_->dimension() ? base_only_rho : node_extents_[static_cast<std::size_t>(a)];
    if (extent < 0.0) {
      space_->FromState(g.state(a), q_a);
      if (!self_data) self_data.emplace(self.model());
      extent = CalcRobotExtent(self.model(), shape_radii_[static_cast<std::size_t>(robot_)], q_a, self.X_WM, *self_data)
                   .horizontal_radius;
    }
    const double radius = std::min(robot_radius_[static_cast<std::size_t>(robot_)], extent + swept);
    const double len2 = d.squaredNorm();
    for (const DynamicCylinder& cyl : dynamic) {
      const double t = len2 > 0.0 ? std::clamp((cyl.c - p).dot(d) / len2, 0.0, 1.0) : 0.0;
      if ((p + t * d - cyl.c).norm() <= radius + cyl.r + 0.01) return false;
    }
    return true;
  };

  auto key = [](int a, int b) {
    if (a > b) std::swap(a, b);
    return (static_cast<std::uint64_t>(a) << 32) | static_cast<std::uint32_t>(b);
  };
  std::vector<std::uint64_t> query_keys;  // verdicts about the query's own nodes (a or b >= mark_nodes)
  auto remember = [&](std::uint64_t k, bool ok) {
    const int a = static_cast<int>(k >> 32), b = static_cast<int>(k & 0xffffffffu);
    if (b >= mark_nodes) query_keys.push_back(k);  // b >= a
    memo.verdicts[k] = ok ? 1 : 2;
    if (ok) return;
    if (a == b) {
      memo.blocked_nodes.push_back(a);
    } else if (const int e = g.FindEdge(a, b); e >= 0 && e < mark_edges) {
      memo.blocked_edges.push_back(e);
    }
  };
  // The verdict memoised in this world, or inherited from a donor world where the moves
  // cannot change it (the node's or the edge's sweep misses the moved objects' boxes).
  auto verdict = [&](int a, int b) -> int {
    const std::uint64_t k = key(a, b);
    if (const auto it = memo.verdicts.find(k); it != memo.verdicts.end()) return it->second;
    if (donors.empty() || std::max(a, b) >= mark_nodes) return 0;
    const Sweep* sw = nullptr;
    int e = -1;
    bool looked = false;  // sw found (or found missing)
    char v = 0;
    for (const Donor& d : donors) {
      const auto it = d.memo->verdicts.find(k);
      if (it == d.memo->verdicts.end()) continue;
      if (!looked) {
        looked = true;
        // (A sweep costs one FK per state of the local path, about what one dynamic check of
        // it costs, and serves every later world.)
        if (a == b) {
          sw = &NodeSweep(a);
        } else if (e = g.FindEdge(a, b); e >= 0 && e < mark_edges) {
          sw = &EdgeSweep(e);
        }
      }
      if (sw == nullptr) return 0;
      if (!SweepClear(*sw, d.moved)) continue;
      v = it->second;
      break;
    }
    if (v == 0) return 0;
    memo.verdicts.emplace(k, v);
    if (v == 2) {
      if (a == b) memo.blocked_nodes.push_back(a);
      else memo.blocked_edges.push_back(e);
    }
    return v;
  };
  // Edges older than this query are roadmap edges: valid against self and environment at the
  // resolution (built, or fed back from a query in some world with the full filter).
  auto static_edge = [&](int a, int b) {
    const int e = g.FindEdge(a, b);
    return e >= 0 && e < mark_edges && same_robot;
  };
  // Verdict of node a in this world (memo key(a, a)): roadmap nodes are statically valid, so
  // only what the roadmap did not see is checked, and not even that when it is out of reach.
  const scene::CollisionFilter dyn = DynamicFilter();
  auto node_ok = [&](int a) {
    if (const int v = verdict(a, a); v != 0) return v == 1;
    const bool ok = a < mark_nodes && same_robot ? far_from_dynamic(a, a) || chunk_clear(NodeSweep(a), 0) ||
                                                       validity.IsValidWith(g.state(a), dyn)
                                                 : validity.IsValid(g.state(a));
    remember(key(a, a), ok);
    return ok;
  };
  // A roadmap edge against what the static roadmap did not see: the chunks of its sweep that
  // meet a dynamic box are checked (dynamic filter, at the resolution), the others are clear.
  // A chunk's first state is the edge's first node (checked by node_ok) or the last state of
  // the chunk before (clear, or checked with it).
  ob::State* chunk_a = space->allocState();
  ob::State* chunk_b = space->allocState();
  auto dynamic_edge_ok = [&](int a, int b) {
    const int e = g.FindEdge(a, b);
    // An edge whose sweep is not computed yet (fed back by a recent query, or first used) in a
    // single query: one certified check of the whole edge against the dynamic filter costs a
    // few collision queries (the movable objects are small and mostly far), its sweep one FK
    // per state; the sweeps pay off when every edge is checked (validate_all).
    if (!options.validate_all && (static_cast<std::size_t>(e) >= edge_sweeps_.size() ||
                                  edge_sweeps_[static_cast<std::size_t>(e)].boxes.empty())) {
      return validity.CheckMotionCertifiedWith(g.state(a), g.state(b), dyn, /*s2_valid=*/true);
    }
    const Sweep& sw = EdgeSweep(e);
    const RoadmapGraph::Edge& edge = g.edge(e);
    for (std::size_t c = 0; c + 1 < sw.t.size(); ++c) {
      if (chunk_clear(sw, c)) continue;
      space->interpolate(g.state(edge.a), g.state(edge.b), sw.t[c], chunk_a);
      space->interpolate(g.state(edge.a), g.state(edge.b), sw.t[c + 1], chunk_b);
      if (!validity.CheckMotionCertifiedWith(chunk_a, chunk_b, dyn)) return false;
    }
    return true;
  };
  // Verdict of the local path a -> b in this world (memoised). Node states are checked too,
  // so a verdict does not depend on the direction it was first asked in.
  auto motion_ok = [&](int a, int b, bool* checked) {
    if (const int v = verdict(a, b); v != 0) return v == 1;
    if (checked) *checked = true;
    bool ok = node_ok(a) && node_ok(b);
    if (ok && static_edge(a, b)) {
      // Statically valid: nothing dynamic within reach, or a check against it alone.
      ok = far_from_dynamic(a, b) || dynamic_edge_ok(a, b);
    } else if (ok) {
      // CheckMotion's verdict; both ends were just verified (node_ok) in this world. A motion
      // across a wall or table (shortcuts, mostly) is often proven blocked without a query.
      ok = !validity.ProvesBlocked(g.state(a), g.state(b)) &&
           validity.CheckMotionCertified(g.state(a), g.state(b), /*s2_valid=*/true);
    }
    remember(key(a, b), ok);
    return ok;
  };

  if (options.validate_all && same_robot) {
    for (int v = 0; v < mark_nodes && !stop.stop_requested(); ++v) node_ok(v);
    for (int e = 0; e < mark_edges && !stop.stop_requested(); ++e) {
      bool checked = false;
      const bool ok = motion_ok(g.edge(e).a, g.edge(e).b, &checked);
      out.revalidated_edges += checked ? 1 : 0;
      out.invalidated_edges += checked && !ok ? 1 : 0;
    }
  }

  // Start and goal as nodes: an existing node when bit-identical, else a new node with
  // unchecked candidate edges to its connect_k nearest nodes (Lazy PRM: only the candidates a
  // searched path uses are ever checked). near_components: their components before the query.
  std::vector<int> near, s_near, t_near;
  std::vector<std::pair<double, int>> scratch;
  std::vector<double> ra(static_cast<std::size_t>(space_->dimension())), rb(ra.size());
  ob::State* tmp = space->allocState();
  auto insert = [&](const Eigen::VectorXd& q, std::vector<int>& candidates, bool* connected) {
    query_space.ToState(q, tmp);
    g.FindNearest(tmp, options_.connect_k, near, scratch);
    if (!near.empty() && scratch.front().first == 0.0) {
      space_->ToReals(tmp, ra.data());
      space_->ToReals(g.state(near[0]), rb.data());
      if (ra == rb) {
        *connected = true;
        return near[0];
      }
    }
    candidates = near;
    return g.AddNode(tmp);
  };
  const int s = insert(q_start, s_near, &out.start_connected);
  const int t = insert(q_goal, t_near, &out.goal_connected);
  space->freeState(tmp);
  if (options.endpoints_valid) {
    for (const int v : {s, t})
      if (verdict(v, v) == 0 && space->satisfiesBounds(g.state(v))) remember(key(v, v), true);
  }
  std::vector<int> s_components, t_components;
  for (int n : s_near) s_components.push_back(n == t ? -1 : g.Component(n));
  for (int n : t_near) t_components.push_back(n == s ? -1 : g.Component(n));
  if (s_near.empty()) s_components.push_back(g.Component(s));
  if (t_near.empty()) t_components.push_back(g.Component(t));
  for (int n : s_near)
    if (n != s && g.FindEdge(s, n) < 0) g.AddEdge(s, n);
  for (int n : t_near)
    if (n != t && g.FindEdge(t, n) < 0) g.AddEdge(t, n);
  if (s != t && g.FindEdge(s, t) < 0) g.AddEdge(s, t);  // the direct motion, the shortest candidate
  std::vector<int> nodes;
  if (s == t) nodes = {s, s};
  // Lazy search: the shortest path over edges not known to be blocked; check its unknown
  // edges cheapest first (free far-from-dynamic roadmap edges, then by the number of states
  // to check, a dynamic-only check counting half); block the first bad one and search again.
  std::vector<char> blocked(static_cast<std::size_t>(g.num_edges()), 0);
  auto block_node = [&](int a) {
    for (const auto& [n, e] : g.neighbours(a)) blocked[static_cast<std::size_t>(e)] = 1;
  };
  for (const int v : memo.blocked_nodes) block_node(v);
  for (const int e : memo.blocked_edges) blocked[static_cast<std::size_t>(e)] = 1;
  // The query's candidate edges may join pairs already found blocked in this world.
  for (int e = mark_edges; e < g.num_edges(); ++e)
    if (verdict(g.edge(e).a, g.edge(e).b) == 2) blocked[static_cast<std::size_t>(e)] = 1;
  // The direct motion first, when the path would be shortcut: it is the first shortcut the
  // shortcuts would try on any path found (the pair saving the most), and when it is free it
  // is the path (the shortest there is: no search, no connection checks, nothing to shortcut).
  // Found blocked, its verdict is memoised and the search skips it.
  bool direct_path = false;  // the path is the direct motion, checked first
  if (s != t && options.shortcut_attempts > 0 && verdict(s, t) == 0 && !stop.stop_requested()) {
    bool checked = false;
    const bool ok = motion_ok(s, t, &checked);
    out.revalidated_edges += checked ? 1 : 0;
    if (ok) {
      nodes = {s, t};
      direct_path = true;
    } else {
      out.invalidated_edges += checked ? 1 : 0;
      blocked[static_cast<std::size_t>(g.FindEdge(s, t))] = 1;
    }
  }
  std::vector<std::pair<double, std::size_t>> order;
  std::vector<double> factor;
  std::optional<GraphSearch> search;  // made for the first search (none after a free direct motion)
  while (nodes.empty() && !stop.stop_requested()) {
    if (!search) {
      // Unchecked candidate motions cost more than roadmap edges in the search (their check
      // is a full one at the resolution, D / resolution states): a slightly longer path over
      // known edges, and candidates whose displacement bound D (validity.h) is small, are
      // preferred.
      factor.assign(static_cast<std::size_t>(g.num_edges() - mark_edges), 1.0);
      for (int e = mark_edges; e < g.num_edges(); ++e) {
        const RoadmapGraph::Edge& edge = g.edge(e);
        if (verdict(edge.a, edge.b) == 1) continue;
        const double bound = validity.CalcDisplacementBound(g.state(edge.a), g.state(edge.b));
        factor[static_cast<std::size_t>(e - mark_edges)] =
            kUncheckedCostFactor * std::max(1.0, edge.length > 0.0 ? bound / edge.length : 1.0);
      }
      search.emplace(g, t, &factor, mark_edges);
    }
    std::vector<int> candidate = search->Find(s, blocked);
    if (candidate.empty()) break;
    // The path's nodes first (one check each at most): a node in collision blocks all its edges.
    bool nodes_valid = true;
    for (int v : candidate) {
      if (!node_ok(v)) {
        block_node(v);
        nodes_valid = false;
      }
    }
    if (!nodes_valid) continue;
    order.clear();
    bool known_blocked = false;
    for (std::size_t i = 0; i + 1 < candidate.size(); ++i) {
      const int a = candidate[i], b = candidate[i + 1];
      if (const int v = verdict(a, b); v != 0) {
        // Blocked verdicts are seeded into `blocked`, except for an edge that joined an
        // already-blocked pair later (a fed-back path's join): block it now.
        if (v == 2) {
          blocked[static_cast<std::size_t>(g.FindEdge(a, b))] = 1;
          known_blocked = true;
        }
        continue;
      }
      const bool roadmap_edge = static_edge(a, b);
      const double cost = roadmap_edge && far_from_dynamic(a, b)
                              ? 0.0
                              : (roadmap_edge ? 0.5 : 1.0) * validity.CalcSteps(g.state(a), g.state(b), validity.resolution());
      order.emplace_back(cost, i);
    }
    if (known_blocked) continue;
    std::sort(order.begin(), order.end());
    bool all_valid = true;
    for (const auto& [cost, i] : order) {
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
  for (int n : s_near) out.start_connected = out.start_connected || verdict(s, n) == 1;
  for (int n : t_near) out.goal_connected = out.goal_connected || verdict(t, n) == 1;
  if (s != t && verdict(s, t) == 1) out.start_connected = out.goal_connected = true;
  if (!nodes.empty()) {
    // Shortcuts between path nodes, the largest length saving first: the saving of a pair is
    // its length along the path minus its direct distance; a pair found blocked is not tried
    // again. Stops after shortcut_attempts tries, or when no untried pair would save more than
    // kMinShortcutSaving of the path's length (not worth its check). Deterministic; verdicts
    // memoised; valid shortcuts are kept as edges.
    const std::size_t m = nodes.size();
    std::vector<double> dist(m * m, -1.0);  // direct distances between the path's nodes, lazily
    std::vector<char> alive(m, 1), tried(m * m, 0);
    std::vector<std::size_t> idx;  // alive positions, in path order
    std::vector<double> along;     // length along the path to each alive position
    auto direct = [&](std::size_t a, std::size_t b) {
      double& d = dist[a * m + b];
      if (d < 0.0) d = space->distance(g.state(nodes[a]), g.state(nodes[b]));
      return d;
    };
    for (int k = 0; k < options.shortcut_attempts && m > 2 && !stop.stop_requested(); ++k) {
      idx.clear();
      along.clear();
      for (std::size_t a = 0; a < m; ++a) {
        if (!alive[a]) continue;
        along.push_back(idx.empty() ? 0.0 : along.back() + direct(idx.back(), a));
        idx.push_back(a);
      }
      double best = kMinShortcutSaving * along.back();
      std::size_t bi = 0, bj = 0;
      for (std::size_t i = 0; i + 2 < idx.size(); ++i) {
        for (std::size_t j = i + 2; j < idx.size(); ++j) {
          if (tried[idx[i] * m + idx[j]]) continue;
          const double saving = along[j] - along[i] - direct(idx[i], idx[j]);
          if (saving > best) {
            best = saving;
            bi = i;
            bj = j;
          }
        }
      }
      if (bj == 0) break;
      const std::size_t a = idx[bi], b = idx[bj];
      tried[a * m + b] = 1;
      if (!motion_ok(nodes[a], nodes[b], nullptr)) continue;
      if (g.FindEdge(nodes[a], nodes[b]) < 0) g.AddEdge(nodes[a], nodes[b]);
      for (std::size_t c = bi + 1; c < bj; ++c) alive[idx[c]] = 0;
    }
    std::vector<int> kept;
    for (std::size_t a = 0; a < m; ++a)
      if (alive[a]) kept.push_back(nodes[a]);
    nodes = std::move(kept);
    out.found = true;
    out.path = std::make_unique<og::PathGeometric>(si);
    for (int v : nodes) out.path->append(g.state(v));
    // Exact endpoints (a matched node is bit-identical anyway).
    query_space.ToState(q_start, out.path->getState(0));
    query_space.ToState(q_goal, out.path->getState(out.path->getStateCount() - 1));
  } else {
    auto all_blocked = [&](int v, const std::vector<int>& candidates) {
      return !candidates.empty() &&
             std::all_of(candidates.begin(), candidates.end(), [&](int n) { return verdict(v, n) == 2; });
    };
    bool shared = false;
    for (int c : s_components) shared = shared || (c >= 0 && std::count(t_components.begin(), t_components.end(), c) > 0);
    out.reason = stop.stop_requested()      ? "stopped while searching the roadmap"
                 : all_blocked(s, s_near) ? "the start could not be connected to the roadmap"
                 : all_blocked(t, t_near) ? "the goal could not be connected to the roadmap"
                 : shared ? "every roadmap path between start and goal is blocked (movable objects, other robots, "
                            "attached objects)"
                          : "start and goal are not connected in the roadmap";
  }
  // Nor is a direct path (its new ends would be joined to the roadmap through each other only:
  // a later query starting or ending there would have to go round by the other end).
  if (!keep || direct_path) {
    // Not valid against the static roadmap world (or a direct path): forget the query's nodes
    // and their verdicts.
    g.Truncate(mark_nodes, mark_edges, &saved_components_);
    // (Only this world's memo can hold them: every query forgets its own.)
    for (const std::uint64_t k : query_keys) memo.verdicts.erase(k);
    std::erase_if(memo.blocked_nodes, [&](int v) { return v >= mark_nodes; });
  } else {
    // Keep the start, the goal and the query's edges verified valid; drop the other candidates.
    std::vector<std::pair<int, int>> valid;
    for (int e = mark_edges; e < g.num_edges(); ++e)
      if (verdict(g.edge(e).a, g.edge(e).b) == 1) valid.emplace_back(g.edge(e).a, g.edge(e).b);
    g.Truncate(g.num_nodes(), mark_edges, &saved_components_);
    for (const auto& [a, b] : valid) g.AddEdge(a, b);
    added_nodes_ += g.num_nodes() - mark_nodes;
  }
  space->freeState(chunk_a);
  space->freeState(chunk_b);
  // Sweeps of the edges (and, without keep, nodes) renumbered or removed above.
  edge_sweeps_.resize(std::min(edge_sweeps_.size(), static_cast<std::size_t>(mark_edges)));
  node_sweeps_.resize(std::min(node_sweeps_.size(), static_cast<std::size_t>(g.num_nodes())));
  node_extents_.resize(std::min(node_extents_.size(), static_cast<std::size_t>(g.num_nodes())));
  revalidated_ += out.revalidated_edges;
  invalidated_ += out.invalidated_edges;
  return out;
}

}  // namespace imap::planning
