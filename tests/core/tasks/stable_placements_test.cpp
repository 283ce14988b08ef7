#include "core/tasks/stable_placements.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <filesystem>
#include <optional>
#include <string>

#include "core/common/check.h"
#include "core/geometry/mass_properties.h"
#include "core/geometry/mesh_io.h"
#include "core/geometry/shapes.h"
#include "tasks_test_util.h"
#include "test_support.h"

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

/// Signed area of a polygon (> 0 counter-clockwise) [m^2].
double PolygonAreaOf(const std::vector<Vector2d>& p) {
  double a = 0.0;
  for (std::size_t i = 0; i < p.size(); ++i) {
    const Vector2d& u = p[i];
    const Vector2d& w = p[(i + 1) % p.size()];
    a += u.x() * w.y() - w.x() * u.y();
  }
  return 0.5 * a;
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
    EXPECT_STREQ(e.what(), "CalcRestingPoses: min_margin must be finite and >= 0, got -1");
  }
  EXPECT_THROW(CalcRestingPoses(geometry::Mesh{}), InvalidArgument);
}

TEST(RestingPosesTest, RejectsToleranceOutOfRange) {
  const geometry::Mesh box = geometry::MakeBox(1, 1, 1);
  auto throws = [&](const RestingPoseOptions& o, const std::string& what) {
    try {
      CalcRestingPoses(box, o);
      ADD_FAILURE() << "expected InvalidArgument mentioning " << what;
    } catch (const InvalidArgument& e) {
      EXPECT_NE(std::string(e.what()).find(what), std::string::npos) << e.what();
    }
  };
  for (double a : {-0.01, 0.8, std::nan("")}) {
    RestingPoseOptions o;
    o.angle_tolerance = a;
    throws(o, "angle_tolerance must be in [0, pi/4] rad");
  }
  for (double d : {-1e-3, 0.2, std::nan("")}) {
    RestingPoseOptions o;
    o.distance_tolerance = d;
    throws(o, "distance_tolerance must be in [0, 0.1]");
  }
  RestingPoseOptions o;
  o.min_margin = std::numeric_limits<double>::infinity();
  throws(o, "min_margin must be finite and >= 0");
  // Both tolerances 0: only exactly coplanar facets merge; the box keeps its six faces.
  RestingPoseOptions exact;
  exact.angle_tolerance = 0.0;
  exact.distance_tolerance = 0.0;
  EXPECT_EQ(CalcRestingPoses(box, exact).size(), 6u);
}

/// A box sx x sy x sz centred at the origin whose faces are n x n grids bulging outwards by
/// `bulge` [m] at their centres (a paraboloid, zero on the edges), as a scan of a cardboard box
/// looks; a triangle soup (each face its own vertices).
geometry::Mesh MakeBulgedBox(double sx, double sy, double sz, double bulge, int n) {
  geometry::Mesh m;
  const Vector3d half(sx / 2, sy / 2, sz / 2);
  for (int axis = 0; axis < 3; ++axis) {
    for (int sign : {-1, 1}) {
      const int u_axis = (axis + 1) % 3, v_axis = (axis + 2) % 3;
      const int base = static_cast<int>(m.vertices.size());
      for (int i = 0; i <= n; ++i)
        for (int j = 0; j <= n; ++j) {
          const double u = -1.0 + 2.0 * i / n, v = -1.0 + 2.0 * j / n;
          Vector3d p;
          p[axis] = sign * (half[axis] + bulge * (1 - u * u) * (1 - v * v));
          p[u_axis] = u * half[u_axis];
          p[v_axis] = v * half[v_axis];
          m.vertices.push_back(p);
        }
      for (int i = 0; i < n; ++i)
        for (int j = 0; j < n; ++j) {
          const int a = base + i * (n + 1) + j, b = a + n + 1;
          if (sign > 0) {
            m.triangles.emplace_back(a, b, b + 1);
            m.triangles.emplace_back(a, b + 1, a + 1);
          } else {
            m.triangles.emplace_back(a, b + 1, b);
            m.triangles.emplace_back(a, a + 1, b + 1);
          }
        }
    }
  }
  return m;
}

