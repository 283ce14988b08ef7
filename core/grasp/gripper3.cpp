#include "core/grasp/gripper3.h"

#include <cmath>

namespace imap::grasp {

using Eigen::Isometry3d;
using Eigen::Vector3d;

const char* ToString(Gripper3Reject reason) {
  switch (reason) {
    case Gripper3Reject::kNone: return "none";
    case Gripper3Reject::kNoFirstContact: return "no_first_contact";
    case Gripper3Reject::kNoSecondContact: return "no_second_contact";
    case Gripper3Reject::kNoThirdContact: return "no_third_contact";
    case Gripper3Reject::kBackFacing: return "back_facing_hit";
    case Gripper3Reject::kOpeningOutOfRange: return "opening_out_of_range";
    case Gripper3Reject::kCount: break;
  }
  return "unknown";
}

namespace {

constexpr int kMaxFacetIterations = 6;

/// True when the projection of p onto triangle f's plane lies inside f
/// (barycentric coordinates >= -tol).
bool ProjectsInside(const geometry::Mesh& mesh, int f, const Vector3d& p, double tol) {
  const Vector3d& a = mesh.corner(f, 0);
  const Vector3d e0 = mesh.corner(f, 1) - a;
  const Vector3d e1 = mesh.corner(f, 2) - a;
  const Vector3d d = p - a;
  const double d00 = e0.dot(e0), d01 = e0.dot(e1), d11 = e1.dot(e1);
  const double d20 = d.dot(e0), d21 = d.dot(e1);
  const double den = d00 * d11 - d01 * d01;
  if (!(den > 0.0)) return false;
  const double v = (d11 * d20 - d01 * d21) / den;
  const double w = (d00 * d21 - d01 * d20) / den;
  return v >= -tol && w >= -tol && v + w <= 1.0 + tol;
}

Contact ContactFromHit(const Vector3d& point, const Vector3d& outward, int face, const Vector3d& z) {
  Contact c;
  c.point = point;
  c.normal = -outward;
  Vector3d t = z.cross(c.normal);
  if (t.squaredNorm() < 1e-12) t = c.normal.unitOrthogonal();
  c.tangent = t.normalized();
  c.face = face;
  return c;
}

/// First hit of the line p + s * dir coming from far on the -dir side, i.e. the
/// surface a finger moving along +dir meets first.
std::optional<geometry::RayHit> HitFromOutside(const ObjectGeometry& object, const Vector3d& p,
                                               const Vector3d& dir) {
  return object.caster.CastRay(p - object.extent * dir, dir, 0.0, 2.0 * object.extent);
}

}  // namespace

Gripper3Reject CalcGripper3Contacts(const Gripper3Model& hand, const ObjectGeometry& object,
                                    const Isometry3d& X_OG, Gripper3Contacts& out) {
  const double rf = hand.tip_radius;
  const double r = hand.tip_spacing;
  const Vector3d o = X_OG.translation();
  const Vector3d x = X_OG.linear().col(0);
  const Vector3d y = X_OG.linear().col(1);
  const Vector3d z = X_OG.linear().col(2);
  const double tol = 1e-9;

  // P1: the double finger closes along -X from the +X side of the grasp plane.
  const auto h1 = HitFromOutside(object, o, -x);
  if (!h1) return Gripper3Reject::kNoFirstContact;
  if (!h1->front_facing) return Gripper3Reject::kBackFacing;
  const Vector3d p1 = h1->point;
  const Vector3d n1 = h1->normal;
  const Vector3d p1t = p1 + rf * n1;  // P'_1

  // P2: tip centre P'_2 on the plane through P'_1 normal to Z (both tips of the
  // finger lie in a plane parallel to the grasp plane), at distance R from
  // P'_1, on the plane of a facet offset by R_f along its normal; the facet is
  // found by a ray near the expected position and refined until P2 lies on it.
  Vector3d guess = p1t + r * y;
  int f2 = -1;
  Vector3d p2t, n2;
  bool found = false;
  for (int it = 0; it < kMaxFacetIterations && !found; ++it) {
    const Vector3d probe = guess - ((guess - o).dot(z)) * z;  // back onto the grasp plane
    const auto h2 = HitFromOutside(object, probe, -x);
    if (!h2) break;
    if (!h2->front_facing) return Gripper3Reject::kBackFacing;
    f2 = h2->face;
    n2 = h2->normal;
    // Line: {q : z.q = z.p1t} ∩ {q : n2.q = n2.a + rf}.
    const double c1 = z.dot(p1t);
    const double c2 = n2.dot(h2->point) + rf;
    const Vector3d u = z.cross(n2);
    const double un = u.squaredNorm();
    if (un < 1e-12) break;  // facet parallel to the finger plane
    const Vector3d q0 = (c1 * n2.cross(u) + c2 * u.cross(z)) / un;  // a point on both planes
    const Vector3d ud = u / std::sqrt(un);
    // |q0 + t ud - p1t|^2 = r^2
    const Vector3d w = q0 - p1t;
    const double b = w.dot(ud);
    const double disc = b * b - (w.squaredNorm() - r * r);
    if (disc < 0.0) break;
    const double sq = std::sqrt(disc);
    const Vector3d ca = q0 + (-b + sq) * ud;
    const Vector3d cb = q0 + (-b - sq) * ud;
    const Vector3d cand = (ca - p1t).dot(y) >= (cb - p1t).dot(y) ? ca : cb;  // eq. 3.6
    if ((cand - p1t).dot(y) <= 0.0) break;
    if (ProjectsInside(object.caster.mesh(), f2, cand - rf * n2, tol)) {
      p2t = cand;
      found = true;
    } else {
      guess = cand;
    }
  }
  if (!found) return Gripper3Reject::kNoSecondContact;
  const Vector3d p2 = p2t - rf * n2;

  // Relocate the frame (eq. 3.7-3.8): Y along the double finger, Z kept, X = Y x Z.
  // (Eq. 3.7 writes Y = P'_1 - P'_2; we take P'_2 - P'_1 so that X keeps pointing
  // to the double finger's side and the frame stays right-handed with Z as approach.)
  const Vector3d yr = (p2t - p1t).normalized();
  const Vector3d xr = yr.cross(z).normalized();
  const Vector3d zr = xr.cross(yr);
  const Vector3d mid = 0.5 * (p1t + p2t);

  // P3: the single finger closes along +X from the -X side, on the line through
  // the midpoint of P'_1 P'_2; P'_3 is where that line meets the facet's offset plane.
  const auto h3 = HitFromOutside(object, mid, xr);
  if (!h3) return Gripper3Reject::kNoThirdContact;
  if (!h3->front_facing) return Gripper3Reject::kBackFacing;
  const Vector3d n3 = h3->normal;
  const double den = n3.dot(xr);
  if (den > -1e-9) return Gripper3Reject::kNoThirdContact;
  const double s = (n3.dot(h3->point) + rf - n3.dot(mid)) / den;
  const Vector3d p3t = mid + s * xr;
  const Vector3d p3 = p3t - rf * n3;
  if (!ProjectsInside(object.caster.mesh(), h3->face, p3, tol)) return Gripper3Reject::kNoThirdContact;

  const double opening = (mid - p3t).dot(xr);
  if (opening < hand.min_opening || opening > hand.max_opening) {
    return Gripper3Reject::kOpeningOutOfRange;
  }

  out.contacts[0] = ContactFromHit(p1, n1, h1->face, zr);
  out.contacts[1] = ContactFromHit(p2, n2, f2, zr);
  out.contacts[2] = ContactFromHit(p3, n3, h3->face, zr);
  out.tips = {p1t, p2t, p3t};
  out.X_OG.setIdentity();
  out.X_OG.linear() << xr, yr, zr;
  out.X_OG.translation() = 0.5 * (p3t + mid);
  out.opening = opening;
  return Gripper3Reject::kNone;
}

}  // namespace imap::grasp
