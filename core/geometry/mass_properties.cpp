#include "core/geometry/mass_properties.h"

#include <fmt/format.h>

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>

#include "core/common/check.h"

namespace imap::geometry {
namespace {

// Volume integrals of 1, x_i and x_i x_j over the solid, relative to a reference point.
// Each oriented triangle (a, b, c) contributes the signed tetrahedron (0, a, b, c):
//   int_T dV       = det / 6,                    det = a . (b x c)
//   int_T x dV     = det / 24 (a + b + c)
//   int_T x x^T dV = det / 120 (a a^T + b b^T + c c^T + s s^T),  s = a + b + c
// Summed over a closed surface these are exactly the divergence-theorem integrals
// of Mirtich 1996 (his volInt reduces them to projection integrals; same values).
struct VolumeIntegrals {
  double det_sum = 0.0;                 // 6 V
  Eigen::Vector3d first = Eigen::Vector3d::Zero();   // 24 int x dV
  // 120 int x_i x_j dV, upper triangle: xx, yy, zz, xy, yz, zx.
  double xx = 0.0, yy = 0.0, zz = 0.0, xy = 0.0, yz = 0.0, zx = 0.0;
};

void CheckIndices(const Mesh& mesh) {
  const int n = mesh.num_vertices();
  for (int f = 0; f < mesh.num_triangles(); ++f) {
    const Mesh::Triangle& t = mesh.triangles[f];
    IMAP_CHECK_ARG((t.array() >= 0).all() && (t.array() < n).all(),
                   fmt::format("mesh.triangles[{}] = ({}, {}, {}) indexes outside the {} vertices", f,
                               t[0], t[1], t[2], n));
  }
}

VolumeIntegrals Integrate(const Mesh& mesh, const Eigen::Vector3d& p_OR) {
  VolumeIntegrals s;
  for (const Mesh::Triangle& t : mesh.triangles) {
    const Eigen::Vector3d a = mesh.vertices[t[0]] - p_OR;
    const Eigen::Vector3d b = mesh.vertices[t[1]] - p_OR;
    const Eigen::Vector3d c = mesh.vertices[t[2]] - p_OR;
    const double det = a.dot(b.cross(c));
    const Eigen::Vector3d sum = a + b + c;
    s.det_sum += det;
    s.first += det * sum;
    s.xx += det * (a.x() * a.x() + b.x() * b.x() + c.x() * c.x() + sum.x() * sum.x());
    s.yy += det * (a.y() * a.y() + b.y() * b.y() + c.y() * c.y() + sum.y() * sum.y());
    s.zz += det * (a.z() * a.z() + b.z() * b.z() + c.z() * c.z() + sum.z() * sum.z());
    s.xy += det * (a.x() * a.y() + b.x() * b.y() + c.x() * c.y() + sum.x() * sum.y());
    s.yz += det * (a.y() * a.z() + b.y() * b.z() + c.y() * c.z() + sum.y() * sum.z());
    s.zx += det * (a.z() * a.x() + b.z() * b.x() + c.z() * c.x() + sum.z() * sum.x());
  }
  return s;
}

// Makes the eigenvector columns deterministic: the largest-magnitude component of
// the first two axes is positive (first such index on ties), the third is x × y.
Eigen::Matrix3d CanonicalAxes(const Eigen::Matrix3d& vectors) {
  Eigen::Matrix3d R = vectors;
  for (int k = 0; k < 2; ++k) {
    int imax = 0;
    for (int i = 1; i < 3; ++i) {
      if (std::abs(R(i, k)) > std::abs(R(imax, k))) imax = i;
    }
    if (R(imax, k) < 0.0) R.col(k) = -R.col(k);
    R.col(k).normalize();
  }
  // Re-orthogonalise y against x (the solver's vectors are orthonormal to roundoff).
  R.col(1) = (R.col(1) - R.col(1).dot(R.col(0)) * R.col(0)).normalized();
  R.col(2) = R.col(0).cross(R.col(1));
  return R;
}

}  // namespace

MassProperties CalcMassProperties(const Mesh& mesh, double density) {
  IMAP_CHECK_ARG(!mesh.empty(), fmt::format("mesh has no triangles ({} vertices)", mesh.num_vertices()));
  IMAP_CHECK_ARG(std::isfinite(density) && density > 0.0,
                 fmt::format("density must be finite and > 0 [kg/m^3], got {}", density));
  CheckIndices(mesh);
  for (int v = 0; v < mesh.num_vertices(); ++v) {
    IMAP_CHECK_ARG(mesh.vertices[v].allFinite(),
                   fmt::format("mesh.vertices[{}] has a non-finite coordinate", v));
  }
  const Aabb box = mesh.CalcBoundingBox();

  // Integrate about the box centre R so that a far-translated mesh keeps its precision.
  const Eigen::Vector3d p_OR = box.center();
  const VolumeIntegrals s = Integrate(mesh, p_OR);
  const double volume = s.det_sum / 6.0;
  const double diag = box.diagonal();
  // Zero volume relative to the size: a flat or cancelling surface.
  IMAP_CHECK_ARG(std::abs(volume) > 1e-12 * diag * diag * diag,
                 fmt::format("mesh encloses zero volume (signed volume {} m^3, bbox diagonal {} m)",
                             volume, diag));

  MassProperties mp;
  mp.volume = volume;
  // An inward-oriented mesh (negative volume) describes the same solid: integrals
  // all flip sign together, so dividing by the signed volume gives the solid's COM
  // and multiplying by sign(V) gives its positive second moments.
  const double sign = volume > 0.0 ? 1.0 : -1.0;
  const double abs_volume = sign * volume;
  mp.mass = density * abs_volume;
  const Eigen::Vector3d p_RC = (s.first / 24.0) / volume;
  mp.center_of_mass = p_OR + p_RC;

  // Second moments about R, then shifted to the COM (parallel axis).
  Eigen::Matrix3d second;
  second << s.xx, s.xy, s.zx,  //
      s.xy, s.yy, s.yz,        //
      s.zx, s.yz, s.zz;
  second *= sign / 120.0;
  const Eigen::Matrix3d C = density * (second - abs_volume * p_RC * p_RC.transpose());
  // I = tr(C) Id - C: diagonal rho int (y^2 + z^2) dV etc., off-diagonals the
  // negated products of inertia (thesis eq. 3.3, 3.5).
  Eigen::Matrix3d I = C.trace() * Eigen::Matrix3d::Identity() - C;
  I = 0.5 * (I + I.transpose());
  mp.inertia = I;

  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(I);
  IMAP_DEMAND(eig.info() == Eigen::Success);
  mp.principal_moments = eig.eigenvalues();  // ascending
  mp.principal_axes = CanonicalAxes(eig.eigenvectors());

  double r2 = 0.0;
  for (const Mesh::Triangle& t : mesh.triangles) {
    for (int k = 0; k < 3; ++k) r2 = std::max(r2, (mesh.vertices[t[k]] - mp.center_of_mass).squaredNorm());
  }
  mp.max_radius = std::sqrt(r2);
  return mp;
}

double CalcSignedVolume(const Mesh& mesh) {
  if (mesh.empty()) return 0.0;
  const int n = mesh.num_vertices();
  IMAP_CHECK_ARG(n > 0, "mesh has triangles but no vertices");
  // Any vertex of the mesh is a reference point close to it (precision when far away).
  const Eigen::Vector3d p_OR = mesh.vertices[std::clamp(mesh.triangles[0][0], 0, n - 1)];
  double det_sum = 0.0;
  for (const Mesh::Triangle& t : mesh.triangles) {
    if (!((t.array() >= 0).all() && (t.array() < n).all())) CheckIndices(mesh);  // throws
    const Eigen::Vector3d a = mesh.vertices[t[0]] - p_OR;
    const Eigen::Vector3d b = mesh.vertices[t[1]] - p_OR;
    const Eigen::Vector3d c = mesh.vertices[t[2]] - p_OR;
    det_sum += a.dot(b.cross(c));
  }
  return det_sum / 6.0;
}

}  // namespace imap::geometry
