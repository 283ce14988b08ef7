#include "core/decomposition/cutting_plane.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>

#include "core/common/check.h"

namespace imap::decomposition {

namespace {

/// Twice the signed section area with vertices at distance <= 0 (strict: < 0)
/// counted below; one of the two symbolic perturbations of on-plane vertices.
template <bool kStrict>
double TwiceSectionArea(const geometry::Mesh& mesh, const std::vector<double>& dist, const Eigen::Vector3d& n,
                        const Eigen::Vector3d& o) {
  double twice_area = 0.0;
  for (const auto& t : mesh.triangles) {
    const double d[3] = {dist[t[0]], dist[t[1]], dist[t[2]]};
    bool below[3];
    for (int k = 0; k < 3; ++k) below[k] = kStrict ? d[k] < 0.0 : d[k] <= 0.0;
    const int count = below[0] + below[1] + below[2];
    if (count == 0 || count == 3) continue;
    // The crossing points on the two edges whose ends differ: going round the face,
    // `enter` is where we pass from above to below, `leave` where we come back.
    Eigen::Vector3d enter = Eigen::Vector3d::Zero(), leave = Eigen::Vector3d::Zero();
    for (int k = 0; k < 3; ++k) {
      const int j = (k + 1) % 3;
      if (below[k] == below[j]) continue;
      const double denom = d[k] - d[j];
      const double s = denom != 0.0 ? d[k] / denom : 0.0;
      const Eigen::Vector3d p = mesh.vertices[t[k]] + s * (mesh.vertices[t[j]] - mesh.vertices[t[k]]);
      (below[k] ? leave : enter) = p;
    }
    // For an outward face the section boundary runs from `enter` to `leave`
    // (counter-clockwise round the solid seen from +n).
    twice_area += n.dot((enter - o).cross(leave - o));
  }
  return twice_area;
}

}  // namespace

double CalcSectionArea(const geometry::Mesh& mesh, const geometry::Plane& plane) {
  thread_local std::vector<double> dist;
  const int nv = mesh.num_vertices();
  dist.resize(nv);
  const Eigen::Vector3d n = plane.normal.normalized();
  const double offset = plane.offset / plane.normal.norm();
  const Eigen::Vector3d o = offset * n;  // a fixed point on the plane
  bool on_plane = false;
  for (int i = 0; i < nv; ++i) {
    dist[i] = n.dot(mesh.vertices[i]) - offset;
    on_plane = on_plane || dist[i] == 0.0;
  }
  // Without a vertex exactly on the plane both perturbations are the same sum.
  if (!on_plane) return 0.5 * TwiceSectionArea<true>(mesh, dist, n, o);
  // Faces lying in the plane make the two perturbations differ (the section of the
  // solid just below vs just above); the cut polygon is where the solid lies on both
  // sides, so the smaller one is taken.
  return 0.5 * std::min(TwiceSectionArea<true>(mesh, dist, n, o), TwiceSectionArea<false>(mesh, dist, n, o));
}

std::vector<CuttingPlane> CalcNotchCuttingPlanes(const geometry::Mesh& mesh, const Notch& notch, int fan_steps) {
  IMAP_CHECK_ARG(fan_steps >= 0, fmt::format("fan_steps must be >= 0, got {}", fan_steps));
  const Eigen::Vector3d& a = mesh.vertices[notch.v0];
  const Eigen::Vector3d e = mesh.vertices[notch.v1] - a;
  const Eigen::Vector3d n0 = mesh.FaceNormal(notch.face0), n1 = mesh.FaceNormal(notch.face1);
  IMAP_CHECK_ARG(e.norm() > 0.0 && !n0.isZero() && !n1.isZero(),
                 fmt::format("degenerate notch ({}, {}): zero-length edge or zero-area face", notch.v0, notch.v1));
  const Eigen::Vector3d u = e.normalized();
  // Bisector: contains the edge and the outside wedge's centre direction n0 + n1.
  Eigen::Vector3d m0 = n0 - n1;
  m0 -= m0.dot(u) * u;
  if (m0.norm() < 1e-12) m0 = u.unitOrthogonal();  // flat notch: any plane through the edge
  m0.normalize();
  const Eigen::Vector3d m90 = u.cross(m0);
  const double bend = std::atan2(n0.cross(n1).norm(), n0.dot(n1));
  const double half_wedge = 0.5 * (M_PI - bend);
  std::vector<CuttingPlane> planes;
  planes.reserve(2 * fan_steps + 1);
  for (int k = -fan_steps; k <= fan_steps; ++k) {
    CuttingPlane c;
    c.angle = fan_steps == 0 ? 0.0 : half_wedge * k / fan_steps;
    c.plane = geometry::Plane::Through(a, std::cos(c.angle) * m0 + std::sin(c.angle) * m90);
    c.section_area = CalcSectionArea(mesh, c.plane);
    planes.push_back(c);
  }
  std::stable_sort(planes.begin(), planes.end(), [](const CuttingPlane& x, const CuttingPlane& y) {
    if (x.section_area != y.section_area) return x.section_area < y.section_area;
    return std::abs(x.angle) < std::abs(y.angle);
  });
  return planes;
}

}  // namespace imap::decomposition
