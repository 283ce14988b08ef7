#include "core/grasp/wrench_space.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <vector>

#include "core/common/check.h"

namespace imap::grasp {
namespace {

using ::testing::HasSubstr;

TEST(WrenchSpaceTest, EdgeWrenchesFollowTheL1Convention) {
  // Contact at (1, 2, 0) with inward normal -x, t1 = +y (so t2 = n x t1 = -z), COM (0, 1, 0), r = 2.
  Contact c;
  c.point = {1.0, 2.0, 0.0};
  c.normal = {-1.0, 0.0, 0.0};
  c.tangent = {0.0, 1.0, 0.0};
  WrenchSpaceParams params;
  params.friction = 0.5;
  params.num_edges = 4;
  params.center_of_mass = {0.0, 1.0, 0.0};
  params.torque_radius = 2.0;
  std::vector<Wrench> w(4);
  ASSERT_EQ(CalcPrimitiveWrenches(std::span<const Contact>(&c, 1), params, w), 4);
  // Edge j = 1 (90 deg): f = n + 0.5 t2 = (-1, 0, -0.5); r = (1, 1, 0) / 2;
  // tau = r x f = (0.5*(-0.5) - 0, 0 - 0.5*(-0.5), 0 - 0.5*(-1)) = (-0.25, 0.25, 0.5).
  Wrench expected;
  expected << -1.0, 0.0, -0.5, -0.25, 0.25, 0.5;
  EXPECT_TRUE(w[1].isApprox(expected, 1e-15)) << w[1].transpose();
  for (const Wrench& x : w) EXPECT_NEAR(x.head<3>().dot(c.normal), 1.0, 1e-15);  // unit normal part
}

TEST(WrenchSpaceTest, FrictionlessContactGivesOneWrench) {
  const Contact c = MakeContact({0, 0, 1}, {0, 0, -1});
  WrenchSpaceParams params;
  params.friction = 0.0;
  std::vector<Wrench> w(1);
  ASSERT_EQ(NumPrimitiveWrenches(1, params), 1);
  ASSERT_EQ(CalcPrimitiveWrenches(std::span<const Contact>(&c, 1), params, w), 1);
  EXPECT_TRUE(w[0].isApprox((Wrench() << 0, 0, -1, 0, 0, 0).finished(), 1e-15));
}

TEST(WrenchSpaceTest, DefaultTangentIsUnitAndOrthogonal) {
  for (const Eigen::Vector3d& n : {Eigen::Vector3d(1, 0, 0), Eigen::Vector3d(0.6, 0.8, 0), Eigen::Vector3d(0, 0, -1)}) {
    const Contact c = MakeContact(Eigen::Vector3d::Zero(), n);
    EXPECT_NEAR(c.tangent.norm(), 1.0, 1e-15);
    EXPECT_NEAR(c.tangent.dot(c.normal), 0.0, 1e-15);
  }
}

TEST(WrenchSpaceTest, RejectsBadInputWithMessages) {
  const Contact c = MakeContact({0, 0, 1}, {0, 0, -1});
  std::vector<Wrench> w(8);
  const std::span<const Contact> one(&c, 1);
  WrenchSpaceParams p;
  p.friction = -0.1;
  EXPECT_THAT([&] { CalcPrimitiveWrenches(one, p, w); },
              ::testing::ThrowsMessage<InvalidArgument>(HasSubstr("friction must be finite and >= 0, got -0.1")));
  p = {};
  p.num_edges = 2;
  EXPECT_THAT([&] { CalcPrimitiveWrenches(one, p, w); },
              ::testing::ThrowsMessage<InvalidArgument>(HasSubstr("num_edges must be in [3, 64], got 2")));
  p = {};
  p.torque_radius = 0.0;
  EXPECT_THAT([&] { CalcPrimitiveWrenches(one, p, w); },
              ::testing::ThrowsMessage<InvalidArgument>(HasSubstr("torque_radius must be finite and > 0, got 0")));
  p = {};
  std::vector<Wrench> small(3);
  EXPECT_THAT([&] { CalcPrimitiveWrenches(one, p, small); },
              ::testing::ThrowsMessage<InvalidArgument>(HasSubstr("wrench buffer too small: need 8, got 3")));
  Contact bad = c;
  bad.normal = {0, 0, -2};
  EXPECT_THAT([&] { CalcPrimitiveWrenches(std::span<const Contact>(&bad, 1), p, w); },
              ::testing::ThrowsMessage<InvalidArgument>(HasSubstr("contacts[0].normal must be a unit vector")));
  bad = c;
  bad.tangent = {0, 0, 1};
  EXPECT_THAT([&] { CalcPrimitiveWrenches(std::span<const Contact>(&bad, 1), p, w); },
              ::testing::ThrowsMessage<InvalidArgument>(HasSubstr("contacts[0].tangent must be a unit vector")));
}

TEST(WrenchSpaceTest, ConeEdgeAnglesAreTheDirectCosinesAndSines) {
  for (int m = 1; m <= kMaxConeEdges; ++m) {
    const ConeEdgeAngles& a = GetConeEdgeAngles(m);
    for (int j = 0; j < m; ++j) {
      const double th = 2.0 * std::numbers::pi * j / m;
      // To the last bit or so: libm's sincos and separate sin / cos may differ by an ulp.
      ASSERT_NEAR(a.cos[j], std::cos(th), 2e-16) << m << " " << j;
      ASSERT_NEAR(a.sin[j], std::sin(th), 2e-16) << m << " " << j;
    }
  }
  EXPECT_THROW(GetConeEdgeAngles(0), InvalidArgument);
  EXPECT_THROW(GetConeEdgeAngles(kMaxConeEdges + 1), InvalidArgument);
}

}  // namespace
}  // namespace imap::grasp
