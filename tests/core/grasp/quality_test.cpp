#include "core/grasp/quality.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <vector>

#include "core/grasp/force_closure.h"
#include "core/grasp/qhull_epsilon.h"
#include "random_grasps.h"

namespace imap::grasp {
namespace {

// Independent values from /work/shared/tools/fcquality.py (scipy Qhull, cross-checked there by
// the polar polytope and an LP), same conventions (L1, m = 8, default tangents).
constexpr double kCylinderEpsilonMu05 = 0.12761513884777226;
constexpr double kCylinderEpsilonMu02 = 0.04988068393183477;
constexpr double kTetraEpsilonMu05 = 0.12084721799424704;
constexpr double kCubeFrictionless12Epsilon = 0.160128154;  // printed to 9 digits

// Epsilon through a full Qhull hull, the independent reference.
HullMargin QhullQuality(const std::vector<Contact>& contacts, const WrenchSpaceParams& params) {
  std::vector<Wrench> w(NumPrimitiveWrenches(static_cast<int>(contacts.size()), params));
  CalcPrimitiveWrenches(contacts, params, w);
  return CalcWrenchHullMarginQhull(w);
}

std::vector<Contact> CylinderGrasp120(double radius) {
  std::vector<Contact> c;
  for (int k = 0; k < 3; ++k) {
    const double a = 2.0 * std::numbers::pi * k / 3.0;
    c.push_back(MakeContact({radius * std::cos(a), radius * std::sin(a), 0.0}, {-std::cos(a), -std::sin(a), 0.0}));
  }
  return c;
}

WrenchSpaceParams Params(double mu, double r, int m = 8) {
  WrenchSpaceParams p;
  p.friction = mu;
  p.num_edges = m;
  p.torque_radius = r;
  return p;
}

TEST(QualityTest, AntipodalHardContactsOnABoxAreNotForceClosure) {
  // Two hard fingers cannot resist torque about the line joining them.
  const std::vector<Contact> c = {MakeContact({0.5, 0, 0}, {-1, 0, 0}), MakeContact({-0.5, 0, 0}, {1, 0, 0})};
  QualityData data;
  for (double mu : {0.2, 0.5, 1.0}) {
    const HullMargin q = CalcEpsilonQuality(c, Params(mu, std::sqrt(3.0) / 2.0), data);
    EXPECT_FALSE(q.force_closure) << "mu " << mu;
    EXPECT_EQ(q.epsilon, 0.0);
    EXPECT_FALSE(IsForceClosure(c, Params(mu, 1.0), data));
  }
}

TEST(QualityTest, ThreeContactsAroundACylinderMatchReferenceEpsilon) {
  // R = 0.5, height 2: r = hypot(0.5, 1). Reference values from Qhull here and from
  // /work/shared/tools/fcquality.py (scipy Qhull + an LP and the polar-polytope check).
  const std::vector<Contact> c = CylinderGrasp120(0.5);
  QualityData data;
  const WrenchSpaceParams p = Params(0.5, std::hypot(0.5, 1.0));
  const HullMargin q = CalcEpsilonQuality(c, p, data);
  const HullMargin ref = QhullQuality(c, p);
  ASSERT_TRUE(ref.force_closure);
  EXPECT_TRUE(q.force_closure);
  EXPECT_NEAR(q.epsilon, ref.epsilon, 1e-12);
  EXPECT_NEAR(q.epsilon, kCylinderEpsilonMu05, 1e-9);
  EXPECT_NEAR(q.worst_direction.norm(), 1.0, 1e-12);
  EXPECT_TRUE(IsForceClosure(c, p, data));
  // Less friction, smaller epsilon.
  const HullMargin q2 = CalcEpsilonQuality(c, Params(0.2, std::hypot(0.5, 1.0)), data);
  EXPECT_TRUE(q2.force_closure);
  EXPECT_NEAR(q2.epsilon, kCylinderEpsilonMu02, 1e-9);
  EXPECT_LT(q2.epsilon, q.epsilon);
}

TEST(QualityTest, FrictionlessGraspsAreNeverForceClosure) {
  QualityData data;
  // Six frictionless contacts at the face centres of a cube: no torque at all (rank 3).
  std::vector<Contact> cube;
  for (int ax = 0; ax < 3; ++ax)
    for (double s : {1.0, -1.0}) {
      Eigen::Vector3d p = Eigen::Vector3d::Zero(), n = Eigen::Vector3d::Zero();
      p[ax] = 0.5 * s;
      n[ax] = -s;
      cube.push_back(MakeContact(p, n));
    }
  EXPECT_FALSE(CalcEpsilonQuality(cube, Params(0.0, 1.0), data).force_closure);
  EXPECT_FALSE(CalcEpsilonQuality(CylinderGrasp120(0.5), Params(0.0, 1.0), data).force_closure);
  // ... whereas 12 frictionless off-centre contacts on a cube are (fcquality.py selftest case).
  std::vector<Contact> twelve;
  for (int ax = 0; ax < 3; ++ax) {
    const int o1 = (ax + 1) % 3, o2 = (ax + 2) % 3;
    for (double s : {1.0, -1.0})
      for (double u : {1.0, -1.0}) {
        Eigen::Vector3d p = Eigen::Vector3d::Zero(), n = Eigen::Vector3d::Zero();
        p[ax] = 0.5 * s;
        p[o1] = 0.25 * u;
        p[o2] = 0.25 * u * s;
        n[ax] = -s;
        twelve.push_back(MakeContact(p, n));
      }
  }
  const HullMargin q12 = CalcEpsilonQuality(twelve, Params(0.0, std::sqrt(3.0) / 2.0), data);
  EXPECT_TRUE(q12.force_closure);
  EXPECT_NEAR(q12.epsilon, kCubeFrictionless12Epsilon, 1e-9);
  // Up to 6 frictionless contacts cannot positively span R^6 (needs >= 7), whatever they are.
  Rng rng(7);
  for (int it = 0; it < 200; ++it) {
    testing::RandomGrasp g = testing::MakeRandomGrasp(rng, 2 + static_cast<int>(rng.UniformIndex(5)));
    g.params.friction = 0.0;
    EXPECT_FALSE(CalcEpsilonQuality(g.contacts, g.params, data).force_closure);
  }
}

TEST(QualityTest, FourContactsOnTheFacesOfARegularTetrahedron) {
  // Tetrahedron with circumradius 1: face centres at -v/3, inward normals +v.
  const double s = 1.0 / std::sqrt(3.0);
  const Eigen::Vector3d v[4] = {{s, s, s}, {s, -s, -s}, {-s, s, -s}, {-s, -s, s}};
  std::vector<Contact> c;
  for (const auto& x : v) c.push_back(MakeContact(-x / 3.0, x));
  QualityData data;
  const WrenchSpaceParams p = Params(0.5, 1.0);
  const HullMargin q = CalcEpsilonQuality(c, p, data);
  const HullMargin ref = QhullQuality(c, p);
  ASSERT_TRUE(ref.force_closure);
  EXPECT_TRUE(q.force_closure);
  EXPECT_NEAR(q.epsilon, ref.epsilon, 1e-12);
  EXPECT_NEAR(q.epsilon, kTetraEpsilonMu05, 1e-9);
  // Frictionless, four contacts can never be force closure.
  EXPECT_FALSE(CalcEpsilonQuality(c, Params(0.0, 1.0), data).force_closure);
}

TEST(QualityTest, ScaledGraspHasTheSameQuality) {
  Rng rng(11);
  QualityData data;
  int checked = 0;
  for (int it = 0; it < 300; ++it) {
    testing::RandomGrasp g = testing::MakeRandomGrasp(rng, 3 + static_cast<int>(rng.UniformIndex(3)));
    g.params.center_of_mass = Eigen::Vector3d(0.1, -0.05, 0.02);
    const HullMargin a = CalcEpsilonQuality(g.contacts, g.params, data);
    const double scale = 7.5;
    for (Contact& c : g.contacts) c.point *= scale;
    g.params.center_of_mass *= scale;
    g.params.torque_radius *= scale;
    const HullMargin b = CalcEpsilonQuality(g.contacts, g.params, data);
    EXPECT_EQ(a.force_closure, b.force_closure);
    EXPECT_NEAR(a.epsilon, b.epsilon, 1e-12);
    checked += a.force_closure;
  }
  EXPECT_GT(checked, 30);
}

TEST(QualityTest, RigidMotionOfTheWholeGraspLeavesEpsilonUnchanged) {
  Rng rng(12);
  QualityData data;
  int checked = 0;
  for (int it = 0; it < 300; ++it) {
    testing::RandomGrasp g = testing::MakeRandomGrasp(rng, 3 + static_cast<int>(rng.UniformIndex(3)));
    const HullMargin a = CalcEpsilonQuality(g.contacts, g.params, data);
    const Eigen::Isometry3d X = Eigen::Translation3d(0.3, -1.0, 2.0) *
                                Eigen::AngleAxisd(rng.Uniform(0.0, 3.0), testing::RandomUnit(rng));
    for (Contact& c : g.contacts) {
      c.point = X * c.point;
      c.normal = X.linear() * c.normal;
      c.tangent = X.linear() * c.tangent;
    }
    g.params.center_of_mass = X * g.params.center_of_mass;
    const HullMargin b = CalcEpsilonQuality(g.contacts, g.params, data);
    EXPECT_EQ(a.force_closure, b.force_closure);
    EXPECT_NEAR(a.epsilon, b.epsilon, 1e-12);
    checked += a.force_closure;
  }
  EXPECT_GT(checked, 30);
}

TEST(QualityTest, DuplicatedContactsDoNotChangeEpsilon) {
  const std::vector<Contact> c = CylinderGrasp120(0.5);
  std::vector<Contact> twice = c;
  twice.insert(twice.end(), c.begin(), c.end());
  twice.push_back(c[1]);
  QualityData data;
  const WrenchSpaceParams p = Params(0.5, 1.0);
  EXPECT_NEAR(CalcEpsilonQuality(twice, p, data).epsilon, CalcEpsilonQuality(c, p, data).epsilon, 1e-13);
}

TEST(QualityTest, ManyContactsMatchQhull) {
  // 20 contacts around a sphere, and an empty / single-contact grasp.
  Rng rng(13);
  QualityData data;
  for (int n : {8, 12, 20}) {
    const testing::RandomGrasp g = testing::MakeRandomGrasp(rng, n, 0.2);
    const HullMargin a = CalcEpsilonQuality(g.contacts, g.params, data);
    const HullMargin b = QhullQuality(g.contacts, g.params);
    EXPECT_EQ(a.force_closure, b.force_closure) << n;
    EXPECT_NEAR(a.epsilon, b.epsilon, 1e-9) << n;
  }
  EXPECT_FALSE(CalcEpsilonQuality({}, Params(0.5, 1.0), data).force_closure);
  const std::vector<Contact> one = {MakeContact({0, 0, 1}, {0, 0, -1})};
  EXPECT_FALSE(CalcEpsilonQuality(one, Params(0.5, 1.0), data).force_closure);
}

}  // namespace
}  // namespace imap::grasp
