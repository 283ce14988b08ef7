#include "core/grasp/hand_body.h"

#include <fcl/narrowphase/collision.h>
#include <fcl/narrowphase/distance.h>
#include <fcl/geometry/bvh/BVH_model.h>
#include <fcl/math/bv/OBBRSS.h>
#include <fcl/geometry/shape/box.h>
#include <fcl/geometry/shape/capsule.h>
#include <fcl/geometry/shape/sphere.h>

#include <limits>

#include "core/common/check.h"
#include "core/geometry/mesh_collider.h"

namespace imap::grasp {

using Eigen::Isometry3d;
using Eigen::Vector3d;

void HandBody::Add(const HandPrimitive& p) {
  IMAP_DEMAND(count < kMaxPrimitives);
  primitives[count++] = p;
}

namespace {

HandPrimitive Sphere(const Vector3d& c, double r, bool tip) {
  HandPrimitive p;
  p.kind = HandPrimitive::Kind::kSphere;
  p.X_OP.translation() = c;
  p.radius = r;
  p.is_fingertip = tip;
  return p;
}

/// Capsule from a to b (its centre between them, Z_P along b - a).
HandPrimitive Capsule(const Vector3d& a, const Vector3d& b, double r) {
  HandPrimitive p;
  p.kind = HandPrimitive::Kind::kCapsule;
  const Vector3d d = b - a;
  p.length = d.norm();
  p.X_OP.linear() = Eigen::Quaterniond::FromTwoVectors(Vector3d::UnitZ(),
                                                       p.length > 0 ? Vector3d(d / p.length) : Vector3d::UnitZ())
                        .toRotationMatrix();
  p.X_OP.translation() = 0.5 * (a + b);
  p.radius = r;
  return p;
}

HandPrimitive Box(const Isometry3d& X_OP, const Vector3d& size) {
  HandPrimitive p;
  p.kind = HandPrimitive::Kind::kBox;
  p.X_OP = X_OP;
  p.size = size;
  return p;
}

/// Adds hand shape `s` posed at X_OS.
void AddShape(const HandShape& s, const Isometry3d& X_OS, HandBody& out) {
  switch (s.kind) {
    case HandShape::Kind::kSphere: out.Add(Sphere(X_OS.translation(), s.radius, false)); break;
    case HandShape::Kind::kCapsule: {
      const Vector3d half = 0.5 * s.length * X_OS.linear().col(2);
      out.Add(Capsule(X_OS.translation() - half, X_OS.translation() + half, s.radius));
      break;
    }
    case HandShape::Kind::kBox: out.Add(Box(X_OS, s.size)); break;
  }
}

}  // namespace

void BuildGripper3Body(const Gripper3Model& hand, const Gripper3BodyModel& body,
                       const Gripper3Contacts& grasp, HandBody& out) {
  out.count = 0;
  if (!body.shapes.empty()) {
    // A robot's gripper: its own shapes, each finger's placed by its planned tips.
    for (int i = 0; i < 3; ++i) out.Add(Sphere(grasp.tips[i], hand.tip_radius, true));
    Isometry3d X_OA = Isometry3d::Identity();
    X_OA.linear() = grasp.X_OG.linear() * Gripper3ToolAxesInGrasp();
    for (const HandShape& s : body.shapes) {
      X_OA.translation() = s.finger == 0   ? Vector3d(0.5 * (grasp.tips[0] + grasp.tips[1]))
                           : s.finger == 2 ? grasp.tips[2]
                                           : grasp.X_OG.translation();
      AddShape(s, X_OA * s.X_HS_open, out);
    }
    return;
  }
  const Eigen::Matrix3d R = grasp.X_OG.linear();
  const Vector3d x = R.col(0), z = R.col(2);
  const Vector3d back = -body.finger_length * z;
  for (int i = 0; i < 3; ++i) {
    out.Add(Sphere(grasp.tips[i], hand.tip_radius, true));
    // The finger links run from a little behind the tip back to the palm.
    const Vector3d start = grasp.tips[i] - (hand.tip_radius + body.finger_radius) * z;
    out.Add(Capsule(start, grasp.tips[i] + back, body.finger_radius));
  }
  // Palm: spans both fingers along X, the double finger along Y, behind the fingers.
  const Vector3d mid12 = 0.5 * (grasp.tips[0] + grasp.tips[1]);
  const Vector3d centre = 0.5 * (mid12 + grasp.tips[2]) + back - 0.5 * body.palm_thickness * z;
  Isometry3d X_OP = Isometry3d::Identity();
  X_OP.linear() = R;
  X_OP.translation() = centre;
  const double sx = std::max(body.palm_size_x, std::abs((mid12 - grasp.tips[2]).dot(x)) + 2 * body.finger_radius);
  const double sy = std::max(body.palm_size_y, hand.tip_spacing + 2 * hand.tip_radius);
  out.Add(Box(X_OP, Vector3d(sx, sy, body.palm_thickness)));
}

void BuildMultiFingerBody(const MultiFingerHandModel& hand, const MultiFingerContacts& grasp,
                          double palm_size, double palm_thickness, HandBody& out) {
  out.count = 0;
  if (!hand.shapes.empty()) {
    // A hand fitted to a robot: the robot's own shapes where its kinematics put them.
    for (const HandShape& s : hand.shapes) {
      const double theta = s.finger >= 0 ? grasp.theta[static_cast<std::size_t>(s.finger)] : 0.0;
      AddShape(s, grasp.X_OH * CalcHandShapePose(hand, s, theta, grasp.spread), out);
    }
    for (int i = 0; i < grasp.num_fingers; ++i) {
      out.Add(Sphere(grasp.tips[static_cast<std::size_t>(i)], hand.fingers[static_cast<std::size_t>(i)].tip_radius, true));
    }
    return;
  }
  for (int i = 0; i < grasp.num_fingers; ++i) {
    const CoupledFinger& f = hand.fingers[i];
    // Joint positions along the chain at the contact angle.
    Vector3d p, d;
    CalcFingerBase(f, grasp.spread, p, d);
    for (int k = 0; k < f.num_links; ++k) {
      const double phi = f.offset[k] + f.gain[k] * grasp.theta[i];
      Vector3d q = p + f.length[k] * (std::sin(phi) * d + std::cos(phi) * Vector3d::UnitZ());
      Vector3d end = q;
      if (k == f.num_links - 1) {
        // Stop the last link short of the tip sphere, which is checked on its own.
        const Vector3d dir = (q - p).normalized();
        end = q - (f.tip_radius) * dir;
      }
      out.Add(Capsule(grasp.X_OH * p, grasp.X_OH * end, 0.8 * f.tip_radius));
      p = q;
    }
    out.Add(Sphere(grasp.tips[i], f.tip_radius, true));
  }
  Isometry3d X_HP = Isometry3d::Identity();
  X_HP.translation() = Vector3d(0, 0, -0.5 * palm_thickness);
  out.Add(Box(grasp.X_OH * X_HP, Vector3d(palm_size, palm_size, palm_thickness)));
}

struct GraspCollisionWorld::Impl {
  // Collision queries use our MeshCollider (exact primitive-triangle tests on a box tree; FCL's
  // mesh-shape collision is its oracle in tests/core/geometry/mesh_collider_test.cpp and costs
  // 10-30x more near contact, where every fingertip is). Distance queries need RSS-type volumes:
  // the obstacles keep an FCL OBBRSS tree for ObstacleClearance.
  using DistanceBvh = fcl::BVHModel<fcl::OBBRSSd>;
  /// A mesh with its trees and its bounding box in O, for a cheap rejection first.
  struct Body {
    std::shared_ptr<const geometry::MeshCollider> collider;
    std::shared_ptr<DistanceBvh> distance;
    Eigen::AlignedBox3d box_O;
  };
  Body object;
  geometry::Mesh object_mesh;  ///< for HasObject
  std::vector<Body> obstacles;

