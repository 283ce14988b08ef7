#include "core/grasp/gripper3.h"

#include <cmath>
#include <limits>
#include <numbers>
#include <optional>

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

constexpr int kMaxTraceSteps = 400;

/// A fingertip sphere touching the object: its centre, and the contact.
struct Touch {
  Vector3d centre;
  Vector3d point;
  Vector3d outward;  ///< unit outward surface normal at the contact
  int face = -1;
};

/// The first touch found by TraceFirstTouch: the path parameter and the closest
/// surface point of the sphere centre there (ClosestPoint of that centre).
struct TraceResult {
  double s = 0.0;
  geometry::ClosestPointResult cp;
};

/// The contact of a sphere of radius `rf` centred at `c`, which touches the
/// surface (distance rf), from `cp` = ClosestPoint(c): the closest surface
/// point; the normal is the facet's when the contact is inside a facet, else
/// the direction to the centre (edge and vertex contacts).
Touch MakeTouch(const geometry::RayCaster& caster, const Vector3d& c, const geometry::ClosestPointResult& cp) {
  Touch t;
  t.centre = c;
  t.point = cp.point;
  t.face = cp.face;
  const Vector3d nf = caster.face_normals()[cp.face];
  const double plane_gap = nf.dot(c - cp.point);
  t.outward = std::abs(plane_gap - cp.distance) <= 1e-9 * std::max(1e-300, cp.distance)
                  ? nf
                  : Vector3d((c - cp.point) / cp.distance);
  return t;
}

/// Sphere tracing along a path p(s), s in [0, s_max], for the first s at which
/// a sphere of radius rf centred at p(s) touches the mesh: advancing by the
/// free distance never overshoots, so the first touch is exact (to `tol`).
/// `speed` bounds |dp/ds| (1 for a line, R for a circle parameterised by angle).
///
/// Plain sphere tracing converges geometrically, slowly when the path grazes
/// the surface (hundreds of distance queries). So each step also tries a
/// Newton step: `predict(s, q, cp, gap)` is the step along the path to where
/// the sphere meets the tangent plane of the distance at q (through the closest
/// point cp.point, normal q - cp.point), 0 if the path never meets it: exact in
/// one step for a facet met inside, an undershoot for a convex edge or vertex.
/// The Newton step is capped at a path length of rf and kept only if the sphere
/// there does not penetrate (gap >= -tol); otherwise the conservative step is
/// taken. The cap keeps the swept sphere's unexplored sliver under 0.12 rf
/// thick, and the hand-collision filter checks the tips on the exact geometry
/// afterwards.
///
/// Every closest-point query is seeded with a face near its answer (`hint` for
/// the start: the face the approach ray hit, or the touch the path swings from;
/// then the previous query's closest face, whose distance from the new point is
/// at most the previous distance plus the step): the same closest points bit for
/// bit as unseeded queries, in one BVH traversal each. Returns the touch and its closest point, which
/// MakeTouch takes instead of querying the same centre again.
template <typename Path, typename Predict>
std::optional<TraceResult> TraceFirstTouch(const geometry::RayCaster& caster, Path&& p, Predict&& predict,
                                           double s_max, double speed, double rf, double tol, int hint) {
  // A sphere reaching deeper than tol ends the trace without a touch (started inside, or
  // stepped in) or rejects a Newton trial: ClosestPointIfClear decides that as
  // `distance - rf < -tol` does, and stops its search at the first face that deep.
  double s = 0.0;
  Vector3d q = p(s);
  const auto cp0 = caster.ClosestPointIfClear(q, hint, rf, tol);
  if (!cp0) return std::nullopt;  // started inside
  geometry::ClosestPointResult cp = *cp0;
  const double cap = rf / speed;
  for (int i = 0; i < kMaxTraceSteps && s <= s_max; ++i) {
    const double gap = cp.distance - rf;
    if (gap <= tol) return TraceResult{s, cp};  // touching (gap >= -tol here)
    const double step = gap / speed;
    const double newton = cp.distance > 0.0 ? std::min(predict(s, q, cp, gap), cap) : 0.0;
    if (newton > step) {
      const Vector3d q_trial = p(s + newton);
      if (const auto cp_trial = caster.ClosestPointIfClear(q_trial, cp.face, rf, tol)) {
        s += newton;
        q = q_trial;
        cp = *cp_trial;
        continue;
      }
    }
    s += step;
    q = p(s);
    const auto cp_next = caster.ClosestPointIfClear(q, cp.face, rf, tol);
    if (!cp_next) return std::nullopt;  // stepped inside: the loop would end without a touch
    cp = *cp_next;
  }
  return std::nullopt;
}

