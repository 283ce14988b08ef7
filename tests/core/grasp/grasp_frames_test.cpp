#include "core/grasp/grasp_frames.h"

#include <gtest/gtest.h>

#include <cmath>

#include "core/common/check.h"
#include "core/geometry/mass_properties.h"
#include "core/geometry/shapes.h"

namespace imap::grasp {
namespace {

using Eigen::Vector3d;

TEST(GraspFramesTest, CountsAndOrderNearestComFirst) {
  const geometry::Mesh box = geometry::MakeBox(0.1, 0.2, 0.4);
  const geometry::MassProperties mp = geometry::CalcMassProperties(box);
  GraspFrameOptions opt;
  opt.tilt_steps = 1;
  opt.roll_steps = 2;
  opt.displacement_steps = 3;
  const auto frames = GenerateGraspFrames(box, mp, opt);
  // 6 signed axes x (COM + 2 division points; the middle one is the COM) x 3 x 3 tilts x 2 rolls.
  EXPECT_EQ(frames.size(), 6u * 3u * 9u * 2u);
  double last = 0.0;
  for (const GraspFrame& f : frames) {
    EXPECT_GE(std::abs(f.displacement), last - 1e-15);
    last = std::abs(f.displacement);
    // Proper rotation, Z along the signed principal axis up to the tilt.
    const Eigen::Matrix3d R = f.X_OG.linear();
    EXPECT_NEAR(R.determinant(), 1.0, 1e-12);
    EXPECT_TRUE((R.transpose() * R).isIdentity(1e-12));
    const Vector3d axis = f.sign * mp.principal_axes.col(f.axis);
    EXPECT_NEAR(R.col(2).dot(axis), std::cos(f.tilt_x) * std::cos(f.tilt_y), 1e-12);
    // The origin is on the approach axis through the COM.
    EXPECT_TRUE(f.X_OG.translation().isApprox(mp.center_of_mass + f.displacement * axis, 1e-12));
  }
  // The first 6 * 9 * 2 frames are at the COM.
  EXPECT_EQ(frames[6 * 9 * 2 - 1].displacement, 0.0);
  EXPECT_NE(frames[6 * 9 * 2].displacement, 0.0);
  // Along the box's long axis (length 0.4) the interior division points are
  // at -0.1, 0, 0.1 (0 is the COM itself, kept once).
  double max_d = 0.0;
  for (const GraspFrame& f : frames) max_d = std::max(max_d, std::abs(f.displacement));
  EXPECT_NEAR(max_d, 0.1, 1e-12);
}

TEST(GraspFramesTest, ZeroStepsGiveTheSixAxes) {
  const geometry::Mesh box = geometry::MakeBox(0.1, 0.2, 0.4);
  const auto mp = geometry::CalcMassProperties(box);
  GraspFrameOptions opt;
  opt.tilt_steps = 0;
  opt.roll_steps = 1;
  opt.displacement_steps = 0;
  const auto frames = GenerateGraspFrames(box, mp, opt);
  ASSERT_EQ(frames.size(), 6u);
  for (const auto& f : frames) EXPECT_EQ(f.displacement, 0.0);
}

TEST(GraspFramesTest, RejectsBadCounts) {
  const geometry::Mesh box = geometry::MakeBox(0.1, 0.2, 0.4);
  const auto mp = geometry::CalcMassProperties(box);
  GraspFrameOptions opt;
  opt.roll_steps = 0;
  try {
    GenerateGraspFrames(box, mp, opt);
    FAIL();
  } catch (const InvalidArgument& e) {
    EXPECT_STREQ(e.what(), "roll_steps must be >= 1, got 0");
  }
  opt.roll_steps = 1;
  opt.tilt_steps = -2;
  EXPECT_THROW(GenerateGraspFrames(box, mp, opt), InvalidArgument);
}

}  // namespace
}  // namespace imap::grasp