  static std::shared_ptr<DistanceBvh> MakeBvh(const geometry::Mesh& mesh) {
    auto bvh = std::make_shared<DistanceBvh>();
    std::vector<fcl::Vector3d> v(mesh.vertices.begin(), mesh.vertices.end());
    std::vector<fcl::Triangle> t;
    t.reserve(mesh.triangles.size());
    for (const auto& tri : mesh.triangles) t.emplace_back(tri[0], tri[1], tri[2]);
    bvh->beginModel(static_cast<int>(t.size()), static_cast<int>(v.size()));
    bvh->addSubModel(v, t);
    bvh->endModel();
    return bvh;
  }

  static Body MakeBody(const geometry::Mesh& mesh, bool with_distance) {
    Body b;
    b.collider = std::make_shared<const geometry::MeshCollider>(mesh);
    if (with_distance) b.distance = MakeBvh(mesh);
    for (const Vector3d& v : mesh.vertices) b.box_O.extend(v);
    // Pad by a relative 1e-9 so that rounding in the primitive's box can never cull a touch.
    const double pad = 1e-9 * (1.0 + b.box_O.diagonal().norm() + b.box_O.center().norm());
    b.box_O.min().array() -= pad;
    b.box_O.max().array() += pad;
    return b;
  }
};

GraspCollisionWorld::GraspCollisionWorld(const geometry::Mesh& object,
                                         const std::vector<geometry::Mesh>& obstacles)
    : impl_(std::make_unique<Impl>()) {
  IMAP_CHECK_ARG(!object.empty(), "object mesh is empty");
  impl_->object = Impl::MakeBody(object, false);
  impl_->object_mesh = object;
  for (const auto& o : obstacles) {
    if (!o.empty()) impl_->obstacles.push_back(Impl::MakeBody(o, true));
  }
}

GraspCollisionWorld::~GraspCollisionWorld() = default;

bool GraspCollisionWorld::HasObject(const geometry::Mesh& mesh) const {
  const geometry::Mesh& m = impl_->object_mesh;
  return m.vertices == mesh.vertices && m.triangles == mesh.triangles;
}

int GraspCollisionWorld::num_obstacles() const { return static_cast<int>(impl_->obstacles.size()); }

namespace {

/// An FCL shape for a hand primitive, shrunk by `shrink` [m], held by value: the collision
/// filter builds one per primitive and query, so it must not allocate.
class PrimitiveShape {
 public:
  PrimitiveShape(const HandPrimitive& p, double shrink) : kind_(p.kind) {
    switch (p.kind) {
      case HandPrimitive::Kind::kSphere: sphere_.radius = std::max(1e-9, p.radius - shrink); break;
      case HandPrimitive::Kind::kCapsule:
        capsule_.radius = std::max(1e-9, p.radius - shrink);
        capsule_.lz = p.length;
        break;
      case HandPrimitive::Kind::kBox: box_.side = (p.size.array() - 2 * shrink).max(1e-9).matrix(); break;
    }
  }
  PrimitiveShape(const PrimitiveShape&) = delete;
  PrimitiveShape& operator=(const PrimitiveShape&) = delete;

