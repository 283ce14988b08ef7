#pragma once
/// @file
/// Indexed triangle mesh, the geometry every IMAP algorithm works on.

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstdint>
#include <vector>

namespace imap::geometry {

/// Axis-aligned bounding box [m].
struct Aabb {
  Eigen::Vector3d min = Eigen::Vector3d::Constant(std::numeric_limits<double>::infinity());
  Eigen::Vector3d max = Eigen::Vector3d::Constant(-std::numeric_limits<double>::infinity());

  bool empty() const { return !(min.array() <= max.array()).all(); }
  Eigen::Vector3d size() const { return empty() ? Eigen::Vector3d::Zero() : Eigen::Vector3d(max - min); }
  Eigen::Vector3d center() const { return 0.5 * (min + max); }
  double diagonal() const { return size().norm(); }
  void Extend(const Eigen::Vector3d& p) {
    min = min.cwiseMin(p);
    max = max.cwiseMax(p);
  }
};

/// An indexed triangle mesh. Triangles are counter-clockwise seen from outside
/// (outward normals by the right-hand rule) once the mesh is valid and oriented;
/// nothing here enforces it — see validation.h.
///
/// Vertices are in the mesh's own frame (usually the object frame O) [m].
struct Mesh {
  using Triangle = Eigen::Vector3i;

  std::vector<Eigen::Vector3d> vertices;
  std::vector<Triangle> triangles;

  int num_vertices() const { return static_cast<int>(vertices.size()); }
  int num_triangles() const { return static_cast<int>(triangles.size()); }
  bool empty() const { return triangles.empty(); }

  /// Vertex `k` (0..2) of triangle `f`.
  const Eigen::Vector3d& corner(int f, int k) const { return vertices[triangles[f][k]]; }

  /// (b - a) x (c - a) of triangle f: direction of the outward normal, length twice the area.
  Eigen::Vector3d FaceCross(int f) const {
    const Eigen::Vector3d& a = corner(f, 0);
    return (corner(f, 1) - a).cross(corner(f, 2) - a);
  }
  /// Unit outward normal of triangle f; zero for a degenerate triangle.
  Eigen::Vector3d FaceNormal(int f) const;
  /// Area of triangle f [m^2].
  double FaceArea(int f) const { return 0.5 * FaceCross(f).norm(); }
  /// Centroid of triangle f.
  Eigen::Vector3d FaceCentroid(int f) const { return (corner(f, 0) + corner(f, 1) + corner(f, 2)) / 3.0; }

  /// Unit normals of all faces (computed on demand, O(F)).
  std::vector<Eigen::Vector3d> CalcFaceNormals() const;
  /// Areas of all faces [m^2].
  std::vector<double> CalcFaceAreas() const;
  /// Total surface area [m^2].
  double CalcSurfaceArea() const;
  /// Bounding box of the vertices referenced or not.
  Aabb CalcBoundingBox() const;

  /// Applies X_AB to every vertex (mesh in frame B becomes mesh in frame A).
  void Transform(const Eigen::Isometry3d& X_AB);
  /// Multiplies every coordinate by s.
  void Scale(double s);
  /// Appends `other`'s vertices and triangles (indices shifted).
  void Append(const Mesh& other);
  /// Reverses every triangle's orientation.
  void FlipOrientation();
};

/// Returns `mesh` with X_AB applied.
Mesh Transformed(Mesh mesh, const Eigen::Isometry3d& X_AB);

}  // namespace imap::geometry