/// TraceFirstTouch's Newton step on the line o + s u (u unit): gap / rate, rate = the
/// distance's decrease per unit s by its tangent plane; 0 when moving away from it.
double PredictLine(const Vector3d& u, const Vector3d& q, const geometry::ClosestPointResult& cp, double gap) {
  const double rate = -(q - cp.point).dot(u) / cp.distance;
  return rate > 0.0 ? gap / rate : 0.0;
}

/// TraceFirstTouch's Newton step on the circle c + r (cos phi x + sin phi y) at q = p(phi):
/// the smallest angle step at which the tangent plane's distance g . (p - cp.point)
/// (g the unit gradient) falls to rf, solved exactly: a cos phi' + b sin phi' = const
/// with a = g . x, b = g . y. (A linear step on the angle overshoots: the circle bends
/// towards the surface.) 0 when the circle never comes that close to the plane.
double PredictCircle(const Vector3d& c, double r, const Vector3d& x, const Vector3d& y, double phi,
                     const Vector3d& q, const geometry::ClosestPointResult& cp, double gap) {
  const Vector3d g = (q - cp.point) / cp.distance;
  const double a = g.dot(x), b = g.dot(y);
  const double rho = std::hypot(a, b);
  const double level = g.dot(q - c) / r - gap / r;  // a cos phi' + b sin phi' at the touch
  if (!(rho > 0.0) || std::abs(level) >= rho) return 0.0;
  const double alpha = std::atan2(b, a), beta = std::acos(level / rho);
  double best = std::numeric_limits<double>::infinity();
  for (const double target : {alpha + beta, alpha - beta}) {
    double d = std::remainder(target - phi, 2.0 * std::numbers::pi);
    if (d <= 0.0) d += 2.0 * std::numbers::pi;
    best = std::min(best, d);
  }
  return best;
}

/// Where the line o + s d (d unit, s >= 0) enters the box grown by `grow` on every side: before
/// that s, a sphere of radius < grow centred on the line is clear of everything inside the box.
/// +inf when the line misses the grown box.
double EnterGrownBox(const geometry::Aabb& box, double grow, const Vector3d& o, const Vector3d& d) {
  double s_in = 0.0, s_out = std::numeric_limits<double>::infinity();
  for (int k = 0; k < 3; ++k) {
    const double lo = box.min[k] - grow, hi = box.max[k] + grow;
    if (d[k] == 0.0) {
      if (o[k] < lo || o[k] > hi) return std::numeric_limits<double>::infinity();
      continue;
    }
    double a = (lo - o[k]) / d[k], b = (hi - o[k]) / d[k];
    if (a > b) std::swap(a, b);
    s_in = std::max(s_in, a);
    s_out = std::min(s_out, b);
  }
  return s_in <= s_out ? s_in : std::numeric_limits<double>::infinity();
}

Contact ContactFromTouch(const Touch& t, const Vector3d& z) {
  Contact c;
  c.point = t.point;
  c.normal = -t.outward;
  Vector3d tangent = z.cross(c.normal);
  if (tangent.squaredNorm() < 1e-12) tangent = c.normal.unitOrthogonal();
  c.tangent = tangent.normalized();
  c.face = t.face;
  return c;
}

}  // namespace

