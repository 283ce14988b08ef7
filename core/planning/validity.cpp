#include "core/planning/validity.h"

#include <fcl/geometry/shape/box.h>
#include <fcl/geometry/shape/cylinder.h>
#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>
#include <mutex>

#include "core/common/check.h"

namespace imap::planning {

namespace ob = ompl::base;

namespace {

std::atomic<std::uint64_t> g_serial{1};

/// Radius of a shape about the link origin [m].
double ShapeRadius(const robot::CollisionShape& s) {
  const double t = s.X_LG.translation().norm();
  switch (s.type) {
    case robot::ShapeType::kBox:
      return t + 0.5 * s.size.norm();
    case robot::ShapeType::kCylinder:
      return t + std::hypot(s.size[0], 0.5 * s.size[1]);
    case robot::ShapeType::kSphere:
      return t + s.size[0];
    case robot::ShapeType::kMesh: {
      double r = 0.0;
      if (s.mesh) {
        for (const Eigen::Vector3d& v : s.mesh->vertices) r = std::max(r, (s.X_LG * v).norm());
      }
      return r;
    }
  }
  return t;
}

/// Radius of a shape about its own frame G's origin [m].
double ShapeOwnRadius(const robot::CollisionShape& s) {
  switch (s.type) {
    case robot::ShapeType::kBox:
      return 0.5 * s.size.norm();
    case robot::ShapeType::kCylinder:
      return std::hypot(s.size[0], 0.5 * s.size[1]);
    case robot::ShapeType::kSphere:
      return s.size[0];
    case robot::ShapeType::kMesh: {
      double r = 0.0;
      if (s.mesh) {
        for (const Eigen::Vector3d& v : s.mesh->vertices) r = std::max(r, v.norm());
      }
      return r;
    }
  }
  return 0.0;
}

double MeshRadius(const geometry::Mesh* mesh, const Eigen::Isometry3d& X_LO) {
  if (mesh == nullptr) return X_LO.translation().norm();
  double r = 0.0;
  for (const Eigen::Vector3d& v : mesh->vertices) r = std::max(r, (X_LO * v).norm());
  return r;
}

/// Radius of each link's own shapes about its origin [m].
std::vector<double> LinkShapeRadii(const robot::RobotModel& model) {
  std::vector<double> R(static_cast<std::size_t>(model.num_links()), 0.0);
  for (int l = 0; l < model.num_links(); ++l) {
    for (const robot::CollisionShape& s : model.links()[static_cast<std::size_t>(l)].collisions)
      R[static_cast<std::size_t>(l)] = std::max(R[static_cast<std::size_t>(l)], ShapeRadius(s));
  }
  return R;
}

/// Turns per-link radii into subtree radii: R(l) bounds the distance from l's origin of any
/// point of l or its descendants over all configurations (links are topological, so
/// children come after parents: sweep backwards).
void SweepSubtreeRadii(const robot::RobotModel& model, std::vector<double>& R) {
  for (int j = model.num_joints() - 1; j >= 0; --j) {
    const robot::Joint& joint = model.joints()[static_cast<std::size_t>(j)];
    double extra = joint.X_PJ.translation().norm();
    if (joint.type == robot::JointType::kPrismatic) extra += std::max(std::abs(joint.lower), std::abs(joint.upper));
    if (joint.type == robot::JointType::kPlanar || joint.type == robot::JointType::kFloating) {
      double m = 0.0;
      for (int k = 0; k < joint.num_q; ++k) {
        const int i = joint.q_index + k;
        m += std::max(std::abs(model.q_lower()[i]), std::abs(model.q_upper()[i]));
      }
      extra += m;
    }
    R[static_cast<std::size_t>(joint.parent_link)] =
        std::max(R[static_cast<std::size_t>(joint.parent_link)], extra + R[static_cast<std::size_t>(joint.child_link)]);
  }
}

}  // namespace

double CalcRobotRadius(const robot::RobotModel& model) {
  std::vector<double> R = LinkShapeRadii(model);
  SweepSubtreeRadii(model, R);
  return R.empty() ? 0.0 : R[0];
}

std::vector<double> CalcShapeRadii(const robot::RobotModel& model) {
  std::vector<double> out;
  for (const robot::Link& link : model.links())
    for (const robot::CollisionShape& shape : link.collisions) out.push_back(ShapeOwnRadius(shape));
  return out;
}

RobotExtent CalcRobotExtent(const robot::RobotModel& model, const std::vector<double>& shape_radii,
                            const Eigen::VectorXd& q, const Eigen::Isometry3d& X_WM, robot::RobotData& data) {
  robot::CalcForwardKinematics(model, q, data, X_WM);
  RobotExtent out;
  if (data.X_WL.empty()) return out;
  const Eigen::Vector3d p_WR = data.X_WL[0].translation();
  const bool upright = std::abs(data.X_WL[0].linear()(2, 2) - 1.0) < 1e-12;
  std::size_t k = 0;
  for (int l = 0; l < model.num_links(); ++l) {
    for (const robot::CollisionShape& shape : model.links()[static_cast<std::size_t>(l)].collisions) {
      // Each shape's centre G (its frame origin) plus its own radius: tighter than the link's.
      IMAP_DEMAND(k < shape_radii.size());
      const Eigen::Vector3d p_RG_W = data.X_WL[static_cast<std::size_t>(l)] * shape.X_LG.translation() - p_WR;
      const double r = shape_radii[k++];
      out.radius = std::max(out.radius, p_RG_W.norm() + r);
      out.horizontal_radius = std::max(out.horizontal_radius, p_RG_W.head<2>().norm() + r);
    }
  }
  if (!upright) out.horizontal_radius = out.radius;
  return out;
}

double CalcMeshRadius(const geometry::Mesh* mesh) { return MeshRadius(mesh, Eigen::Isometry3d::Identity()); }

scene::CollisionFilter StaticFilter() {
  scene::CollisionFilter f;
  f.self = true;
  f.environment = true;
  f.objects = false;
  f.other_robots = false;
  f.attached = false;
  return f;
}

scene::CollisionFilter DynamicFilter() {
  scene::CollisionFilter f;
  f.self = false;
  f.environment = false;
  f.objects = true;
  f.other_robots = true;
  f.attached = true;
  return f;
}

namespace {

/// Collision scratch kept across RobotValidity objects of the same scene (a planner builds
/// several per request): constructing a scene::CollisionData builds an FCL object for every
/// shape of every robot and object, and FCL recomputes each mesh's local box on the way (a
/// pass over its vertices), tens of microseconds per validity otherwise. A CollisionData
/// holds no verdicts: its cached poses of other robots are re-used only for the same
/// configuration. Entries hold the scene weakly (an unloaded scene's entries are dropped; a
/// scene allocated at the same address has another control block); at most kPerScene spares.
class CollisionDataPool {
 public:
  static std::unique_ptr<scene::CollisionData> Acquire(const std::shared_ptr<const scene::SceneModel>& scene) {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      Purge();
      for (Entry& e : entries_) {
        if (Same(e, scene) && !e.spares.empty()) {
          std::unique_ptr<scene::CollisionData> data = std::move(e.spares.back());
          e.spares.pop_back();
          return data;
        }
      }
    }
    return std::make_unique<scene::CollisionData>(*scene);
  }
  static void Release(const std::shared_ptr<const scene::SceneModel>& scene, std::unique_ptr<scene::CollisionData> data) {
    std::lock_guard<std::mutex> lock(mutex_);
    Purge();
    for (Entry& e : entries_) {
      if (!Same(e, scene)) continue;
      if (e.spares.size() < kPerScene) e.spares.push_back(std::move(data));
      return;
    }
    entries_.push_back({scene, {}});
    entries_.back().spares.push_back(std::move(data));
  }