TEST(RestingPosesTest, BulgedFacesClusterIntoWholeFaces) {
  // 0.5 mm bulges: the facets of a face tilt up to 2 * 0.5 / 30 rad = 1.9 deg, within 3 deg, and
  // lie within 0.5 mm of the face's top plane, within 0.5 % of the 0.27 m diagonal.
  const geometry::Mesh box = MakeBulgedBox(0.16, 0.06, 0.21, 0.0005, 8);
  const std::vector<RestingPose> poses = CalcRestingPoses(box, Vector3d::Zero());
  ASSERT_EQ(poses.size(), 6u);
  for (const RestingPose& p : poses) {
    // One support per face: the normal is the face's axis (the bulge is symmetric), the polygon
    // the whole face, the box resting on the bulge's apex 0.5 mm beyond the face.
    const Eigen::Index axis = [&] {
      Eigen::Index k;
      p.n_O.cwiseAbs().maxCoeff(&k);
      return k;
    }();
    EXPECT_NEAR(std::abs(p.n_O[axis]), 1.0, 1e-12);
    const Vector3d size(0.16, 0.06, 0.21);
    const double a = size[(axis + 1) % 3], b = size[(axis + 2) % 3];
    EXPECT_NEAR(std::abs(PolygonAreaOf(p.polygon_S)), a * b, 1e-12);
    EXPECT_NEAR(p.margin, std::min(a, b) / 2, 1e-12);
    EXPECT_NEAR(p.com_height, size[axis] / 2 + 0.0005, 1e-12);
    EXPECT_NEAR(MinZ(box, p.X_SO()), 0.0, 1e-12);
  }
  // The two 0.16 x 0.21 faces first.
  EXPECT_NEAR(std::abs(poses[0].n_O.y()), 1.0, 1e-12);
  EXPECT_NEAR(std::abs(poses[1].n_O.y()), 1.0, 1e-12);
  // With a 0.5 deg angle tolerance the four faces 0.06 m across (facets tilting up to 1.9 deg)
  // split: none of their supports spans half the face; the 0.16 x 0.21 faces (up to 0.36 deg)
  // stay (nearly) whole.
  RestingPoseOptions fine;
  fine.angle_tolerance = 0.5 * M_PI / 180;
  int whole = 0;
  for (const RestingPose& p : CalcRestingPoses(box, Vector3d::Zero(), fine)) {
    const double area = std::abs(PolygonAreaOf(p.polygon_S));
    if (std::abs(p.n_O.y()) > 0.999) {
      EXPECT_GT(area, 0.999 * 0.16 * 0.21);
      ++whole;
    } else {
      const double face = std::abs(p.n_O.x()) > 0.999 ? 0.06 * 0.21 : 0.16 * 0.06;
      EXPECT_LT(area, 0.5 * face) << p.n_O.transpose();
    }
  }
  EXPECT_EQ(whole, 2);
}

TEST(RestingPosesTest, ABowlOnItsRimRanksAfterItsBottom) {
  // The bowl's rim (radius 0.08) is a wider support than its flat bottom (radius 0.036) at about
  // the same COM height: more stable, but the object is open above it.
  const geometry::Mesh bowl = geometry::MakeBowl(0.08, 0.055, 0.006, 32);
  const std::vector<RestingPose> poses = CalcRestingPoses(bowl);
  ASSERT_GE(poses.size(), 2u);
  EXPECT_TRUE(poses[0].n_O.isApprox(-Vector3d::UnitZ(), 1e-9)) << poses[0].n_O.transpose();
  EXPECT_FALSE(poses[0].over_opening);
  const RestingPose& rim = poses.back();
  EXPECT_TRUE(rim.n_O.isApprox(Vector3d::UnitZ(), 1e-9)) << rim.n_O.transpose();
  EXPECT_TRUE(rim.over_opening);
  EXPECT_GT(rim.stability, poses[0].stability);
  for (std::size_t i = 0; i + 1 < poses.size(); ++i) EXPECT_FALSE(poses[i].over_opening);
}

