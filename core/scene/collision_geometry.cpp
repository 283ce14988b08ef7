#include "core/scene/collision_geometry.h"

#include <fcl/geometry/bvh/BVH_model.h>
#include <fcl/geometry/shape/box.h>
#include <fcl/geometry/shape/cylinder.h>
#include <fcl/geometry/shape/sphere.h>
#include <fcl/math/bv/OBBRSS.h>
#include <fmt/format.h>

#include "core/common/check.h"

namespace imap::scene {

FclGeometryPtr MakeMeshGeometry(const geometry::Mesh& mesh, const std::string& what) {
  IMAP_CHECK_ARG(!mesh.empty(), fmt::format("{}: collision mesh has no triangles", what));
  std::vector<fcl::Triangle> tris;
  tris.reserve(mesh.triangles.size());
  const int nv = mesh.num_vertices();
  for (const Eigen::Vector3i& t : mesh.triangles) {
    IMAP_CHECK_ARG(t.minCoeff() >= 0 && t.maxCoeff() < nv,
                   fmt::format("{}: triangle index out of range [0, {})", what, nv));
    tris.emplace_back(static_cast<std::size_t>(t[0]), static_cast<std::size_t>(t[1]), static_cast<std::size_t>(t[2]));
  }
  auto bvh = std::make_shared<MeshGeometry>(mesh);
  bvh->beginModel(static_cast<int>(tris.size()), nv);
  bvh->addSubModel(mesh.vertices, tris);
  bvh->endModel();
  bvh->computeLocalAABB();
  return bvh;
}

FclGeometryPtr MakeShapeGeometry(const robot::CollisionShape& shape, const std::string& what) {
  std::shared_ptr<fcl::CollisionGeometryd> g;
  switch (shape.type) {
    case robot::ShapeType::kBox:
      g = std::make_shared<fcl::Boxd>(shape.size.x(), shape.size.y(), shape.size.z());
      break;
    case robot::ShapeType::kCylinder:
      g = std::make_shared<fcl::Cylinderd>(shape.size.x(), shape.size.y());
      break;
    case robot::ShapeType::kSphere:
      g = std::make_shared<fcl::Sphered>(shape.size.x());
      break;
    case robot::ShapeType::kMesh:
      IMAP_CHECK_ARG(shape.mesh != nullptr, fmt::format("{}: mesh shape without a mesh", what));
      return MakeMeshGeometry(*shape.mesh, what);
  }
  g->computeLocalAABB();
  return g;
}

}  // namespace imap::scene