 private:
  static constexpr std::size_t kPerScene = 16;
  struct Entry {
    std::weak_ptr<const scene::SceneModel> scene;
    std::vector<std::unique_ptr<scene::CollisionData>> spares;
  };
  static bool Same(const Entry& e, const std::shared_ptr<const scene::SceneModel>& scene) {
    return !e.scene.owner_before(scene) && !scene.owner_before(e.scene);
  }
  static void Purge() {
    std::erase_if(entries_, [](const Entry& e) { return e.scene.expired(); });
  }
  static inline std::mutex mutex_;
  static inline std::vector<Entry> entries_;
};

}  // namespace

/// The robot's collision shapes at one state: world poses and boxes per shape, boxes per link
/// (empty for a link without shapes) and of the whole robot.
struct RobotValidity::ShapePose {
  std::vector<Eigen::AlignedBox3d> shape_box, link_box;
  std::vector<Eigen::Isometry3d> X_WG;  // per shape
  Eigen::AlignedBox3d robot_box;
};

struct RobotValidity::Scratch {
  explicit Scratch(const RobotValidity& v)
      : scene(v.scene_),
        owned(CollisionDataPool::Acquire(v.scene_)),
        data(*owned),
        q(v.space_.q_template()),
        a(v.space_.space()->allocState()),
        fk(v.space_.robot()) {}
  ~Scratch() {
    space->freeState(a);
    CollisionDataPool::Release(scene, std::move(owned));
  }
  Scratch(const Scratch&) = delete;
  Scratch& operator=(const Scratch&) = delete;
  std::shared_ptr<const scene::SceneModel> scene;
  std::unique_ptr<scene::CollisionData> owned;
  scene::CollisionData& data;
  Eigen::VectorXd q;
  ob::State* a;
  const ob::StateSpace* space = nullptr;
  // Clearance certificates: FK, the robot's shape and link world boxes at the posed state,
  // the obstacle boxes near the motion, the unchecked index gaps (a max-heap by length).
  robot::RobotData fk;
  ShapePose pose[3];  // CheckMotionCertifiedImpl: s1, s2, the state checked last
  std::vector<const Eigen::AlignedBox3d*> near;
  std::vector<std::pair<int, int>> gaps;
  std::vector<int> upright_near;  // ProvesBlocked: indices of the upright boxes near the path
  std::vector<double> link_d, pair_d, dq;  // Motion's per-link and per-pair bounds, |dq| per entry
};

/// Displacement bounds of one local path s1 -> s2 (validity.h's D, split): every point of a
/// link moved by a planned non-base entry moves by at most |t - t'| d between the states at
/// fractions t and t'; a link moved by the base alone by at most |t - t'| d_base (horizontally
/// when the mount is upright); two links' relative displacement in the root frame is at most
/// |t - t'| d_arm per moved link.
///
/// Per link and per self pair the bounds are tighter (BuildCertificateData's coefficients): a
/// link is moved only by the joints above it, each by at most the distance of the link's
/// points from the joint's origin times |dq|, and the two links of a self pair move relative
/// to each other only by the joints below their common ancestor.
struct RobotValidity::Motion {
  double d = 0.0;       // [m]
  double d_base = 0.0;  // |dxy| + R_yaw |dyaw| [m]
  double d_arm = 0.0;   // sum over non-base planned entries of r_k |dq_k| [m]
  const double* link_d = nullptr;  // per link: bound on its points' displacement per unit t [m]
  const double* pair_d = nullptr;  // per self pair: bound on their relative displacement [m]
  double link_d_max = 0.0;         // max over links of link_d (<= d) [m]
};

RobotValidity::RobotValidity(std::shared_ptr<const scene::SceneModel> scene, scene::SceneState state, int robot,
                             const RobotSpace& space, const scene::CollisionFilter& filter, double resolution)
    : scene_(std::move(scene)),
      state_(std::move(state)),
      robot_(robot),
      space_(space),
      filter_(filter),
      resolution_(resolution),
      serial_(g_serial.fetch_add(1)) {
  IMAP_CHECK_ARG(scene_ != nullptr, "RobotValidity: scene is null");
  IMAP_CHECK_ARG(robot >= 0 && robot < static_cast<int>(scene_->robots().size()),
                 fmt::format("RobotValidity: robot index {} out of range [0, {})", robot, scene_->robots().size()));
  IMAP_CHECK_ARG(&scene_->robots()[static_cast<std::size_t>(robot)].model() == &space.robot(),
                 fmt::format("RobotValidity: the space is not for scene robot '{}'",
                             scene_->robots()[static_cast<std::size_t>(robot)].name));
  IMAP_CHECK_ARG(resolution > 0.0 && std::isfinite(resolution),
                 fmt::format("RobotValidity: resolution must be > 0 m, got {}", resolution));

  // Subtree radii R(l) about each link origin, over all configurations.
  const robot::RobotModel& model = space.robot();
  std::vector<double> R = LinkShapeRadii(model);
  if (filter_.attached) {
    for (const scene::Attachment& a : state_.attachments) {
      if (a.robot != robot_) continue;
      const auto& body = scene_->objects()[static_cast<std::size_t>(a.object)];
      R[static_cast<std::size_t>(a.link)] =
          std::max(R[static_cast<std::size_t>(a.link)], MeshRadius(body.mesh.get(), a.X_LO));
    }
  }
  SweepSubtreeRadii(model, R);
  // Per configuration entry: the radius it sweeps with (mimic followers add theirs).
  std::vector<double> r_q(static_cast<std::size_t>(model.num_q()), 1.0);
  for (const robot::Joint& joint : model.joints()) {
    const bool rotary = joint.type == robot::JointType::kRevolute || joint.type == robot::JointType::kContinuous;
    const double r = rotary ? R[static_cast<std::size_t>(joint.child_link)] : 1.0;
    if (joint.q_index >= 0 && joint.num_q == 1) {
      r_q[static_cast<std::size_t>(joint.q_index)] = r;
    } else if (joint.q_index >= 0) {
      // Planar / floating joints: rotations sweep the subtree radius, translations 1.
      for (int k = 0; k < joint.num_q; ++k)
        r_q[static_cast<std::size_t>(joint.q_index + k)] = std::max(1.0, R[static_cast<std::size_t>(joint.child_link)]);
    }
  }
  for (const robot::Joint& joint : model.joints()) {
    if (joint.mimic_q_index < 0) continue;
    const bool rotary = joint.type == robot::JointType::kRevolute || joint.type == robot::JointType::kContinuous;
    const double r = rotary ? R[static_cast<std::size_t>(joint.child_link)] : 1.0;
    r_q[static_cast<std::size_t>(joint.mimic_q_index)] += std::abs(joint.mimic_multiplier) * r;
  }
  radius_yaw_ = R[0];
  // Only the base planned: the rest of the robot (and what it holds) is rigid at the template's
  // configuration, so a base turn moves each point by its distance to the root's vertical axis
  // times |dyaw|: that extent replaces the bound over all configurations (half of it for
  // jido's travel pose, as many fewer states per turning motion).
  if (space.dimension() == 3 && space.kinds()[0] == EntryKind::kBaseX) {
    const scene::RobotInstance& ri = scene_->robots()[static_cast<std::size_t>(robot_)];
    robot::RobotData data(model);
    RobotExtent extent = CalcRobotExtent(model, CalcShapeRadii(model), space.q_template(), ri.X_WM, data);
    if (filter_.attached && !data.X_WL.empty()) {
      const Eigen::Vector3d p_WR = data.X_WL[0].translation();
      const bool upright = std::abs(data.X_WL[0].linear()(2, 2) - 1.0) < 1e-12;  // as CalcRobotExtent's
      for (const scene::Attachment& a : state_.attachments) {
        if (a.robot != robot_) continue;
        const auto& body = scene_->objects()[static_cast<std::size_t>(a.object)];
        const Eigen::Isometry3d X_WO = data.X_WL[static_cast<std::size_t>(a.link)] * a.X_LO;
        if (!body.mesh) {
          extent.radius = extent.horizontal_radius = R[0];  // unknown extent: the general bound
          break;
        }
        for (const Eigen::Vector3d& v : body.mesh->vertices) {
          const Eigen::Vector3d d = X_WO * v - p_WR;
          extent.radius = std::max(extent.radius, d.norm());
          extent.horizontal_radius = std::max(extent.horizontal_radius, upright ? d.head<2>().norm() : d.norm());
        }
      }
    }
    radius_yaw_ = std::min(radius_yaw_, extent.horizontal_radius);
  }
  radii_.resize(space.planned().size());
  for (std::size_t k = 0; k < radii_.size(); ++k) {
    const EntryKind kind = space.kinds()[k];
    radii_[k] = kind == EntryKind::kBaseYaw ? radius_yaw_
                : (kind == EntryKind::kBaseX || kind == EntryKind::kBaseY)
                    ? 1.0
                    : r_q[static_cast<std::size_t>(space.planned()[k])];
  }
}

