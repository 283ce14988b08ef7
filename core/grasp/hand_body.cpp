#include "core/grasp/hand_body.h"

#include <fcl/narrowphase/collision.h>
#include <fcl/narrowphase/distance.h>
#include <fcl/geometry/bvh/BVH_model.h>
#include <fcl/geometry/shape/box.h>
#include <fcl/geometry/shape/capsule.h>
#include <fcl/geometry/shape/sphere.h>

#include <limits>

#include "core/common/check.h"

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

}  // namespace

void BuildGripper3Body(const Gripper3Model& hand, const Gripper3BodyModel& body,
                       const Gripper3Contacts& grasp, HandBody& out) {
  out.count = 0;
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
  using Bvh = fcl::BVHModel<fcl::OBBRSSd>;
  std::shared_ptr<Bvh> object;
  std::vector<std::shared_ptr<Bvh>> obstacles;

  static std::shared_ptr<Bvh> MakeBvh(const geometry::Mesh& mesh) {
    auto bvh = std::make_shared<Bvh>();
    std::vector<fcl::Vector3d> v(mesh.vertices.begin(), mesh.vertices.end());
    std::vector<fcl::Triangle> t;
    t.reserve(mesh.triangles.size());
    for (const auto& tri : mesh.triangles) t.emplace_back(tri[0], tri[1], tri[2]);
    bvh->beginModel(static_cast<int>(t.size()), static_cast<int>(v.size()));
    bvh->addSubModel(v, t);
    bvh->endModel();
    return bvh;
  }
};

GraspCollisionWorld::GraspCollisionWorld(const geometry::Mesh& object,
                                         const std::vector<geometry::Mesh>& obstacles)
    : impl_(std::make_unique<Impl>()) {
  IMAP_CHECK_ARG(!object.empty(), "object mesh is empty");
  impl_->object = Impl::MakeBvh(object);
  for (const auto& o : obstacles) {
    if (!o.empty()) impl_->obstacles.push_back(Impl::MakeBvh(o));
  }
}

GraspCollisionWorld::~GraspCollisionWorld() = default;

int GraspCollisionWorld::num_obstacles() const { return static_cast<int>(impl_->obstacles.size()); }

namespace {

std::shared_ptr<fcl::CollisionGeometryd> MakeShape(const HandPrimitive& p, double shrink) {
  switch (p.kind) {
    case HandPrimitive::Kind::kSphere: return std::make_shared<fcl::Sphered>(std::max(1e-9, p.radius - shrink));
    case HandPrimitive::Kind::kCapsule:
      return std::make_shared<fcl::Capsuled>(std::max(1e-9, p.radius - shrink), p.length);
    case HandPrimitive::Kind::kBox: {
      const Vector3d s = (p.size.array() - 2 * shrink).max(1e-9);
      return std::make_shared<fcl::Boxd>(s.x(), s.y(), s.z());
    }
  }
  return nullptr;
}

bool Collide(const fcl::CollisionGeometryd& a, const Isometry3d& X_a, const fcl::CollisionGeometryd& b) {
  fcl::CollisionRequestd request;
  fcl::CollisionResultd result;
  fcl::collide(&a, X_a, &b, Isometry3d::Identity(), request, result);
  return result.isCollision();
}

}  // namespace

bool GraspCollisionWorld::HitsObject(const HandBody& body, double tolerance) const {
  for (int i = 0; i < body.count; ++i) {
    const HandPrimitive& p = body.primitives[i];
    // Fingertips touch the object by design; only a penetration deeper than the
    // tolerance counts. Other parts must stay clear of it.
    const auto shape = MakeShape(p, p.is_fingertip ? tolerance : 0.0);
    if (Collide(*shape, p.X_OP, *impl_->object)) return true;
  }
  return false;
}

bool GraspCollisionWorld::HitsObstacles(const HandBody& body) const {
  for (int i = 0; i < body.count; ++i) {
    const HandPrimitive& p = body.primitives[i];
    const auto shape = MakeShape(p, 0.0);
    for (const auto& o : impl_->obstacles) {
      if (Collide(*shape, p.X_OP, *o)) return true;
    }
  }
  return false;
}

bool HandBodiesIntersect(std::span<const HandPrimitive> a, std::span<const HandPrimitive> b,
                         const Isometry3d& X_AB) {
  for (const HandPrimitive& pa : a) {
    const auto sa = MakeShape(pa, 0.0);
    for (const HandPrimitive& pb : b) {
      const auto sb = MakeShape(pb, 0.0);
      fcl::CollisionRequestd request;
      fcl::CollisionResultd result;
      fcl::collide(sa.get(), pa.X_OP, sb.get(), X_AB * pb.X_OP, request, result);
      if (result.isCollision()) return true;
    }
  }
  return false;
}

double GraspCollisionWorld::ObstacleClearance(const HandBody& body) const {
  double best = std::numeric_limits<double>::infinity();
  for (int i = 0; i < body.count; ++i) {
    const HandPrimitive& p = body.primitives[i];
    const auto shape = MakeShape(p, 0.0);
    for (const auto& o : impl_->obstacles) {
      fcl::DistanceRequestd request;
      fcl::DistanceResultd result;
      fcl::distance(shape.get(), p.X_OP, o.get(), Isometry3d::Identity(), request, result);
      best = std::min(best, std::max(0.0, result.min_distance));
    }
  }
  return best;
}

}  // namespace imap::grasp
