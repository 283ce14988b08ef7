// The non-convex grasp planner (thesis 4.5, alg. 15) and double grasps (4.6, alg. 16): grasps
// guided by components, re-checked here on the whole object.
#include "core/grasp/nonconvex_planner.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "core/common/check.h"
#include "core/common/rng.h"
#include "core/geometry/shapes.h"

namespace imap::grasp {
namespace {

using Eigen::Vector3d;

HandModel SmallGripper(double max_opening) {
  HandModel h;
  h.type = EndEffectorType::kGripper3;
  h.gripper3.tip_radius = 0.008;
  h.gripper3.tip_spacing = 0.02;
  h.gripper3.max_opening = max_opening;
  h.gripper3_body.finger_length = 0.06;
  return h;
}

/// Contacts on the whole object's surface; quality recomputed from them with the whole
/// object's centre of mass and torque scale.
void RecheckOnWhole(const GraspObject& whole, const Grasp& g, const GraspPlannerOptions& opt) {
  for (const Contact& c : g.contacts) {
    EXPECT_LT(whole.caster->ClosestPoint(c.point).distance, 1e-9);
  }
  WrenchSpaceParams p;
  p.friction = opt.friction;
  p.num_edges = opt.cone_edges;
  p.center_of_mass = whole.mass.center_of_mass;
  p.torque_radius = whole.mass.max_radius;
  QualityData data;
  const HullMargin m = CalcEpsilonQuality(g.contacts, p, data);
  EXPECT_TRUE(m.force_closure);
  EXPECT_NEAR(m.epsilon, g.quality.epsilon, 1e-12);
}

decomposition::DecompositionResult Acd(const geometry::Mesh& mesh, double lambda) {
  decomposition::DecompositionOptions d;
  d.method = decomposition::Method::kApproximateConvex;
  d.acd.lambda = lambda;
  return decomposition::Decompose(mesh, d);
}

TEST(NonConvexPlannerTest, BottleTooWideForTheGripperIsGraspedByItsNeck) {
  const double R = 0.035, H = 0.25;
  const auto whole = MakeGraspObject(geometry::MakeBottle(R, H, 24), true);
  const HandModel hand = SmallGripper(0.05);  // < body diameter + tips, > neck's
  NonConvexOptions opt;
  opt.grasp.max_grasps = 1;
  opt.grasp.frames.displacement_steps = 0;  // frames at the centre of mass of what is planned on
  // On the whole object the frames through its centre of mass meet the body: no grasp.
  EXPECT_TRUE(PlanGrasps(*whole, hand, opt.grasp, nullptr).grasps.empty());

  const auto dec = Acd(whole->mesh, 0.01);
  ASSERT_GE(dec.parts.size(), 2u);
  const NonConvexGraspResult r = PlanNonConvexGrasps(*whole, dec, hand, opt, nullptr);
  ASSERT_EQ(r.status, GraspPlanStatus::kOk) << r.reason;
  ASSERT_EQ(r.grasps.size(), 1u);
  ASSERT_EQ(r.grasp_node.size(), 1u);
  EXPECT_GT(r.grasp_node[0], 0);
  const Grasp& g = r.grasps[0];
  RecheckOnWhole(*whole, g, opt.grasp);
  for (const Contact& c : g.contacts) {
    EXPECT_GT(c.point.z(), 0.6 * H) << "contact below the shoulder";
    EXPECT_LT(std::hypot(c.point.x(), c.point.y()), 0.8 * R) << "contact on the body";
  }
  // Iterative: it stopped at the first component giving a grasp.
  EXPECT_EQ(r.attempts.back().node, r.grasp_node[0]);
  EXPECT_EQ(r.attempts.back().grasps, 1);
  // The hand is clear of the whole object (the planner's filter used it; recheck from the body).
  const GraspCollisionWorld world(whole->mesh, {});
  HandBody body;
  for (const HandPrimitive& p : g.body) body.Add(p);
  EXPECT_FALSE(world.HitsObject(body, opt.grasp.contact_tolerance));
}

TEST(NonConvexPlannerTest, MugTooWideForTheGripperIsGraspedByItsHandle) {
  const double R = 0.04, H = 0.1;
  const auto whole = MakeGraspObject(geometry::MakeMug(R, H, 0.005, 32), true);
  const HandModel hand = SmallGripper(0.05);
  NonConvexOptions opt;
  opt.grasp.max_grasps = 1;
  opt.grasp.frames.displacement_steps = 0;
  EXPECT_TRUE(PlanGrasps(*whole, hand, opt.grasp, nullptr).grasps.empty());
  const auto dec = Acd(whole->mesh, 0.05);
  const NonConvexGraspResult r = PlanNonConvexGrasps(*whole, dec, hand, opt, nullptr);
  ASSERT_EQ(r.status, GraspPlanStatus::kOk) << r.reason;
  RecheckOnWhole(*whole, r.grasps[0], opt.grasp);
  for (const Contact& c : r.grasps[0].contacts) EXPECT_GT(c.point.x(), R) << "contact not on the handle";
}

TEST(NonConvexPlannerTest, CompleteStrategyPlansOnEveryPartAndKeepsTheBest) {
  const auto whole = MakeGraspObject(geometry::MakeLShape(), true);
  const auto dec = Acd(whole->mesh, 0.01);
  ASSERT_EQ(dec.parts.size(), 2u);
  NonConvexOptions opt;
  opt.strategy = DecompositionStrategy::kComplete;
  opt.grasp.max_grasps = 4;
  const HandModel hand = SmallGripper(0.1);
  const NonConvexGraspResult r = PlanNonConvexGrasps(*whole, dec, hand, opt, nullptr);
  ASSERT_EQ(r.status, GraspPlanStatus::kOk) << r.reason;
  EXPECT_EQ(r.attempts.size(), dec.parts.size());
  ASSERT_EQ(r.grasps.size(), 4u);
  for (std::size_t i = 1; i < r.grasps.size(); ++i) {
    EXPECT_GE(r.grasps[i - 1].quality.total, r.grasps[i].quality.total);
  }
  for (const Grasp& g : r.grasps) RecheckOnWhole(*whole, g, opt.grasp);
}

// Independent hand-hand check: points sampled on each primitive's surface must not lie inside
// any primitive of the other hand (analytic inside tests, no FCL).
bool Inside(const Vector3d& p, const HandPrimitive& q) {
  const Vector3d l = q.X_OP.inverse() * p;
  switch (q.kind) {
    case HandPrimitive::Kind::kSphere: return l.norm() < q.radius;
    case HandPrimitive::Kind::kCapsule: {
      const double z = std::clamp(l.z(), -0.5 * q.length, 0.5 * q.length);
      return (l - Vector3d(0, 0, z)).norm() < q.radius;
    }
    case HandPrimitive::Kind::kBox: return (l.array().abs() < 0.5 * q.size.array()).all();
  }
  return false;
}

Vector3d SampleSurface(const HandPrimitive& p, Rng& rng) {
  const Vector3d u = Vector3d(rng.Normal(), rng.Normal(), rng.Normal()).normalized();
  switch (p.kind) {
    case HandPrimitive::Kind::kSphere: return p.X_OP * (p.radius * u);
    case HandPrimitive::Kind::kCapsule:
      return p.X_OP * (p.radius * u + Vector3d(0, 0, rng.Uniform(-0.5 * p.length, 0.5 * p.length)));
    case HandPrimitive::Kind::kBox: {
      Vector3d l(rng.Uniform(-0.5, 0.5), rng.Uniform(-0.5, 0.5), rng.Uniform(-0.5, 0.5));
      const int axis = static_cast<int>(rng.UniformIndex(3));
      l[axis] = rng.Uniform(0.0, 1.0) < 0.5 ? -0.5 : 0.5;
      return p.X_OP * Vector3d(l.cwiseProduct(p.size));
    }
  }
  return Vector3d::Zero();
}

void ExpectHandsApart(const Grasp& a, const Grasp& b) {
  Rng rng(99);
  for (const auto* pair : {&a, &b}) {
    const Grasp& from = *pair;
    const Grasp& to = pair == &a ? b : a;
    for (const HandPrimitive& p : from.body) {
      for (int k = 0; k < 400; ++k) {
        const Vector3d x = SampleSurface(p, rng);
        for (const HandPrimitive& q : to.body) ASSERT_FALSE(Inside(x, q)) << "hands intersect";
      }
    }
  }
}

bool IsAncestor(const decomposition::DecompositionResult& d, int a, int b) {
  for (int n = b; n >= 0; n = d.tree[static_cast<std::size_t>(n)].parent) {
    if (n == a) return true;
  }
  return false;
}

void CheckDoubleGrasp(const geometry::Mesh& mesh, double lambda) {
  const auto whole = MakeGraspObject(mesh, true);
  const auto dec = Acd(whole->mesh, lambda);
  ASSERT_GE(dec.parts.size(), 2u);
  const HandModel hand = SmallGripper(0.09);
  DoubleGraspOptions opt;
  const DoubleGraspResult r = PlanDoubleGrasps(*whole, dec, hand, hand, opt, nullptr);
  ASSERT_EQ(r.status, GraspPlanStatus::kOk) << r.reason;
  ASSERT_TRUE(r.grasp.has_value());
  const DoubleGrasp& d = *r.grasp;
  // Different components: neither contains the other.
  EXPECT_NE(d.first_node, d.second_node);
  EXPECT_FALSE(IsAncestor(dec, d.first_node, d.second_node));
  EXPECT_FALSE(IsAncestor(dec, d.second_node, d.first_node));
  RecheckOnWhole(*whole, d.first, opt.grasp);
  RecheckOnWhole(*whole, d.second, opt.grasp);
  EXPECT_DOUBLE_EQ(d.quality, std::min(d.first.quality.total, d.second.quality.total));
  ExpectHandsApart(d.first, d.second);
  EXPECT_GE(r.tries, 1);
}

TEST(DoubleGraspTest, BottleGetsTwoCollisionFreeGraspsOnDifferentComponents) {
  CheckDoubleGrasp(geometry::MakeBottle(0.035, 0.25, 24), 0.01);
}

TEST(DoubleGraspTest, GlassGetsTwoCollisionFreeGraspsOnDifferentComponents) {
  CheckDoubleGrasp(geometry::MakeDrinkingGlass(0.035, 0.15, 24), 0.05);
}

// Robot-human (thesis 4.6): the second hand is the human hand model of 3.7.1.
TEST(DoubleGraspTest, GripperAndHumanHandShareABottle) {
  const auto whole = MakeGraspObject(geometry::MakeBottle(0.035, 0.25, 24), true);
  const auto dec = Acd(whole->mesh, 0.01);
  HandModel human;
  human.type = EndEffectorType::kHumanHand;
  human.multi = MakeHumanHand({0.045, 0.025, 0.02}, {0.05, 0.03, 0.022}, {0.04, 0.032, 0.025}, 1.0);
  const DoubleGraspResult r = PlanDoubleGrasps(*whole, dec, SmallGripper(0.09), human, {}, nullptr);
  ASSERT_EQ(r.status, GraspPlanStatus::kOk) << r.reason;
  EXPECT_EQ(r.grasp->second.contacts.size(), 3u);  // thumb, index, middle
  EXPECT_NE(r.grasp->first_node, r.grasp->second_node);
  RecheckOnWhole(*whole, r.grasp->first, {});
  RecheckOnWhole(*whole, r.grasp->second, {});
  ExpectHandsApart(r.grasp->first, r.grasp->second);
}

TEST(DoubleGraspTest, AConvexObjectHasNoSecondComponent) {
  const auto whole = MakeGraspObject(geometry::MakeBox(0.05, 0.06, 0.2), true);
  const auto dec = Acd(whole->mesh, 0.05);
  ASSERT_EQ(dec.parts.size(), 1u);
  const DoubleGraspResult r = PlanDoubleGrasps(*whole, dec, SmallGripper(0.09), SmallGripper(0.09), {}, nullptr);
  EXPECT_EQ(r.status, GraspPlanStatus::kNoGrasp);
  EXPECT_NE(r.reason.find("two components"), std::string::npos) << r.reason;
  DoubleGraspOptions bad;
  bad.max_tries = 0;
  EXPECT_THROW(PlanDoubleGrasps(*whole, dec, SmallGripper(0.09), SmallGripper(0.09), bad, nullptr), InvalidArgument);
}

}  // namespace
}  // namespace imap::grasp

