#include "core/scene/collision_checker.h"

#include <fcl/broadphase/broadphase_dynamic_AABB_tree.h>
#include <fcl/geometry/shape/box.h>
#include <fcl/geometry/shape/sphere.h>
#include <fcl/narrowphase/collision.h>
#include <fcl/narrowphase/collision_object.h>
#include <fcl/narrowphase/distance.h>
#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <array>
#include <cstdint>
#include <cstring>
#include <optional>
#include <tuple>
#include <typeinfo>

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
  // Where each link's and object's shapes were last placed (placed_* valid): a query whose
  // FK gives a link bit for bit the same pose leaves its shapes as they are (placement is a
  // pure function of the pose, so nothing changes but the time), e.g. all but the fingers
  // while they close, all but the arm between a base test and the arm IK's checks.
  std::vector<std::vector<Eigen::Isometry3d>> link_X_WL;  // [robot][link]
  std::vector<std::vector<char>> link_placed;             // [robot][link]
  std::vector<Eigen::Isometry3d> object_X_WO;             // [object]
  std::vector<char> object_placed;                        // [object]
  // Links placed at the robot's posed configuration (a query with CollisionFilter::links places
  // only the links it tests and their self-pair partners), and whether that is all of them.
  std::vector<std::vector<char>> link_current;            // [robot][link]
  std::vector<char> all_current;                          // [robot]
  std::vector<char> need;                                 // scratch: links a query needs placed
  std::vector<char> tested;                               // scratch: links a query tests
  // What the last forward kinematics of a robot's RobotData was computed from, so the next
  // recomputes only the joints whose value or parent pose changed (see UpdateKinematics).
  struct FkMemo {
    bool valid = false;
    bool supported = true;               // every joint fixed, revolute, continuous or prismatic
    std::array<double, 3> base{};        // q[0..2] of a mobile base
    std::vector<double> value;           // [joint]: value the joint's child pose was computed at
    std::vector<Eigen::Matrix3d> R_JC;   // [joint]: revolute rotation at that value
    std::vector<char> moved;             // [link]: scratch
  };
  std::vector<FkMemo> fk;                                 // [robot]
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
  // Every BVH made by MakeMeshGeometry is exactly a MeshGeometry: typeid is one comparison,
  // dynamic_cast a library call per shape pair.
  if (typeid(*g) != typeid(MeshGeometry)) return std::nullopt;
  const auto* mesh = static_cast<const MeshGeometry*>(g);
  const Eigen::Isometry3d X_MP = mesh_object.getTransform().inverse(Eigen::Isometry) * other.getTransform();
  if (t == fcl::GEOM_SPHERE) {
    const auto& sphere = static_cast<const fcl::Sphered&>(*other.collisionGeometry());
    return mesh->collider().HitsSphere(X_MP.translation(), sphere.radius);
  }
  const auto& box = static_cast<const fcl::Boxd&>(*other.collisionGeometry());
  return mesh->collider().HitsBox(X_MP, 0.5 * box.side);
}

/// Whether two boxes intersect (touching counts), by the separating-axis test on their 15
/// candidate axes (Gottschalk et al., "OBBTree", 1996: the 3 + 3 face normals and the 9 edge-edge
/// cross products). |R| is padded by 10 eps of the larger extent (at least 1), as FCL pads it, so
/// that nearly parallel edges, whose cross product is a rounding artefact, never separate. FCL's
/// own box-box test then computes contact points we never use (~4k instructions and an
/// allocation per colliding pair); FCL stays the oracle (collision_checker_test compares the
/// two on jido's base boxes across the scene). side*: full extents; R*, T*: box frames in W.
template <typename DerivedA, typename DerivedB>
bool CollideBoxes(const Eigen::Vector3d& side1, const Eigen::MatrixBase<DerivedA>& R1,
                  const Eigen::MatrixBase<DerivedB>& T1, const Eigen::Vector3d& side2,
                  const Eigen::MatrixBase<DerivedA>& R2, const Eigen::MatrixBase<DerivedB>& T2) {
  const Eigen::Vector3d a = 0.5 * side1, b = 0.5 * side2;  // half extents
  const Eigen::Matrix3d R = R1.transpose() * R2;             // box 2's axes in box 1's frame
  const Eigen::Vector3d t = R1.transpose() * (T2 - T1);      // box 2's centre in box 1's frame
  Eigen::Matrix3d abs_r = R.cwiseAbs();
  for (int i = 0; i < 3; ++i) {  // box 1's face normals
    if (std::abs(t[i]) > a[i] + abs_r.row(i).dot(b)) return false;
  }
  for (int j = 0; j < 3; ++j) {  // box 2's face normals
    if (std::abs(R.col(j).dot(t)) > b[j] + abs_r.col(j).dot(a)) return false;
  }
  abs_r.array() += std::max({a.maxCoeff(), b.maxCoeff(), 1.0}) * 10.0 * std::numeric_limits<double>::epsilon();
  for (int i = 0; i < 3; ++i) {  // edge i of box 1 x edge j of box 2
    const int i1 = (i + 1) % 3, i2 = (i + 2) % 3;
    for (int j = 0; j < 3; ++j) {
      const int j1 = (j + 1) % 3, j2 = (j + 2) % 3;
      const double dist = std::abs(t[i2] * R(i1, j) - t[i1] * R(i2, j));
      const double reach = a[i1] * abs_r(i2, j) + a[i2] * abs_r(i1, j) + b[j1] * abs_r(i, j2) + b[j2] * abs_r(i, j1);
      if (dist > reach) return false;
    }
  }
  return true;
}