RobotValidity::~RobotValidity() = default;

RobotValidity::Scratch& RobotValidity::scratch() const {
  struct Cache {
    const RobotValidity* owner = nullptr;
    std::uint64_t serial = 0;
    Scratch* scratch = nullptr;
  };
  thread_local Cache cache;
  if (cache.owner == this && cache.serial == serial_) return *cache.scratch;
  std::lock_guard<std::mutex> lock(mutex_);
  std::unique_ptr<Scratch>& slot = pool_[std::this_thread::get_id()];
  if (!slot) {
    slot = std::make_unique<Scratch>(*this);
    slot->space = space_.space().get();
  }
  cache = {this, serial_, slot.get()};
  return *slot;
}

bool RobotValidity::IsValidScratch(const ob::State* s, Scratch& sc, const scene::CollisionFilter& filter) const {
  if (!space_.space()->satisfiesBounds(s)) return false;
  space_.FromState(s, sc.q);
  checks_.fetch_add(1, std::memory_order_relaxed);
  return !scene::IsInCollision(*scene_, state_, robot_, sc.q, sc.data, filter);
}

bool RobotValidity::IsValid(const ob::State* s) const { return IsValidScratch(s, scratch(), filter_); }

bool RobotValidity::IsValidWith(const ob::State* s, const scene::CollisionFilter& filter) const {
  return IsValidScratch(s, scratch(), filter);
}

bool RobotValidity::IsValidConfiguration(const Eigen::VectorXd& q) const {
  const robot::RobotModel& model = space_.robot();
  if (q.size() != model.num_q() || !model.WithinLimits(q, 1e-9)) return false;
  Scratch& sc = scratch();
  checks_.fetch_add(1, std::memory_order_relaxed);
  return !scene::IsInCollision(*scene_, state_, robot_, q, sc.data, filter_);
}

double RobotValidity::CalcDisplacementBound(const ob::State* s1, const ob::State* s2) const {
  const int n = space_.dimension();
  double a[64], b[64];
  IMAP_DEMAND(n <= 64);
  space_.ToReals(s1, a);
  space_.ToReals(s2, b);
  double d = 0.0;
  int k = 0;
  if (n >= 3 && space_.kinds()[0] == EntryKind::kBaseX) {
    d += std::hypot(b[0] - a[0], b[1] - a[1]) + radius_yaw_ * std::abs(std::remainder(b[2] - a[2], 2.0 * M_PI));
    k = 3;
  }
  for (; k < n; ++k) {
    const double delta = space_.kinds()[static_cast<std::size_t>(k)] == EntryKind::kContinuous
                             ? std::remainder(b[k] - a[k], 2.0 * M_PI)
                             : b[k] - a[k];
    d += radii_[static_cast<std::size_t>(k)] * std::abs(delta);
  }
  return d;
}

int RobotValidity::CalcSteps(const ob::State* s1, const ob::State* s2, double resolution) const {
  const double d = CalcDisplacementBound(s1, s2);
  return std::max(1, static_cast<int>(std::ceil(d / resolution)));
}

bool RobotValidity::CheckMotion(const ob::State* s1, const ob::State* s2, double resolution) const {
  return CheckMotionImpl(s1, s2, resolution <= 0.0 ? resolution_ : resolution, filter_);
}

bool RobotValidity::CheckMotionWith(const ob::State* s1, const ob::State* s2,
                                    const scene::CollisionFilter& filter) const {
  return CheckMotionImpl(s1, s2, resolution_, filter);
}

bool RobotValidity::CheckMotionImpl(const ob::State* s1, const ob::State* s2, double resolution,
                                    const scene::CollisionFilter& filter) const {
  Scratch& sc = scratch();
  if (!IsValidScratch(s2, sc, filter)) return false;
  const int n = CalcSteps(s1, s2, resolution);
  if (n <= 1) return true;
  return BisectMotion(s1, s2, n, sc, filter);
}

namespace {

/// Certificates are worth their cost from this many intervals of a local path on.
constexpr int kMinCertifiedSteps = 4;
/// States ProvesBlocked tests besides the middle one (about evenly spread).
constexpr int kBlockedProbes = 8;
/// Safety margin on certified clearances [m] (rounding in interpolation and box arithmetic).
constexpr double kCertMargin = 1e-9;

/// World box of a shape with local box (centre c_G, half extents e_G) at X_WG: exact for a box.
Eigen::AlignedBox3d WorldBox(const Eigen::Isometry3d& X_WG, const Eigen::Vector3d& c_G, const Eigen::Vector3d& e_G) {
  const Eigen::Vector3d c = X_WG * c_G;
  const Eigen::Vector3d e = X_WG.linear().cwiseAbs() * e_G;
  return Eigen::AlignedBox3d(c - e, c + e);
}

Eigen::AlignedBox3d WorldBox(const Eigen::Isometry3d& X_WB, const scene::PlacedGeometry& g) {
  const fcl::AABBd& local = g.geometry->aabb_local;
  return WorldBox(X_WB * g.X_BG, 0.5 * (local.min_ + local.max_), 0.5 * (local.max_ - local.min_));
}

/// Euclidean distance between two boxes (0 when they meet) [m].
double BoxDistance(const Eigen::AlignedBox3d& a, const Eigen::AlignedBox3d& b) {
  return (a.min() - b.max()).cwiseMax(b.min() - a.max()).cwiseMax(0.0).norm();
}

/// The same in the xy plane [m].
double BoxDistanceXy(const Eigen::AlignedBox3d& a, const Eigen::AlignedBox3d& b) {
  return (a.min() - b.max()).cwiseMax(b.min() - a.max()).cwiseMax(0.0).head<2>().norm();
}

/// Lower bound on the xy distance between the footprint of a shape (CertShape::Footprint) at
/// X_WG and box o [m]: for a disc, the exact distance; for a rectangle, its largest separation
/// along the four axes of the two rectangles (each projection is 1-Lipschitz). 0 when the
/// shape's axis is not vertical (no footprint).
/// `kind`: 0 none, 1 rectangle, 2 disc; c_G, e_G: the shape's local box centre and half
/// extents (a disc's radius in e_G.x).
double FootprintGap(int kind, const Eigen::Vector3d& c_G, const Eigen::Vector3d& e_G, const Eigen::Isometry3d& X_WG,
                    const Eigen::AlignedBox3d& o) {
  if (kind == 0 || std::abs(X_WG.linear()(2, 2)) < 1.0 - 1e-12) return 0.0;
  const Eigen::Vector2d c = (X_WG * c_G).head<2>();
  const Eigen::Vector2d o_min = o.min().head<2>(), o_max = o.max().head<2>();
  if (kind == 2) return std::max(0.0, (o_min - c).cwiseMax(c - o_max).cwiseMax(0.0).norm() - e_G.x());
  const Eigen::Vector2d u = X_WG.linear().col(0).head<2>().normalized();
  const Eigen::Vector2d v(-u.y(), u.x());
  const Eigen::Vector2d oc = 0.5 * (o_min + o_max), oe = 0.5 * (o_max - o_min);
  double sep = 0.0;
  auto along = [&](const Eigen::Vector2d& a) {
    const double r_shape = e_G.x() * std::abs(u.dot(a)) + e_G.y() * std::abs(v.dot(a));
    const double r_box = oe.x() * std::abs(a.x()) + oe.y() * std::abs(a.y());
    sep = std::max(sep, std::abs((c - oc).dot(a)) - r_shape - r_box);
  };
  along(Eigen::Vector2d::UnitX());
  along(Eigen::Vector2d::UnitY());
  along(u);
  along(v);
  return sep;
}

/// Number of states j >= 1 past a certified state with j / n < tau.
int CoveredSteps(double tau, int n) {
  if (!(tau > 0.0)) return 0;
  return std::clamp(static_cast<int>(std::ceil(tau * n)) - 1, 0, n);
}

}  // namespace