  const fcl::CollisionGeometryd& get() const {
    switch (kind_) {
      case HandPrimitive::Kind::kSphere: return sphere_;
      case HandPrimitive::Kind::kCapsule: return capsule_;
      case HandPrimitive::Kind::kBox: break;
    }
    return box_;
  }

 private:
  HandPrimitive::Kind kind_;
  fcl::Sphered sphere_{1.0};
  fcl::Capsuled capsule_{1.0, 1.0};
  fcl::Boxd box_{1.0, 1.0, 1.0};
};

/// Axis-aligned box in O containing primitive p (unshrunk, so it contains any shrunk copy).
Eigen::AlignedBox3d PrimitiveBox(const HandPrimitive& p) {
  const Vector3d c = p.X_OP.translation();
  Vector3d half = Vector3d::Zero();
  switch (p.kind) {
    case HandPrimitive::Kind::kSphere: half.setConstant(p.radius); break;
    case HandPrimitive::Kind::kCapsule:
      half = (0.5 * p.length) * p.X_OP.linear().col(2).cwiseAbs() + Vector3d::Constant(p.radius);
      break;
    case HandPrimitive::Kind::kBox: half = p.X_OP.linear().cwiseAbs() * (0.5 * p.size); break;
  }
  return Eigen::AlignedBox3d(c - half, c + half);
}

/// Primitive p, shrunk by `shrink` [m] (radii and half extents, floored at 1e-9 like the FCL
/// shapes), against a mesh.
bool Hits(const geometry::MeshCollider& mesh, const HandPrimitive& p, double shrink) {
  switch (p.kind) {
    case HandPrimitive::Kind::kSphere: return mesh.HitsSphere(p.X_OP.translation(), std::max(1e-9, p.radius - shrink));
    case HandPrimitive::Kind::kCapsule: {
      const Vector3d half_axis = (0.5 * p.length) * p.X_OP.linear().col(2);
      return mesh.HitsCapsule(p.X_OP.translation() - half_axis, p.X_OP.translation() + half_axis,
                              std::max(1e-9, p.radius - shrink));
    }
    case HandPrimitive::Kind::kBox: break;
  }
  return mesh.HitsBox(p.X_OP, (0.5 * p.size.array() - shrink).max(0.5e-9).matrix());
}

}  // namespace

bool GraspCollisionWorld::HitsObject(const HandBody& body, double tolerance, bool tips_certified) const {
  // Box (0.6 us), capsule (2.4 us), sphere (0.2 us, but a fingertip touches: it meets
  // every face near its contact) on a 1232-face mug (BM_PrimitiveMeshCollision).
  for (const HandPrimitive::Kind kind :
       {HandPrimitive::Kind::kBox, HandPrimitive::Kind::kCapsule, HandPrimitive::Kind::kSphere}) {
    for (int i = 0; i < body.count; ++i) {
      const HandPrimitive& p = body.primitives[i];
      if (p.kind != kind || (p.is_fingertip && tips_certified)) continue;
      // A primitive whose box misses the object's cannot touch it.
      if (!PrimitiveBox(p).intersects(impl_->object.box_O)) continue;
      // Fingertips touch the object by design; only a penetration deeper than the
      // tolerance counts. Other parts must stay clear of it.
      if (Hits(*impl_->object.collider, p, p.is_fingertip ? tolerance : 0.0)) return true;
    }
  }
  return false;
}

bool GraspCollisionWorld::HitsObstacles(const HandBody& body) const {
  for (int i = 0; i < body.count; ++i) {
    const HandPrimitive& p = body.primitives[i];
    const Eigen::AlignedBox3d box = PrimitiveBox(p);
    for (const auto& o : impl_->obstacles) {
      if (box.intersects(o.box_O) && Hits(*o.collider, p, 0.0)) return true;
    }
  }
  return false;
}

bool HandBodiesIntersect(std::span<const HandPrimitive> a, std::span<const HandPrimitive> b,
                         const Isometry3d& X_AB) {
  for (const HandPrimitive& pa : a) {
    const PrimitiveShape sa(pa, 0.0);
    for (const HandPrimitive& pb : b) {
      const PrimitiveShape sb(pb, 0.0);
      fcl::CollisionRequestd request;
      fcl::CollisionResultd result;
      fcl::collide(&sa.get(), pa.X_OP, &sb.get(), X_AB * pb.X_OP, request, result);
      if (result.isCollision()) return true;
    }
  }
  return false;
}

double GraspCollisionWorld::ObstacleClearance(const HandBody& body) const {
  double best = std::numeric_limits<double>::infinity();
  for (int i = 0; i < body.count; ++i) {
    const HandPrimitive& p = body.primitives[i];
    const PrimitiveShape shape(p, 0.0);
    for (const auto& o : impl_->obstacles) {
      fcl::DistanceRequestd request;
      fcl::DistanceResultd result;
      fcl::distance(&shape.get(), p.X_OP, o.distance.get(), Isometry3d::Identity(), request, result);
      best = std::min(best, std::max(0.0, result.min_distance));
    }
  }
  return best;
}

}  // namespace imap::grasp
