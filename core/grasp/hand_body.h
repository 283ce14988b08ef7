#pragma once
/// @file
/// The hand's collision body for a generated grasp (thesis 3.4.2): fingertip
/// spheres, finger links as capsules and the palm as a box, in the object frame,
/// and their collision test against the object and the obstacles around it (FCL).

#include <Eigen/Geometry>
#include <array>
#include <memory>
#include <span>
#include <vector>

#include "core/geometry/mesh.h"
#include "core/grasp/gripper3.h"
#include "core/grasp/multi_finger.h"

namespace imap::grasp {

/// One primitive of the hand body, posed in the object frame O.
struct HandPrimitive {
  enum class Kind { kSphere, kCapsule, kBox };
  Kind kind = Kind::kSphere;
  Eigen::Isometry3d X_OP = Eigen::Isometry3d::Identity();  ///< capsule axis and box axes along P
  double radius = 0.0;                                      ///< sphere / capsule [m]
  double length = 0.0;                                      ///< capsule segment length along Z_P [m]
  Eigen::Vector3d size = Eigen::Vector3d::Zero();           ///< box full extents [m]
  bool is_fingertip = false;  ///< touches the object by design: checked with a shrunk radius
};

/// The hand body of one grasp; fixed capacity, no allocation.
struct HandBody {
  static constexpr int kMaxPrimitives = 24;
  std::array<HandPrimitive, kMaxPrimitives> primitives;
  int count = 0;
  void Add(const HandPrimitive& p);
};

/// Dimensions of the gripper3 body that the contact generator does not need.
struct Gripper3BodyModel {
  double finger_length = 0.08;    ///< from the tip centres back to the palm along -Z_G [m]
  double finger_radius = 0.006;   ///< capsule radius of the finger links [m]
  double palm_thickness = 0.02;   ///< [m]
  /// Palm extents along X_G (the closing direction) and Y_G [m]; 0 = just wide enough to
  /// join the fingers. A robot's hand model takes them from its palm link (MakeHandModel).
  double palm_size_x = 0.0;
  double palm_size_y = 0.0;
  /// A robot's hand shapes (FitGripper3Shapes), fingertip spheres excluded; when not empty,
  /// the body is these shapes and the tip spheres, and the dimensions above are not used.
  /// HandShape::finger 0: on the double finger, X_HS_open its pose in the frame with the tool
  /// frame's axes at the midpoint of tips 0 and 1; 2: on the single finger, likewise at tip 2;
  /// -1: on the palm, its pose in the tool frame.
  std::vector<HandShape> shapes;
};

/// Body of a gripper3 grasp: three tip spheres, a capsule from each tip back to
/// the palm, and the palm box joining the fingers.
void BuildGripper3Body(const Gripper3Model& hand, const Gripper3BodyModel& body,
                       const Gripper3Contacts& grasp, HandBody& out);

/// Body of a multi-finger grasp: tip spheres, link capsules from the finger
/// kinematics at the contact angles, and the palm box behind the palm plane.
void BuildMultiFingerBody(const MultiFingerHandModel& hand, const MultiFingerContacts& grasp,
                          double palm_size, double palm_thickness, HandBody& out);

/// True when any primitive of hand body `a` intersects any of `b` (FCL, exact for spheres,
/// capsules and boxes); b's primitives are posed in a's frame by X_AB (identity when both
/// are in the same object frame). For double grasps: the two hands must not touch.
bool HandBodiesIntersect(std::span<const HandPrimitive> a, std::span<const HandPrimitive> b,
                         const Eigen::Isometry3d& X_AB = Eigen::Isometry3d::Identity());

/// Immutable collision geometry in the object frame: the object and the
/// obstacles around it. Thread-safe to query.
class GraspCollisionWorld {
 public:
  /// `object` and every obstacle are in the object frame O. Throws InvalidArgument for an empty object.
  GraspCollisionWorld(const geometry::Mesh& object, const std::vector<geometry::Mesh>& obstacles);
  ~GraspCollisionWorld();
  GraspCollisionWorld(const GraspCollisionWorld&) = delete;
  GraspCollisionWorld& operator=(const GraspCollisionWorld&) = delete;

  /// True when the world's object is exactly `mesh` (the same vertices and triangles).
  bool HasObject(const geometry::Mesh& mesh) const;

  /// True when a non-fingertip primitive intersects the object, or a fingertip
  /// penetrates it deeper than `tolerance` [m]. With `tips_certified`, the caller
  /// vouches that no fingertip penetrates deeper than tolerance / 2 (the gripper3
  /// generator's last exact closest-point query of each tip centre says so), and the
  /// fingertips are not tested again. Boxes are tested first, then capsules, then
  /// spheres: the same answer in any order, the cheapest tests that usually decide first.
  bool HitsObject(const HandBody& body, double tolerance, bool tips_certified = false) const;
  /// True when any primitive intersects an obstacle.
  bool HitsObstacles(const HandBody& body) const;
  /// Smallest distance from the hand body to the obstacles [m] (inf when none).
  double ObstacleClearance(const HandBody& body) const;
  int num_obstacles() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace imap::grasp
