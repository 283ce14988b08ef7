#include "core/geometry/mesh.h"

namespace imap::geometry {

Eigen::Vector3d Mesh::FaceNormal(int f) const {
  const Eigen::Vector3d c = FaceCross(f);
  const double n = c.norm();
  return n > 0.0 ? Eigen::Vector3d(c / n) : Eigen::Vector3d::Zero();
}

std::vector<Eigen::Vector3d> Mesh::CalcFaceNormals() const {
  std::vector<Eigen::Vector3d> normals(triangles.size());
  for (int f = 0; f < num_triangles(); ++f) normals[f] = FaceNormal(f);
  return normals;
}

std::vector<double> Mesh::CalcFaceAreas() const {
  std::vector<double> areas(triangles.size());
  for (int f = 0; f < num_triangles(); ++f) areas[f] = FaceArea(f);
  return areas;
}

double Mesh::CalcSurfaceArea() const {
  double a = 0.0;
  for (int f = 0; f < num_triangles(); ++f) a += FaceArea(f);
  return a;
}

Aabb Mesh::CalcBoundingBox() const {
  Aabb box;
  for (const auto& v : vertices) box.Extend(v);
  return box;
}

void Mesh::Transform(const Eigen::Isometry3d& X_AB) {
  for (auto& v : vertices) v = X_AB * v;
}

void Mesh::Scale(double s) {
  for (auto& v : vertices) v *= s;
}

void Mesh::Append(const Mesh& other) {
  const int offset = num_vertices();
  vertices.insert(vertices.end(), other.vertices.begin(), other.vertices.end());
  triangles.reserve(triangles.size() + other.triangles.size());
  for (const auto& t : other.triangles) triangles.push_back(t + Triangle::Constant(offset));
}

void Mesh::FlipOrientation() {
  for (auto& t : triangles) std::swap(t[1], t[2]);
}

Mesh Transformed(Mesh mesh, const Eigen::Isometry3d& X_AB) {
  mesh.Transform(X_AB);
  return mesh;
}

}  // namespace imap::geometry