void RobotValidity::BuildCertificateData() const {
  const robot::RobotModel& model = space_.robot();
  const scene::RobotInstance& self = scene_->robots()[static_cast<std::size_t>(robot_)];
  for (int l = 0; l < model.num_links(); ++l) {
    for (const scene::PlacedGeometry& g : self.collision->link_geometry[static_cast<std::size_t>(l)]) {
      const fcl::AABBd& local = g.geometry->aabb_local;
      CertShape sh{l, g.X_BG, 0.5 * (local.min_ + local.max_), 0.5 * (local.max_ - local.min_)};
      if (dynamic_cast<const fcl::Boxd*>(g.geometry.get()) != nullptr) {
        sh.footprint = CertShape::Footprint::kBox;
      } else if (const auto* cyl = dynamic_cast<const fcl::Cylinderd*>(g.geometry.get()); cyl != nullptr) {
        sh.footprint = CertShape::Footprint::kCylinder;
        sh.e_G = Eigen::Vector3d(cyl->radius, cyl->radius, 0.5 * cyl->lz);
        sh.c_G.setZero();
      }
      cert_shapes_.push_back(sh);
    }
  }
  link_shapes_.assign(static_cast<std::size_t>(model.num_links()) + 1, 0);
  for (const CertShape& sh : cert_shapes_) ++link_shapes_[static_cast<std::size_t>(sh.link) + 1];
  for (std::size_t l = 1; l < link_shapes_.size(); ++l) link_shapes_[l] += link_shapes_[l - 1];
  // Links moved by a planned entry other than the base's (links are topologically sorted).
  std::vector<char> arm_q(static_cast<std::size_t>(model.num_q()), 0);
  for (std::size_t k = 0; k < space_.planned().size(); ++k) {
    const EntryKind kind = space_.kinds()[k];
    if (kind != EntryKind::kBaseX && kind != EntryKind::kBaseY && kind != EntryKind::kBaseYaw)
      arm_q[static_cast<std::size_t>(space_.planned()[k])] = 1;
  }
  link_arm_moved_.assign(static_cast<std::size_t>(model.num_links()), 0);
  for (int l = 0; l < model.num_links(); ++l) {
    const robot::Link& link = model.links()[static_cast<std::size_t>(l)];
    if (link.parent_joint < 0) continue;
    const robot::Joint& joint = model.joints()[static_cast<std::size_t>(link.parent_joint)];
    bool moved = link.parent_link >= 0 && link_arm_moved_[static_cast<std::size_t>(link.parent_link)];
    for (int k = 0; k < joint.num_q && joint.q_index >= 0; ++k) moved = moved || arm_q[static_cast<std::size_t>(joint.q_index + k)];
    if (joint.mimic_q_index >= 0) moved = moved || arm_q[static_cast<std::size_t>(joint.mimic_q_index)];
    link_arm_moved_[static_cast<std::size_t>(l)] = moved ? 1 : 0;
  }
  // Per-link displacement coefficients. A joint j above link l moves l's points about j's
  // origin o_j: a revolute entry by at most |p - o_j| |dq| (the distance to the axis is at most
  // that to o_j), a prismatic one by |dq|; |p - o_j| is bounded over all configurations by the
  // chain from o_j down to l (each lower joint's offset plus its prismatic travel, as
  // SweepSubtreeRadii) plus l's own shapes' radius about its origin. Mimic followers add
  // |multiplier| times theirs to their leader's entry. Planar / floating joints below the
  // root: max(1, radius) per entry, as r_k. Each coefficient is also capped by r_k (validity.h),
  // which bounds it too.
  const int dim = space_.dimension();
  const int first_arm = dim >= 3 && space_.kinds()[0] == EntryKind::kBaseX ? 3 : 0;
  std::vector<int> state_of_q(static_cast<std::size_t>(model.num_q()), -1);
  for (std::size_t k = 0; k < space_.planned().size(); ++k) state_of_q[static_cast<std::size_t>(space_.planned()[k])] = static_cast<int>(k);
  const std::vector<double> own = LinkShapeRadii(model);
  auto joint_extra = [&](const robot::Joint& joint) {
    double extra = joint.X_PJ.translation().norm();
    if (joint.type == robot::JointType::kPrismatic) extra += std::max(std::abs(joint.lower), std::abs(joint.upper));
    if (joint.type == robot::JointType::kPlanar || joint.type == robot::JointType::kFloating) {
      for (int k = 0; k < joint.num_q; ++k) {
        const int i = joint.q_index + k;
        extra += std::max(std::abs(model.q_lower()[i]), std::abs(model.q_upper()[i]));
      }
    }
    return extra;
  };
  // Adds to coef (size dim) what the joints from link l up to (not above) link `stop` do to
  // l's points; returns the bound on their distance from `stop`'s origin (-1: the root's).
  auto accumulate = [&](int l, int stop, double* coef) {
    double chain = own[static_cast<std::size_t>(l)];
    for (int c = l; c != stop && model.links()[static_cast<std::size_t>(c)].parent_joint >= 0;
         c = model.links()[static_cast<std::size_t>(c)].parent_link) {
      const robot::Joint& joint = model.joints()[static_cast<std::size_t>(model.links()[static_cast<std::size_t>(c)].parent_joint)];
      const bool rotary = joint.type == robot::JointType::kRevolute || joint.type == robot::JointType::kContinuous;
      for (int k = 0; k < joint.num_q && joint.q_index >= 0; ++k) {
        const int s = state_of_q[static_cast<std::size_t>(joint.q_index + k)];
        if (s < first_arm) continue;
        coef[s] += joint.num_q == 1 ? (rotary ? chain : 1.0) : std::max(1.0, chain);
      }
      if (joint.mimic_q_index >= 0) {
        const int s = state_of_q[static_cast<std::size_t>(joint.mimic_q_index)];
        if (s >= first_arm) coef[s] += std::abs(joint.mimic_multiplier) * (rotary ? chain : 1.0);
      }
      chain += joint_extra(joint);
    }
    return chain;
  };
  link_coef_.assign(static_cast<std::size_t>(model.num_links() * dim), 0.0);
  link_yaw_radius_.assign(static_cast<std::size_t>(model.num_links()), radius_yaw_);
  for (int l = 0; l < model.num_links(); ++l) {
    double* coef = link_coef_.data() + static_cast<std::size_t>(l * dim);
    const double from_root = accumulate(l, -1, coef);
    for (int k = first_arm; k < dim; ++k) coef[k] = std::min(coef[k], radii_[static_cast<std::size_t>(k)]);
    // |p - p_R| bounds the distance to the root's vertical axis.
    link_yaw_radius_[static_cast<std::size_t>(l)] = std::min(radius_yaw_, from_root);
  }
  if (first_arm == 3 && dim == 3) {
    // Only the base planned: the rest is rigid at the template, so each link's extent about
    // the root's vertical axis there bounds it (as radius_yaw_ for the whole robot).
    robot::RobotData data(model);
    robot::CalcForwardKinematics(model, space_.q_template(), data, self.X_WM);
    if (!data.X_WL.empty()) {
      // The links' poses in the root frame, for PoseShapes without FK.
      const Eigen::Isometry3d X_RW = data.X_WL[0].inverse();
      for (const Eigen::Isometry3d& X_WL : data.X_WL) X_RL_rigid_.push_back(X_RW * X_WL);
      const Eigen::Vector3d p_WR = data.X_WL[0].translation();
      const bool upright = std::abs(data.X_WL[0].linear()(2, 2) - 1.0) < 1e-12;  // as CalcRobotExtent's
      for (int l = 0; l < model.num_links(); ++l) {
        double r = 0.0;
        for (const robot::CollisionShape& shape : model.links()[static_cast<std::size_t>(l)].collisions) {
          const Eigen::Vector3d p = data.X_WL[static_cast<std::size_t>(l)] * shape.X_LG.translation() - p_WR;
          r = std::max(r, (upright ? p.head<2>().norm() : p.norm()) + ShapeOwnRadius(shape));
        }
        link_yaw_radius_[static_cast<std::size_t>(l)] = std::min(link_yaw_radius_[static_cast<std::size_t>(l)], r);
      }
    }
  }
  for (std::size_t i = 0; i < cert_shapes_.size(); ++i)
    if (cert_shapes_[i].link == 0 && cert_shapes_[i].footprint != CertShape::Footprint::kNone)
      upright_root_shapes_.push_back(static_cast<int>(i));
  // Self pairs: relative to their common ancestor c, only the joints between c and each link
  // move it (the joints above c move both rigidly together).
  const auto& pairs = self.collision->self_pairs;
  pair_coef_.assign(pairs.size() * static_cast<std::size_t>(dim), 0.0);
  std::vector<char> above_a(static_cast<std::size_t>(model.num_links()), 0);
  for (std::size_t p = 0; p < pairs.size(); ++p) {
    const auto [a, b] = pairs[p];
    std::fill(above_a.begin(), above_a.end(), 0);
    for (int c = a; c >= 0; c = model.links()[static_cast<std::size_t>(c)].parent_link) above_a[static_cast<std::size_t>(c)] = 1;
    int common = b;
    while (common >= 0 && !above_a[static_cast<std::size_t>(common)]) common = model.links()[static_cast<std::size_t>(common)].parent_link;
    double* coef = pair_coef_.data() + p * static_cast<std::size_t>(dim);
    accumulate(a, common, coef);
    accumulate(b, common, coef);
    for (int k = first_arm; k < dim; ++k) coef[k] = std::min(coef[k], 2.0 * radii_[static_cast<std::size_t>(k)]);
  }
  // The root moves in the mount's xy plane: links it carries alone keep their height in W
  // when the mount's z axis is W's.
  base_upright_ = std::abs(self.X_WM.linear()(2, 2) - 1.0) < 1e-12;
  own_attachments_ = std::any_of(state_.attachments.begin(), state_.attachments.end(),
                                 [&](const scene::Attachment& a) { return a.robot == robot_; });
  for (const scene::Body& body : scene_->environment())
    for (const scene::PlacedGeometry& g : body.shapes) {
      env_boxes_.push_back(WorldBox(body.X_WB, g));
      const auto* box = dynamic_cast<const fcl::Boxd*>(g.geometry.get());
      const Eigen::Isometry3d X_WG = body.X_WB * g.X_BG;
      if (box == nullptr || std::abs(X_WG.linear()(2, 2) - 1.0) > 1e-12) continue;
      const Eigen::Vector3d c = X_WG.translation();
      upright_env_.push_back({c.head<2>(), X_WG.linear().col(0).head<2>().normalized(),
                              Eigen::Vector2d(0.5 * box->side.x(), 0.5 * box->side.y()), c.z() - 0.5 * box->side.z(),
                              c.z() + 0.5 * box->side.z(), env_boxes_.back()});
    }
  BuildWorldBoxes();
  cert_built_ = true;
}

