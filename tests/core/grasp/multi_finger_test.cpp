#include "core/grasp/multi_finger.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <limits>
#include <numbers>
#include <random>

#include "core/geometry/mass_properties.h"
#include "core/geometry/raycast.h"
#include "core/geometry/shapes.h"
#include "core/grasp/grasp_frames.h"

namespace imap::grasp {
namespace {

using Eigen::Isometry3d;
using Eigen::Vector3d;

/// The generator as first written (thesis alg. 10 stepped finely, a whole-mesh
/// closest-point query at every step and every bisection point), kept as the
/// reference the accelerated generator must reproduce bit for bit.
MultiFingerReject ReferenceContacts(const MultiFingerHandModel& hand, const ObjectGeometry& object,
                                    const Isometry3d& X_OG, double spread, MultiFingerContacts& out,
                                    double standoff) {
  const geometry::RayCaster& caster = object.caster;
  const Vector3d o = X_OG.translation();
  const Vector3d z = X_OG.linear().col(2);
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
  auto bisect = [](double lo, double hi, auto&& gap) {
    for (int it = 0; it < 60 && hi - lo > 1e-13; ++it) {
      const double mid = 0.5 * (lo + hi);
      if (gap(mid) > 0.0) lo = mid; else hi = mid;
    }
    return hi;
  };
  for (int i = 0; i < out.num_fingers; ++i) {
    const CoupledFinger& f = hand.fingers[i];
    const double r = f.tip_radius;
    auto tip_at = [&](double t) -> Vector3d { return X_OH * CalcFingertip(f, t, spread); };
    auto mesh_gap = [&](double t) { return caster.ClosestPoint(tip_at(t)).distance - r; };
    if (mesh_gap(f.theta_open) <= 0.0 || caster.Contains(tip_at(f.theta_open))) {
      return MultiFingerReject::kPalmInCollision;
    }
    const int n = std::max(2, hand.closing_steps);
    const double step = (f.theta_closed - f.theta_open) / n;
    Vector3d prev = tip_at(f.theta_open);
    double theta_contact = std::numeric_limits<double>::quiet_NaN();
    for (int k = 1; k <= n && std::isnan(theta_contact); ++k) {
      const double t0 = f.theta_open + (k - 1) * step;
      const double t1 = f.theta_open + k * step;
      const Vector3d cur = tip_at(t1);
      const Vector3d seg = cur - prev;
      const double len = seg.norm();
      prev = cur;
      if (!(len > 0.0)) continue;
      const auto hit = caster.CastRay(cur - seg, seg, 0.0, len + r);
      const bool near_surface = mesh_gap(t1) <= 0.0;
      if (!hit && !near_surface) continue;
      if (hit && !hit->front_facing) return MultiFingerReject::kBackFacing;
      double theta_plane = std::numeric_limits<double>::quiet_NaN();
      if (hit) {
        const Vector3d nf = hit->normal, a = hit->point;
        const double hi = std::min(f.theta_closed, t1 + step);
        auto gap = [&](double t) { return nf.dot(tip_at(t) - a) - r; };
        if (gap(t0) > 0.0 && gap(hi) <= 0.0) theta_plane = bisect(t0, hi, gap);
      }
      double theta;
      if (!std::isnan(theta_plane) && std::abs(mesh_gap(theta_plane)) <= tol) {
        theta = theta_plane;
      } else {
        const double hi = (!std::isnan(theta_plane) && mesh_gap(theta_plane) < 0.0) ? theta_plane : t1;
        if (mesh_gap(hi) > 0.0) continue;
        if (mesh_gap(t0) <= 0.0) return MultiFingerReject::kPalmInCollision;
        theta = bisect(t0, hi, mesh_gap);
      }
      theta_contact = theta;
    }
    if (std::isnan(theta_contact)) return MultiFingerReject::kFingerMissed;
    const Vector3d tip = tip_at(theta_contact);
    const auto cp = caster.ClosestPoint(tip);
    Contact c;
    c.point = cp.point;
    c.face = cp.face;
    const Vector3d nf = caster.face_normals()[cp.face];
    const double plane_gap = nf.dot(tip - cp.point);
    c.normal = std::abs(plane_gap - cp.distance) <= 1e-9 * std::max(r, cp.distance) ? Vector3d(-nf)
                                                                                    : Vector3d((cp.point - tip).normalized());
    Vector3d t = z.cross(c.normal);
    if (t.squaredNorm() < 1e-12) t = c.normal.unitOrthogonal();
    c.tangent = t.normalized();
    out.contacts[i] = c;
    out.tips[i] = tip;
    out.theta[i] = theta_contact;
  }
  return MultiFingerReject::kNone;
}

bool SameBits(const Vector3d& a, const Vector3d& b) { return std::memcmp(a.data(), b.data(), sizeof(double) * 3) == 0; }

// Skipping closing steps far from the object, and bisecting over a short list of
// nearby faces, must change nothing: same outcome, same contacts, same joints.
TEST(MultiFingerTest, AcceleratedGeneratorMatchesReferenceBitForBit) {
  const std::vector<geometry::Mesh> meshes = {geometry::MakeCube(0.06), geometry::MakeDrinkingGlass(0.035, 0.15, 20),
                                              geometry::MakeTorus(0.05, 0.018, 25, 20)};
  std::vector<MultiFingerHandModel> hands = {
      MakeBarrettHand(0.07, 0.058, 1.0 / 3.0, 2.44, std::numbers::pi, 0.008),
      MakeHumanHand({0.045, 0.028, 0.022}, {0.048, 0.03, 0.024}, {0.04, 0.032, 0.028}, 1.0)};
  hands.push_back(hands[0]);
  hands.back().closing_steps = 12;
  std::mt19937_64 rng(2024);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::array<int, static_cast<int>(MultiFingerReject::kCount)> outcomes{};
  for (const geometry::Mesh& mesh : meshes) {
    const geometry::RayCaster caster(mesh);
    const geometry::Aabb box = mesh.CalcBoundingBox();
    const ObjectGeometry object{caster, 1.01 * box.diagonal()};
    for (const MultiFingerHandModel& hand : hands) {
      MultiFingerContacts want, got;
      for (int i = 0; i < 700; ++i) {
        Eigen::Quaterniond q(u(rng), u(rng), u(rng), u(rng));
        q.normalize();
        Isometry3d X_OG = Isometry3d::Identity();
        X_OG.linear() = q.toRotationMatrix();
        X_OG.translation() = box.center() + 0.5 * box.size().cwiseProduct(Vector3d(u(rng), u(rng), u(rng)));
        const double spread = hand.spread_max * 0.5 * (1.0 + u(rng));
        const double standoff = i % 3 == 0 ? 0.0 : 0.03 * (1.0 + u(rng));
        const MultiFingerReject a = ReferenceContacts(hand, object, X_OG, spread, want, standoff);
        const MultiFingerReject b = CalcMultiFingerContacts(hand, object, X_OG, spread, got, standoff);
        ASSERT_EQ(a, b) << i;
        ++outcomes[static_cast<int>(a)];
        if (a != MultiFingerReject::kNone) continue;
        ASSERT_TRUE(want.X_OH.isApprox(got.X_OH, 0.0)) << i;
        for (int k = 0; k < want.num_fingers; ++k) {
          EXPECT_EQ(std::memcmp(&want.theta[k], &got.theta[k], sizeof(double)), 0) << i << " finger " << k;
          EXPECT_TRUE(SameBits(want.tips[k], got.tips[k])) << i;
          EXPECT_TRUE(SameBits(want.contacts[k].point, got.contacts[k].point)) << i;
          EXPECT_TRUE(SameBits(want.contacts[k].normal, got.contacts[k].normal)) << i;
          EXPECT_TRUE(SameBits(want.contacts[k].tangent, got.contacts[k].tangent)) << i;
          EXPECT_EQ(want.contacts[k].face, got.contacts[k].face) << i;
        }
      }
    }
  }
  // The sample exercises contacts, misses and open-hand collisions.
  EXPECT_GT(outcomes[static_cast<int>(MultiFingerReject::kNone)], 500);
  EXPECT_GT(outcomes[static_cast<int>(MultiFingerReject::kFingerMissed)], 500);
  EXPECT_GT(outcomes[static_cast<int>(MultiFingerReject::kPalmInCollision)], 50);
}

// With a memo, the fixed finger (Barrett finger 3) is solved once per palm pose and reused
// over the spreads: the same contacts, bit for bit, as solving every finger each time; a
// rejected candidate stays rejected (its reason may be another failing finger's).
TEST(MultiFingerTest, MemoOverSpreadsGivesTheSameContacts) {
  const std::vector<geometry::Mesh> meshes = {geometry::MakeCube(0.06), geometry::MakeDrinkingGlass(0.035, 0.15, 20)};
  const MultiFingerHandModel hand = MakeBarrettHand(0.07, 0.058, 1.0 / 3.0, 2.44, std::numbers::pi, 0.008);
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  int accepted = 0;
  for (const geometry::Mesh& mesh : meshes) {
    const geometry::RayCaster caster(mesh);
    const geometry::Aabb box = mesh.CalcBoundingBox();
    const ObjectGeometry object{caster, 1.01 * box.diagonal()};
    MultiFingerMemo memo;
    MultiFingerContacts want, got;
    for (int i = 0; i < 300; ++i) {
      Eigen::Quaterniond q(u(rng), u(rng), u(rng), u(rng));
      q.normalize();
      Isometry3d X_OG = Isometry3d::Identity();
      X_OG.linear() = q.toRotationMatrix();
      X_OG.translation() = box.center() + 0.5 * box.size().cwiseProduct(Vector3d(u(rng), u(rng), u(rng)));
      const double standoff = i % 2 == 0 ? 0.0 : 0.02;
      for (const double spread : {0.0, 0.5 * hand.spread_max, hand.spread_max}) {
        const MultiFingerReject a = CalcMultiFingerContacts(hand, object, X_OG, spread, want, standoff);
        const MultiFingerReject b = CalcMultiFingerContacts(hand, object, X_OG, spread, got, standoff, &memo);
        ASSERT_EQ(a == MultiFingerReject::kNone, b == MultiFingerReject::kNone) << i;
        if (a != MultiFingerReject::kNone) continue;
        ++accepted;
        ASSERT_TRUE(want.X_OH.isApprox(got.X_OH, 0.0)) << i;
        for (int k = 0; k < want.num_fingers; ++k) {
          EXPECT_EQ(std::memcmp(&want.theta[k], &got.theta[k], sizeof(double)), 0) << i << " finger " << k;
          EXPECT_TRUE(SameBits(want.tips[k], got.tips[k])) << i;
          EXPECT_TRUE(SameBits(want.contacts[k].point, got.contacts[k].point)) << i;
          EXPECT_TRUE(SameBits(want.contacts[k].normal, got.contacts[k].normal)) << i;
          EXPECT_TRUE(SameBits(want.contacts[k].tangent, got.contacts[k].tangent)) << i;
          EXPECT_EQ(want.contacts[k].face, got.contacts[k].face) << i;
        }
      }
    }
  }
  EXPECT_GT(accepted, 100);
}

TEST(MultiFingerTest, FingertipFollowsEquation39) {
  const double l1 = 0.07, l2 = 0.058, tau = 1.0 / 3.0;
  const MultiFingerHandModel hand = MakeBarrettHand(l1, l2, tau, 2.44, std::numbers::pi, 0.008);
  const CoupledFinger& f3 = hand.fingers[2];  // fixed finger closing towards +Y
  for (double th : {0.0, 0.3, 1.1, 2.0}) {
    const Vector3d tip = CalcFingertip(f3, th, 0.7);  // spread does not move finger 3
    // In the finger plane (Y = closing direction, Z = out of the palm).
    const double y = l1 * std::sin(th) + l2 * std::sin((1 + tau) * th);
    const double zz = l1 * std::cos(th) + l2 * std::cos((1 + tau) * th);
    EXPECT_NEAR(tip.x(), 0.0, 1e-15);
    EXPECT_NEAR(tip.y(), f3.p_HB.y() + y, 1e-15);
    EXPECT_NEAR(tip.z(), zz, 1e-15);
  }
  // Spread turns fingers 1 and 2 towards each other.
  const Vector3d a = CalcFingertip(hand.fingers[0], 0.5, std::numbers::pi / 2);
  const Vector3d b = CalcFingertip(hand.fingers[1], 0.5, std::numbers::pi / 2);
  EXPECT_NEAR(a.y(), b.y(), 1e-12);
  Vector3d base_a, base_b, da, db;
  CalcFingerBase(hand.fingers[0], std::numbers::pi / 2, base_a, da);
  CalcFingerBase(hand.fingers[1], std::numbers::pi / 2, base_b, db);
  EXPECT_TRUE(base_a.isApprox(Vector3d(0.075, 0, 0), 1e-12));
  EXPECT_TRUE(da.isApprox(-Vector3d::UnitX(), 1e-12));
  EXPECT_TRUE(db.isApprox(Vector3d::UnitX(), 1e-12));
  EXPECT_LT(a.x() - base_a.x(), 0.0);
  EXPECT_GT(b.x() - base_b.x(), 0.0);
}

TEST(MultiFingerTest, HumanFingerCouplingsFollowEquation319) {
  const double tau = 0.8;
  const MultiFingerHandModel hand = MakeHumanHand({0.045, 0.025, 0.02}, {0.05, 0.03, 0.02},
                                                  {0.04, 0.03, 0.025}, tau);
  const CoupledFinger& thumb = hand.fingers[0];
  const double th = 0.6;
  const Vector3d tip = CalcFingertip(thumb, th, 0.0);
  const double a1 = th, a2 = (1 + tau) * th, a3 = (1 + 5.0 / 3.0 * tau) * th;
  EXPECT_NEAR(tip.y() - thumb.p_HB.y(), 0.04 * std::sin(a1) + 0.03 * std::sin(a2) + 0.025 * std::sin(a3), 1e-15);
  EXPECT_NEAR(tip.z(), 0.04 * std::cos(a1) + 0.03 * std::cos(a2) + 0.025 * std::cos(a3), 1e-15);
}

void ExpectTouching(const MultiFingerContacts& out, const geometry::RayCaster& caster, double r) {
  for (int i = 0; i < out.num_fingers; ++i) {
    const auto cp = caster.ClosestPoint(out.contacts[i].point);
    EXPECT_LT(cp.distance, 1e-9) << "contact " << i << " off the surface";
    // The tip sphere touches the surface: nearest surface point at exactly r.
    EXPECT_NEAR(caster.ClosestPoint(out.tips[i]).distance, r, 1e-9) << "finger " << i;
    EXPECT_NEAR(out.contacts[i].normal.norm(), 1.0, 1e-12);
    EXPECT_NEAR(out.contacts[i].normal.dot(out.contacts[i].tangent), 0.0, 1e-12);
    // Inward normal points from the contact into the sphere's opposite side.
    EXPECT_GT(out.contacts[i].normal.dot(out.contacts[i].point - out.tips[i]), 0.0);
  }
}

TEST(MultiFingerTest, BarrettClosesOnABox) {
  const geometry::Mesh box = geometry::MakeBox(0.06, 0.06, 0.12);
  const geometry::RayCaster caster(box);
  const ObjectGeometry object{caster, 1.0};
  const MultiFingerHandModel hand = MakeBarrettHand(0.07, 0.058, 1.0 / 3.0, 2.44, std::numbers::pi, 0.008);
  // Approach from +Z down onto the top face.
  Isometry3d X_OG = Isometry3d::Identity();
  X_OG.linear() << Vector3d::UnitX(), -Vector3d::UnitY(), -Vector3d::UnitZ();
  MultiFingerContacts out;
  ASSERT_EQ(CalcMultiFingerContacts(hand, object, X_OG, 0.0, out), MultiFingerReject::kNone);
  EXPECT_NEAR(out.X_OH.translation().z(), 0.06 + hand.palm_clearance, 1e-12);
  ExpectTouching(out, caster, 0.008);
  // Finger 3 presses on the face opposite fingers 1 and 2.
  EXPECT_LT(out.contacts[2].normal.dot(out.contacts[0].normal), -0.5);
  EXPECT_LT(out.contacts[2].normal.dot(out.contacts[1].normal), -0.5);
}

TEST(MultiFingerTest, BarrettAndHumanOnCylinderFrames) {
  const geometry::Mesh cyl = geometry::MakeCylinder(0.035, 0.16, 48);
  const geometry::RayCaster caster(cyl);
  const ObjectGeometry object{caster, 1.0};
  const auto mp = geometry::CalcMassProperties(cyl);
  const MultiFingerHandModel barrett = MakeBarrettHand(0.07, 0.058, 1.0 / 3.0, 2.44, std::numbers::pi, 0.008);
  const MultiFingerHandModel human = MakeHumanHand({0.045, 0.025, 0.02}, {0.05, 0.03, 0.02},
                                                   {0.04, 0.03, 0.025}, 0.8);
  int ok_b = 0, ok_h = 0;
  for (const GraspFrame& f : GenerateGraspFrames(cyl, mp, GraspFrameOptions{})) {
    MultiFingerContacts out;
    if (CalcMultiFingerContacts(barrett, object, f.X_OG, 0.3, out) == MultiFingerReject::kNone) {
      ++ok_b;
      ExpectTouching(out, caster, 0.008);
    }
    if (CalcMultiFingerContacts(human, object, f.X_OG, 0.0, out) == MultiFingerReject::kNone) {
      ++ok_h;
      ExpectTouching(out, caster, 0.008);
    }
  }
  EXPECT_GT(ok_b, 10);
  EXPECT_GT(ok_h, 10);
}

}  // namespace
}  // namespace imap::grasp
