#pragma once
/// @file
/// FCL collision geometry for our shapes: primitives stay analytic (fcl::Box, Cylinder,
/// Sphere), meshes become fcl::BVHModel<fcl::OBBRSSd>. Geometry is immutable once built and
/// shared between threads through std::shared_ptr<const ...>; poses are per query.

#include <fcl/geometry/collision_geometry.h>

#include <memory>
#include <string>

#include "core/geometry/mesh.h"
#include "core/robot/robot_model.h"

namespace imap::scene {

/// Immutable FCL geometry (the scene and every worker thread share it).
using FclGeometryPtr = std::shared_ptr<const fcl::CollisionGeometryd>;

/// A collision shape placed in a body or link frame B.
struct PlacedGeometry {
  FclGeometryPtr geometry;
  Eigen::Isometry3d X_BG = Eigen::Isometry3d::Identity();  ///< shape frame G in B
};

/// BVH (OBBRSS) of a triangle mesh. Throws imap::InvalidArgument naming `what` for an empty mesh
/// or an out-of-range triangle index.
FclGeometryPtr MakeMeshGeometry(const geometry::Mesh& mesh, const std::string& what);

/// FCL geometry for a URDF collision shape (primitive or mesh).
FclGeometryPtr MakeShapeGeometry(const robot::CollisionShape& shape, const std::string& what);

}  // namespace imap::scene
