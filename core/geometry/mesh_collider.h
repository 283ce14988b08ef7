#pragma once
/// @file
/// Exact overlap tests of convex primitives (sphere, capsule, box) against a triangle mesh's
/// surface, on a bounding-box tree built once per mesh.
///
/// Why not FCL's mesh-shape collision: a fingertip touching an object, or a finger closing on
/// it, makes the query descend to the leaves near the contact; FCL visits ~100 oriented-box
/// nodes per primitive there (each an obbDisjoint of 15 axes), and on an OBBRSS tree it also
/// fits an oriented box to the primitive per query (an eigen-decomposition). Measured in the
/// robot grasp stage: 40-110 µs per finger check on the default scene's objects. Here a node
/// test is a box-box or point-box comparison and a leaf test is the exact point-, segment- or
/// box-triangle test. FCL stays the oracle (tests/core/geometry/mesh_collider_test.cpp).

#include <Eigen/Geometry>
#include <array>
#include <vector>

#include "core/geometry/mesh.h"

namespace imap::geometry {

/// Immutable collision model of one triangle mesh (frame M). Build once, O(F log F); every
/// query is const and keeps its state on the stack: share one model between threads.
///
/// A primitive "hits" the mesh when it overlaps some triangle: the solid primitive against
/// the surface, as FCL decides (a primitive wholly inside a closed mesh does not hit it).
/// Spheres and capsules hit when their distance to a triangle is below the radius; boxes when
/// no separating axis exists (touching counts).
class MeshCollider {
 public:
  explicit MeshCollider(const Mesh& mesh);

  /// Sphere of centre c [m, frame M] and radius r [m].
  bool HitsSphere(const Eigen::Vector3d& c, double r) const;
  /// Capsule: the points within r [m] of segment [a, b] (frame M).
  bool HitsCapsule(const Eigen::Vector3d& a, const Eigen::Vector3d& b, double r) const;
  /// Box of half extents `half` [m] at pose X_MB (its centre and axes in M).
  bool HitsBox(const Eigen::Isometry3d& X_MB, const Eigen::Vector3d& half) const;

  /// Bounding box of the mesh in M.
  const Eigen::AlignedBox3d& bounds() const { return nodes_.front().box; }
  int num_triangles() const { return static_cast<int>(tris_.size()); }

 private:
  /// A leaf holds triangles [first, first + count); an inner node (count == 0) has its
  /// children at `first` and `first + 1`.
  struct Node {
    Eigen::AlignedBox3d box;
    int first = 0;
    int count = 0;
  };
  /// A triangle with its plane n . x = offset (n unit; zero for a degenerate triangle): the
  /// cheap first rejection of every leaf test.
  struct Tri {
    Eigen::Vector3d a, b, c;
    Eigen::Vector3d n;
    double offset;
  };
  template <typename NodeTest, typename LeafTest>
  bool Traverse(NodeTest&& node_test, LeafTest&& leaf_test) const;

  std::vector<Node> nodes_;
  std::vector<Tri> tris_;  ///< in leaf order
};

/// Squared distance between segments [p1, q1] and [p2, q2] (Ericson, "Real-Time Collision
/// Detection", 5.1.9); works for degenerate segments.
double SegmentSegmentDistanceSquared(const Eigen::Vector3d& p1, const Eigen::Vector3d& q1, const Eigen::Vector3d& p2,
                                     const Eigen::Vector3d& q2);

/// Squared distance between segment [p, q] and triangle (a, b, c); 0 when they cross.
double SegmentTriangleDistanceSquared(const Eigen::Vector3d& p, const Eigen::Vector3d& q, const Eigen::Vector3d& a,
                                      const Eigen::Vector3d& b, const Eigen::Vector3d& c);

/// True when triangle (a, b, c) and the axis-aligned box [-half, half] overlap (separating
/// axis theorem on the 13 axes, Akenine-Möller 2001); touching counts.
bool TriangleOverlapsCenteredBox(const Eigen::Vector3d& a, const Eigen::Vector3d& b, const Eigen::Vector3d& c,
                                 const Eigen::Vector3d& half);

}  // namespace imap::geometry
