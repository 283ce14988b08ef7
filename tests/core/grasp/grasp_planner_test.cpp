#include "core/grasp/grasp_planner.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cstring>
#include <string>
#include <vector>
#include <numbers>

#include "core/common/check.h"
#include "core/geometry/mass_properties.h"
#include "core/geometry/shapes.h"
#include "core/grasp/force_closure.h"
#include "core/grasp/gripper3.h"
#include "core/grasp/hand_body.h"
#include "core/grasp/quality.h"
#include "planner_hands.h"
#include "tests/core/common/recording_sink.h"

namespace imap::grasp {
namespace {

using Eigen::Isometry3d;
using Eigen::Vector3d;

using testing::Barrett;
using testing::Gripper;

/// Re-checks a grasp independently: contacts on the surface, quality recomputed.
void Recheck(const GraspObject& obj, const Grasp& g, const GraspPlannerOptions& opt) {
  for (const Contact& c : g.contacts) {
    EXPECT_LT(obj.caster->ClosestPoint(c.point).distance, 1e-6 * obj.mesh.CalcBoundingBox().diagonal());
    EXPECT_NEAR(c.normal.norm(), 1.0, 1e-12);
  }
  WrenchSpaceParams p;
  p.friction = opt.friction;
  p.num_edges = opt.cone_edges;
  p.center_of_mass = obj.mass.center_of_mass;
  p.torque_radius = obj.mass.max_radius;
  QualityData data;
  const HullMargin m = CalcEpsilonQuality(g.contacts, p, data);
  EXPECT_TRUE(m.force_closure);
  EXPECT_NEAR(m.epsilon, g.quality.epsilon, 1e-12);
  EXPECT_GT(g.quality.epsilon, 0.0);
}

TEST(GraspPlannerTest, Gripper3OnABoxFindsForceClosureGrasps) {
  const auto obj = MakeGraspObject(geometry::MakeBox(0.05, 0.07, 0.12), true);
  GraspPlannerOptions opt;
  opt.max_grasps = 8;
  const GraspPlanResult r = PlanGrasps(*obj, Gripper(), opt, nullptr);
  ASSERT_EQ(r.status, GraspPlanStatus::kOk) << r.reason;
  ASSERT_EQ(r.grasps.size(), 8u);
  for (std::size_t i = 0; i < r.grasps.size(); ++i) {
    Recheck(*obj, r.grasps[i], opt);
    if (i > 0) {
      EXPECT_GE(r.grasps[i - 1].quality.total, r.grasps[i].quality.total);
    }
  }
  EXPECT_GE(r.stats.evaluated, 8);
  EXPECT_EQ(r.stats.force_closure >= r.stats.collision_free, true);
  EXPECT_NEAR(r.torque_scale, 1.0 / obj->mass.max_radius, 1e-15);
}

// The hand filter skips gripper3 fingertips (the generator certifies them); the whole
// hand body of every grasp must still pass the full test, tips included.
TEST(GraspPlannerTest, Gripper3HandsPassTheFullCollisionTestTipsIncluded) {
  for (const geometry::Mesh& mesh : {geometry::MakeCylinder(0.03, 0.12, 48), geometry::MakeBox(0.05, 0.07, 0.12)}) {
    const auto obj = MakeGraspObject(mesh, true);
    const GraspCollisionWorld world(mesh, {});
    EXPECT_TRUE(world.HasObject(mesh));
    EXPECT_FALSE(world.HasObject(geometry::MakeBox(0.05, 0.07, 0.13)));
    GraspPlannerOptions opt;
    opt.max_grasps = 20;
    const GraspPlanResult r = PlanGrasps(*obj, Gripper(), opt, &world);
    ASSERT_EQ(r.status, GraspPlanStatus::kOk) << r.reason;
    for (const Grasp& g : r.grasps) {
      HandBody body;
      for (const HandPrimitive& p : g.body) body.Add(p);
      EXPECT_FALSE(world.HitsObject(body, opt.contact_tolerance));
      // With no tolerance at all, the touching tips may or may not count: shrink them by the
      // trace tolerance and they must not.
      for (int i = 0; i < body.count; ++i) {
        if (body.primitives[i].is_fingertip) body.primitives[i].radius -= 2.0 * Gripper3TraceTolerance(obj->extent);
      }
      EXPECT_FALSE(world.HitsObject(body, 0.0));
    }
  }
}

TEST(GraspPlannerTest, ResultsAreBitIdenticalAtAnyThreadCount) {
  const auto obj = MakeGraspObject(geometry::MakeCylinder(0.03, 0.14, 40), true);
  GraspPlannerOptions opt;
  opt.max_grasps = 6;
  const auto a = PlanGrasps(*obj, Barrett(), opt, nullptr);
  opt.threads = 3;
  const auto b = PlanGrasps(*obj, Barrett(), opt, nullptr);
  ASSERT_EQ(a.grasps.size(), b.grasps.size());
  ASSERT_FALSE(a.grasps.empty());
  for (std::size_t i = 0; i < a.grasps.size(); ++i) {
    EXPECT_EQ(a.grasps[i].candidate, b.grasps[i].candidate);
    EXPECT_EQ(std::memcmp(&a.grasps[i].quality.total, &b.grasps[i].quality.total, sizeof(double)), 0);
    for (std::size_t k = 0; k < a.grasps[i].contacts.size(); ++k) {
      EXPECT_TRUE(a.grasps[i].contacts[k].point == b.grasps[i].contacts[k].point);
    }
  }
  EXPECT_EQ(a.stats.evaluated, b.stats.evaluated);
}

TEST(GraspPlannerTest, ObstacleChangesTheChosenGraspWhichStaysCollisionFree) {
  const geometry::Mesh box = geometry::MakeBox(0.05, 0.05, 0.12);
  const auto obj = MakeGraspObject(box, true);
  GraspPlannerOptions opt;
  opt.max_grasps = 5;
  opt.clearance_weight = 0.1;
  const auto free = PlanGrasps(*obj, Gripper(), opt, nullptr);
  ASSERT_FALSE(free.grasps.empty());
  // A wall just beside the best grasp's hand: put it where the best hand's palm is.
  const Grasp& best = free.grasps.front();
  geometry::Mesh wall = geometry::MakeBox(0.02, 0.3, 0.3);
  Isometry3d X = Isometry3d::Identity();
  X.translation() = best.X_OH.translation();
  wall.Transform(X);
  const GraspCollisionWorld world(box, {wall});
  const auto blocked = PlanGrasps(*obj, Gripper(), opt, &world);
  ASSERT_FALSE(blocked.grasps.empty()) << blocked.reason;
  EXPECT_NE(blocked.grasps.front().candidate, best.candidate);
  for (const Grasp& g : blocked.grasps) {
    Recheck(*obj, g, opt);
    EXPECT_GT(g.quality.clearance, 0.0);
  }
  bool counted = false;
  for (const auto& [reason, n] : blocked.stats.rejected) counted |= (reason == "hand_hits_obstacle" && n > 0);
  EXPECT_TRUE(counted);
}

TEST(GraspPlannerTest, HumanHandOnABottle) {
  const auto obj = MakeGraspObject(geometry::MakeBottle(), true);
  HandModel h;
  h.type = EndEffectorType::kHumanHand;
  h.multi = MakeHumanHand({0.045, 0.025, 0.02}, {0.05, 0.03, 0.02}, {0.04, 0.03, 0.025}, 0.8);
  GraspPlannerOptions opt;
  opt.max_grasps = 3;
  const auto r = PlanGrasps(*obj, h, opt, nullptr);
  ASSERT_FALSE(r.grasps.empty()) << r.reason;
  for (const Grasp& g : r.grasps) Recheck(*obj, g, opt);
}

TEST(GraspPlannerTest, RejectsBadOptionsWithTheirName) {
  const auto obj = MakeGraspObject(geometry::MakeCube(0.05), true);
  GraspPlannerOptions opt;
  opt.friction = -0.1;
  try {
    PlanGrasps(*obj, Gripper(), opt, nullptr);
    FAIL();
  } catch (const InvalidArgument& e) {
    EXPECT_STREQ(e.what(), "friction must be > 0, got -0.1");
  }
  opt.friction = 0.5;
  opt.cone_edges = 2;
  EXPECT_THROW(PlanGrasps(*obj, Gripper(), opt, nullptr), InvalidArgument);
}

}  // namespace
}  // namespace imap::grasp

