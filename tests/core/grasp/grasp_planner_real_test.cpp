// The planner on the real household meshes of ../shared/data (skipped without it).
#include <gtest/gtest.h>

#include <numbers>

#include "core/geometry/mesh_io.h"
#include "core/geometry/repair.h"
#include "core/geometry/validation.h"
#include "core/grasp/grasp_planner.h"
#include "core/grasp/quality.h"
#include "test_support.h"

namespace imap::grasp {
namespace {

struct RealCase {
  const char* file;
  int min_grasps;
};

class GraspPlannerRealTest : public ::testing::TestWithParam<RealCase> {};

TEST_P(GraspPlannerRealTest, FindsCheckedForceClosureGrasps) {
  IMAP_REQUIRE_SHARED_DATA(data);
  geometry::Mesh mesh = geometry::LoadMesh(data / "objects" / GetParam().file);
  geometry::MeshReport report = geometry::ValidateMesh(mesh);
  if (!report.closed || !report.outward) {
    geometry::RepairMesh(mesh);
    report = geometry::ValidateMesh(mesh);
  }
  const auto obj = MakeGraspObject(mesh, report.closed);
  for (int h = 0; h < 2; ++h) {
    HandModel hand;
    if (h == 0) {
      hand.type = EndEffectorType::kGripper3;
      hand.gripper3.tip_radius = 0.01;
      hand.gripper3.tip_spacing = 0.04;
      hand.gripper3.max_opening = 0.12;
    } else {
      hand.type = EndEffectorType::kBarrett;
      hand.multi = MakeBarrettHand(0.07, 0.058, 1.0 / 3.0, 2.44, std::numbers::pi, 0.008);
    }
    GraspPlannerOptions opt;
    opt.max_grasps = 5;
    const GraspPlanResult r = PlanGrasps(*obj, hand, opt, nullptr);
    ASSERT_GE(static_cast<int>(r.grasps.size()), GetParam().min_grasps)
        << GetParam().file << " " << ToString(hand.type) << ": " << r.reason;
    WrenchSpaceParams p;
    p.friction = opt.friction;
    p.num_edges = opt.cone_edges;
    p.center_of_mass = obj->mass.center_of_mass;
    p.torque_radius = obj->mass.max_radius;
    QualityData qd;
    const double size = mesh.CalcBoundingBox().diagonal();
    for (const Grasp& g : r.grasps) {
      for (const Contact& c : g.contacts) EXPECT_LT(obj->caster->ClosestPoint(c.point).distance, 1e-6 * size);
      for (std::size_t i = 0; i < g.fingertips.size(); ++i) {
        // Fingertip spheres touch, never penetrate.
        EXPECT_GT(obj->caster->ClosestPoint(g.fingertips[i]).distance, 0.0);
      }
      EXPECT_NEAR(CalcEpsilonQuality(g.contacts, p, qd).epsilon, g.quality.epsilon, 1e-12);
    }
  }
}

INSTANTIATE_TEST_SUITE_P(Ycb, GraspPlannerRealTest,
                         ::testing::Values(RealCase{"ycb_011_banana/nontextured.ply", 1},
                                           RealCase{"ycb_006_mustard_bottle/nontextured.stl", 1},
                                           RealCase{"ycb_025_mug/nontextured.stl", 1},
                                           RealCase{"ycb_065-a_cups/nontextured.stl", 1},
                                           RealCase{"ycb_048_hammer/nontextured.stl", 1},
                                           RealCase{"stanford_bunny/bunny.off", 1}),
                         [](const auto& param_info) { return "case" + std::to_string(param_info.index); });

}  // namespace
}  // namespace imap::grasp
