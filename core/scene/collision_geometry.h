#pragma once
/// @file
/// FCL collision geometry for our shapes: primitives stay analytic (fcl::Box, Cylinder,
/// Sphere), meshes become fcl::BVHModel<fcl::OBBRSSd>. Geometry is immutable once built and
/// shared between threads through std::shared_ptr<const ...>; poses are per query.

#include <fcl/geometry/bvh/BVH_model.h>
#include <fcl/geometry/collision_geometry.h>
#include <fcl/math/bv/OBBRSS.h>

#include <memory>
#include <string>

#include "core/geometry/mesh.h"
#include "core/geometry/mesh_collider.h"
#include "core/robot/robot_model.h"

namespace imap::scene {

/// Immutable FCL geometry (the scene and every worker thread share it).
using FclGeometryPtr = std::shared_ptr<const fcl::CollisionGeometryd>;

/// A collision shape placed in a body or link frame B.
struct PlacedGeometry {
  FclGeometryPtr geometry;
  Eigen::Isometry3d X_BG = Eigen::Isometry3d::Identity();  ///< shape frame G in B
};

/// FCL's BVH of a mesh (distance queries, mesh pairs, cylinders) carrying our MeshCollider of
/// the same triangles: the collision checker tests spheres and boxes against the mesh with it
/// (an order of magnitude faster near contact, same answers; see mesh_collider.h).
class MeshGeometry : public fcl::BVHModel<fcl::OBBRSSd> {
 public:
  explicit MeshGeometry(const geometry::Mesh& mesh) : collider_(mesh) {}
  const geometry::MeshCollider& collider() const { return collider_; }

 private:
  geometry::MeshCollider collider_;
};

/// BVH (OBBRSS) of a triangle mesh, as a MeshGeometry. Throws imap::InvalidArgument naming `what` for an empty mesh
/// or an out-of-range triangle index.
FclGeometryPtr MakeMeshGeometry(const geometry::Mesh& mesh, const std::string& what);

/// FCL geometry for a URDF collision shape (primitive or mesh).
FclGeometryPtr MakeShapeGeometry(const robot::CollisionShape& shape, const std::string& what);

}  // namespace imap::scene