namespace imap::grasp {
namespace {

// Thesis fig. 3.14 / 5.15: a banana standing in a mug can only be grasped from the top.
TEST(GraspPlannerTest, BananaInsideAMugIsGraspedFromTheTop) {
  geometry::Mesh banana = geometry::MakeBanana(0.17, 0.015, 20, 28);
  const geometry::MassProperties mp0 = geometry::CalcMassProperties(banana);
  // Stand it up: long axis (smallest moment) along +Z, COM on the mug's axis.
  Isometry3d X = Isometry3d::Identity();
  X.linear() = Eigen::Quaterniond::FromTwoVectors(mp0.principal_axes.col(0), Vector3d::UnitZ()).toRotationMatrix();
  banana.Transform(X);
  const double zmin = banana.CalcBoundingBox().min.z();
  const Vector3d c = X.linear() * mp0.center_of_mass;
  Isometry3d T = Isometry3d::Identity();
  T.translation() = Vector3d(-c.x(), -c.y(), 0.012 - zmin);
  banana.Transform(T);
  const geometry::Mesh mug = geometry::MakeMug(0.045, 0.1, 0.004, 40);
  const double rim = mug.CalcBoundingBox().max.z();

  const auto obj = MakeGraspObject(banana, true);
  const GraspCollisionWorld world(banana, {mug});
  GraspPlannerOptions opt;
  opt.max_grasps = 5;
  const auto r = PlanGrasps(*obj, Gripper(), opt, &world);
  ASSERT_FALSE(r.grasps.empty()) << r.reason;
  for (const Grasp& g : r.grasps) {
    Recheck(*obj, g, opt);
    // The hand holds the part sticking out of the mug: every fingertip sphere above the rim.
    for (const Vector3d& tip : g.fingertips) EXPECT_GT(tip.z() - 0.008, rim);
  }
  // Without the mug, grasps around the COM (below the rim) are accepted too.
  const auto r_free = PlanGrasps(*obj, Gripper(), opt, nullptr);
  ASSERT_FALSE(r_free.grasps.empty());
  double lowest = 1.0;
  for (const Grasp& g : r_free.grasps) {
    for (const Contact& ct : g.contacts) lowest = std::min(lowest, ct.point.z());
  }
  EXPECT_LT(lowest, rim);
}

}  // namespace
}  // namespace imap::grasp