bool Collide(const Object& a, const Object& b) {
  if (!Overlap(Box(a), Box(b))) return false;
  if (const std::optional<bool> hit = CollideMeshPrimitive(a, b)) return *hit;
  if (const std::optional<bool> hit = CollideMeshPrimitive(b, a)) return *hit;
  if (a.collisionGeometry()->getNodeType() == fcl::GEOM_BOX && b.collisionGeometry()->getNodeType() == fcl::GEOM_BOX) {
    const Eigen::Isometry3d& X_WA = a.getTransform();
    const Eigen::Isometry3d& X_WB = b.getTransform();
    return CollideBoxes(static_cast<const fcl::Boxd&>(*a.collisionGeometry()).side, X_WA.linear(), X_WA.translation(),
                        static_cast<const fcl::Boxd&>(*b.collisionGeometry()).side, X_WB.linear(), X_WB.translation());
  }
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

/// Bit-for-bit equal poses (not ==, which takes -0.0 for 0.0); the rotation and translation
/// columns only (an isometry's last row is constant).
inline bool SamePose(const Eigen::Isometry3d& a, const Eigen::Isometry3d& b) {
  bool same = true;
  for (int k = 0; k < 16; ++k) {
    if ((k & 3) == 3) continue;
    std::uint64_t x, y;
    std::memcpy(&x, a.data() + k, sizeof x);
    std::memcpy(&y, b.data() + k, sizeof y);
    same &= x == y;
  }
  return same;
}

/// Bit-for-bit equal doubles.
inline bool SameBits(double a, double b) {
  std::uint64_t x, y;
  std::memcpy(&x, &a, sizeof x);
  std::memcpy(&y, &b, sizeof y);
  return x == y;
}

/// robot::CalcForwardKinematics(model, q, rd, X_WM), bit for bit, recomputing only what changed
/// since the memo's last call (memo.moved: the links whose pose was recomputed): a joint's child pose when its value or its parent link's pose
/// changed, a revolute joint's rotation (sine, cosine) only when its value changed. The
/// per-joint arithmetic is kinematics.cpp's, expression for expression (collision_checker_test
/// compares the two on random configuration sequences). Robots with planar or floating joints
/// take the full computation.
void UpdateKinematics(const robot::RobotModel& model, const Eigen::VectorXd& q, robot::RobotData& rd,
                      const Eigen::Isometry3d& X_WM, CollisionData::Impl::FkMemo& memo) {
  const std::vector<robot::Joint>& joints = model.joints();
  if (memo.value.empty() && !joints.empty()) {
    memo.value.resize(joints.size());
    memo.R_JC.resize(joints.size(), Eigen::Matrix3d::Identity());
    memo.moved.resize(static_cast<std::size_t>(model.num_links()));
    for (const robot::Joint& j : joints) {
      memo.supported = memo.supported && (j.type == robot::JointType::kFixed || j.type == robot::JointType::kRevolute ||
                                          j.type == robot::JointType::kContinuous ||
                                          j.type == robot::JointType::kPrismatic);
    }
  }
  if (!memo.supported) {
    robot::CalcForwardKinematics(model, q, rd, X_WM);
    std::fill(memo.moved.begin(), memo.moved.end(), 1);
    return;
  }
  const bool all = !memo.valid || !SamePose(rd.X_WM, X_WM);
  std::fill(memo.moved.begin(), memo.moved.end(), 0);
  const bool mobile = model.num_base_q() == 3;
  if (all || (mobile && !(SameBits(memo.base[0], q[0]) && SameBits(memo.base[1], q[1]) && SameBits(memo.base[2], q[2])))) {
    rd.X_WM = X_WM;
    rd.X_WL[0] = mobile ? X_WM * robot::PlanarPose(q[0], q[1], q[2]) : X_WM;
    if (mobile) memo.base = {q[0], q[1], q[2]};
    memo.moved[0] = 1;
  }
  for (std::size_t j = 0; j < joints.size(); ++j) {
    const robot::Joint& joint = joints[j];
    double value = 0.0;
    if (joint.q_index >= 0) value = q[joint.q_index];
    if (joint.mimic_q_index >= 0) value = joint.mimic_multiplier * q[joint.mimic_q_index] + joint.mimic_offset;
    const bool value_changed = all || !SameBits(value, memo.value[j]);
    const bool parent_moved = memo.moved[static_cast<std::size_t>(joint.parent_link)] != 0;
    if (!value_changed && !parent_moved) continue;
    Eigen::Isometry3d& X_WJ = rd.X_WJ[j];
    if (parent_moved) X_WJ = rd.X_WL[static_cast<std::size_t>(joint.parent_link)] * joint.X_PJ;
    Eigen::Isometry3d& X_WC = rd.X_WL[static_cast<std::size_t>(joint.child_link)];
    rd.joint_value[j] = value;
    memo.value[j] = value;
    switch (joint.type) {
      case robot::JointType::kFixed:
        X_WC = X_WJ;
        break;
      case robot::JointType::kRevolute:
      case robot::JointType::kContinuous:
        if (value_changed) memo.R_JC[j] = Eigen::AngleAxisd(value, joint.axis_J).toRotationMatrix();
        X_WC.translation() = X_WJ.translation();
        X_WC.linear() = X_WJ.linear() * memo.R_JC[j];
        break;
      case robot::JointType::kPrismatic:
        X_WC.linear() = X_WJ.linear();
        X_WC.translation() = X_WJ.translation() + X_WJ.linear() * (joint.axis_J * value);
        break;
      default:
        IMAP_DEMAND(false);  // ruled out by memo.supported
    }
    memo.moved[static_cast<std::size_t>(joint.child_link)] = 1;
  }
  memo.valid = true;
}

/// FK of robot r at q (unless q is the configuration it was last posed at) and the shapes of
/// the links `need` selects (null: all) placed at their poses; shapes already placed at the same
/// pose are left alone. The robot's AABB is the union of the boxes of the links placed at q:
/// all of them after a call with `need` null.
void PoseRobot(const SceneModel& scene, CollisionData& data, int r, const Eigen::VectorXd& q,
               const std::vector<char>* need = nullptr) {
  const RobotInstance& inst = scene.robots()[static_cast<std::size_t>(r)];
  CollisionData::Impl& impl = data.impl();
  const std::size_t ri = static_cast<std::size_t>(r);
  robot::RobotData& rd = data.robot_data(r);
  std::vector<char>& current = impl.link_current[ri];
  bool reposed = false;
  if (!impl.posed[ri] || impl.posed_q[ri] != q) {  // other robots rarely move between queries
    UpdateKinematics(inst.model(), q, rd, inst.X_WM, impl.fk[ri]);
    impl.posed_q[ri] = q;
    impl.posed[ri] = true;
    const std::vector<char>& moved = impl.fk[ri].moved;
    for (std::size_t l = 0; l < current.size(); ++l) {
      if (moved[l]) current[l] = 0;
    }
    impl.all_current[ri] = 0;
    reposed = true;
  }
  if (impl.all_current[ri]) return;
  auto& links = impl.links[ri];
  bool added = false, all = true;
  for (std::size_t l = 0; l < links.size(); ++l) {
    if (links[l].empty() || current[l]) continue;
    if (need != nullptr && !(*need)[l]) {
      all = false;
      continue;
    }
    if (!impl.link_placed[ri][l] || !SamePose(impl.link_X_WL[ri][l], rd.X_WL[l])) {
      PlaceShapes(links[l], inst.collision->link_geometry[l], rd.X_WL[l], impl.link_aabb[ri][l]);
      impl.link_X_WL[ri][l] = rd.X_WL[l];
      impl.link_placed[ri][l] = 1;
    }
    current[l] = 1;
    added = true;
  }
  impl.all_current[ri] = all ? 1 : 0;
  if (!added && !reposed) return;
  bool first = true;
  fcl::AABBd& total = impl.robot_aabb[ri];
  for (std::size_t l = 0; l < links.size(); ++l) {
    if (!current[l]) continue;
    if (first) {
      total = impl.link_aabb[ri][l];
      first = false;
    } else {
      Merge(total, impl.link_aabb[ri][l]);
    }
  }
}

/// Places every movable object at its current pose (attached ones follow their link; their
/// robots must have been posed).
void PoseObjects(const SceneModel& scene, const SceneState& state, CollisionData& data) {
  CollisionData::Impl& impl = data.impl();
  std::fill(impl.object_owner.begin(), impl.object_owner.end(), -1);
  // Nothing attached and every object placed at its state pose already (the usual case: one
  // memcmp instead of a pose comparison per object).
  if (state.attachments.empty() && !state.X_WO.empty() &&
      std::all_of(impl.object_placed.begin(), impl.object_placed.end(), [](char c) { return c != 0; }) &&
      std::memcmp(state.X_WO.data(), impl.object_X_WO.data(), state.X_WO.size() * sizeof(Eigen::Isometry3d)) == 0) {
    return;
  }
  for (std::size_t a = 0; a < state.attachments.size(); ++a) {
    impl.object_owner[static_cast<std::size_t>(state.attachments[a].object)] = static_cast<int>(a);
  }
  auto place = [&](std::size_t o, const Eigen::Isometry3d& X_WO) {
    if (impl.object_placed[o] && SamePose(impl.object_X_WO[o], X_WO)) return;
    PlaceShapes(impl.objects[o], scene.objects()[o].shapes, X_WO, impl.object_aabb[o]);
    impl.object_X_WO[o] = X_WO;
    impl.object_placed[o] = 1;
  };
  for (std::size_t o = 0; o < scene.objects().size(); ++o) {
    if (const int a = impl.object_owner[o]; a >= 0) {
      const Attachment& at = state.attachments[static_cast<std::size_t>(a)];
      place(o, data.robot_data(at.robot).X_WL[static_cast<std::size_t>(at.link)] * at.X_LO);
    } else {
      place(o, state.X_WO[o]);
    }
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
  const auto& links = impl.links[static_cast<std::size_t>(r)];
  const auto& link_boxes = impl.link_aabb[static_cast<std::size_t>(r)];
  // The links filter.links selects, as a mask (scratch sized once per robot size: no allocation
  // after the first query).
  if (!filter.links.empty()) {
    impl.tested.assign(links.size(), 0);
    for (const int l : filter.links) {
      if (l >= 0 && l < static_cast<int>(links.size())) impl.tested[static_cast<std::size_t>(l)] = 1;
    }
  }
  auto tested = [&](int l) { return filter.links.empty() || impl.tested[static_cast<std::size_t>(l)] != 0; };
  // With a link filter only the tested links and their self-pair partners need their shapes
  // placed (attached objects against our own links need them all).
  const std::vector<char>* need = nullptr;
  const bool attached_vs_self =
      filter.attached && filter.self &&
      std::any_of(state.attachments.begin(), state.attachments.end(), [&](const Attachment& a) { return a.robot == r; });
  if (!filter.links.empty() && !attached_vs_self) {
    impl.need = impl.tested;
    if (filter.self) {
      for (const auto& [a, b] : inst.collision->self_pairs) {
        if (tested(a) || tested(b)) impl.need[static_cast<std::size_t>(a)] = impl.need[static_cast<std::size_t>(b)] = 1;
      }
    }
    need = &impl.need;
  }
  PoseRobot(scene, data, r, q, need);
  for (int o = 0; o < static_cast<int>(scene.robots().size()); ++o) {
    if (o != r) PoseRobot(scene, data, o, state.q[static_cast<std::size_t>(o)]);
  }
  PoseObjects(scene, state, data);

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
  for (const auto& links : impl_->links) {
    impl_->link_X_WL.emplace_back(links.size(), Eigen::Isometry3d::Identity());
    impl_->link_placed.emplace_back(links.size(), 0);
    impl_->link_current.emplace_back(links.size(), 0);
  }
  impl_->fk.resize(scene.robots().size());
  impl_->all_current.assign(scene.robots().size(), 0);
  impl_->object_X_WO.assign(scene.objects().size(), Eigen::Isometry3d::Identity());
  impl_->object_placed.assign(scene.objects().size(), 0);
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
  impl.object_placed[static_cast<std::size_t>(object)] = 0;  // moved from its state pose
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
