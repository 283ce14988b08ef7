#include "core/planning/validity.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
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

struct RobotValidity::Scratch {
  explicit Scratch(const RobotValidity& v)
      : scene(v.scene_),
        owned(CollisionDataPool::Acquire(v.scene_)),
        data(*owned),
        q(v.space_.q_template()),
        a(v.space_.space()->allocState()) {}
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
  const bool ok = validity_.CheckMotion(s1, s2);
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
