#include "core/grasp/gripper3.h"

#include <gtest/gtest.h>

#include <cmath>

#include "core/geometry/mass_properties.h"
#include "core/geometry/shapes.h"
#include "core/grasp/grasp_frames.h"

namespace imap::grasp {
namespace {

using Eigen::Isometry3d;
using Eigen::Vector3d;

Isometry3d FrameAt(const Vector3d& x, const Vector3d& z, const Vector3d& o) {
  Isometry3d X = Isometry3d::Identity();
  X.linear() << x, z.cross(x), z;
  X.translation() = o;
  return X;
}

TEST(Gripper3Test, BoxSideGraspHasExactContacts) {
  // Box 6 x 8 x 10 cm, hand approaching along +Z, closing along X.
  const geometry::Mesh box = geometry::MakeBox(0.06, 0.08, 0.10);
  const geometry::RayCaster caster(box);
  const ObjectGeometry object{caster, 1.0};
  Gripper3Model hand;
  hand.tip_radius = 0.01;
  hand.tip_spacing = 0.03;
  hand.max_opening = 0.2;
  Gripper3Contacts out;
  const Isometry3d X_OG = FrameAt(Vector3d::UnitX(), Vector3d::UnitZ(), Vector3d(0, 0, 0.01));
  ASSERT_EQ(CalcGripper3Contacts(hand, object, X_OG, out), Gripper3Reject::kNone);
  // P1 at the +X face on the grasp plane, P2 a distance R along +Y, P3 on -X.
  EXPECT_TRUE(out.contacts[0].point.isApprox(Vector3d(0.03, 0.0, 0.01), 1e-12));
  EXPECT_TRUE(out.contacts[1].point.isApprox(Vector3d(0.03, 0.03, 0.01), 1e-12));
  EXPECT_TRUE(out.contacts[2].point.isApprox(Vector3d(-0.03, 0.015, 0.01), 1e-12));
  EXPECT_TRUE(out.contacts[0].normal.isApprox(-Vector3d::UnitX(), 1e-12));
  EXPECT_TRUE(out.contacts[2].normal.isApprox(Vector3d::UnitX(), 1e-12));
  // Tip centres R_f off the surface; double-finger tips R apart.
  for (int i = 0; i < 3; ++i) {
    EXPECT_NEAR((out.tips[i] - out.contacts[i].point).norm(), hand.tip_radius, 1e-12);
    EXPECT_NEAR(out.contacts[i].tangent.dot(out.contacts[i].normal), 0.0, 1e-12);
    EXPECT_NEAR(out.contacts[i].tangent.norm(), 1.0, 1e-12);
  }
  EXPECT_NEAR((out.tips[1] - out.tips[0]).norm(), hand.tip_spacing, 1e-12);
  EXPECT_NEAR(out.opening, 0.08, 1e-12);  // 6 cm + 2 R_f between tip centres
  // New origin: midway between P'_3 and the midpoint of P'_1 P'_2.
  EXPECT_TRUE(out.X_OG.translation().isApprox(Vector3d(0.0, 0.015, 0.01), 1e-12));
  EXPECT_NEAR(out.X_OG.linear().determinant(), 1.0, 1e-12);
}

TEST(Gripper3Test, ContactsLieOnTheSurfaceOfACylinder) {
  const geometry::Mesh cyl = geometry::MakeCylinder(0.03, 0.12, 64);
  const geometry::RayCaster caster(cyl);
  const ObjectGeometry object{caster, 1.0};
  Gripper3Model hand;
  hand.tip_radius = 0.008;
  hand.tip_spacing = 0.02;
  hand.max_opening = 0.2;
  const auto mp = geometry::CalcMassProperties(cyl);
  GraspFrameOptions fo;
  int ok = 0;
  for (const GraspFrame& f : GenerateGraspFrames(cyl, mp, fo)) {
    Gripper3Contacts out;
    if (CalcGripper3Contacts(hand, object, f.X_OG, out) != Gripper3Reject::kNone) continue;
    ++ok;
    for (int i = 0; i < 3; ++i) {
      const auto cp = caster.ClosestPoint(out.contacts[i].point);
      EXPECT_LT(cp.distance, 1e-9);
      // The tip sphere touches the surface at the contact and nowhere penetrates it;
      // the inward normal points from the tip centre to the contact.
      EXPECT_NEAR((out.tips[i] - out.contacts[i].point).norm(), hand.tip_radius, 1e-9);
      EXPECT_NEAR(caster.ClosestPoint(out.tips[i]).distance, hand.tip_radius, 1e-9);
      EXPECT_TRUE(out.contacts[i].normal.isApprox((out.contacts[i].point - out.tips[i]) / hand.tip_radius, 1e-6));
    }
    EXPECT_NEAR((out.tips[1] - out.tips[0]).norm(), hand.tip_spacing, 1e-9);
  }
  EXPECT_GT(ok, 10);
}

// Each contact is exactly (bit for bit) the closest surface point of its tip centre, as an
// unseeded whole-mesh query finds it: the generator reuses its sphere tracer's last seeded
// query for it. On a BVH-searched mesh (a 64-sided cylinder) and a scanned one (a box).
TEST(Gripper3Test, ContactIsExactlyTheClosestPointOfItsTip) {
  Gripper3Model hand;
  hand.tip_radius = 0.008;
  hand.tip_spacing = 0.02;
  hand.max_opening = 0.2;
  for (const geometry::Mesh& mesh : {geometry::MakeCylinder(0.03, 0.12, 64), geometry::MakeBox(0.06, 0.08, 0.10),
                                     geometry::MakeCylinder(0.05, 0.02, 7)}) {
    const geometry::RayCaster caster(mesh);
    const ObjectGeometry object{caster, 1.0};
    GraspFrameOptions fo;
    fo.tilt_steps = 3;
    fo.roll_steps = 8;
    int ok = 0;
    for (const GraspFrame& f : GenerateGraspFrames(mesh, geometry::CalcMassProperties(mesh), fo)) {
      Gripper3Contacts out;
      if (CalcGripper3Contacts(hand, object, f.X_OG, out) != Gripper3Reject::kNone) continue;
      ++ok;
      for (int i = 0; i < 3; ++i) {
        const geometry::ClosestPointResult cp = caster.ClosestPoint(out.tips[i]);
        EXPECT_EQ(out.contacts[i].point, cp.point);
        EXPECT_EQ(out.contacts[i].face, cp.face);
        // Every tip touches, reaching no deeper than the trace tolerance: the planner's hand
        // collision filter relies on it to skip the tips (HitsObject, tips_certified).
        EXPECT_GE(cp.distance, hand.tip_radius - Gripper3TraceTolerance(object.extent)) << i;
        EXPECT_LE(cp.distance, hand.tip_radius + 1e-9) << i;
      }
    }
    EXPECT_GT(ok, 20) << mesh.num_triangles();
  }
}

TEST(Gripper3Test, RejectsWhenTheObjectIsTooWide) {
  const geometry::Mesh box = geometry::MakeBox(0.3, 0.3, 0.3);
  const geometry::RayCaster caster(box);
  Gripper3Model hand;
  hand.max_opening = 0.1;
  Gripper3Contacts out;
  EXPECT_EQ(CalcGripper3Contacts(hand, ObjectGeometry{caster, 2.0},
                                 FrameAt(Vector3d::UnitX(), Vector3d::UnitZ(), Vector3d::Zero()), out),
            Gripper3Reject::kOpeningOutOfRange);
  // A frame that misses the object entirely.
  EXPECT_EQ(CalcGripper3Contacts(hand, ObjectGeometry{caster, 2.0},
                                 FrameAt(Vector3d::UnitX(), Vector3d::UnitZ(), Vector3d(0, 0, 1.0)), out),
            Gripper3Reject::kNoFirstContact);
  EXPECT_STREQ(ToString(Gripper3Reject::kOpeningOutOfRange), "opening_out_of_range");
}

}  // namespace
}  // namespace imap::grasp
