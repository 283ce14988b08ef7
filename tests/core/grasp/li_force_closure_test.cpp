#include "core/grasp/li_force_closure.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <numbers>
#include <vector>

#include "core/common/check.h"
#include "core/grasp/force_closure.h"
#include "random_grasps.h"

namespace imap::grasp {
namespace {

std::vector<Contact> CylinderGrasp120() {
  std::vector<Contact> c;
  for (int k = 0; k < 3; ++k) {
    const double a = 2.0 * std::numbers::pi * k / 3.0;
    c.push_back(MakeContact({0.5 * std::cos(a), 0.5 * std::sin(a), 0.0}, {-std::cos(a), -std::sin(a), 0.0}));
  }
  return c;
}

TEST(LiForceClosureTest, CylinderGraspIsForceClosure) {
  EXPECT_EQ(TestForceClosureLi(CylinderGrasp120(), 0.5), LiOutcome::kForceClosure);
  EXPECT_EQ(TestForceClosureLi(CylinderGrasp120(), 0.5, /*num_edges=*/0), LiOutcome::kForceClosure);
  EXPECT_EQ(TestForceClosureLi(CylinderGrasp120(), 0.0), LiOutcome::kConeMissesPlane);
}

TEST(LiForceClosureTest, NormalsTiltedOutOfTheContactPlaneLoseForceClosure) {
  // Tilt every normal by more than the cone half-angle atan(0.5) = 26.6 deg out of the plane.
  std::vector<Contact> c = CylinderGrasp120();
  for (Contact& x : c) {
    x.normal = (x.normal + std::tan(0.6) * Eigen::Vector3d::UnitZ()).normalized();
    x.tangent = DefaultTangent(x.normal);
  }
  EXPECT_EQ(TestForceClosureLi(c, 0.5, 0), LiOutcome::kConeMissesPlane);
  EXPECT_EQ(TestForceClosureLi(c, 0.8, 0), LiOutcome::kForceClosure);  // atan(0.8) = 38.7 deg
}

TEST(LiForceClosureTest, ThreeContactsOnOneSideHaveNoEquilibrium) {
  // All normals point the same way (+y): the forces cannot positively span the plane.
  const std::vector<Contact> c = {MakeContact({0, 0, 0}, {0, 1, 0}), MakeContact({1, 0, 0}, {0, 1, 0}),
                                  MakeContact({0.5, 0, 1}, {0, 1, 0})};
  // Contact plane y = 0 contains no cone interior direction... use a plane that does:
  const std::vector<Contact> d = {MakeContact({0, 0, 0}, {0, 1, 0}), MakeContact({1, 0, 0}, {0, 1, 0}),
                                  MakeContact({0.5, 1, 0}, {0, 1, 0})};
  EXPECT_EQ(TestForceClosureLi(c, 0.5), LiOutcome::kConeMissesPlane);
  EXPECT_EQ(TestForceClosureLi(d, 0.5), LiOutcome::kNoEquilibriumPoint);
}

TEST(LiForceClosureTest, CollinearContactsAreRejected) {
  const std::vector<Contact> c = {MakeContact({0, 0, 0}, {1, 0, 0}), MakeContact({1, 0, 0}, {-1, 0, 0}),
                                  MakeContact({2, 0, 0}, {0, 1, 0})};
  EXPECT_EQ(TestForceClosureLi(c, 0.5), LiOutcome::kCollinearContacts);
}

TEST(LiForceClosureTest, RejectsBadInput) {
  const std::vector<Contact> two = {MakeContact({0, 0, 0}, {1, 0, 0}), MakeContact({1, 0, 0}, {-1, 0, 0})};
  EXPECT_THAT([&] { TestForceClosureLi(two, 0.5); },
              ::testing::ThrowsMessage<InvalidArgument>(::testing::HasSubstr("needs exactly 3 contacts, got 2")));
  EXPECT_THAT([&] { TestForceClosureLi(CylinderGrasp120(), -1.0); },
              ::testing::ThrowsMessage<InvalidArgument>(::testing::HasSubstr("friction must be finite and >= 0, got -1")));
  EXPECT_THAT([&] { TestForceClosureLi(CylinderGrasp120(), 0.5, 2); },
              ::testing::ThrowsMessage<InvalidArgument>(::testing::HasSubstr("num_edges must be 0 (circular) or in [3, 64], got 2")));
}

// Li's test vs the general 6-D test on random contact triples. Tilts up to 0.6 rad with mu in
// [0.1, 1] (cone half-angles 6..45 deg) put many triples near the boundary.
void CompareWithGeneral(std::uint64_t seed, int count, double max_tilt, int& disagreements, int& fc) {
  Rng rng(seed);
  QualityData data;
  for (int it = 0; it < count; ++it) {
    const testing::RandomGrasp g = testing::MakeRandomGrasp(rng, 3, max_tilt);
    const bool li = IsForceClosureLi(g.contacts, g.params.friction, g.params.num_edges);
    const bool general = IsForceClosure(g.contacts, g.params, data);
    if (li != general) {
      ++disagreements;
      const HullMargin q = CalcEpsilonQuality(g.contacts, g.params, data);
      ADD_FAILURE() << "seed " << seed << " triple " << it << ": Li " << li << " general " << general
                    << " epsilon " << q.epsilon;
    }
    fc += general;
  }
}

TEST(LiForceClosureTest, AgreesWithGeneralTestOnRandomTriples) {
  int disagreements = 0, fc = 0, total = 0;
  const double tilts[] = {0.2, 0.4, 0.6, 0.9};
  for (int k = 0; k < 4; ++k) {
    CompareWithGeneral(500 + k, 30000, tilts[k], disagreements, fc);
    total += 30000;
  }
  std::printf("Li vs general: %d triples, %d force closure, %d disagreements\n", total, fc, disagreements);
  EXPECT_EQ(disagreements, 0);
  EXPECT_GT(fc, total / 10);
  EXPECT_LT(fc, total * 9 / 10);
}

// Triples pushed onto the boundary: bisect the friction coefficient mu* at which the general
// test flips, then both tests must agree at mu* (1 -+ 1e-5).
TEST(LiForceClosureTest, AgreesWithGeneralTestAtTheFrictionThreshold) {
  Rng rng(77);
  QualityData data;
  int tested = 0, disagreements = 0;
  for (int it = 0; it < 800; ++it) {
    testing::RandomGrasp g = testing::MakeRandomGrasp(rng, 3, 0.9);
    WrenchSpaceParams p = g.params;
    p.friction = 5.0;
    if (!IsForceClosure(g.contacts, p, data)) continue;  // not force closure for any mu
    double lo = 0.0, hi = 5.0;
    for (int k = 0; k < 40; ++k) {
      p.friction = 0.5 * (lo + hi);
      (IsForceClosure(g.contacts, p, data) ? hi : lo) = p.friction;
    }
    for (const double f : {1.0 - 1e-5, 1.0 + 1e-5}) {
      p.friction = hi * f;
      const bool general = IsForceClosure(g.contacts, p, data);
      EXPECT_EQ(general, f > 1.0) << "triple " << it;
      if (IsForceClosureLi(g.contacts, p.friction, p.num_edges) != general) {
        ++disagreements;
        ADD_FAILURE() << "triple " << it << " mu " << p.friction << ": Li disagrees with general " << general;
      }
    }
    ++tested;
  }
  std::printf("Li vs general at the threshold: %d triples x 2, %d disagreements\n", tested, disagreements);
  EXPECT_GT(tested, 200);
}

}  // namespace
}  // namespace imap::grasp