void RobotValidity::BuildWorldBoxes() const {
  robot_boxes_.clear();
  object_boxes_.clear();
  // Other robots at their configurations; movable objects at their poses, or following the
  // link of the other robot holding them (the robot's own are not obstacles).
  std::vector<std::vector<Eigen::Isometry3d>> X_WL(scene_->robots().size());
  for (std::size_t k = 0; k < scene_->robots().size(); ++k) {
    if (static_cast<int>(k) == robot_) continue;
    const scene::RobotInstance& other = scene_->robots()[k];
    robot::RobotData data(other.model());
    robot::CalcForwardKinematics(other.model(), state_.q[k], data, other.X_WM);
    X_WL[k] = data.X_WL;
    for (std::size_t l = 0; l < other.collision->link_geometry.size(); ++l)
      for (const scene::PlacedGeometry& g : other.collision->link_geometry[l]) robot_boxes_.push_back(WorldBox(data.X_WL[l], g));
  }
  for (std::size_t o = 0; o < scene_->objects().size(); ++o) {
    Eigen::Isometry3d X_WO = state_.X_WO[o];
    bool ours = false;
    for (const scene::Attachment& a : state_.attachments) {
      if (a.object != static_cast<int>(o)) continue;
      ours = a.robot == robot_;
      if (!ours) X_WO = X_WL[static_cast<std::size_t>(a.robot)][static_cast<std::size_t>(a.link)] * a.X_LO;
    }
    if (ours) continue;
    for (const scene::PlacedGeometry& g : scene_->objects()[o].shapes) object_boxes_.push_back(WorldBox(X_WO, g));
  }
}

bool RobotValidity::Retarget(const scene::SceneState& state) {
  if (state.q.size() != state_.q.size() || state.X_WO.size() != state_.X_WO.size() ||
      state.attachments.size() != state_.attachments.size())
    return false;
  for (std::size_t i = 0; i < state.attachments.size(); ++i) {
    const scene::Attachment& a = state.attachments[i];
    const scene::Attachment& b = state_.attachments[i];
    if (a.object != b.object || a.robot != b.robot || a.link != b.link || a.X_LO.matrix() != b.X_LO.matrix()) return false;
  }
  state_ = state;
  if (cert_built_) BuildWorldBoxes();
  return true;
}

bool RobotValidity::Certifiable(const scene::CollisionFilter& filter) const {
  std::call_once(cert_once_, [this] { BuildCertificateData(); });
  return filter.links.empty() && !(filter.attached && own_attachments_);
}

RobotValidity::Motion RobotValidity::CalcMotion(const ob::State* s1, const ob::State* s2, Scratch& sc) const {
  const int n = space_.dimension();
  double a[64], b[64];
  IMAP_DEMAND(n <= 64);
  space_.ToReals(s1, a);
  space_.ToReals(s2, b);
  Motion m;
  int k = 0;
  double dxy = 0.0, dyaw = 0.0;
  if (n >= 3 && space_.kinds()[0] == EntryKind::kBaseX) {
    dxy = std::hypot(b[0] - a[0], b[1] - a[1]);
    dyaw = std::abs(std::remainder(b[2] - a[2], 2.0 * M_PI));
    m.d_base = dxy + radius_yaw_ * dyaw;
    k = 3;
  }
  const int first_arm = k;
  sc.dq.assign(static_cast<std::size_t>(n), 0.0);
  for (; k < n; ++k) {
    const double delta = space_.kinds()[static_cast<std::size_t>(k)] == EntryKind::kContinuous
                             ? std::remainder(b[k] - a[k], 2.0 * M_PI)
                             : b[k] - a[k];
    sc.dq[static_cast<std::size_t>(k)] = std::abs(delta);
    m.d_arm += radii_[static_cast<std::size_t>(k)] * std::abs(delta);
  }
  m.d = m.d_base + m.d_arm;
  const std::size_t links = link_yaw_radius_.size();
  sc.link_d.resize(links);
  for (std::size_t l = 0; l < links; ++l) {
    const double* coef = link_coef_.data() + l * static_cast<std::size_t>(n);
    double d = dxy + link_yaw_radius_[l] * dyaw;
    for (int i = first_arm; i < n; ++i) d += coef[i] * sc.dq[static_cast<std::size_t>(i)];
    sc.link_d[l] = d;
    m.link_d_max = std::max(m.link_d_max, d);
  }
  const std::size_t pairs = pair_coef_.size() / static_cast<std::size_t>(std::max(n, 1));
  sc.pair_d.resize(pairs);
  for (std::size_t p = 0; p < pairs; ++p) {
    const double* coef = pair_coef_.data() + p * static_cast<std::size_t>(n);
    double d = 0.0;
    for (int i = first_arm; i < n; ++i) d += coef[i] * sc.dq[static_cast<std::size_t>(i)];
    sc.pair_d[p] = d;
  }
  m.link_d = sc.link_d.data();
  m.pair_d = sc.pair_d.data();
  return m;
}

