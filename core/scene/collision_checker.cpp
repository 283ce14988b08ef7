#include "core/scene/collision_checker.h"

#include <fcl/broadphase/broadphase_dynamic_AABB_tree.h>
#include <fcl/geometry/shape/box.h>
#include <fcl/geometry/shape/sphere.h>
#include <fcl/narrowphase/collision.h>
#include <fcl/narrowphase/collision_object.h>
#include <fcl/narrowphase/distance.h>
#include <fmt/format.h>

#include <algorithm>
#include <optional>
#include <tuple>

#include "core/common/check.h"
#include "core/scene/collision_geometry.h"

namespace imap::scene {

using Object = fcl::CollisionObjectd;

struct CollisionData::Impl {
  std::vector<std::vector<std::vector<Object>>> links;  // [robot][link][shape]
  std::vector<std::vector<Object>> objects;             // [object][shape]
  std::vector<fcl::AABBd> robot_aabb;                   // union of link AABBs, per robot
  std::vector<std::vector<fcl::AABBd>> link_aabb;       // [robot][link]: union of its shapes' AABBs
  std::vector<fcl::AABBd> object_aabb;
  std::vector<std::vector<int>> ee_links;               // per robot: end-effector link indices
  std::vector<int> object_owner;                        // per object: attachment index or -1
  std::vector<Eigen::VectorXd> posed_q;                 // per robot: configuration its objects are at
  std::vector<bool> posed;                              // per robot: posed_q valid
  // The environment's objects (static), by body index, and their world boxes, for a flat scan
  // per robot part instead of a broad-phase tree query per shape; env_near is scratch.
  std::vector<const Object*> env;
  std::vector<fcl::AABBd> env_aabb;
  std::vector<int> env_near;
  std::vector<int> env_all;    // 0 .. env.size() - 1
  std::vector<int> env_robot;  // scratch: those meeting the queried robot's box
};

namespace {

/// One side of a contact.
struct Part {
  enum class Kind { kLink, kEnvironment, kObject } kind;
  int index;  // robot (kLink), env body, object
  int link;   // kLink only
};

std::string Name(const SceneModel& scene, const Part& p) {
  switch (p.kind) {
    case Part::Kind::kLink: {
      const RobotInstance& r = scene.robots()[static_cast<std::size_t>(p.index)];
      return fmt::format("{}/{}", r.name, r.model().links()[static_cast<std::size_t>(p.link)].name);
    }
    case Part::Kind::kEnvironment:
      return fmt::format("environment/{}", scene.environment()[static_cast<std::size_t>(p.index)].name);
    case Part::Kind::kObject:
      return fmt::format("object/{}", scene.objects()[static_cast<std::size_t>(p.index)].name);
  }
  return "?";
}

/// Write access to fcl::CollisionObject's world AABB (a protected member; pointer to member
/// formed in a derived class, applied to base objects).
struct AabbAccess : Object {
  static constexpr fcl::AABBd Object::*kAabb = &AabbAccess::aabb;
};

/// fcl::CollisionObject::getAABB without the out-of-line library call.
inline const fcl::AABBd& Box(const Object& o) { return o.*AabbAccess::kAabb; }

/// fcl::AABB::operator+=, inlined.
inline void Merge(fcl::AABBd& a, const fcl::AABBd& b) {
  a.min_ = a.min_.cwiseMin(b.min_);
  a.max_ = a.max_.cwiseMax(b.max_);
}

/// fcl::AABB::overlap, inlined (it is an out-of-line library call and runs per shape pair).
inline bool Overlap(const fcl::AABBd& a, const fcl::AABBd& b) {
  return !(a.min_[0] > b.max_[0] || a.min_[1] > b.max_[1] || a.min_[2] > b.max_[2] || a.max_[0] < b.min_[0] ||
           a.max_[1] < b.min_[1] || a.max_[2] < b.min_[2]);
}

/// Sphere or box against a MeshGeometry with its MeshCollider; nullopt for other pairs.
std::optional<bool> CollideMeshPrimitive(const Object& mesh_object, const Object& other) {
  const fcl::CollisionGeometryd* g = mesh_object.collisionGeometry().get();
  if (g->getObjectType() != fcl::OT_BVH) return std::nullopt;
  const fcl::NODE_TYPE t = other.collisionGeometry()->getNodeType();
  if (t != fcl::GEOM_SPHERE && t != fcl::GEOM_BOX) return std::nullopt;
  const auto* mesh = dynamic_cast<const MeshGeometry*>(g);
  if (mesh == nullptr) return std::nullopt;
  const Eigen::Isometry3d X_MP = mesh_object.getTransform().inverse(Eigen::Isometry) * other.getTransform();
  if (t == fcl::GEOM_SPHERE) {
    const auto& sphere = static_cast<const fcl::Sphered&>(*other.collisionGeometry());
    return mesh->collider().HitsSphere(X_MP.translation(), sphere.radius);
  }
  const auto& box = static_cast<const fcl::Boxd&>(*other.collisionGeometry());
  return mesh->collider().HitsBox(X_MP, 0.5 * box.side);
}

bool Collide(const Object& a, const Object& b) {
  if (!Overlap(Box(a), Box(b))) return false;
  if (const std::optional<bool> hit = CollideMeshPrimitive(a, b)) return *hit;
  if (const std::optional<bool> hit = CollideMeshPrimitive(b, a)) return *hit;
  static const fcl::CollisionRequestd kRequest;  // one contact, no penetration data (immutable)
  fcl::CollisionResultd result;
  return fcl::collide(&a, &b, kRequest, result) > 0;
}

bool CollideSets(const std::vector<Object>& a, const std::vector<Object>& b) {
  for (const Object& x : a) {
    for (const Object& y : b) {
      if (Collide(x, y)) return true;
    }
  }
  return false;
}


/// Places `o` at X_WG with the exact world box of its rotated local AABB: centre R c + p,
/// half extents |R| e. FCL's computeAABB takes the local box's bounding sphere as soon as the
/// rotation is not the identity, up to sqrt(3) times wider per axis: more broad-phase overlaps
/// and narrow-phase calls for every robot link. Either box contains the geometry, so collision
/// verdicts are the same.
void PlaceTight(Object& o, const Eigen::Isometry3d& X_WG) {
  o.setTransform(X_WG);
  const fcl::AABBd& local = o.collisionGeometry()->aabb_local;
  const Eigen::Vector3d c = X_WG * (0.5 * (local.min_ + local.max_));
  const Eigen::Vector3d e = X_WG.linear().cwiseAbs() * (0.5 * (local.max_ - local.min_));
  fcl::AABBd& box = o.*AabbAccess::kAabb;
  box.min_ = c - e;
  box.max_ = c + e;
}

void PlaceShapes(std::vector<Object>& shapes, const std::vector<PlacedGeometry>& geometry, const Eigen::Isometry3d& X_WB,
           fcl::AABBd& box) {
  bool first = true;
  for (std::size_t k = 0; k < shapes.size(); ++k) {
    PlaceTight(shapes[k], X_WB * geometry[k].X_BG);
    if (first) {
      box = Box(shapes[k]);
      first = false;
    } else {
      Merge(box, Box(shapes[k]));
    }
  }
}

/// FK of robot r at q and its link objects placed; returns the robot's AABB.
void PoseRobot(const SceneModel& scene, CollisionData& data, int r, const Eigen::VectorXd& q) {
  const RobotInstance& inst = scene.robots()[static_cast<std::size_t>(r)];
  CollisionData::Impl& impl = data.impl();
  const std::size_t ri = static_cast<std::size_t>(r);
  if (impl.posed[ri] && impl.posed_q[ri] == q) return;  // other robots rarely move between queries
  robot::RobotData& rd = data.robot_data(r);
  robot::CalcForwardKinematics(inst.model(), q, rd, inst.X_WM);
  impl.posed_q[ri] = q;
  impl.posed[ri] = true;
  auto& links = impl.links[static_cast<std::size_t>(r)];
  bool first = true;
  fcl::AABBd& total = impl.robot_aabb[static_cast<std::size_t>(r)];
  for (std::size_t l = 0; l < links.size(); ++l) {
    if (links[l].empty()) continue;
    fcl::AABBd& box = impl.link_aabb[ri][l];
    PlaceShapes(links[l], inst.collision->link_geometry[l], rd.X_WL[l], box);
    if (first) {
      total = box;
      first = false;
    } else {
      Merge(total, box);
    }
  }
}

/// Places every movable object at its current pose (attached ones follow their link; their
/// robots must have been posed).
void PoseObjects(const SceneModel& scene, const SceneState& state, CollisionData& data) {
  CollisionData::Impl& impl = data.impl();
  std::fill(impl.object_owner.begin(), impl.object_owner.end(), -1);
  for (std::size_t a = 0; a < state.attachments.size(); ++a) {
    impl.object_owner[static_cast<std::size_t>(state.attachments[a].object)] = static_cast<int>(a);
  }
  for (std::size_t o = 0; o < scene.objects().size(); ++o) {
    Eigen::Isometry3d X_WO = state.X_WO[o];
    if (const int a = impl.object_owner[o]; a >= 0) {
      const Attachment& at = state.attachments[static_cast<std::size_t>(a)];
      X_WO = data.robot_data(at.robot).X_WL[static_cast<std::size_t>(at.link)] * at.X_LO;
    }
    PlaceShapes(impl.objects[o], scene.objects()[o].shapes, X_WO, impl.object_aabb[o]);
  }
}

struct EnvQuery {
  const Object* query = nullptr;
  bool stop_at_first = true;
  std::vector<int>* bodies = nullptr;  // hit environment bodies (find-all mode)
  bool hit = false;
};

bool EnvCallback(Object* o1, Object* o2, void* cdata) {
  auto* q = static_cast<EnvQuery*>(cdata);
  if (!Collide(*o1, *o2)) return false;
  q->hit = true;
  if (q->bodies != nullptr) {
    const Object* env = o1 == q->query ? o2 : o1;
    const int b = SceneModel::EnvironmentBodyOf(*env);
    if (std::find(q->bodies->begin(), q->bodies->end(), b) == q->bodies->end()) q->bodies->push_back(b);
  }
  return q->stop_at_first;
}

/// Runs the query; sink(Part, Part) returns true to stop. Returns true when stopped by the sink.
template <typename Sink>
bool Run(const SceneModel& scene, const SceneState& state, int r, const Eigen::VectorXd& q, CollisionData& data,
         const CollisionFilter& filter, bool stop_at_first, Sink&& sink) {
  IMAP_CHECK_ARG(r >= 0 && r < static_cast<int>(scene.robots().size()),
                 fmt::format("collision query: robot index {} out of range [0, {})", r, scene.robots().size()));
  IMAP_CHECK_ARG(state.q.size() == scene.robots().size() && state.X_WO.size() == scene.objects().size(),
                 "collision query: SceneState does not belong to this scene");
  const RobotInstance& inst = scene.robots()[static_cast<std::size_t>(r)];
  // The message is only formatted for a bad configuration (this runs per collision check).
  if (q.size() != inst.model().num_q() || !q.allFinite())
    inst.model().CheckConfiguration(q, fmt::format("collision query for robot '{}'", inst.name));
  CollisionData::Impl& impl = data.impl();
  PoseRobot(scene, data, r, q);
  for (int o = 0; o < static_cast<int>(scene.robots().size()); ++o) {
    if (o != r) PoseRobot(scene, data, o, state.q[static_cast<std::size_t>(o)]);
  }
  PoseObjects(scene, state, data);
  const auto& links = impl.links[static_cast<std::size_t>(r)];
  const auto& link_boxes = impl.link_aabb[static_cast<std::size_t>(r)];
  auto tested = [&](int l) {
    return filter.links.empty() || std::find(filter.links.begin(), filter.links.end(), l) != filter.links.end();
  };

  // Self collision over the checked pairs of the allowed-collision matrix.
  if (filter.self) {
    for (const auto& [a, b] : inst.collision->self_pairs) {
      if (!tested(a) && !tested(b)) continue;
      if (!Overlap(link_boxes[static_cast<std::size_t>(a)], link_boxes[static_cast<std::size_t>(b)])) continue;
      if (CollideSets(links[static_cast<std::size_t>(a)], links[static_cast<std::size_t>(b)]) &&
          sink(Part{Part::Kind::kLink, r, a}, Part{Part::Kind::kLink, r, b})) {
        return true;
      }
    }
  }
  // Parts of the robot: its links, then its attached objects.
  std::vector<int> env_hits;  // only used in find-all mode
  // Environment objects that may meet the robot's links (its box), and all of them (for
  // attached objects, which stick out of it).
  const std::vector<int>* env_candidates = &impl.env_all;
  if (filter.environment) {
    impl.env_robot.clear();
    const fcl::AABBd& robot_box = impl.robot_aabb[static_cast<std::size_t>(r)];
    for (std::size_t e = 0; e < impl.env_aabb.size(); ++e)
      if (Overlap(robot_box, impl.env_aabb[e])) impl.env_robot.push_back(static_cast<int>(e));
    env_candidates = &impl.env_robot;
  }
  auto against_world = [&](const std::vector<Object>& shapes, const fcl::AABBd& box, const Part& self_part,
                           int skip_object) -> bool {
    if (filter.environment) {
      // The environment objects the part's box meets, then its shapes against those.
      std::vector<int>& near = impl.env_near;
      near.clear();
      for (const int e : *env_candidates)
        if (Overlap(box, impl.env_aabb[static_cast<std::size_t>(e)])) near.push_back(e);
      for (const Object& s : shapes) {
        env_hits.clear();
        for (const int e : near) {
          const Object& env = *impl.env[static_cast<std::size_t>(e)];
          if (!Collide(s, env)) continue;
          const int b = SceneModel::EnvironmentBodyOf(env);
          if (std::find(env_hits.begin(), env_hits.end(), b) == env_hits.end()) env_hits.push_back(b);
          if (stop_at_first) break;
        }
        for (int b : env_hits) {
          if (sink(self_part, Part{Part::Kind::kEnvironment, b, 0})) return true;
        }
      }
    }
    if (filter.objects) {
      for (std::size_t o = 0; o < scene.objects().size(); ++o) {
        if (static_cast<int>(o) == skip_object) continue;
        const int owner = impl.object_owner[o];
        if (owner >= 0 && state.attachments[static_cast<std::size_t>(owner)].robot == r) continue;  // ours
        if (!Overlap(box, impl.object_aabb[o])) continue;
        if (CollideSets(shapes, impl.objects[o]) &&
            sink(self_part, Part{Part::Kind::kObject, static_cast<int>(o), 0})) {
          return true;
        }
      }
    }
    if (filter.other_robots) {
      for (int o = 0; o < static_cast<int>(scene.robots().size()); ++o) {
        if (o == r || !Overlap(box, impl.robot_aabb[static_cast<std::size_t>(o)])) continue;
        const auto& other = impl.links[static_cast<std::size_t>(o)];
        const auto& other_boxes = impl.link_aabb[static_cast<std::size_t>(o)];
        for (std::size_t l = 0; l < other.size(); ++l) {
          if (!Overlap(box, other_boxes[l])) continue;
          if (CollideSets(shapes, other[l]) && sink(self_part, Part{Part::Kind::kLink, o, static_cast<int>(l)})) {
            return true;
          }
        }
      }
    }
    return false;
  };
  for (std::size_t l = 0; l < links.size(); ++l) {
    if (links[l].empty() || !tested(static_cast<int>(l))) continue;
    if (against_world(links[l], link_boxes[l], Part{Part::Kind::kLink, r, static_cast<int>(l)}, -1)) return true;
  }
  if (filter.attached) {
    env_candidates = &impl.env_all;
    const std::vector<int>& ee = impl.ee_links[static_cast<std::size_t>(r)];
    for (const Attachment& at : state.attachments) {
      if (at.robot != r) continue;
      const auto& shapes = impl.objects[static_cast<std::size_t>(at.object)];
      const Part self_part{Part::Kind::kObject, at.object, 0};
      if (against_world(shapes, impl.object_aabb[static_cast<std::size_t>(at.object)], self_part, at.object)) return true;
      // Against our own links, except the carrying link and the end-effector's.
      if (filter.self) {
        for (std::size_t l = 0; l < links.size(); ++l) {
          const int li = static_cast<int>(l);
          if (li == at.link || std::find(ee.begin(), ee.end(), li) != ee.end()) continue;
          if (CollideSets(shapes, links[l]) && sink(self_part, Part{Part::Kind::kLink, r, li})) return true;
        }
      }
    }
  }
  return false;
}

void CheckObjectIndex(const SceneModel& scene, int object) {
  IMAP_CHECK_ARG(object >= 0 && object < static_cast<int>(scene.objects().size()),
                 fmt::format("object index {} out of range [0, {})", object, scene.objects().size()));
}

}  // namespace

SceneState::SceneState(const SceneModel& scene) {
  for (const Body& b : scene.objects()) X_WO.push_back(b.X_WB);
  for (const RobotInstance& r : scene.robots()) q.push_back(r.q_start);
}

void Attach(const SceneModel& scene, SceneState& state, int object, int robot, const std::string& link,
            const Eigen::Isometry3d& X_LO) {
  CheckObjectIndex(scene, object);
  IMAP_CHECK_ARG(robot >= 0 && robot < static_cast<int>(scene.robots().size()),
                 fmt::format("Attach: robot index {} out of range", robot));
  for (const Attachment& a : state.attachments) {
    IMAP_CHECK_ARG(a.object != object, fmt::format("Attach: object '{}' is already attached",
                                                   scene.objects()[static_cast<std::size_t>(object)].name));
  }
  const robot::RobotModel& m = scene.robots()[static_cast<std::size_t>(robot)].model();
  state.attachments.push_back({object, robot, m.GetLink(link, "Attach link"), X_LO});
}

void AttachInPlace(const SceneModel& scene, SceneState& state, int object, int robot, const std::string& link) {
  CheckObjectIndex(scene, object);
  IMAP_CHECK_ARG(robot >= 0 && robot < static_cast<int>(scene.robots().size()),
                 fmt::format("AttachInPlace: robot index {} out of range", robot));
  const RobotInstance& inst = scene.robots()[static_cast<std::size_t>(robot)];
  robot::RobotData rd(inst.model());
  robot::CalcForwardKinematics(inst.model(), state.q[static_cast<std::size_t>(robot)], rd, inst.X_WM);
  const int l = inst.model().GetLink(link, "AttachInPlace link");
  const Eigen::Isometry3d X_WO = CalcObjectPose(scene, state, object);
  Attach(scene, state, object, robot, link, rd.X_WL[static_cast<std::size_t>(l)].inverse() * X_WO);
}

Eigen::Isometry3d CalcObjectPose(const SceneModel& scene, const SceneState& state, int object) {
  CheckObjectIndex(scene, object);
  for (const Attachment& a : state.attachments) {
    if (a.object != object) continue;
    const RobotInstance& inst = scene.robots()[static_cast<std::size_t>(a.robot)];
    robot::RobotData rd(inst.model());
    robot::CalcForwardKinematics(inst.model(), state.q[static_cast<std::size_t>(a.robot)], rd, inst.X_WM);
    return rd.X_WL[static_cast<std::size_t>(a.link)] * a.X_LO;
  }
  return state.X_WO[static_cast<std::size_t>(object)];
}

void Detach(const SceneModel& scene, SceneState& state, int object) {
  CheckObjectIndex(scene, object);
  const auto it = std::find_if(state.attachments.begin(), state.attachments.end(),
                               [&](const Attachment& a) { return a.object == object; });
  IMAP_CHECK_ARG(it != state.attachments.end(), fmt::format("Detach: object '{}' is not attached",
                                                            scene.objects()[static_cast<std::size_t>(object)].name));
  state.X_WO[static_cast<std::size_t>(object)] = CalcObjectPose(scene, state, object);
  state.attachments.erase(it);
}

CollisionData::CollisionData(const SceneModel& scene) : impl_(std::make_unique<Impl>()) {
  for (const RobotInstance& r : scene.robots()) {
    robot_data_.emplace_back(r.model());
    auto& links = impl_->links.emplace_back();
    for (const auto& geoms : r.collision->link_geometry) {
      auto& shapes = links.emplace_back();
      for (const PlacedGeometry& g : geoms) shapes.emplace_back(std::const_pointer_cast<fcl::CollisionGeometryd>(g.geometry));
    }
    std::vector<int> ee;
    for (const std::string& n : r.model().description().end_effector.links) ee.push_back(*r.model().FindLink(n));
    impl_->ee_links.push_back(std::move(ee));
  }
  impl_->robot_aabb.resize(scene.robots().size());
  for (const auto& links : impl_->links) impl_->link_aabb.emplace_back(links.size());
  for (const Body& b : scene.objects()) {
    auto& shapes = impl_->objects.emplace_back();
    for (const PlacedGeometry& g : b.shapes) shapes.emplace_back(std::const_pointer_cast<fcl::CollisionGeometryd>(g.geometry));
  }
  impl_->object_aabb.resize(scene.objects().size());
  impl_->object_owner.assign(scene.objects().size(), -1);
  impl_->posed_q.resize(scene.robots().size());
  impl_->posed.assign(scene.robots().size(), false);
  std::vector<fcl::CollisionObjectd*> env;
  scene.environment_manager().getObjects(env);
  // The manager's order is not deterministic: by body, then box.
  auto key = [](const Object* o) {
    const fcl::AABBd& b = o->getAABB();
    return std::make_tuple(SceneModel::EnvironmentBodyOf(*o), b.min_[0], b.min_[1], b.min_[2], b.max_[0], b.max_[1],
                           b.max_[2]);
  };
  std::sort(env.begin(), env.end(), [&](const Object* a, const Object* b) { return key(a) < key(b); });
  for (const Object* o : env) {
    impl_->env_all.push_back(static_cast<int>(impl_->env.size()));
    impl_->env.push_back(o);
    impl_->env_aabb.push_back(o->getAABB());
  }
}

CollisionData::~CollisionData() = default;

bool IsInCollision(const SceneModel& scene, const SceneState& state, int robot, const Eigen::VectorXd& q,
                   CollisionData& data, const CollisionFilter& filter) {
  return Run(scene, state, robot, q, data, filter, true, [](const Part&, const Part&) { return true; });
}

std::vector<CollisionPair> FindCollisions(const SceneModel& scene, const SceneState& state, int robot,
                                          const Eigen::VectorXd& q, CollisionData& data, const CollisionFilter& filter,
                                          int max_pairs) {
  std::vector<CollisionPair> out;
  Run(scene, state, robot, q, data, filter, false, [&](const Part& a, const Part& b) {
    CollisionPair p{Name(scene, a), Name(scene, b)};
    for (const CollisionPair& e : out) {
      if (e.a == p.a && e.b == p.b) return false;  // another shape of the same two parts
    }
    out.push_back(std::move(p));
    return static_cast<int>(out.size()) >= max_pairs;
  });
  return out;
}

namespace {

struct EnvDistance {
  const Object* query = nullptr;
  double best = std::numeric_limits<double>::infinity();
  int body = -1;
  Eigen::Vector3d p_query = Eigen::Vector3d::Zero(), p_env = Eigen::Vector3d::Zero();
};

void Distance(const Object& a, const Object& b, double& best, Eigen::Vector3d& pa, Eigen::Vector3d& pb, bool& better) {
  fcl::DistanceRequestd request(true);
  fcl::DistanceResultd result;
  fcl::distance(&a, &b, request, result);
  better = result.min_distance < best;
  if (better) {
    best = result.min_distance;
    pa = result.nearest_points[0];
    pb = result.nearest_points[1];
  }
}

/// Lower bound of the distance between two boxes [m].
double AabbDistance(const fcl::AABBd& a, const fcl::AABBd& b) {
  const Eigen::Vector3d gap = (a.min_ - b.max_).cwiseMax(b.min_ - a.max_).cwiseMax(0.0);
  return gap.norm();
}

bool EnvDistanceCallback(Object* o1, Object* o2, void* cdata, double& dist) {
  auto* q = static_cast<EnvDistance*>(cdata);
  const bool first_is_query = o1 == q->query;
  const Object& env = first_is_query ? *o2 : *o1;
  bool better = false;
  Eigen::Vector3d pq, pe;
  Distance(*q->query, env, q->best, pq, pe, better);
  if (better) {
    q->body = SceneModel::EnvironmentBodyOf(env);
    q->p_query = pq;
    q->p_env = pe;
  }
  dist = q->best;
  return q->best <= 0.0;
}

}  // namespace

Clearance CalcClearance(const SceneModel& scene, const SceneState& state, int robot, const Eigen::VectorXd& q,
                        CollisionData& data, const CollisionFilter& filter) {
  Clearance c;
  // Pose everything (the sink never fires with every check disabled).
  CollisionFilter none;
  none.self = none.environment = none.objects = none.other_robots = none.attached = false;
  Run(scene, state, robot, q, data, none, true, [](const Part&, const Part&) { return true; });
  CollisionData::Impl& impl = data.impl();
  auto consider = [&](const std::vector<Object>& shapes, const Part& self_part, int skip_object) {
    for (const Object& s : shapes) {
      if (filter.environment) {
        EnvDistance ed;
        ed.query = &s;
        ed.best = c.distance;
        scene.environment_manager().distance(const_cast<Object*>(&s), &ed, EnvDistanceCallback);
        if (ed.body >= 0 && ed.best < c.distance) {
          c.distance = ed.best;
          c.robot_part = Name(scene, self_part);
          c.obstacle = Name(scene, Part{Part::Kind::kEnvironment, ed.body, 0});
          c.p_W_robot = ed.p_query;
          c.p_W_obstacle = ed.p_env;
        }
      }
      auto versus = [&](const std::vector<Object>& other, const Part& other_part) {
        for (const Object& o : other) {
          if (AabbDistance(s.getAABB(), o.getAABB()) >= c.distance) continue;  // cannot beat the best
          bool better = false;
          Distance(s, o, c.distance, c.p_W_robot, c.p_W_obstacle, better);
          if (better) {
            c.robot_part = Name(scene, self_part);
            c.obstacle = Name(scene, other_part);
          }
        }
      };
      if (filter.objects) {
        for (std::size_t o = 0; o < scene.objects().size(); ++o) {
          const int owner = impl.object_owner[o];
          if (static_cast<int>(o) == skip_object ||
              (owner >= 0 && state.attachments[static_cast<std::size_t>(owner)].robot == robot)) {
            continue;
          }
          versus(impl.objects[o], Part{Part::Kind::kObject, static_cast<int>(o), 0});
        }
      }
      if (filter.other_robots) {
        for (int o = 0; o < static_cast<int>(scene.robots().size()); ++o) {
          if (o == robot) continue;
          const auto& other = impl.links[static_cast<std::size_t>(o)];
          for (std::size_t l = 0; l < other.size(); ++l) versus(other[l], Part{Part::Kind::kLink, o, static_cast<int>(l)});
        }
      }
    }
  };
  const auto& links = impl.links[static_cast<std::size_t>(robot)];
  for (std::size_t l = 0; l < links.size(); ++l) consider(links[l], Part{Part::Kind::kLink, robot, static_cast<int>(l)}, -1);
  if (filter.attached) {
    for (const Attachment& at : state.attachments) {
      if (at.robot == robot) {
        consider(impl.objects[static_cast<std::size_t>(at.object)], Part{Part::Kind::kObject, at.object, 0}, at.object);
      }
    }
  }
  return c;
}

bool IsObjectInCollision(const SceneModel& scene, const SceneState& state, int object, const Eigen::Isometry3d& X_WO,
                         CollisionData& data, int ignore_body) {
  CheckObjectIndex(scene, object);
  for (int r = 0; r < static_cast<int>(scene.robots().size()); ++r) PoseRobot(scene, data, r, state.q[static_cast<std::size_t>(r)]);
  PoseObjects(scene, state, data);
  CollisionData::Impl& impl = data.impl();
  std::vector<Object>& shapes = impl.objects[static_cast<std::size_t>(object)];
  fcl::AABBd box;
  PlaceShapes(shapes, scene.objects()[static_cast<std::size_t>(object)].shapes, X_WO, box);
  for (Object& s : shapes) {
    std::vector<int> bodies;
    EnvQuery eq;
    eq.query = &s;
    eq.stop_at_first = false;
    eq.bodies = &bodies;
    scene.environment_manager().collide(&s, &eq, EnvCallback);
    for (int b : bodies) {
      if (b != ignore_body) return true;
    }
  }
  for (std::size_t o = 0; o < scene.objects().size(); ++o) {
    if (static_cast<int>(o) != object && Overlap(box, impl.object_aabb[o]) && CollideSets(shapes, impl.objects[o])) return true;
  }
  for (std::size_t r = 0; r < scene.robots().size(); ++r) {
    if (!Overlap(box, impl.robot_aabb[r])) continue;
    for (const auto& link : impl.links[r]) {
      if (CollideSets(shapes, link)) return true;
    }
  }
  return false;
}

}  // namespace imap::scene
