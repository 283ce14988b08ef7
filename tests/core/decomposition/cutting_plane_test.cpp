#include "core/decomposition/cutting_plane.h"

#include <gtest/gtest.h>

#include <cmath>

#include "core/decomposition/concavity.h"
#include "core/common/check.h"
#include "core/geometry/shapes.h"

namespace imap::decomposition {
namespace {

using geometry::Plane;

TEST(SectionAreaTest, BoxSectionIsTheFaceArea) {
  const geometry::Mesh box = geometry::MakeBox(0.2, 0.3, 0.4);
  EXPECT_NEAR(CalcSectionArea(box, Plane::Through({0, 0, 0.05}, {0, 0, 1})), 0.06, 1e-15);
  EXPECT_NEAR(CalcSectionArea(box, Plane::Through({0.01, 0, 0}, {-1, 0, 0})), 0.12, 1e-15);
  EXPECT_EQ(CalcSectionArea(box, Plane::Through({0, 0, 0.3}, {0, 0, 1})), 0.0);  // misses
}

TEST(SectionAreaTest, DiagonalSectionOfACube) {
  // The plane x + y = 0 cuts a cube of side s in an s x s*sqrt(2) rectangle.
  const geometry::Mesh cube = geometry::MakeCube(1.0);
  EXPECT_NEAR(CalcSectionArea(cube, Plane::Through({0, 0, 0}, {1, 1, 0})), std::sqrt(2.0), 1e-14);
}

TEST(SectionAreaTest, TorusSectionIsAnAnnulusWithTheHoleSubtracted) {
  // z = 0 passes through the vertex rings at tube angles 0 and pi (even minor count),
  // so the section is the difference of two regular n-gons of radii R + r and R - r.
  const double R = 0.1, r = 0.03;
  const int n = 24;
  const geometry::Mesh torus = geometry::MakeTorus(R, r, n, 12);
  const double ngon = 0.5 * n * std::sin(2.0 * M_PI / n);
  const double expected = ngon * ((R + r) * (R + r) - (R - r) * (R - r));
  EXPECT_NEAR(CalcSectionArea(torus, Plane::Through({0, 0, 0}, {0, 0, 1})), expected, 1e-14);
}

TEST(CuttingPlaneTest, LShapeFanContainsTheNotchAndEndsAtTheFacePlanes) {
  const geometry::Mesh l = geometry::MakeLShape(0.1, 0.06, 0.03, 0.03);
  const ConcavityAnalysis a = AnalyzeConcavity(l);
  ASSERT_EQ(a.notches.size(), 1u);
  const Notch& notch = a.notches[0];
  const int steps = 4;
  const std::vector<CuttingPlane> planes = CalcNotchCuttingPlanes(l, notch, steps);
  ASSERT_EQ(planes.size(), 2u * steps + 1);
  double max_angle = 0.0;
  for (std::size_t i = 0; i < planes.size(); ++i) {
    const CuttingPlane& c = planes[i];
    EXPECT_NEAR(c.plane.SignedDistance(l.vertices[notch.v0]), 0.0, 1e-15);
    EXPECT_NEAR(c.plane.SignedDistance(l.vertices[notch.v1]), 0.0, 1e-15);
    EXPECT_NEAR(c.section_area, CalcSectionArea(l, c.plane), 1e-18);
    if (i > 0) {
      EXPECT_LE(planes[i - 1].section_area, c.section_area);
    }
    max_angle = std::max(max_angle, std::abs(c.angle));
  }
  // A right-angle notch: the fan spans +-45 degrees; its ends are the planes x = -0.02
  // and y = 0 of the two inner walls. Each cuts only where the solid lies on both sides:
  // 0.03 (the other arm's width) x 0.03 (height). Every plane in between cuts more.
  EXPECT_NEAR(max_angle, M_PI / 4, 1e-12);
  for (int i = 0; i < 2; ++i) {
    EXPECT_NEAR(std::abs(planes[i].angle), M_PI / 4, 1e-12);
    EXPECT_NEAR(planes[i].plane.normal.cwiseAbs().maxCoeff(), 1.0, 1e-12);
    EXPECT_NEAR(planes[i].section_area, 0.03 * 0.03, 1e-15);
  }
  EXPECT_GT(planes[2].section_area, 0.03 * 0.03 * 1.01);
}

TEST(CuttingPlaneTest, RejectsNegativeFanSteps) {
  const geometry::Mesh l = geometry::MakeLShape();
  const ConcavityAnalysis a = AnalyzeConcavity(l);
  ASSERT_FALSE(a.notches.empty());
  EXPECT_THROW(
      {
        try {
          CalcNotchCuttingPlanes(l, a.notches[0], -1);
        } catch (const InvalidArgument& e) {
          EXPECT_STREQ(e.what(), "fan_steps must be >= 0, got -1");
          throw;
        }
      },
      InvalidArgument);
}

}  // namespace
}  // namespace imap::decomposition