// Thesis algorithm 9, solved exactly on the mesh: the thesis intersects the
// grasp plane with facet planes offset by R_f; the union of those offset
// planes (restricted to the facets) is the offset surface {dist = R_f}, and
// we find the fingertip centres on it by sphere tracing on the exact
// point-to-mesh distance. On coarse meshes (large facets) this gives the
// thesis' points; on fine meshes (scans) it also handles contacts on edges
// and vertices, where the facet-plane construction has no solution.
Gripper3Reject CalcGripper3Contacts(const Gripper3Model& hand, const ObjectGeometry& object,
                                    const Isometry3d& X_OG, Gripper3Contacts& out) {
  const geometry::RayCaster& caster = object.caster;
  const double rf = hand.tip_radius;
  const double r = hand.tip_spacing;
  const double far = object.extent;
  const double tol = Gripper3TraceTolerance(far);
  const Vector3d o = X_OG.translation();
  const Vector3d x = X_OG.linear().col(0);
  const Vector3d y = X_OG.linear().col(1);
  const Vector3d z = X_OG.linear().col(2);

  // P1: the ray along X meets the object; the first tip closes along -X on that
  // line from outside until it touches (P'_1 = its centre).
  const auto h1 = caster.CastRay(o + far * x, -x, 0.0, 2.0 * far);
  if (!h1) return Gripper3Reject::kNoFirstContact;
  if (!h1->front_facing) return Gripper3Reject::kBackFacing;
  // The straight traces start where the tip's centre line enters the object's bounding box
  // grown by the tip radius and a margin far above rounding: no touch is possible before.
  const double grow = rf + 1e-9 * far;
  const double enter1 = EnterGrownBox(caster.bounding_box(), grow, o + far * x, -x);
  if (!(enter1 <= 2.0 * far)) return Gripper3Reject::kNoFirstContact;
  const Vector3d start1 = o + (far - enter1) * x;
  const auto s1 = TraceFirstTouch(
      caster, [&](double s) { return Vector3d(start1 - s * x); },
      [&](double, const Vector3d& q, const geometry::ClosestPointResult& cp, double gap) {
        return PredictLine(-x, q, cp, gap);
      },
      2.0 * far - enter1, 1.0, rf, tol, h1->face);
  if (!s1) return Gripper3Reject::kNoFirstContact;
  const Touch t1 = MakeTouch(caster, start1 - s1->s * x, s1->cp);

  // P2: the second tip of the same finger is R from P'_1 in the plane through
  // P'_1 parallel to the grasp plane, on the +Y side (eq. 3.6): swing a circle
  // of radius R about P'_1 from +X (outside) through +Y until the tip touches.
  const Vector3d c1 = t1.centre;
  const auto circle = [&](double phi) { return Vector3d(c1 + r * (std::cos(phi) * x + std::sin(phi) * y)); };
  const auto predict = [&](double phi, const Vector3d& q, const geometry::ClosestPointResult& cp, double gap) {
    return PredictCircle(c1, r, x, y, phi, q, cp, gap);
  };
  const auto phi2 = TraceFirstTouch(caster, circle, predict, std::numbers::pi, r, rf, tol, t1.face);
  if (!phi2) return Gripper3Reject::kNoSecondContact;
  const Touch t2 = MakeTouch(caster, circle(phi2->s), phi2->cp);
  if ((t2.centre - c1).dot(y) <= 0.0) return Gripper3Reject::kNoSecondContact;

  // Relocate the frame (eq. 3.7-3.8): Y along the double finger, Z kept, X = Y x Z.
  // (Eq. 3.7 writes Y = P'_1 - P'_2; we take P'_2 - P'_1 so that X keeps pointing
  // to the double finger's side and the frame stays right-handed with Z as approach.)
  const Vector3d yr = (t2.centre - c1).normalized();
  const Vector3d xr = yr.cross(z).normalized();
  const Vector3d zr = xr.cross(yr);
  const Vector3d mid = 0.5 * (c1 + t2.centre);

  // P3: the single finger closes along +X on the line through the midpoint of
  // P'_1 P'_2, from outside, until its tip touches.
  const auto h3 = caster.CastRay(mid - far * xr, xr, 0.0, 2.0 * far);
  if (!h3) return Gripper3Reject::kNoThirdContact;
  // The tip touches no later than its centre comes within rf of the surface point the ray hits,
  // so the opening is at least (mid - hit).xr + rf: too wide already, the trace is not needed.
  // The slack covers Embree's float hit point (rays start `far` away) and the trace's tolerance.
  const double slack = 1e-5 * far;
  if ((mid - h3->point).dot(xr) + rf - slack > hand.max_opening) return Gripper3Reject::kOpeningOutOfRange;
  const double enter3 = EnterGrownBox(caster.bounding_box(), grow, mid - far * xr, xr);
  if (!(enter3 <= 2.0 * far)) return Gripper3Reject::kNoThirdContact;
  const Vector3d start3 = mid - (far - enter3) * xr;
  const auto s3 = TraceFirstTouch(
      caster, [&](double s) { return Vector3d(start3 + s * xr); },
      [&](double, const Vector3d& q, const geometry::ClosestPointResult& cp, double gap) {
        return PredictLine(xr, q, cp, gap);
      },
      2.0 * far - enter3, 1.0, rf, tol, h3->face);
  if (!s3) return Gripper3Reject::kNoThirdContact;
  const Touch t3 = MakeTouch(caster, start3 + s3->s * xr, s3->cp);

  const double opening = (mid - t3.centre).dot(xr);
  if (opening < hand.min_opening || opening > hand.max_opening) return Gripper3Reject::kOpeningOutOfRange;

  out.contacts[0] = ContactFromTouch(t1, zr);
  out.contacts[1] = ContactFromTouch(t2, zr);
  out.contacts[2] = ContactFromTouch(t3, zr);
  out.tips = {t1.centre, t2.centre, t3.centre};
  out.X_OG.setIdentity();
  out.X_OG.linear() << xr, yr, zr;
  out.X_OG.translation() = 0.5 * (t3.centre + mid);
  out.opening = opening;
  return Gripper3Reject::kNone;
}

}  // namespace imap::grasp