#include "core/geometry/mesh_io.h"
#include "core/geometry/repair.h"
#include "core/geometry/validation.h"
#include "tests/test_support.h"

namespace imap::grasp {
namespace {

// The scanned YCB mug (3 non-manifold edges, repaired first): its body is too wide for a small
// gripper, a component is not.
TEST(NonConvexPlannerRealTest, YcbMugTooWideForTheGripperIsGraspedOnAComponent) {
  IMAP_REQUIRE_SHARED_DATA(data);
  geometry::Mesh mesh = geometry::LoadMesh(data / "objects/ycb_025_mug/nontextured.stl");
  if (!geometry::ValidateMesh(mesh).IsSolid()) geometry::RepairMesh(mesh);
  ASSERT_TRUE(geometry::ValidateMesh(mesh).IsSolid());
  const auto whole = MakeGraspObject(mesh, true);
  const HandModel hand = SmallGripper(0.05);
  NonConvexOptions opt;
  opt.grasp.max_grasps = 1;
  opt.grasp.frames.displacement_steps = 0;
  EXPECT_TRUE(PlanGrasps(*whole, hand, opt.grasp, nullptr).grasps.empty());
  const auto dec = Acd(whole->mesh, 0.05);
  const NonConvexGraspResult r = PlanNonConvexGrasps(*whole, dec, hand, opt, nullptr);
  ASSERT_EQ(r.status, GraspPlanStatus::kOk) << r.reason;
  RecheckOnWhole(*whole, r.grasps[0], opt.grasp);
  // A component gave it (the scanned mug's rim wall or its handle: both are narrower than the
  // gripper's opening, unlike the body).
  EXPECT_GT(r.grasp_node[0], 0);
}

}  // namespace
}  // namespace imap::grasp