namespace imap::grasp {
namespace {

using RecordingSink = imap::testing::RecordingSink;

TEST(GraspPlannerTest, ProgressReportsCandidatesWithoutChangingTheGrasps) {
  const auto obj = MakeGraspObject(geometry::MakeBox(0.05, 0.07, 0.12), true);
  GraspPlannerOptions opt;
  opt.max_grasps = 8;
  const GraspPlanResult quiet = PlanGrasps(*obj, Gripper(), opt, nullptr);
  RecordingSink sink;
  opt.progress = Progress(&sink);
  const GraspPlanResult r = PlanGrasps(*obj, Gripper(), opt, nullptr);
  ASSERT_EQ(r.grasps.size(), quiet.grasps.size());
  for (std::size_t i = 0; i < r.grasps.size(); ++i) {
    EXPECT_EQ(r.grasps[i].candidate, quiet.grasps[i].candidate);
    EXPECT_EQ(r.grasps[i].quality.total, quiet.grasps[i].quality.total);
  }
  ASSERT_GE(sink.states.size(), 2u);
  EXPECT_EQ(sink.states.front(), "frames");
  for (std::size_t i = 1; i < sink.states.size(); ++i) {
    EXPECT_EQ(sink.states[i], "evaluating");  // no filter: the free hand
    EXPECT_GE(sink.fractions[i], sink.fractions[i - 1]);
    EXPECT_LE(sink.fractions[i], 1.0);
  }
  EXPECT_NE(sink.messages.back().find("of " + std::to_string(r.stats.candidates) + " candidates evaluated"),
            std::string::npos)
      << sink.messages.back();
}

TEST(GraspPlannerTest, WithAFilterProgressReportsReachingPerFilteredGrasp) {
  const auto obj = MakeGraspObject(geometry::MakeBox(0.05, 0.07, 0.12), true);
  GraspPlannerOptions opt;
  opt.max_grasps = 4;
  RecordingSink sink;
  opt.progress = Progress(&sink);
  int filtered = 0;
  const GraspPlanResult r = PlanGrasps(*obj, Gripper(), opt, nullptr, {}, [&](const Grasp&) {
    ++filtered;
    return filtered % 2 == 0 ? FilterVerdict::kAccept : FilterVerdict::kReject;
  });
  ASSERT_EQ(r.grasps.size(), 4u);
  // One after each filtered grasp, one at the start of each chunk.
  EXPECT_GT(std::count(sink.states.begin(), sink.states.end(), "reaching"), filtered);
  EXPECT_DOUBLE_EQ(sink.fractions.back(), 1.0);  // 4 of 4 grasps kept
}

}  // namespace
}  // namespace imap::grasp
