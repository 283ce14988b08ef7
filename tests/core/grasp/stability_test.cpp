#include "core/grasp/stability.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include "core/common/check.h"

namespace imap::grasp {
namespace {

// 3-4-5 right triangle: inradius (3 + 4 - 5) / 2 = 1, incentre (1, 1).
const Eigen::Vector3d kA(0, 0, 0), kB(4, 0, 0), kC(0, 3, 0);

TEST(StabilityTest, IncircleOfRightTriangle) {
  const Incircle ic = CalcIncircle(kA, kB, kC);
  EXPECT_NEAR(ic.radius, 1.0, 1e-14);
  EXPECT_TRUE(ic.center.isApprox(Eigen::Vector3d(1, 1, 0), 1e-14));
}

TEST(StabilityTest, IncircleIsInvariantUnderRigidMotion) {
  const Eigen::Isometry3d X = Eigen::Translation3d(1, -2, 3) * Eigen::AngleAxisd(0.7, Eigen::Vector3d(1, 2, 3).normalized());
  const Incircle ic = CalcIncircle(X * kA, X * kB, X * kC);
  EXPECT_NEAR(ic.radius, 1.0, 1e-13);
  EXPECT_TRUE(ic.center.isApprox(X * Eigen::Vector3d(1, 1, 0), 1e-13));
}

TEST(StabilityTest, RegionsAroundTheIncentre) {
  const double rc = 1.0;
  EXPECT_EQ(CalcStabilityRegion(kA, kB, kC, {1.0, 1.0, 0.0}, rc), 1);
  EXPECT_EQ(CalcStabilityRegion(kA, kB, kC, {1.49, 1.0, 0.0}, rc), 1);
  EXPECT_EQ(CalcStabilityRegion(kA, kB, kC, {1.51, 1.0, 0.0}, rc), 2);
  EXPECT_EQ(CalcStabilityRegion(kA, kB, kC, {1.0, 1.99, 0.0}, rc), 2);
  EXPECT_EQ(CalcStabilityRegion(kA, kB, kC, {3.0, 0.2, 0.0}, rc), 3);  // near vertex B
  // A smaller region radius moves the same point outwards.
  EXPECT_EQ(CalcStabilityRegion(kA, kB, kC, {1.3, 1.0, 0.0}, 0.5), 2);
}

TEST(StabilityTest, PenaltyUsesConfiguredWeights) {
  const StabilityWeights w{0.1, 2.0, 7.0};
  EXPECT_EQ(CalcStabilityPenalty(kA, kB, kC, {1.0, 1.2, 0.0}, 1.0, w), 0.1);
  EXPECT_EQ(CalcStabilityPenalty(kA, kB, kC, {1.0, 1.8, 0.0}, 1.0, w), 2.0);
  EXPECT_EQ(CalcStabilityPenalty(kA, kB, kC, {0.1, 2.5, 0.0}, 1.0, w), 7.0);
  EXPECT_EQ(CalcStabilityPenalty(kA, kB, kC, {0.1, 2.5, 0.0}, 1.0), 1.0);  // default outer weight
}

TEST(StabilityTest, RejectsDegenerateInput) {
  EXPECT_THAT([] { CalcIncircle(kA, kB, Eigen::Vector3d(8, 0, 0)); },
              ::testing::ThrowsMessage<InvalidArgument>(::testing::HasSubstr("triangle must have non-zero area")));
  EXPECT_THAT([] { CalcStabilityRegion(kA, kB, kC, kA, 0.0); },
              ::testing::ThrowsMessage<InvalidArgument>(::testing::HasSubstr("region_radius must be > 0, got 0")));
}

}  // namespace
}  // namespace imap::grasp