namespace imap::grasp {
namespace {

// IAD per axis (thesis fig. 4.5) hangs one whole copy of the bottle per partition under the
// root; those copies are not components: double grasps pair two halves of one cut.
TEST(DoubleGraspTest, IadPartitionsArePairedWithinACutOnly) {
  const auto whole = MakeGraspObject(geometry::MakeBottle(0.035, 0.25, 24), true);
  decomposition::DecompositionOptions d;
  d.method = decomposition::Method::kInertialAxis;
  const auto dec = decomposition::Decompose(whole->mesh, d);
  ASSERT_EQ(dec.parts.size(), 6u);
  const DoubleGraspResult r = PlanDoubleGrasps(*whole, dec, SmallGripper(0.09), SmallGripper(0.09), {}, nullptr);
  ASSERT_EQ(r.status, GraspPlanStatus::kOk) << r.reason;
  const auto& t = dec.tree;
  EXPECT_EQ(t[static_cast<std::size_t>(r.grasp->first_node)].parent, t[static_cast<std::size_t>(r.grasp->second_node)].parent);
  EXPECT_NE(t[static_cast<std::size_t>(r.grasp->first_node)].parent, 0);
  ExpectHandsApart(r.grasp->first, r.grasp->second);
  // The non-convex planner never tries a whole copy either.
  NonConvexOptions o;
  o.grasp.max_grasps = 50;
  const NonConvexGraspResult nc = PlanNonConvexGrasps(*whole, dec, SmallGripper(0.09), o, nullptr);
  for (const ComponentAttempt& a : nc.attempts) EXPECT_NE(t[static_cast<std::size_t>(a.node)].parent, 0) << a.node;
}

}  // namespace
}  // namespace imap::grasp
