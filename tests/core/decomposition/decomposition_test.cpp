#include "core/decomposition/decomposition.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <string>
#include <vector>

#include "core/common/check.h"
#include "core/geometry/mass_properties.h"
#include "core/geometry/mesh_io.h"
#include "core/geometry/shapes.h"
#include "core/geometry/validation.h"
#include "decomposition_test_util.h"
#include "test_support.h"
#include "tests/core/common/recording_sink.h"

namespace imap::decomposition {
namespace {

using testing::ExpectValidPartition;

TEST(DecomposeTest, DispatchesOnTheMethod) {
  const geometry::Mesh bottle = geometry::MakeBottle();
  DecompositionOptions o;
  o.method = Method::kInertialAxis;
  EXPECT_EQ(Decompose(bottle, o).parts.size(), 6u);
  o.method = Method::kApproximateConvex;
  const DecompositionResult acd = Decompose(bottle, o);
  EXPECT_EQ(acd.method, Method::kApproximateConvex);
  EXPECT_FALSE(acd.repair.has_value());
  ExpectValidPartition(acd, geometry::CalcSignedVolume(bottle));
  EXPECT_STREQ(MethodName(Method::kExact), "exact");
  EXPECT_STREQ(StopReasonName(StopReason::kMaxParts), "max_parts");
}

TEST(DecomposeTest, InsideOutMeshIsRepairedAndTheResultSaysSo) {
  geometry::Mesh box = geometry::MakeLShape();
  box.FlipOrientation();
  const DecompositionResult r = Decompose(box);
  ASSERT_TRUE(r.repair.has_value());
  EXPECT_TRUE(r.repair->inverted);
  EXPECT_FALSE(r.repair->actions.empty());
  ExpectValidPartition(r, 0.03 * (0.1 * 0.03 + 0.03 * 0.03), 1e-12);
}

TEST(DecomposeTest, MeshThatCannotBeMadeSolidIsRefused) {
  geometry::Mesh open = geometry::MakeCube(1.0);
  open.triangles.resize(10);  // a box without its last face
  DecompositionOptions o;
  o.repair_options.fill_holes = false;
  try {
    Decompose(open, o);
    FAIL();
  } catch (const InvalidArgument& e) {
    EXPECT_NE(std::string(e.what()).find("could not be repaired into one"), std::string::npos) << e.what();
  }
  o.repair = false;
  try {
    Decompose(open, o);
    FAIL();
  } catch (const InvalidArgument& e) {
    EXPECT_NE(std::string(e.what()).find("options.repair is false"), std::string::npos) << e.what();
  }
}

TEST(DecomposeTest, ExactRefusesLargeMeshesBeforeAnyWork) {
  DecompositionOptions o;
  o.method = Method::kExact;
  EXPECT_THROW(Decompose(geometry::MakeIcosphere(1.0, 4), o), InvalidArgument);  // 5120 > 2000
}

TEST(DecomposeTest, YcbMugWithNonManifoldEdgesIsRepairedThenDecomposed) {
  IMAP_REQUIRE_SHARED_DATA(data);
  const geometry::Mesh mug = geometry::LoadMesh(data / "objects/ycb_025_mug/nontextured.stl");
  ASSERT_FALSE(geometry::ValidateMesh(mug).IsSolid());  // 3 non-manifold edges
  DecompositionOptions o;
  o.acd.lambda = 0.1;
  const DecompositionResult r = Decompose(mug, o);
  ASSERT_TRUE(r.repair.has_value());
  EXPECT_EQ(r.repair->before.non_manifold_edges, 3);
  EXPECT_FALSE(r.repair->actions.empty());
  EXPECT_TRUE(r.repair->after.IsSolid());
  EXPECT_GE(r.parts.size(), 2u);
  ExpectValidPartition(r, r.stats.input_volume);
  if (r.stop_reason == StopReason::kConverged) {
    for (const Part& p : r.parts) EXPECT_LE(p.concavity, r.stats.lambda);
  }
}

TEST(DecomposeTest, RealMeshesDecomposeIntoValidParts) {
  IMAP_REQUIRE_SHARED_DATA(data);
  for (const char* file : {"objects/torus/torus.obj", "objects/chair_gothic/ob_chair_gothic.obj",
                           "objects/shape_sorter/shape_sorter.obj", "objects/stanford_bunny/bunny.off",
                           "objects/teddy_bear/teddy.obj", "objects/ycb_065-a_cups/nontextured.stl",
                           "objects/ycb_011_banana/nontextured.ply", "objects/cube/cube.obj"}) {
    SCOPED_TRACE(file);
    const geometry::Mesh mesh = geometry::LoadMesh(data / file);
    DecompositionOptions o;
    o.acd.lambda = 0.1;
    o.acd.max_parts = 24;
    const DecompositionResult r = Decompose(mesh, o);
    EXPECT_GE(r.parts.size(), 1u);
    ExpectValidPartition(r, r.stats.input_volume);
    if (r.stop_reason == StopReason::kConverged) {
      for (const Part& p : r.parts) EXPECT_LE(p.concavity, r.stats.lambda);
    }
    o.method = Method::kInertialAxis;
    ExpectValidPartition(Decompose(mesh, o), r.stats.input_volume);
  }
}

}  // namespace
}  // namespace imap::decomposition