void RobotValidity::PoseShapes(const ob::State* s, Scratch& sc, ShapePose& out) const {
  const Eigen::Isometry3d& X_WM = scene_->robots()[static_cast<std::size_t>(robot_)].X_WM;
  if (!X_RL_rigid_.empty()) {
    // Only the base planned: the root's pose carries the rigid rest (FK's result, rounding aside).
    double r[3];
    space_.ToReals(s, r);
    const Eigen::Isometry3d X_WR = X_WM * robot::PlanarPose(r[0], r[1], r[2]);
    for (std::size_t l = 0; l < X_RL_rigid_.size(); ++l) sc.fk.X_WL[l] = X_WR * X_RL_rigid_[l];
    PoseShapesAt(sc.fk.X_WL, out);
    return;
  }
  space_.FromState(s, sc.q);
  robot::CalcForwardKinematics(space_.robot(), sc.q, sc.fk, X_WM);
  PoseShapesAt(sc.fk.X_WL, out);
}

void RobotValidity::PoseShapesAt(const std::vector<Eigen::Isometry3d>& X_WL, ShapePose& out) const {
  out.shape_box.resize(cert_shapes_.size());
  out.X_WG.resize(cert_shapes_.size());
  out.link_box.resize(static_cast<std::size_t>(space_.robot().num_links()));
  for (Eigen::AlignedBox3d& b : out.link_box) b.setEmpty();
  out.robot_box.setEmpty();
  for (std::size_t i = 0; i < cert_shapes_.size(); ++i) {
    const CertShape& sh = cert_shapes_[i];
    out.X_WG[i] = X_WL[static_cast<std::size_t>(sh.link)] * sh.X_LG;
    out.shape_box[i] = WorldBox(out.X_WG[i], sh.c_G, sh.e_G);
    out.link_box[static_cast<std::size_t>(sh.link)].extend(out.shape_box[i]);
    out.robot_box.extend(out.shape_box[i]);
  }
}

const std::vector<Eigen::Isometry3d>& RobotValidity::CheckedLinkPoses(Scratch& sc) const {
  // IsInCollision poses the robot first (the same FK as PoseShapes', or kept from the query
  // before at the same configuration), and its CollisionData keeps the link poses.
  return sc.data.robot_data(robot_).X_WL;
}

void RobotValidity::SelectNear(const Motion& m, const Eigen::AlignedBox3d& ends_box, const scene::CollisionFilter& filter,
                               Scratch& sc) const {
  // Every state of the path is within min(t, 1 - t) d of an end state: obstacles away from
  // both ends' robot boxes (`ends_box`, s1's box extended by s2's) inflated by d / 2 meet none
  // of them.
  Eigen::AlignedBox3d swept = ends_box;
  swept.min().array() -= 0.5 * m.d + 1e-6;
  swept.max().array() += 0.5 * m.d + 1e-6;
  sc.near.clear();
  auto add = [&](const std::vector<Eigen::AlignedBox3d>& boxes) {
    for (const Eigen::AlignedBox3d& b : boxes)
      if (b.intersects(swept)) sc.near.push_back(&b);
  };
  if (filter.environment) add(env_boxes_);
  if (filter.objects) add(object_boxes_);
  if (filter.other_robots) add(robot_boxes_);
}

double RobotValidity::Certify(const Motion& m, const scene::CollisionFilter& filter, double tau_min, double tau_max,
                              const ShapePose& p, const Eigen::AlignedBox3d& robot_box, const Scratch& sc) const {
  certificates_.fetch_add(1, std::memory_order_relaxed);
  double tau = tau_max;
  for (const Eigen::AlignedBox3d* o : sc.near) {
    // The robot's box bounds every shape's gap from below (a level shape's xy gap is its 3-D
    // gap when their heights overlap), and no shape moves more than d: an obstacle that far
    // constrains nothing.
    if (BoxDistance(robot_box, *o) >= tau * m.link_d_max) continue;
    for (std::size_t i = 0; i < cert_shapes_.size(); ++i) {
      const bool moved = link_arm_moved_[static_cast<std::size_t>(cert_shapes_[i].link)] != 0;
      const double bound = m.link_d[static_cast<std::size_t>(cert_shapes_[i].link)];
      if (bound <= 0.0) continue;  // the shape does not move
      const Eigen::AlignedBox3d& b = p.shape_box[i];
      const bool level = !moved && base_upright_;  // moves horizontally only
      double gap = 0.0;
      if (level) {
        if (b.min().z() > o->max().z() || b.max().z() < o->min().z()) continue;
        // The footprint's gap only matters when the box's does not already allow tau.
        gap = BoxDistanceXy(b, *o);
        if ((gap - kCertMargin) / bound >= tau) continue;
        gap = std::max(gap, FootprintGap(static_cast<int>(cert_shapes_[i].footprint), cert_shapes_[i].c_G,
                                         cert_shapes_[i].e_G, p.X_WG[i], *o));
      } else {
        gap = BoxDistance(b, *o);
      }
      tau = std::min(tau, (gap - kCertMargin) / bound);
      if (tau <= tau_min) return 0.0;
    }
  }
  // Self pairs: rigid while only the base moves; otherwise the two links move relative to
  // each other by at most |t - t_s| pair_d (Motion).
  if (filter.self && m.d_arm > 0.0) {
    const auto& pairs = scene_->robots()[static_cast<std::size_t>(robot_)].collision->self_pairs;
    for (std::size_t k = 0; k < pairs.size(); ++k) {
      const auto [a, b] = pairs[k];
      const double bound = m.pair_d[k];
      const Eigen::AlignedBox3d& ba = p.link_box[static_cast<std::size_t>(a)];
      const Eigen::AlignedBox3d& bb = p.link_box[static_cast<std::size_t>(b)];
      if (!(bound > 0.0) || ba.isEmpty() || bb.isEmpty()) continue;
      double gap = BoxDistance(ba, bb);
      // The links' world boxes are loose (several shapes, rotated): refine when they bind.
      if ((gap - kCertMargin) / bound < tau) gap = std::max(gap, ShapePairGap(a, b, p, tau * bound + kCertMargin));
      tau = std::min(tau, (gap - kCertMargin) / bound);
      if (tau <= tau_min) return 0.0;
    }
  }
  return std::max(tau, 0.0);
}

void RobotValidity::CalcLinkDisplacementBounds(const ob::State* s1, const ob::State* s2, std::vector<double>& link_d,
                                               std::vector<double>& pair_d) const {
  std::call_once(cert_once_, [this] { BuildCertificateData(); });
  Scratch& sc = scratch();
  CalcMotion(s1, s2, sc);
  link_d = sc.link_d;
  pair_d = sc.pair_d;
}

