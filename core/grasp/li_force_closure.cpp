#include "core/grasp/li_force_closure.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <numbers>

#include "core/common/check.h"
#include "core/grasp/wrench_space.h"

namespace imap::grasp {
namespace {

using Vec2 = Eigen::Vector2d;

double Cross(const Vec2& a, const Vec2& b) { return a.x() * b.y() - a.y() * b.x(); }

// Relative tolerances (plane coordinates are scaled so that the contact triangle has size 1).
constexpr double kCollinearTol = 1e-12;
constexpr double kSectionTol = 1e-12;
constexpr double kParallelTol = 1e-12;
constexpr double kOnLineTol = 1e-10;

// Section of contact c's friction cone by the plane with unit normal nu, as the two boundary
// directions (3-D, in the plane) of the wedge. False if the wedge has no interior.
bool SectionPolyhedralCone(const Contact& c, double mu, int m, const Eigen::Vector3d& nu,
                           Eigen::Vector3d& b1, Eigen::Vector3d& b2) {
  Eigen::Vector3d e[kMaxConeEdges];
  double s[kMaxConeEdges];
  const Eigen::Vector3d t2 = c.normal.cross(c.tangent);
  bool pos = false, neg = false;
  const ConeEdgeAngles& angles = GetConeEdgeAngles(m);
  for (int j = 0; j < m; ++j) {
    e[j] = c.normal + mu * (angles.cos[j] * c.tangent + angles.sin[j] * t2);
    s[j] = nu.dot(e[j]) / e[j].norm();
    pos |= s[j] > kSectionTol;
    neg |= s[j] < -kSectionTol;
  }
  if (!pos || !neg) return false;
  int found = 0;
  for (int j = 0; j < m; ++j) {
    const int k = (j + 1) % m;
    const bool pj = s[j] > 0.0, pk = s[k] > 0.0;
    if (pj == pk) continue;
    // The plane crosses the face (e_j, e_k): e_j + t (e_k - e_j) with nu . () = 0.
    const double sj = nu.dot(e[j]), sk = nu.dot(e[k]);
    const Eigen::Vector3d x = e[j] + (sj / (sj - sk)) * (e[k] - e[j]);
    (pj ? b1 : b2) = x.normalized();
    ++found;
  }
  return found == 2;
}

// Section of the circular cone {f : f.n >= |f| cos(alpha)}, tan(alpha) = mu.
bool SectionCircularCone(const Contact& c, double mu, const Eigen::Vector3d& nu, Eigen::Vector3d& b1,
                         Eigen::Vector3d& b2) {
  const Eigen::Vector3d np = c.normal - nu.dot(c.normal) * nu;  // in-plane part of n
  const double len = np.norm();
  const double cos_alpha = 1.0 / std::sqrt(1.0 + mu * mu);
  if (len <= cos_alpha * (1.0 + kSectionTol)) return false;
  const double phi = std::acos(cos_alpha / len);
  const Eigen::Vector3d u = np / len, w = nu.cross(u);
  b1 = std::cos(phi) * u + std::sin(phi) * w;
  b2 = std::cos(phi) * u - std::sin(phi) * w;
  return true;
}

struct Planar {
  Vec2 c[3];     // contact points
  Vec2 a[3];     // wedge boundary n_i1
  Vec2 b[3];     // wedge boundary n_i2
  Vec2 mid[3];   // a + b: inside the wedge
};

// Strict planar equilibrium with concurrent lines of action through P (see the header).
bool FeasiblePoint(const Planar& g, const Vec2& p) {
  Vec2 f[3];
  for (int i = 0; i < 3; ++i) {
    const Vec2 d = p - g.c[i];
    if (!(Cross(d, g.a[i]) * Cross(d, g.b[i]) < 0.0)) return false;  // eq. 3.13
    f[i] = d.dot(g.mid[i]) > 0.0 ? d : Vec2(-d);
  }
  const double k0 = Cross(f[1], f[2]), k1 = Cross(f[2], f[0]), k2 = Cross(f[0], f[1]);
  return (k0 > 0.0 && k1 > 0.0 && k2 > 0.0) || (k0 < 0.0 && k1 < 0.0 && k2 < 0.0);
}

struct Line {
  Vec2 q;  // a point
  Vec2 d;  // unit direction
};

}  // namespace

LiOutcome TestForceClosureLi(std::span<const Contact> contacts, double friction, int num_edges) {
  IMAP_CHECK_ARG(contacts.size() == 3, fmt::format("Li's test needs exactly 3 contacts, got {}", contacts.size()));
  IMAP_CHECK_ARG(std::isfinite(friction) && friction >= 0.0,
                 fmt::format("friction must be finite and >= 0, got {}", friction));
  IMAP_CHECK_ARG(num_edges == 0 || (num_edges >= 3 && num_edges <= kMaxConeEdges),
                 fmt::format("num_edges must be 0 (circular) or in [3, {}], got {}", kMaxConeEdges, num_edges));
  // (1) The contact plane S_p.
  const Eigen::Vector3d& c0 = contacts[0].point;
  const Eigen::Vector3d e1 = contacts[1].point - c0, e2 = contacts[2].point - c0;
  const double scale = std::max({e1.norm(), e2.norm(), (contacts[2].point - contacts[1].point).norm()});
  const Eigen::Vector3d nu_raw = e1.cross(e2);
  if (scale == 0.0 || nu_raw.norm() <= kCollinearTol * scale * scale) return LiOutcome::kCollinearContacts;
  const Eigen::Vector3d nu = nu_raw.normalized();
  const Eigen::Vector3d ux = e1.normalized(), uy = nu.cross(ux);
  // Sections of the friction cones by S_p (thesis fig. 3.8), in plane coordinates.
  Planar g;
  for (int i = 0; i < 3; ++i) {
    if (friction == 0.0) return LiOutcome::kConeMissesPlane;
    Eigen::Vector3d b1, b2;
    const bool ok = num_edges == 0 ? SectionCircularCone(contacts[i], friction, nu, b1, b2)
                                   : SectionPolyhedralCone(contacts[i], friction, num_edges, nu, b1, b2);
    if (!ok) return LiOutcome::kConeMissesPlane;
    const Eigen::Vector3d r = (contacts[i].point - c0) / scale;
    g.c[i] = Vec2(r.dot(ux), r.dot(uy));
    g.a[i] = Vec2(b1.dot(ux), b1.dot(uy)).normalized();
    g.b[i] = Vec2(b2.dot(ux), b2.dot(uy)).normalized();
    g.mid[i] = g.a[i] + g.b[i];
  }
  // (2) Arrangement of the cone boundary lines and the lines C_iC_j (disposition H).
  Line lines[9];
  for (int i = 0; i < 3; ++i) {
    lines[2 * i] = {g.c[i], g.a[i]};
    lines[2 * i + 1] = {g.c[i], g.b[i]};
    const int j = (i + 1) % 3;
    lines[6 + i] = {g.c[i], (g.c[j] - g.c[i]).normalized()};
  }
  // Each line's two directions and their angles, once (not per candidate point).
  double line_angle[9];
  for (int l = 0; l < 9; ++l) line_angle[l] = std::atan2(lines[l].d.y(), lines[l].d.x());
  struct Ray {
    double angle;
    Vec2 d;  // unit
  };
  for (int l1 = 0; l1 < 9; ++l1) {
    for (int l2 = l1 + 1; l2 < 9; ++l2) {
      const double den = Cross(lines[l1].d, lines[l2].d);
      if (std::abs(den) < kParallelTol) continue;
      // Candidate point B: intersection of the two lines.
      const Vec2 v = lines[l1].q + (Cross(lines[l2].q - lines[l1].q, lines[l2].d) / den) * lines[l1].d;
      // Lines through B split its neighbourhood into sectors; a disc of radius `reach`
      // meets no other line, so one point per sector samples every incident cell.
      Ray rays[18];
      int na = 0;
      double reach = 1.0;
      for (int l = 0; l < 9; ++l) {
        const double dist = std::abs(Cross(v - lines[l].q, lines[l].d));
        if (l == l1 || l == l2 || dist < kOnLineTol * std::max(1.0, (v - lines[l].q).norm())) {
          const double th = line_angle[l];
          rays[na++] = {th, lines[l].d};
          rays[na++] = {th > 0.0 ? th - std::numbers::pi : th + std::numbers::pi, Vec2(-lines[l].d)};
        } else {
          reach = std::min(reach, dist);
        }
      }
      std::sort(rays, rays + na, [](const Ray& a, const Ray& b) { return a.angle < b.angle; });
      const double h = 0.5 * reach;
      // Two lines at least cross at B (not parallel), so every sector is narrower than pi and
      // its bisector is the sum of its two boundary directions.
      for (int k = 0; k < na; ++k) {
        const Ray& lo = rays[k];
        const Ray& hi = rays[k + 1 < na ? k + 1 : 0];
        const double width = k + 1 < na ? hi.angle - lo.angle : hi.angle + 2.0 * std::numbers::pi - lo.angle;
        if (width < 1e-15) continue;
        if (FeasiblePoint(g, v + h * (lo.d + hi.d).normalized())) return LiOutcome::kForceClosure;
      }
    }
  }
  return LiOutcome::kNoEquilibriumPoint;
}

}  // namespace imap::grasp
