#include "core/tasks/stable_placements.h"

#include <gtest/gtest.h>

#include <cmath>

#include "core/common/check.h"
#include "core/geometry/mass_properties.h"
#include "core/geometry/shapes.h"
#include "tasks_test_util.h"

namespace imap::tasks {
namespace {

using Eigen::Isometry3d;
using Eigen::Vector2d;
using Eigen::Vector3d;

double MinZ(const geometry::Mesh& mesh, const Isometry3d& X) {
  double z = 1e300;
  for (const Vector3d& v : mesh.vertices) z = std::min(z, (X * v).z());
  return z;
}

TEST(RestingPosesTest, TetrahedronFacesAndMargins) {
  const geometry::Mesh tet = geometry::MakeTetrahedron({0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1});
  const std::vector<RestingPose> poses = CalcRestingPoses(tet);
  ASSERT_EQ(poses.size(), 4u);
  // The slanted face: COM projects onto its centroid, the inradius of an equilateral triangle
  // of side sqrt(2) is sqrt(2) / (2 sqrt(3)) = 1 / sqrt(6).
  EXPECT_NEAR(poses[0].margin, 1.0 / std::sqrt(6.0), 1e-12);
  EXPECT_TRUE(poses[0].n_O.isApprox(Vector3d(1, 1, 1).normalized(), 1e-12));
  // The three right-angled faces: COM (1/4, 1/4, 1/4) is 1/4 from both legs.
  for (int i = 1; i < 4; ++i) {
    EXPECT_NEAR(poses[static_cast<std::size_t>(i)].margin, 0.25, 1e-12);
    EXPECT_EQ(poses[static_cast<std::size_t>(i)].polygon_S.size(), 3u);
  }
  for (const RestingPose& p : poses) {
    const Isometry3d X = p.X_SO();
    EXPECT_NEAR(MinZ(tet, X), 0.0, 1e-12);
    EXPECT_TRUE((p.R_SO * p.n_O).isApprox(-Vector3d::UnitZ(), 1e-12));
    EXPECT_NEAR(p.com_height, (X * Vector3d(0.25, 0.25, 0.25)).z(), 1e-12);
  }
  // Slanted face: the COM is at distance (1 - 3/4) / sqrt(3) from it.
  EXPECT_NEAR(poses[0].com_height, 0.25 / std::sqrt(3.0), 1e-12);
}

TEST(RestingPosesTest, BoxOrderAndOffCentreMassRemovesFaces) {
  const geometry::Mesh box = geometry::MakeBox(0.16, 0.06, 0.21);
  const std::vector<RestingPose> all = CalcRestingPoses(box);
  ASSERT_EQ(all.size(), 6u);
  // Largest faces (normal +-y, 0.16 x 0.21) first: margin 0.08; then +-x (COM 0.08 high)
  // before +-z (COM 0.105 high), all with margin 0.03.
  EXPECT_NEAR(all[0].margin, 0.08, 1e-12);
  EXPECT_NEAR(all[1].margin, 0.08, 1e-12);
  EXPECT_NEAR(std::abs(all[0].n_O.y()), 1.0, 1e-12);
  for (int i = 2; i < 6; ++i) EXPECT_NEAR(all[static_cast<std::size_t>(i)].margin, 0.03, 1e-12);
  EXPECT_NEAR(all[2].com_height, 0.08, 1e-12);
  EXPECT_NEAR(all[5].com_height, 0.105, 1e-12);
  for (const RestingPose& p : all) EXPECT_EQ(p.polygon_S.size(), 4u);
  // COM near the +x end: only the two x faces keep a margin of 1 cm or more (+x: 0.03, -x: 0.03).
  RestingPoseOptions opt;
  opt.min_margin = 0.01;
  const std::vector<RestingPose> few = CalcRestingPoses(box, Vector3d(0.075, 0, 0), opt);
  ASSERT_EQ(few.size(), 2u);
  for (const RestingPose& p : few) {
    EXPECT_NEAR(std::abs(p.n_O.x()), 1.0, 1e-12);
    EXPECT_NEAR(p.margin, 0.03, 1e-12);
  }
  EXPECT_NEAR(few[0].com_height, 0.005, 1e-12);  // on +x, the COM 5 mm above the surface
}

TEST(RestingPosesTest, TessellatedCylinderStandsOnItsCaps) {
  const geometry::Mesh cyl = geometry::MakeCylinder(0.035, 0.15, 32);
  const std::vector<RestingPose> poses = CalcRestingPoses(cyl);
  // Side strips are 2 r sin(pi/32) = 6.9 mm wide: margin 3.4 mm > 3 mm default.
  RestingPoseOptions strict;
  strict.min_margin = 0.005;
  const std::vector<RestingPose> caps = CalcRestingPoses(cyl, strict);
  ASSERT_EQ(caps.size(), 2u);
  EXPECT_NEAR(caps[0].margin, 0.035 * std::cos(M_PI / 32), 1e-9);  // apothem of the 32-gon
  EXPECT_NEAR(caps[0].com_height, 0.075, 1e-12);
  EXPECT_EQ(caps[0].polygon_S.size(), 32u);
  EXPECT_EQ(poses.size(), 34u);
}

TEST(RestingPosesTest, RejectsBadInput) {
  const geometry::Mesh box = geometry::MakeBox(1, 1, 1);
  RestingPoseOptions opt;
  opt.min_margin = -1;
  try {
    CalcRestingPoses(box, opt);
    FAIL() << "expected InvalidArgument";
  } catch (const InvalidArgument& e) {
    EXPECT_STREQ(e.what(), "CalcRestingPoses: min_margin must be >= 0, got -1");
  }
  EXPECT_THROW(CalcRestingPoses(geometry::Mesh{}), InvalidArgument);
}

TEST(PolygonContainsTest, InsideOutsideBoundary) {
  const std::vector<Vector2d> sq{{0, 0}, {1, 0}, {1, 1}, {0, 1}};
  EXPECT_TRUE(PolygonContains(sq, {0.5, 0.5}));
  EXPECT_TRUE(PolygonContains(sq, {1.0, 0.5}));
  EXPECT_FALSE(PolygonContains(sq, {1.01, 0.5}));
  const std::vector<Vector2d> l{{0, 0}, {2, 0}, {2, 1}, {1, 1}, {1, 2}, {0, 2}};  // L shape
  EXPECT_FALSE(PolygonContains(l, {1.5, 1.5}));
  EXPECT_TRUE(PolygonContains(l, {0.5, 1.5}));
}

class PlacementSceneTest : public ::testing::Test {
 protected:
  std::shared_ptr<const scene::SceneModel> scene_ = testing::DefaultScene();
};

void ExpectValidPlacement(const scene::SceneModel& scene, const scene::SceneState& state, int o,
                          const std::vector<RestingPose>& poses, const Placement& p) {
  const scene::Body& body = scene.objects()[static_cast<std::size_t>(o)];
  const scene::Support& s = scene.supports()[static_cast<std::size_t>(p.support)];
  // Rests exactly on the surface.
  EXPECT_NEAR(MinZ(*body.mesh, p.X_WO), s.height, 1e-9);
  // Upright axis of the resting face points down.
  const RestingPose& rp = poses[static_cast<std::size_t>(p.resting)];
  EXPECT_TRUE((p.X_WO.linear() * rp.n_O).isApprox(-Vector3d::UnitZ(), 1e-12));
  // COM (recomputed) projects inside the support polygon and the contact polygon.
  const Vector3d c_W = p.X_WO * geometry::CalcMassProperties(*body.mesh).center_of_mass;
  EXPECT_TRUE(s.Contains(c_W.head<2>()));
  // The mesh vertices on the surface: all inside the support polygon.
  for (const Vector3d& v : body.mesh->vertices) {
    const Vector3d w = p.X_WO * v;
    if (w.z() < s.height + 1e-9) {
      EXPECT_TRUE(s.Contains(w.head<2>()));
    }
  }
  // Collision-free, re-checked.
  scene::CollisionData cd(scene);
  const int support_body = scene.FindEnvironmentBody(s.body).value_or(-1);
  EXPECT_FALSE(scene::IsObjectInCollision(scene, state, o, p.X_WO, cd, support_body));
  Isometry3d up = p.X_WO;
  up.translation().z() += 0.002;
  EXPECT_FALSE(scene::IsObjectInCollision(scene, state, o, up, cd, -1));
}

TEST_F(PlacementSceneTest, GlassOnTheKitchenTable) {
  const scene::SceneState state(*scene_);
  const int o = scene_->GetObject("glass");
  const int s = *scene_->FindSupport("kitchen_table");
  const std::vector<RestingPose> poses = CalcRestingPoses(*scene_->objects()[static_cast<std::size_t>(o)].mesh);
  ASSERT_FALSE(poses.empty());
  scene::CollisionData cd(*scene_);
  PlacementOptions opt;
  opt.count = 6;
  opt.seed = 7;
  const PlacementResult r = SamplePlacements(*scene_, state, o, s, poses, opt, cd);
  ASSERT_TRUE(r.status.ok()) << r.status.reason;
  ASSERT_EQ(r.placements.size(), 6u);
  for (const Placement& p : r.placements) ExpectValidPlacement(*scene_, state, o, poses, p);
  // Deterministic.
  const PlacementResult again = SamplePlacements(*scene_, state, o, s, poses, opt, cd);
  ASSERT_EQ(again.placements.size(), r.placements.size());
  for (std::size_t i = 0; i < r.placements.size(); ++i) {
    EXPECT_EQ(again.placements[i].X_WO.matrix(), r.placements[i].X_WO.matrix());
  }
}

TEST_F(PlacementSceneTest, BottleOnTheLowerShelfBoardAvoidsTheBook) {
  const scene::SceneState state(*scene_);
  const int o = scene_->GetObject("bottle");
  const int s = *scene_->FindSupport("shelf_lower");
  const std::vector<RestingPose> poses = CalcRestingPoses(*scene_->objects()[static_cast<std::size_t>(o)].mesh);
  scene::CollisionData cd(*scene_);
  PlacementOptions opt;
  opt.count = 5;
  const PlacementResult r = SamplePlacements(*scene_, state, o, s, poses, opt, cd);
  ASSERT_TRUE(r.status.ok()) << r.status.reason;
  for (const Placement& p : r.placements) ExpectValidPlacement(*scene_, state, o, poses, p);
  // Around the book (at x = 3.35 on that board) every placement collides.
  PlacementOptions at_book = opt;
  at_book.region_W = {{3.34, 3.75}, {3.36, 3.75}, {3.36, 3.77}, {3.34, 3.77}};
  const PlacementResult blocked = SamplePlacements(*scene_, state, o, s, poses, at_book, cd);
  EXPECT_EQ(blocked.status.flag, Flag::kNoSolution);
  EXPECT_TRUE(blocked.placements.empty());
  EXPECT_GT(blocked.in_collision, 0);
  EXPECT_NE(blocked.status.reason.find("no stable placement of 'bottle' on 'shelf_lower'"), std::string::npos);
}

TEST_F(PlacementSceneTest, CheckPlacementRejectsOffSupportOutsideRegionAndUnderTheBoard) {
  const scene::SceneState state(*scene_);
  const int o = scene_->GetObject("box");  // 0.16 x 0.06 x 0.21 cracker box
  const int s = *scene_->FindSupport("shelf_lower");
  const std::vector<RestingPose> poses = CalcRestingPoses(*scene_->objects()[static_cast<std::size_t>(o)].mesh);
  scene::CollisionData cd(*scene_);
  const PlacementOptions opt;
  for (const RestingPose& p : poses) {
    // Off the board's edge.
    EXPECT_EQ(
        CheckPlacement(*scene_, state, o, s, p,
                       CalcPlacementPose(p, scene_->supports()[static_cast<std::size_t>(s)], 3.6, 3.75, 0.0), opt, cd),
        PlacementCheck::kOutsideSupport);
  }
  // Upright it fits under the upper board (0.21 < 0.38 m); in the free middle it is valid.
  const RestingPose& upright = poses.back();  // +-z faces have the highest COM
  ASSERT_NEAR(std::abs(upright.n_O.z()), 1.0, 1e-12);
  const auto& sup = scene_->supports()[static_cast<std::size_t>(s)];
  EXPECT_EQ(CheckPlacement(*scene_, state, o, s, upright, CalcPlacementPose(upright, sup, 3.0, 3.75, 0.3), opt, cd),
            PlacementCheck::kValid);
  // Raised 0.18 m its top (1.19 m) is inside the upper board (z 1.18-1.20), part of the support's own body
  // "shelf": only the lifted test (clearance > 0) sees it.
  Isometry3d X_high = CalcPlacementPose(upright, sup, 3.0, 3.75, 0.3);
  X_high.translation().z() += 0.18;
  EXPECT_EQ(CheckPlacement(*scene_, state, o, s, upright, X_high, opt, cd), PlacementCheck::kInCollision);
  PlacementOptions no_lift = opt;
  no_lift.clearance = 0.0;
  EXPECT_EQ(CheckPlacement(*scene_, state, o, s, upright, X_high, no_lift, cd), PlacementCheck::kValid);
  // Region restriction.
  PlacementOptions region = opt;
  region.region_W = {{3.3, 3.6}, {3.5, 3.6}, {3.5, 3.9}, {3.3, 3.9}};
  EXPECT_EQ(CheckPlacement(*scene_, state, o, s, upright, CalcPlacementPose(upright, sup, 3.0, 3.75, 0.3), region, cd),
            PlacementCheck::kOutsideRegion);
  EXPECT_THROW(CheckPlacement(*scene_, state, o, 99, upright, Isometry3d::Identity(), opt, cd), InvalidArgument);
}

TEST_F(PlacementSceneTest, SamplePlacementsRejectsBadArguments) {
  const scene::SceneState state(*scene_);
  scene::CollisionData cd(*scene_);
  const int o = scene_->GetObject("glass");
  try {
    SamplePlacements(*scene_, state, o, 0, {}, {}, cd);
    FAIL();
  } catch (const InvalidArgument& e) {
    EXPECT_STREQ(e.what(), "SamplePlacements: no resting poses given");
  }
  const std::vector<RestingPose> poses = CalcRestingPoses(*scene_->objects()[static_cast<std::size_t>(o)].mesh);
  PlacementOptions opt;
  opt.resting = {static_cast<int>(poses.size())};
  EXPECT_THROW(SamplePlacements(*scene_, state, o, 0, poses, opt, cd), InvalidArgument);
  opt.resting.clear();
  opt.count = 0;
  EXPECT_THROW(SamplePlacements(*scene_, state, o, 0, poses, opt, cd), InvalidArgument);
}

}  // namespace
}  // namespace imap::tasks