namespace imap::decomposition {
namespace {

using RecordingSink = imap::testing::RecordingSink;

TEST(DecomposeTest, AcdReportsItsCutsWithoutChangingTheParts) {
  const geometry::Mesh torus = geometry::MakeTorus(0.1, 0.03, 32, 16);
  DecompositionOptions o;
  o.method = Method::kApproximateConvex;
  const DecompositionResult quiet = Decompose(torus, o);
  RecordingSink sink;
  o.progress = Progress(&sink);
  const DecompositionResult r = Decompose(torus, o);
  ASSERT_EQ(r.parts.size(), quiet.parts.size());
  for (std::size_t i = 0; i < r.parts.size(); ++i) EXPECT_EQ(r.parts[i].volume, quiet.parts[i].volume) << i;
  ASSERT_GE(r.stats.cuts, 1);
  ASSERT_FALSE(sink.states.empty());
  EXPECT_EQ(sink.states.front(), "analysing");
  EXPECT_EQ(r.stop_reason, StopReason::kConverged);
  // A "cutting" report before each cut, and one when the loop ends.
  EXPECT_GT(std::count(sink.states.begin(), sink.states.end(), "cutting"), r.stats.cuts);
  for (double f : sink.fractions) {
    EXPECT_GE(f, 0.0);
    EXPECT_LE(f, 1.0);
  }
  EXPECT_DOUBLE_EQ(sink.fractions.back(), 1.0);  // converged: the largest concavity is within lambda
  EXPECT_NE(sink.messages.back().find(std::to_string(r.stats.cuts) + " cuts"), std::string::npos) << sink.messages.back();
}

TEST(DecomposeTest, IadReportsPartitionsThenPartAnalyses) {
  const geometry::Mesh bottle = geometry::MakeBottle();
  DecompositionOptions o;
  o.method = Method::kInertialAxis;
  RecordingSink sink;
  o.progress = Progress(&sink);
  const DecompositionResult r = Decompose(bottle, o);
  ASSERT_EQ(r.num_partitions, 3);
  EXPECT_EQ(std::count(sink.states.begin(), sink.states.end(), "cutting"), 3);
  EXPECT_EQ(std::count(sink.states.begin(), sink.states.end(), "analysing"), static_cast<long>(r.parts.size()));
  EXPECT_TRUE(std::is_sorted(sink.fractions.begin(), sink.fractions.end()));
  EXPECT_LT(sink.fractions.back(), 1.0);
}

}  // namespace
}  // namespace imap::decomposition