TEST(RestingPosesTest, FindRestingPoseTakesTheNearestWithinTheAngle) {
  const std::vector<RestingPose> poses = CalcRestingPoses(geometry::MakeBox(0.16, 0.06, 0.21));
  ASSERT_EQ(poses.size(), 6u);
  for (std::size_t i = 0; i < poses.size(); ++i) {
    // Resting on pose i, tilted 2 deg about a horizontal axis.
    Isometry3d X = poses[i].X_SO();
    X.linear() = Eigen::AngleAxisd(2 * M_PI / 180, Vector3d::UnitX()).toRotationMatrix() * X.linear();
    EXPECT_EQ(FindRestingPose(poses, X), static_cast<int>(i));
    EXPECT_EQ(FindRestingPose(poses, X, 1 * M_PI / 180), -1);
  }
  Isometry3d tilted = Isometry3d::Identity();
  tilted.linear() = Eigen::AngleAxisd(M_PI / 4, Vector3d::UnitX()).toRotationMatrix();
  EXPECT_EQ(FindRestingPose(poses, tilted), -1);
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


// ---- Scanned YCB objects (../shared/data/objects): the top resting pose is the way the object
// stands in real life, checked against facts computed here from the mesh alone.

/// The scan in ../shared/data/objects/<name>/nontextured.*, nullopt when absent.
std::optional<geometry::Mesh> LoadYcbScan(const std::filesystem::path& data, const std::string& name) {
  const std::filesystem::path dir = data / "objects" / name;
  for (const char* ext : {".stl", ".ply", ".obj"}) {
    const std::filesystem::path file = dir / (std::string("nontextured") + ext);
    if (std::filesystem::is_regular_file(file)) return geometry::LoadMesh(file);
  }
  return std::nullopt;
}

#define IMAP_LOAD_YCB(var, name)                                              \
  IMAP_REQUIRE_SHARED_DATA(var##_data);                                       \
  const std::optional<geometry::Mesh> var##_opt = LoadYcbScan(var##_data, name); \
  if (!var##_opt) GTEST_SKIP() << name << " not in " << var##_data;           \
  const geometry::Mesh& var = *var##_opt

/// Extent of the mesh along unit direction u [m].
double ExtentAlong(const geometry::Mesh& mesh, const Vector3d& u) {
  double lo = 1e300, hi = -1e300;
  for (const Vector3d& v : mesh.vertices) {
    lo = std::min(lo, u.dot(v));
    hi = std::max(hi, u.dot(v));
  }
  return hi - lo;
}

/// Highest point where the posed mesh X * mesh crosses the vertical line through (x, y): the
/// first surface seen looking straight down; -inf when the line misses the mesh.
double FirstHitFromAbove(const geometry::Mesh& mesh, const Isometry3d& X, const Vector2d& xy) {
  double top = -std::numeric_limits<double>::infinity();
  for (const auto& t : mesh.triangles) {
    const Vector3d a = X * mesh.vertices[static_cast<std::size_t>(t[0])];
    const Vector3d b = X * mesh.vertices[static_cast<std::size_t>(t[1])];
    const Vector3d c = X * mesh.vertices[static_cast<std::size_t>(t[2])];
    const double det = (b.x() - a.x()) * (c.y() - a.y()) - (c.x() - a.x()) * (b.y() - a.y());
    if (std::abs(det) < 1e-18) continue;
    const double u = ((xy.x() - a.x()) * (c.y() - a.y()) - (c.x() - a.x()) * (xy.y() - a.y())) / det;
    const double v = ((b.x() - a.x()) * (xy.y() - a.y()) - (xy.x() - a.x()) * (b.y() - a.y())) / det;
    if (u < 0 || v < 0 || u + v > 1) continue;
    top = std::max(top, a.z() + u * (b.z() - a.z()) + v * (c.z() - a.z()));
  }
  return top;
}

/// Largest horizontal distance from (x, y) of the posed vertices with height in [z0, z1] [m].
double SliceRadius(const geometry::Mesh& mesh, const Isometry3d& X, const Vector2d& xy, double z0, double z1) {
  double r = 0.0;
  for (const Vector3d& v : mesh.vertices) {
    const Vector3d w = X * v;
    if (w.z() >= z0 && w.z() <= z1) r = std::max(r, (w.head<2>() - xy).norm());
  }
  return r;
}

/// The principal axis whose moment is farthest from the other two (an axisymmetric solid's axis).
Vector3d OddPrincipalAxis(const geometry::MassProperties& mp) {
  const Vector3d& m = mp.principal_moments;  // ascending
  return (m[1] - m[0] > m[2] - m[1]) ? Vector3d(mp.principal_axes.col(0)) : Vector3d(mp.principal_axes.col(2));
}

/// Facts every resting pose of a scan must have: resting exactly on the surface, the support
/// normal straight down, and the COM above the posed mesh's own footprint (the convex hull of
/// the vertices within `band` of the surface, with the stated margin inside it up to `band`).
void ExpectRestsOnTheSurface(const geometry::Mesh& mesh, const Vector3d& com, const RestingPose& p, double band) {
  const Isometry3d X = p.X_SO();
  EXPECT_NEAR(MinZ(mesh, X), 0.0, 1e-9);
  EXPECT_TRUE((p.R_SO * p.n_O).isApprox(-Vector3d::UnitZ(), 1e-12));
  const Vector3d c = X * com;
  EXPECT_NEAR(p.com_height, c.z(), 1e-9);
  EXPECT_NEAR(p.stability, p.margin / c.z(), 1e-12);
  EXPECT_GE(p.margin, RestingPoseOptions{}.min_margin);
  // Footprint: the vertices of the posed mesh within `band` of the surface.
  std::vector<Vector2d> low;
  for (const Vector3d& v : mesh.vertices) {
    const Vector3d w = X * v;
    if (w.z() <= band) low.push_back(w.head<2>());
  }
  ASSERT_GE(low.size(), 3u);
  // The COM is at least margin - band inside the footprint's hull: no footprint vertex pair
  // spans a half-plane excluding a disc of that radius about the COM, checked via the
  // footprint's support function in 64 directions.
  for (int k = 0; k < 64; ++k) {
    const Vector2d d(std::cos(2 * M_PI * k / 64), std::sin(2 * M_PI * k / 64));
    double h = -1e300;
    for (const Vector2d& q : low) h = std::max(h, d.dot(q - c.head<2>()));
    EXPECT_GE(h, p.margin - band) << "direction " << k;
  }
}

class YcbRestingPosesTest : public ::testing::Test {
 protected:
  static constexpr double kCos5 = 0.99619469809174555;   // cos(5 deg)
  static constexpr double kCos10 = 0.98480775301220802;  // cos(10 deg)
};

TEST_F(YcbRestingPosesTest, CrackerBoxLiesOnALargestFace) {
  IMAP_LOAD_YCB(mesh, "ycb_003_cracker_box");
  const geometry::MassProperties mp = geometry::CalcMassProperties(mesh);
  const std::vector<RestingPose> poses = CalcRestingPoses(mesh);
  ASSERT_FALSE(poses.empty());
  const double diag = std::sqrt(ExtentAlong(mesh, Vector3d::UnitX()) * ExtentAlong(mesh, Vector3d::UnitX()) +
                                ExtentAlong(mesh, Vector3d::UnitY()) * ExtentAlong(mesh, Vector3d::UnitY()) +
                                ExtentAlong(mesh, Vector3d::UnitZ()) * ExtentAlong(mesh, Vector3d::UnitZ()));
  for (const RestingPose& p : poses) ExpectRestsOnTheSurface(mesh, mp.center_of_mass, p, 0.01 * diag);
  // The axis normal to the two largest faces has the largest moment of inertia.
  const RestingPose& top = poses[0];
  const Vector3d thin = mp.principal_axes.col(2);
  EXPECT_GT(std::abs(top.n_O.dot(thin)), kCos5) << top.n_O.transpose() << " vs " << thin.transpose();
  // The COM is half the box's thickness up, and the contact polygon is a good part of the face
  // (the scanned cardboard bulges: its outer rim curves away from the table).
  EXPECT_NEAR(top.com_height, 0.5 * ExtentAlong(mesh, thin), 0.005);
  const double face = ExtentAlong(mesh, mp.principal_axes.col(0)) * ExtentAlong(mesh, mp.principal_axes.col(1));
  EXPECT_GT(PolygonAreaOf(top.polygon_S), 0.5 * face);
}

TEST_F(YcbRestingPosesTest, MustardBottleStandsUprightCapUp) {
  IMAP_LOAD_YCB(mesh, "ycb_006_mustard_bottle");
  const geometry::MassProperties mp = geometry::CalcMassProperties(mesh);
  const std::vector<RestingPose> poses = CalcRestingPoses(mesh);
  ASSERT_FALSE(poses.empty());
  for (const RestingPose& p : poses) ExpectRestsOnTheSurface(mesh, mp.center_of_mass, p, 0.003);
  const RestingPose& top = poses[0];
  // Upright: resting along the long axis (the smallest moment of inertia).
  const Vector3d axis = mp.principal_axes.col(0);
  EXPECT_GT(std::abs(top.n_O.dot(axis)), kCos10) << top.n_O.transpose() << " vs " << axis.transpose();
  // Cap up: the top tenth of the posed bottle is far narrower than its bottom tenth.
  const Isometry3d X = top.X_SO();
  const double h = ExtentAlong(mesh, top.n_O);
  const Vector2d c = (X * mp.center_of_mass).head<2>();
  EXPECT_LT(SliceRadius(mesh, X, c, 0.9 * h, h), 0.6 * SliceRadius(mesh, X, c, 0.0, 0.1 * h));
}

/// An open container (bowl, cup, mug) standing on its bottom, opening up: looking straight down
/// the vertical through the COM, the first surface is the inside of the bottom, below mid-height.
void ExpectOpeningUp(const geometry::Mesh& mesh, const Vector3d& com, const RestingPose& top) {
  const Isometry3d X = top.X_SO();
  const double h = ExtentAlong(mesh, top.n_O);
  const double hit = FirstHitFromAbove(mesh, X, (X * com).head<2>());
  EXPECT_LT(hit, 0.5 * h) << "height " << h;
  EXPECT_GE(hit, 0.0);
}

TEST_F(YcbRestingPosesTest, BowlStandsOnItsBottomOpeningUp) {
  IMAP_LOAD_YCB(mesh, "ycb_024_bowl");
  const geometry::MassProperties mp = geometry::CalcMassProperties(mesh);
  const std::vector<RestingPose> poses = CalcRestingPoses(mesh);
  ASSERT_FALSE(poses.empty());
  for (const RestingPose& p : poses) ExpectRestsOnTheSurface(mesh, mp.center_of_mass, p, 0.003);
  EXPECT_GT(std::abs(poses[0].n_O.dot(OddPrincipalAxis(mp))), kCos10);
  ExpectOpeningUp(mesh, mp.center_of_mass, poses[0]);
}

TEST_F(YcbRestingPosesTest, CupsStandOnTheirBottomOpeningUp) {
  IMAP_LOAD_YCB(mesh, "ycb_065-a_cups");
  const geometry::MassProperties mp = geometry::CalcMassProperties(mesh);
  const std::vector<RestingPose> poses = CalcRestingPoses(mesh);
  ASSERT_FALSE(poses.empty());
  for (const RestingPose& p : poses) ExpectRestsOnTheSurface(mesh, mp.center_of_mass, p, 0.003);
  ExpectOpeningUp(mesh, mp.center_of_mass, poses[0]);
  // On its bottom: the cup widens upwards, its top tenth wider than its bottom tenth.
  const Isometry3d X = poses[0].X_SO();
  const double h = ExtentAlong(mesh, poses[0].n_O);
  const Vector2d c = (X * mp.center_of_mass).head<2>();
  EXPECT_GT(SliceRadius(mesh, X, c, 0.9 * h, h), 1.1 * SliceRadius(mesh, X, c, 0.0, 0.1 * h));
}

TEST_F(YcbRestingPosesTest, MugStandsOnItsBottom) {
  IMAP_LOAD_YCB(mesh, "ycb_025_mug");
  const geometry::MassProperties mp = geometry::CalcMassProperties(mesh);
  const std::vector<RestingPose> poses = CalcRestingPoses(mesh);
  ASSERT_FALSE(poses.empty());
  for (const RestingPose& p : poses) ExpectRestsOnTheSurface(mesh, mp.center_of_mass, p, 0.003);
  ExpectOpeningUp(mesh, mp.center_of_mass, poses[0]);
}

TEST_F(YcbRestingPosesTest, BananaAndHammerHaveAStablePose) {
  for (const char* name : {"ycb_011_banana", "ycb_048_hammer"}) {
    SCOPED_TRACE(name);
    IMAP_REQUIRE_SHARED_DATA(data);
    const std::optional<geometry::Mesh> mesh = LoadYcbScan(data, name);
    if (!mesh) GTEST_SKIP() << name << " not in " << data;
    const geometry::MassProperties mp = geometry::CalcMassProperties(*mesh);
    const std::vector<RestingPose> poses = CalcRestingPoses(*mesh);
      ASSERT_FALSE(poses.empty());
    for (const RestingPose& p : poses) ExpectRestsOnTheSurface(*mesh, mp.center_of_mass, p, 0.003);
    // Lying down: the COM is lower than along any other principal axis's half extent.
    EXPECT_LT(poses[0].com_height, 0.5 * ExtentAlong(*mesh, mp.principal_axes.col(1)));
  }
}

}  // namespace
}  // namespace imap::tasks
