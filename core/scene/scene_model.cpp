#include "core/scene/scene_model.h"

#include <fcl/broadphase/broadphase_dynamic_AABB_tree.h>
#include <fcl/geometry/shape/box.h>
#include <fcl/narrowphase/collision_object.h>
#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <set>

#include "core/common/check.h"

namespace imap::scene {
namespace {

template <typename T>
std::optional<int> FindByName(const std::vector<T>& items, const std::string& n) {
  for (std::size_t i = 0; i < items.size(); ++i) {
    if (items[i].name == n) return static_cast<int>(i);
  }
  return std::nullopt;
}

template <typename T>
void CheckUnique(const std::vector<T>& items, const std::string& scene, const char* kind) {
  std::set<std::string> seen;
  for (const T& item : items) {
    IMAP_CHECK_ARG(!item.name.empty(), fmt::format("scene '{}': a {} has an empty name", scene, kind));
    IMAP_CHECK_ARG(seen.insert(item.name).second,
                   fmt::format("scene '{}': duplicate {} name '{}'", scene, kind, item.name));
  }
}

// The working range of scene geometry (protocol/PROTOCOL.md, "Working range") [m]: beyond it
// float ray casting loses every digit and FCL's broad-phase tree breaks down (non-finite box
// sizes), so a scene that reaches further is refused.
constexpr double kMaxSceneCoordinate = 1e4;

bool WithinRange(const Eigen::Vector3d& p) { return (p.array().abs() <= kMaxSceneCoordinate).all(); }

// Every vertex of each body's surface, once posed in W, lies in the working range.
void CheckBodiesInRange(const std::vector<Body>& bodies, const std::string& scene, const char* kind) {
  for (const Body& b : bodies) {
    IMAP_CHECK_ARG(WithinRange(b.X_WB.translation()),
                   fmt::format("scene '{}': {} '{}' pose must be within |x|, |y|, |z| <= {} m (the working range)",
                               scene, kind, b.name, kMaxSceneCoordinate));
    if (!b.mesh) continue;
    for (const Eigen::Vector3d& v : b.mesh->vertices) {
      const Eigen::Vector3d v_W = b.X_WB * v;
      IMAP_CHECK_ARG(WithinRange(v_W),
                     fmt::format("scene '{}': {} '{}' reaches ({}, {}, {}), outside |x|, |y|, |z| <= {} m (the "
                                 "working range)",
                                 scene, kind, b.name, v_W.x(), v_W.y(), v_W.z(), kMaxSceneCoordinate));
    }
  }
}

}  // namespace

std::optional<Support> SupportOnTopOf(const Body& body) {
  Support s;
  double best = -std::numeric_limits<double>::infinity();
  for (const PlacedGeometry& g : body.shapes) {
    const auto* box = dynamic_cast<const fcl::Boxd*>(g.geometry.get());
    if (box == nullptr) continue;
    const Eigen::Isometry3d X_WG = body.X_WB * g.X_BG;
    if (std::abs(X_WG.linear()(2, 2)) < 1.0 - 1e-9) continue;  // not upright
    const Eigen::Vector3d h = box->side / 2.0;
    const double top = X_WG.translation().z() + h.z();
    if (top <= best) continue;
    best = top;
    s.height = top;
    s.polygon_W.clear();
    for (const Eigen::Vector2d& c : {Eigen::Vector2d(-h.x(), -h.y()), Eigen::Vector2d(h.x(), -h.y()),
                                    Eigen::Vector2d(h.x(), h.y()), Eigen::Vector2d(-h.x(), h.y())}) {
      const Eigen::Vector3d p = X_WG * Eigen::Vector3d(c.x(), c.y(), h.z());
      s.polygon_W.emplace_back(p.x(), p.y());
    }
    if (X_WG.linear()(2, 2) < 0) std::reverse(s.polygon_W.begin(), s.polygon_W.end());
  }
  if (s.polygon_W.empty()) return std::nullopt;
  s.body = body.name;
  return s;
}

bool Support::Contains(const Eigen::Vector2d& p) const {
  // Winding-number-free crossing test; boundary points count as inside.
  bool inside = false;
  const std::size_t n = polygon_W.size();
  for (std::size_t i = 0, j = n - 1; i < n; j = i++) {
    const Eigen::Vector2d& a = polygon_W[i];
    const Eigen::Vector2d& b = polygon_W[j];
    const Eigen::Vector2d ab = b - a, ap = p - a;
    const double cross = ab.x() * ap.y() - ab.y() * ap.x();
    if (std::abs(cross) < 1e-12 && ap.dot(p - b) <= 1e-12) return true;  // on the edge
    if ((a.y() > p.y()) != (b.y() > p.y()) && p.x() < a.x() + ab.x() * (p.y() - a.y()) / ab.y()) inside = !inside;
  }
  return inside;
}

SceneModel::SceneModel(std::string name, std::vector<Body> environment, std::vector<Body> objects,
                       std::vector<Support> supports, std::vector<Place> places, std::vector<RobotInstance> robots)
    : name_(std::move(name)),
      environment_(std::move(environment)),
      objects_(std::move(objects)),
      supports_(std::move(supports)),
      places_(std::move(places)),
      robots_(std::move(robots)),
      env_manager_(std::make_unique<fcl::DynamicAABBTreeCollisionManager<double>>()) {
  CheckUnique(environment_, name_, "environment body");
  CheckUnique(objects_, name_, "object");
  CheckUnique(supports_, name_, "support");
  CheckUnique(places_, name_, "place");
  CheckUnique(robots_, name_, "robot");
  for (const Support& s : supports_) {
    IMAP_CHECK_ARG(s.polygon_W.size() >= 3,
                   fmt::format("scene '{}': support '{}' polygon needs >= 3 vertices, got {}", name_, s.name,
                               s.polygon_W.size()));
    for (const Eigen::Vector2d& c : s.polygon_W) {
      IMAP_CHECK_ARG(WithinRange(Eigen::Vector3d(c.x(), c.y(), s.height)),
                     fmt::format("scene '{}': support '{}' must be within |x|, |y|, |z| <= {} m (the working range)",
                                 name_, s.name, kMaxSceneCoordinate));
    }
  }
  CheckBodiesInRange(environment_, name_, "environment body");
  CheckBodiesInRange(objects_, name_, "object");
  for (const Place& p : places_) {
    IMAP_CHECK_ARG(WithinRange(p.X_WP.translation()),
                   fmt::format("scene '{}': place '{}' must be within |x|, |y|, |z| <= {} m (the working range)", name_,
                               p.name, kMaxSceneCoordinate));
  }
  for (const RobotInstance& r : robots_) {
    IMAP_CHECK_ARG(r.collision != nullptr, fmt::format("scene '{}': robot '{}' has no model", name_, r.name));
    r.model().CheckConfiguration(r.q_start, fmt::format("scene '{}' robot '{}' start configuration", name_, r.name));
  }
  std::size_t count = 0;
  for (const Body& b : environment_) count += b.shapes.size();
  env_body_index_ = std::make_unique<int[]>(count);
  std::vector<fcl::CollisionObject<double>*> raw;
  std::size_t k = 0;
  for (std::size_t i = 0; i < environment_.size(); ++i) {
    for (const PlacedGeometry& g : environment_[i].shapes) {
      auto obj = std::make_unique<fcl::CollisionObject<double>>(
          std::const_pointer_cast<fcl::CollisionGeometryd>(g.geometry), environment_[i].X_WB * g.X_BG);
      obj->computeAABB();
      IMAP_CHECK_ARG(WithinRange(obj->getAABB().min_) && WithinRange(obj->getAABB().max_),
                     fmt::format("scene '{}': environment body '{}' must be within |x|, |y|, |z| <= {} m (the "
                                 "working range)",
                                 name_, environment_[i].name, kMaxSceneCoordinate));
      env_body_index_[k] = static_cast<int>(i);
      obj->setUserData(&env_body_index_[k]);
      ++k;
      raw.push_back(obj.get());
      env_objects_.push_back(std::move(obj));
    }
  }
  if (!raw.empty()) env_manager_->registerObjects(raw);
  env_manager_->setup();
}

SceneModel::~SceneModel() = default;

int SceneModel::EnvironmentBodyOf(const fcl::CollisionObject<double>& object) {
  const void* data = object.getUserData();
  return data == nullptr ? -1 : *static_cast<const int*>(data);
}

std::optional<int> SceneModel::FindObject(const std::string& n) const { return FindByName(objects_, n); }
std::optional<int> SceneModel::FindEnvironmentBody(const std::string& n) const { return FindByName(environment_, n); }
std::optional<int> SceneModel::FindSupport(const std::string& n) const { return FindByName(supports_, n); }
std::optional<int> SceneModel::FindPlace(const std::string& n) const { return FindByName(places_, n); }
std::optional<int> SceneModel::FindRobot(const std::string& n) const { return FindByName(robots_, n); }

int SceneModel::GetObject(const std::string& n) const {
  const std::optional<int> i = FindObject(n);
  IMAP_CHECK_ARG(i.has_value(), fmt::format("scene '{}' has no object named '{}'", name_, n));
  return *i;
}

int SceneModel::GetRobot(const std::string& n) const {
  const std::optional<int> i = FindRobot(n);
  IMAP_CHECK_ARG(i.has_value(), fmt::format("scene '{}' has no robot named '{}'", name_, n));
  return *i;
}

}  // namespace imap::scene