bool RobotValidity::ProvesBlocked(const ob::State* s1, const ob::State* s2) const {
  std::call_once(cert_once_, [this] { BuildCertificateData(); });
  if (!filter_.environment || !filter_.links.empty() || upright_env_.empty() || upright_root_shapes_.empty() ||
      !base_upright_ || space_.dimension() < 3 || space_.kinds()[0] != EntryKind::kBaseX)
    return false;
  constexpr double kDepth = 1e-3;  // required overlap [m]: far beyond the checker's tolerances
  Scratch& sc = scratch();
  const int n = CalcSteps(s1, s2, resolution_);
  if (n < 2) return false;
  double r[64];
  IMAP_DEMAND(space_.dimension() <= 64);
  const Eigen::Isometry3d& X_WM = scene_->robots()[static_cast<std::size_t>(robot_)].X_WM;
  // Broad phase: x and y interpolate linearly, so the root's origin moves on the segment
  // between the ends' (the mount is upright), and its upright shapes' footprints stay within
  // `reach` of it: only the upright boxes meeting that segment's box grown by `reach` can hold
  // them at any state of the path.
  double reach = 0.0;
  for (const int i : upright_root_shapes_) {
    const CertShape& sh = cert_shapes_[static_cast<std::size_t>(i)];
    reach = std::max(reach, (sh.X_LG * sh.c_G).head<2>().norm() + sh.e_G.head<2>().norm());
  }
  space_.ToReals(s1, r);
  const Eigen::Vector2d p1 = (X_WM * robot::PlanarPose(r[0], r[1], r[2])).translation().head<2>();
  space_.ToReals(s2, r);
  const Eigen::Vector2d p2 = (X_WM * robot::PlanarPose(r[0], r[1], r[2])).translation().head<2>();
  const Eigen::Vector2d lo = p1.cwiseMin(p2).array() - reach - 1e-6, hi = p1.cwiseMax(p2).array() + reach + 1e-6;
  sc.upright_near.clear();
  for (std::size_t k = 0; k < upright_env_.size(); ++k) {
    const Eigen::AlignedBox3d& box = upright_env_[k].box;
    if (box.min().x() <= hi.x() && box.max().x() >= lo.x() && box.min().y() <= hi.y() && box.max().y() >= lo.y())
      sc.upright_near.push_back(static_cast<int>(k));
  }
  if (sc.upright_near.empty()) return false;
  // True when an upright shape of the root overlaps a near upright box by more than kDepth at
  // the path's state j / n (one CheckMotion checks, so it rejects the path).
  auto blocked_at = [&](int j) {
    space_.space()->interpolate(s1, s2, static_cast<double>(j) / n, sc.a);
    space_.ToReals(sc.a, r);
    const Eigen::Isometry3d X_WR = X_WM * robot::PlanarPose(r[0], r[1], r[2]);
    for (const int i : upright_root_shapes_) {
      const CertShape& sh = cert_shapes_[static_cast<std::size_t>(i)];
      const Eigen::Isometry3d X_WG = X_WR * sh.X_LG;
      if (std::abs(X_WG.linear()(2, 2) - 1.0) > 1e-12) continue;
      const Eigen::AlignedBox3d b = WorldBox(X_WG, sh.c_G, sh.e_G);
      const Eigen::Vector2d c = (X_WG * sh.c_G).head<2>();
      const Eigen::Vector2d u = X_WG.linear().col(0).head<2>().normalized();
      const Eigen::Vector2d v(-u.y(), u.x());
      for (const int k : sc.upright_near) {
        const UprightBox& o = upright_env_[static_cast<std::size_t>(k)];
        if (!b.intersects(o.box)) continue;
        if (std::min(b.max().z(), o.z1) - std::max(b.min().z(), o.z0) <= kDepth) continue;
        const Eigen::Vector2d ov(-o.u.y(), o.u.x());
        bool inside = true;
        if (sh.footprint == CertShape::Footprint::kCylinder) {
          // Disc of radius e_G.x about c against the rectangle: the centre's distance to it.
          const Eigen::Vector2d d = c - o.c;
          const Eigen::Vector2d local(d.dot(o.u), d.dot(ov));
          const double dist = (local.cwiseAbs() - o.e).cwiseMax(0.0).norm();
          inside = dist < sh.e_G.x() - kDepth;
        } else {
          // Two rectangles overlap by more than kDepth along each of their four axes (SAT: then
          // they intersect, and every separating direction is among those axes).
          for (const Eigen::Vector2d& a : {u, v, o.u, ov}) {
            const double r_shape = sh.e_G.x() * std::abs(u.dot(a)) + sh.e_G.y() * std::abs(v.dot(a));
            const double r_box = o.e.x() * std::abs(o.u.dot(a)) + o.e.y() * std::abs(ov.dot(a));
            if (std::abs((c - o.c).dot(a)) > r_shape + r_box - kDepth) {
              inside = false;
              break;
            }
          }
        }
        if (inside) return true;
      }
    }
    return false;
  };
  // The middle state first (CheckMotionCertified's first), then kBlockedProbes more evenly
  // spread: a shortcut across a wall away from its middle is proven too.
  if (blocked_at(n / 2)) return true;
  const int stride = std::max(1, n / kBlockedProbes);
  for (int j = stride; j < n; j += stride)
    if (j != n / 2 && blocked_at(j)) return true;
  return false;
}

double RobotValidity::ShapePairGap(int a, int b, const ShapePose& p, double enough) const {
  // Lower bound on the distance between links a and b: the smallest over their shape pairs of
  // the largest of three lower bounds of the pair's distance — their world boxes' gap, and
  // the gap between one shape's own local box and the other's box expressed in that shape's
  // frame (exact on that side; distances are frame-invariant). A pair whose world boxes are
  // at least `enough` apart needs no refinement.
  double out = std::numeric_limits<double>::infinity();
  for (int i = link_shapes_[static_cast<std::size_t>(a)]; i < link_shapes_[static_cast<std::size_t>(a) + 1]; ++i) {
    const CertShape& si = cert_shapes_[static_cast<std::size_t>(i)];
    for (int j = link_shapes_[static_cast<std::size_t>(b)]; j < link_shapes_[static_cast<std::size_t>(b) + 1]; ++j) {
      const CertShape& sj = cert_shapes_[static_cast<std::size_t>(j)];
      double gap = BoxDistance(p.shape_box[static_cast<std::size_t>(i)], p.shape_box[static_cast<std::size_t>(j)]);
      if (gap < enough) {
        const Eigen::Isometry3d X_ij = p.X_WG[static_cast<std::size_t>(i)].inverse() * p.X_WG[static_cast<std::size_t>(j)];
        gap = std::max(gap, BoxDistance(Eigen::AlignedBox3d(si.c_G - si.e_G, si.c_G + si.e_G), WorldBox(X_ij, sj.c_G, sj.e_G)));
      }
      if (gap < enough) {
        const Eigen::Isometry3d X_ji = p.X_WG[static_cast<std::size_t>(j)].inverse() * p.X_WG[static_cast<std::size_t>(i)];
        gap = std::max(gap, BoxDistance(Eigen::AlignedBox3d(sj.c_G - sj.e_G, sj.c_G + sj.e_G), WorldBox(X_ji, si.c_G, si.e_G)));
      }
      out = std::min(out, gap);
    }
  }
  return out;
}

double RobotValidity::CalcFreeSpan(const ob::State* s1, const ob::State* s2, double t_s,
                                   const scene::CollisionFilter& filter) const {
  IMAP_CHECK_ARG(t_s >= 0.0 && t_s <= 1.0, fmt::format("CalcFreeSpan: t_s must be in [0, 1], got {}", t_s));
  if (!Certifiable(filter)) return 0.0;
  Scratch& sc = scratch();
  const Motion m = CalcMotion(s1, s2, sc);
  if (m.d <= 0.0) return 1.0;  // nothing moves: the valid state is the whole path
  ShapePose& p1 = sc.pose[0];
  ShapePose& p2 = sc.pose[1];
  PoseShapes(s2, sc, p2);
  PoseShapes(s1, sc, p1);
  Eigen::AlignedBox3d ends = p1.robot_box;
  ends.extend(p2.robot_box);
  SelectNear(m, ends, filter, sc);
  space_.space()->interpolate(s1, s2, t_s, sc.a);
  ShapePose& p = sc.pose[2];
  PoseShapes(sc.a, sc, p);
  return Certify(m, filter, 0.0, 1.0, p, p.robot_box, sc);
}

