#include "core/grasp/multi_finger.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "core/geometry/mass_properties.h"
#include "core/geometry/shapes.h"
#include "core/grasp/grasp_frames.h"

namespace imap::grasp {
namespace {

using Eigen::Isometry3d;
using Eigen::Vector3d;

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
