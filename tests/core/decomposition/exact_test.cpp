#include "core/decomposition/exact.h"

#include <gtest/gtest.h>

#include "core/common/check.h"
#include "core/geometry/mass_properties.h"
#include "core/geometry/shapes.h"
#include "decomposition_test_util.h"

namespace imap::decomposition {
namespace {

using testing::ExpectValidPartition;

TEST(ExactTest, LShapeGivesConvexPartsAddingUpToItsVolume) {
  const geometry::Mesh l = geometry::MakeLShape(0.1, 0.06, 0.03, 0.03);
  const DecompositionResult r = DecomposeExact(l);
  ASSERT_GE(r.parts.size(), 2u);
  ExpectValidPartition(r, 0.03 * (0.1 * 0.03 + 0.03 * 0.03), 1e-12);
  for (const Part& p : r.parts) {
    EXPECT_LE(p.concavity, 1e-12);
    EXPECT_NEAR(p.hull_volume, p.volume, 1e-12);
  }
  EXPECT_EQ(r.method, Method::kExact);
}

TEST(ExactTest, LowPolyTorusComesApartIntoConvexPieces) {
  const geometry::Mesh torus = geometry::MakeTorus(0.1, 0.03, 8, 4);
  const DecompositionResult r = DecomposeExact(torus);
  EXPECT_GE(r.parts.size(), 4u);
  ExpectValidPartition(r, geometry::CalcSignedVolume(torus), 1e-12);
  for (const Part& p : r.parts) EXPECT_NEAR(p.hull_volume, p.volume, 1e-9 * p.volume);
}

TEST(ExactTest, RefusesMeshesAboveTheSizeLimit) {
  const geometry::Mesh sphere = geometry::MakeIcosphere(1.0, 3);  // 1280 triangles
  ExactOptions o;
  o.max_triangles = 1000;
  try {
    DecomposeExact(sphere, o);
    FAIL();
  } catch (const InvalidArgument& e) {
    EXPECT_NE(std::string(e.what()).find("the mesh has 1280 triangles, more than exact.max_triangles = 1000"),
              std::string::npos)
        << e.what();
  }
}

}  // namespace
}  // namespace imap::decomposition
