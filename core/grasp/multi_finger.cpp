#include "core/grasp/multi_finger.h"

#include <cmath>
#include <numbers>

#include "core/common/check.h"

namespace imap::grasp {

using Eigen::Isometry3d;
using Eigen::Vector3d;

const char* ToString(MultiFingerReject reason) {
  switch (reason) {
    case MultiFingerReject::kNone: return "none";
    case MultiFingerReject::kPalmInCollision: return "finger_in_collision_when_open";
    case MultiFingerReject::kFingerMissed: return "finger_missed";
    case MultiFingerReject::kBackFacing: return "back_facing_hit";
    case MultiFingerReject::kCount: break;
  }
  return "unknown";
}

void CalcFingerBase(const CoupledFinger& finger, double spread, Vector3d& p_HB, Vector3d& d_H) {
  const double s = finger.spread_sign * spread;
  const double a = finger.closing_angle + s;
  d_H = Vector3d(std::cos(a), std::sin(a), 0.0);
  const Eigen::Matrix3d R = Eigen::AngleAxisd(s, Vector3d::UnitZ()).toRotationMatrix();
  p_HB = finger.p_HS + R * (finger.p_HB - finger.p_HS);
}

namespace {

/// Fingertip centre in H from the finger's inner joint p_HB and closing direction
/// d_H (CalcFingerBase): the chain of eq. 3.9 / 3.19. The one formula every
/// fingertip position comes from, so that hoisting the base out of the closing
/// loop changes no bit.
Vector3d ChainTip(const CoupledFinger& finger, const Vector3d& p_HB, const Vector3d& d_H, double theta) {
  Vector3d p = p_HB;
  for (int k = 0; k < finger.num_links; ++k) {
    const double phi = finger.offset[k] + finger.gain[k] * theta;
    p += finger.length[k] * (std::sin(phi) * d_H + std::cos(phi) * Vector3d::UnitZ());
  }
  return p;
}

/// Signed gap between the fingertip sphere at p_O and facet plane (n, a): n.(p - a) - r.
double PlaneGap(double tip_radius, const Vector3d& p_O, const Vector3d& n, const Vector3d& a) {
  return n.dot(p_O - a) - tip_radius;
}

/// Bisection for the first theta in [lo, hi] where `touches(theta, half_width)`,
/// given !touches(lo) and touches(hi); half_width [rad] bounds how far from the
/// queried theta every later query lies.
template <typename Touches>
double Bisect(double lo, double hi, Touches&& touches) {
  for (int it = 0; it < 60 && hi - lo > 1e-13; ++it) {
    const double mid = 0.5 * (lo + hi);
    if (!touches(mid, 0.5 * (hi - lo))) lo = mid; else hi = mid;
  }
  return hi;
}

}  // namespace

Vector3d CalcFingertip(const CoupledFinger& finger, double theta, double spread) {
  Vector3d p, d;
  CalcFingerBase(finger, spread, p, d);
  return ChainTip(finger, p, d, theta);
}

Isometry3d CalcHandShapePose(const MultiFingerHandModel& hand, const HandShape& shape, double theta, double spread) {
  Isometry3d X = shape.X_HS_open;
  int sign = shape.spread_sign;
  Vector3d pivot = shape.p_HS;
  if (shape.finger >= 0) {
    const CoupledFinger& f = hand.fingers[static_cast<std::size_t>(shape.finger)];
    // The chain at zero spread: joint `link` moves from its open position to its position at
    // theta, and the link turns about the joint axis n = Z x d by gain * (theta - theta_open),
    // which takes Z towards d as the link angles phi grow (ChainTip).
    const Vector3d d(std::cos(f.closing_angle), std::sin(f.closing_angle), 0.0);
    Vector3d p_open = f.p_HB, p = f.p_HB;
    for (int k = 0; k < shape.link; ++k) {
      const double phi_open = f.offset[k] + f.gain[k] * f.theta_open, phi = f.offset[k] + f.gain[k] * theta;
      p_open += f.length[k] * (std::sin(phi_open) * d + std::cos(phi_open) * Vector3d::UnitZ());
      p += f.length[k] * (std::sin(phi) * d + std::cos(phi) * Vector3d::UnitZ());
    }
    const double turn = f.gain[shape.link] * (theta - f.theta_open);
    const Eigen::Matrix3d R = Eigen::AngleAxisd(turn, Vector3d::UnitZ().cross(d)).toRotationMatrix();
    X.linear() = R * X.linear();
    X.translation() = p + R * (X.translation() - p_open);
    sign = f.spread_sign;
    pivot = f.p_HS;
  }
  if (sign != 0) {
    const Eigen::Matrix3d R = Eigen::AngleAxisd(sign * spread, Vector3d::UnitZ()).toRotationMatrix();
    X.linear() = R * X.linear();
    X.translation() = pivot + R * (X.translation() - pivot);
  }
  return X;
}

MultiFingerReject CalcMultiFingerContacts(const MultiFingerHandModel& hand, const ObjectGeometry& object,
                                          const Isometry3d& X_OG, double spread,
                                          MultiFingerContacts& out, double standoff, MultiFingerMemo* memo) {
  IMAP_CHECK_ARG(!hand.fingers.empty() &&
                     static_cast<int>(hand.fingers.size()) <= MultiFingerContacts::kMaxFingers,
                 "hand must have 1..5 fingers");
  const Vector3d o = X_OG.translation();
  const Vector3d z = X_OG.linear().col(2);
  const geometry::RayCaster& caster = object.caster;

  // Palm on the approach axis, just outside the first surface met along +Z.
  Isometry3d X_OH = X_OG;
  if (const auto hit = caster.CastRay(o - object.extent * z, z, 0.0, 2.0 * object.extent)) {
    if (!hit->front_facing) return MultiFingerReject::kBackFacing;
    X_OH.translation() = hit->point - (hand.palm_clearance + standoff) * z;
  } else {
    X_OH.translation() = o - (hand.default_standoff + standoff) * z;
  }

  out.num_fingers = static_cast<int>(hand.fingers.size());
  out.spread = spread;
  out.X_OH = X_OH;
  const double tol = 1e-10 * object.extent;
  // Allowance for rounding in the fingertip positions and face distances [m].
  const double margin = 1e-9 * object.extent;
  const Vector3d box_center = caster.bounding_box().center();
  constexpr int kMaxBlock = 32;  // closing steps skipped at most by one test

  // Each finger's contact depends on the palm pose, the spread and the finger alone. A finger
  // that does not spread gives the same answer for every spread of one palm pose: with a `memo`
  // it is solved first and its answer kept, so the other spreads of the pose reuse it (and are
  // rejected at once when it fails). The grasps are those of solving every finger in turn; only
  // the reason given when several fingers fail may be another finger's.
  auto solve_finger = [&](int i) -> MultiFingerReject {
    const CoupledFinger& f = hand.fingers[i];
    const double r = f.tip_radius;
    Vector3d p_HB, d_H;
    CalcFingerBase(f, spread, p_HB, d_H);
    // Fingertip centre in O at actuated angle theta.
    auto tip_at = [&](double theta) -> Vector3d { return X_OH * ChainTip(f, p_HB, d_H, theta); };
    // Bound on the fingertip's speed |d tip / d theta| [m/rad]: each link turns at gain_k.
    double speed = 0.0;
    for (int k = 0; k < f.num_links; ++k) speed += f.length[k] * std::abs(f.gain[k]);

    const Vector3d open_tip = tip_at(f.theta_open);
    if (caster.IsWithinDistance(open_tip, r) || caster.Contains(open_tip, out.hits)) {
      return MultiFingerReject::kPalmInCollision;
    }

    const int n = std::max(2, hand.closing_steps);
    const double step = (f.theta_closed - f.theta_open) / n;
    Vector3d prev = open_tip;
    double theta_contact = std::numeric_limits<double>::quiet_NaN();
    geometry::ClosestPointResult plane_cp;  // of the fingertip at the last plane solution
    bool plane_contact = false;             // the contact is that plane solution
    // Conservative advancement over blocks of closing steps: every point a step
    // in a block examines (its fingertip sphere, its ray from the previous tip,
    // len + r <= speed * step + r long) lies within `reach` of the tip at the
    // block's middle; when no face is that near, no step of the block can hit or
    // touch anything, so the block is skipped (no ray, no overlap query, no
    // fingertip) with the same outcome as stepping through it. The block grows
    // while the finger is far from the object and shrinks near it.
    int block = 4;
    int checked_until = 0;  // steps <= this were already covered by a block test
    for (int k = 1; k <= n && std::isnan(theta_contact); ++k) {
      if (k > checked_until) {
        const int m = std::min(block, n - k + 1);
        const double ta = f.theta_open + (k - 1) * step;
        const double tb = f.theta_open + (k - 1 + m) * step;
        const Vector3d c = tip_at(0.5 * (ta + tb));
        // Embree decides ray hits in float: allow for its rounding (relative to
        // the coordinates in its frame, centred on the box) a hundredfold.
        const double float_slack = 1e-5 * (object.extent + (c - box_center).norm());
        const double reach = 2.0 * r + speed * (0.5 * (tb - ta) + step) * (1.0 + 1e-9) + margin + float_slack;
        checked_until = k - 1 + m;
        if (!caster.IsWithinDistance(c, reach)) {
          block = std::min(2 * block, kMaxBlock);
          k = checked_until;
          prev = tip_at(f.theta_open + k * step);
          continue;
        }
        block = std::max(1, block / 2);
      }
      const double t0 = f.theta_open + (k - 1) * step;
      const double t1 = f.theta_open + k * step;
      const Vector3d cur = tip_at(t1);
      const Vector3d seg = cur - prev;
      const double len = seg.norm();
      prev = cur;
      if (!(len > 0.0)) continue;
      const auto hit = caster.CastRay(cur - seg, seg, 0.0, len + r);
      if (!hit && !caster.IsWithinDistance(cur, r)) continue;
      if (hit && !hit->front_facing) return MultiFingerReject::kBackFacing;

      // Eq. 3.11 / 3.19 with the tip radius: the sphere touches the facet plane.
      double theta_plane = std::numeric_limits<double>::quiet_NaN();
      int plane_face = -1;
      if (hit) {
        plane_face = hit->face;
        const Vector3d nf = hit->normal;
        const Vector3d a = hit->point;
        const double hi = std::min(f.theta_closed, t1 + step);
        auto gap = [&](double t) { return PlaneGap(r, tip_at(t), nf, a); };
        if (gap(t0) > 0.0 && gap(hi) <= 0.0) {
          theta_plane = Bisect(t0, hi, [&](double t, double) { return !(gap(t) > 0.0); });
        }
      }
      // Verify against the whole mesh: the plane may be met outside its facet,
      // or an edge or another facet may be met first. Then solve the exact
      // sphere-to-mesh first contact by bisection on the overlap test (exactly
      // "sphere-to-mesh gap <= 0", decided without a closest-point query).
      // (Seeded with the hit face, the closest-point query gives the unseeded answer in one
      // traversal; when the plane solution is the contact, its closest point is the contact's.)
      double theta;
      if (!std::isnan(theta_plane)) plane_cp = caster.ClosestPoint(tip_at(theta_plane), plane_face);
      const double plane_mesh_gap =
          std::isnan(theta_plane) ? std::numeric_limits<double>::quiet_NaN() : plane_cp.distance - r;
      if (!std::isnan(theta_plane) && std::abs(plane_mesh_gap) <= tol) {
        theta = theta_plane;
        plane_contact = true;
      } else {
        const double hi = (!std::isnan(theta_plane) && plane_mesh_gap < 0.0) ? theta_plane : t1;
        // Every fingertip this bisection visits lies within speed * (hi - t0) / 2
        // of the one at the interval's middle, so the faces within that much
        // more than r of it are all any of them can touch: one traversal, then
        // each overlap test runs over that short list, with the same answers.
        const Vector3d mid_tip = tip_at(0.5 * (t0 + hi));
        const double reach = r + speed * 0.5 * (hi - t0) + margin + 1e-9 * mid_tip.norm();
        caster.CollectFacesNear(mid_tip, reach, out.faces);
        // Each test also drops the faces too far from it for any later fingertip
        // (within speed * half_width of this one) to touch.
        auto touches_near = [&](double t, double half_width) {
          const Vector3d p = tip_at(t);
          const double keep = r + speed * half_width * (1.0 + 1e-9) + margin + 1e-9 * p.norm();
          return caster.IsWithinDistancePruning(p, r, keep, out.faces);
        };
        if (!touches_near(hi, hi - t0)) continue;  // not touching yet in this step
        if (touches_near(t0, hi - t0)) return MultiFingerReject::kPalmInCollision;
        theta = Bisect(t0, hi, touches_near);
        plane_contact = false;
      }
      theta_contact = theta;
    }
    if (std::isnan(theta_contact)) return MultiFingerReject::kFingerMissed;

    const Vector3d tip = tip_at(theta_contact);
    // The bisection's face list holds a face within r of the last touching fingertip, near
    // this one: a seed for the exact query (the same answer as unseeded).
    const geometry::ClosestPointResult cp = plane_contact      ? plane_cp
                                            : out.faces.empty() ? caster.ClosestPoint(tip)
                                                                : caster.ClosestPoint(tip, out.faces.front());
    Contact c;
    c.point = cp.point;
    c.face = cp.face;
    // Inside a facet the contact normal is the facet's; on an edge or vertex it
    // is the direction from the sphere centre to the closest point.
    const Vector3d nf = caster.face_normals()[cp.face];
    const double plane_gap = nf.dot(tip - cp.point);
    c.normal = std::abs(plane_gap - cp.distance) <= 1e-9 * std::max(r, cp.distance)
                   ? Vector3d(-nf)
                   : Vector3d((cp.point - tip).normalized());
    Vector3d t = z.cross(c.normal);
    if (t.squaredNorm() < 1e-12) t = c.normal.unitOrthogonal();
    c.tangent = t.normalized();
    out.contacts[i] = c;
    out.tips[i] = tip;
    out.theta[i] = theta_contact;
    return MultiFingerReject::kNone;
  };

  // Without a memo the fingers go in their order (so the reason is the first failing finger's).
  std::array<int, MultiFingerContacts::kMaxFingers> order{};
  int n_order = 0;
  for (int i = 0; i < out.num_fingers; ++i)
    if (memo == nullptr || hand.fingers[i].spread_sign == 0) order[n_order++] = i;
  for (int i = 0; i < out.num_fingers; ++i)
    if (memo != nullptr && hand.fingers[i].spread_sign != 0) order[n_order++] = i;
  for (int k = 0; k < n_order; ++k) {
    const int i = order[k];
    MultiFingerMemo::Finger* m =
        memo != nullptr && hand.fingers[i].spread_sign == 0 ? &memo->fingers[static_cast<std::size_t>(i)] : nullptr;
    if (m != nullptr && m->valid && m->X_OH.matrix() == X_OH.matrix()) {
      if (m->reject != MultiFingerReject::kNone) return m->reject;
      out.contacts[i] = m->contact;
      out.tips[i] = m->tip;
      out.theta[i] = m->theta;
      continue;
    }
    const MultiFingerReject r = solve_finger(i);
    if (m != nullptr) {
      m->valid = true;
      m->X_OH = X_OH;
      m->reject = r;
      m->contact = out.contacts[i];
      m->tip = out.tips[i];
      m->theta = out.theta[i];
    }
    if (r != MultiFingerReject::kNone) return r;
  }
  return MultiFingerReject::kNone;
}

MultiFingerHandModel MakeBarrettHand(double inner_length, double outer_length, double tau,
                                     double theta_max, double spread_max, double tip_radius,
                                     double pivot_offset, double base_radius) {
  IMAP_CHECK_ARG(inner_length > 0 && outer_length > 0, "Barrett link lengths must be > 0");
  IMAP_CHECK_ARG(theta_max > 0, "Barrett theta_max must be > 0");
  MultiFingerHandModel hand;
  hand.type = "barrett";
  hand.spread_min = 0.0;
  hand.spread_max = spread_max;
  auto finger = [&](const char* name, Vector3d pivot, Vector3d base, double closing, int sign) {
    CoupledFinger f;
    f.name = name;
    f.p_HS = pivot;
    f.p_HB = base;
    f.closing_angle = closing;
    f.spread_sign = sign;
    f.num_links = 2;
    f.length = {inner_length, outer_length, 0.0};
    // Eq. 3.9: inner link at theta_1, outer link at theta_0 + (1 + tau) theta_1.
    f.gain = {1.0, 1.0 + tau, 0.0};
    f.offset = {0.0, 0.0, 0.0};
    f.theta_open = 0.0;
    f.theta_closed = theta_max;
    f.tip_radius = tip_radius;
    return f;
  };
  const double half_pi = std::numbers::pi / 2;
  // Fingers 1 and 2 on one side close towards -Y at zero spread and turn
  // towards each other as they spread; finger 3 is fixed and closes towards +Y.
  hand.fingers.push_back(finger("finger_1", Vector3d(pivot_offset, 0, 0), Vector3d(pivot_offset, base_radius, 0),
                                -half_pi, -1));
  hand.fingers.push_back(finger("finger_2", Vector3d(-pivot_offset, 0, 0), Vector3d(-pivot_offset, base_radius, 0),
                                -half_pi, 1));
  hand.fingers.push_back(finger("finger_3", Vector3d::Zero(), Vector3d(0, -base_radius, 0), half_pi, 0));
  return hand;
}

MultiFingerHandModel MakeHumanHand(const std::array<double, 3>& index_links,
                                   const std::array<double, 3>& middle_links,
                                   const std::array<double, 3>& thumb_links, double tau,
                                   double tip_radius) {
  MultiFingerHandModel hand;
  hand.type = "human_hand";
  auto finger = [&](const char* name, const std::array<double, 3>& links, Vector3d base, double closing) {
    for (double l : links) IMAP_CHECK_ARG(l > 0, std::string("human hand link lengths must be > 0 (") + name + ")");
    CoupledFinger f;
    f.name = name;
    f.p_HB = base;
    f.closing_angle = closing;
    f.spread_sign = 0;
    f.num_links = 3;
    f.length = links;
    // Thesis 3.7.1: theta_3 = tau theta_2, theta_4 = 2/3 theta_3, so the link
    // angles are theta_2, (1 + tau) theta_2, (1 + 5/3 tau) theta_2 (eq. 3.19).
    f.gain = {1.0, 1.0 + tau, 1.0 + 5.0 / 3.0 * tau};
    f.offset = {0.0, 0.0, 0.0};
    f.theta_open = -0.5;  // fingers spread open (hyper-extended) before closing
    f.theta_closed = 1.6;
    f.tip_radius = tip_radius;
    return f;
  };
  const double half_pi = std::numbers::pi / 2;
  hand.fingers.push_back(finger("thumb", thumb_links, Vector3d(0.0, -0.04, 0), half_pi));
  hand.fingers.push_back(finger("index", index_links, Vector3d(0.015, 0.04, 0), -half_pi));
  hand.fingers.push_back(finger("middle", middle_links, Vector3d(-0.015, 0.04, 0), -half_pi));
  return hand;
}

}  // namespace imap::grasp