bool RobotValidity::CheckMotionCertified(const ob::State* s1, const ob::State* s2, bool s2_valid) const {
  return CheckMotionCertifiedImpl(s1, s2, filter_, s2_valid);
}

bool RobotValidity::CheckMotionCertifiedWith(const ob::State* s1, const ob::State* s2,
                                             const scene::CollisionFilter& filter, bool s2_valid) const {
  return CheckMotionCertifiedImpl(s1, s2, filter, s2_valid);
}

bool RobotValidity::CheckMotionCertifiedImpl(const ob::State* s1, const ob::State* s2,
                                             const scene::CollisionFilter& filter, bool s2_valid) const {
  Scratch& sc = scratch();
  const int n = CalcSteps(s1, s2, resolution_);
  const bool certified = n >= kMinCertifiedSteps && Certifiable(filter);
  ShapePose& p1 = sc.pose[0];
  ShapePose& p2 = sc.pose[1];
  ShapePose& p = sc.pose[2];
  // Each checked state's shapes are posed from the link poses its collision query computed
  // (CheckedLinkPoses): no second FK.
  if (!s2_valid) {
    if (!IsValidScratch(s2, sc, filter)) return false;
    if (certified) PoseShapesAt(CheckedLinkPoses(sc), p2);
  }
  if (n <= 1) return true;
  if (!certified) return BisectMotion(s1, s2, n, sc, filter);
  const int first = n / 2;
  auto check_middle = [&] {
    space_.space()->interpolate(s1, s2, static_cast<double>(first) / n, sc.a);
    if (!IsValidScratch(sc.a, sc, filter)) return false;
    PoseShapesAt(CheckedLinkPoses(sc), p);
    return true;
  };
  // The middle state first, before any certificate: a blocked local path is most often
  // blocked there (a shortcut across an obstacle), and then costs one query. Except for a
  // path checked against the movable objects and other robots alone between two states known
  // free of them (a roadmap edge re-validated in a world): those few small obstacles rarely
  // block it, and the ends' certificates often cover it whole, with no query at all.
  const bool ends_first = s2_valid && !filter.environment && !filter.self;
  if (!ends_first && !check_middle()) return false;
  const Motion m = CalcMotion(s1, s2, sc);
  const double tau_min = 1.0 / n;  // a certificate below one interval certifies nothing
  if (s2_valid) PoseShapes(s2, sc, p2);
  PoseShapes(s1, sc, p1);
  Eigen::AlignedBox3d ends = p1.robot_box;
  ends.extend(p2.robot_box);
  SelectNear(m, ends, filter, sc);
  // States 0 (s1, valid by contract) and n (s2, checked) certify their neighbourhoods; the
  // unknown index ranges [lo, hi] are then checked at their middle, the largest first.
  // (A certificate need not reach past the far end of its gap: tau_max. s1's is bounded with
  // both ends' box as the robot's.)
  const int k1 = CoveredSteps(Certify(m, filter, tau_min, 1.0, p1, ends, sc), n);
  const int k2 =
      k1 >= n - 1 ? 0 : CoveredSteps(Certify(m, filter, tau_min, static_cast<double>(n - 1 - k1) / n, p2, p2.robot_box, sc), n);
  // (The middle state, when certified, needs no query: the gaps below skip it either way.)
  if (ends_first && first > k1 && first < n - k2 && !check_middle()) return false;
  auto longer = [](const std::pair<int, int>& x, const std::pair<int, int>& y) {
    return x.second - x.first < y.second - y.first || (x.second - x.first == y.second - y.first && x.first > y.first);
  };
  sc.gaps.clear();
  auto push = [&](int lo, int hi) {
    if (lo > hi) return;
    sc.gaps.emplace_back(lo, hi);
    std::push_heap(sc.gaps.begin(), sc.gaps.end(), longer);
  };
  // The middle state's certificate splits what the ends left unknown.
  if (k1 + 1 <= n - 1 - k2) {
    const int k = first > k1 && first < n - k2
                      ? CoveredSteps(Certify(m, filter, tau_min, static_cast<double>(std::max(first - k1, n - k2 - first)) / n,
                                             p, p.robot_box, sc),
                                     n)
                      : 0;
    push(k1 + 1, std::min(first - k - 1, n - 1 - k2));
    push(std::max(first + k + 1, k1 + 1), n - 1 - k2);
  }
  while (!sc.gaps.empty()) {
    std::pop_heap(sc.gaps.begin(), sc.gaps.end(), longer);
    const auto [lo, hi] = sc.gaps.back();
    sc.gaps.pop_back();
    const int mid = lo + (hi - lo) / 2;
    space_.space()->interpolate(s1, s2, static_cast<double>(mid) / n, sc.a);
    if (!IsValidScratch(sc.a, sc, filter)) return false;
    int k = 0;
    if (hi - lo + 1 >= kMinCertifiedSteps - 1) {
      PoseShapesAt(CheckedLinkPoses(sc), p);
      k = CoveredSteps(
          Certify(m, filter, tau_min, static_cast<double>(std::max(mid - lo, hi - mid) + 1) / n, p, p.robot_box, sc), n);
    }
    push(lo, mid - k - 1);
    push(mid + k + 1, hi);
  }
  return true;
}

bool RobotValidity::BisectMotion(const ob::State* s1, const ob::State* s2, int n, Scratch& sc,
                                 const scene::CollisionFilter& filter) const {
  // Bisection order (as OMPL's DiscreteMotionValidator): coarse first, collisions found early.
  // Intermediate states i/n, i = 1..n-1, visited by halving intervals.
  int stride = 1;
  while (stride < n) stride <<= 1;
  for (; stride >= 1; stride >>= 1) {
    for (int i = stride; i < n; i += 2 * stride) {
      space_.space()->interpolate(s1, s2, static_cast<double>(i) / n, sc.a);
      if (!IsValidScratch(sc.a, sc, filter)) return false;
    }
  }
  return true;
}

bool RobotValidity::CheckMotionFrom(const ob::State* s1, const ob::State* s2, double* last_valid_t) const {
  Scratch& sc = scratch();
  const int n = CalcSteps(s1, s2, resolution_);
  for (int i = 1; i <= n; ++i) {
    const double t = static_cast<double>(i) / n;
    if (i == n) {
      if (!IsValidScratch(s2, sc, filter_)) {
        if (last_valid_t) *last_valid_t = static_cast<double>(i - 1) / n;
        return false;
      }
    } else {
      space_.space()->interpolate(s1, s2, t, sc.a);
      if (!IsValidScratch(sc.a, sc, filter_)) {
        if (last_valid_t) *last_valid_t = static_cast<double>(i - 1) / n;
        return false;
      }
    }
  }
  return true;
}

bool MotionValidity::checkMotion(const ob::State* s1, const ob::State* s2) const {
  // CheckMotion's verdict (s1 valid by OMPL's contract), with the states a clearance
  // certificate proves free skipped: the same tree, fewer collision queries.
  const bool ok = validity_.CheckMotionCertified(s1, s2);
  if (ok) {
    ++valid_;
  } else {
    ++invalid_;
  }
  return ok;
}

bool MotionValidity::checkMotion(const ob::State* s1, const ob::State* s2,
                                 std::pair<ob::State*, double>& last_valid) const {
  double t = 0.0;
  const bool ok = validity_.CheckMotionFrom(s1, s2, &t);
  if (ok) {
    ++valid_;
  } else {
    if (last_valid.first != nullptr) si_->getStateSpace()->interpolate(s1, s2, t, last_valid.first);
    last_valid.second = t;
    ++invalid_;
  }
  return ok;
}

ob::SpaceInformationPtr MakeSpaceInformation(const RobotValidity& validity) {
  auto si = std::make_shared<ob::SpaceInformation>(validity.space().space());
  si->setStateValidityChecker(std::make_shared<StateValidity>(si, validity));
  si->setMotionValidator(std::make_shared<MotionValidity>(si, validity));
  si->setup();
  return si;
}

}  // namespace imap::planning
