// Loads every real mesh in ../shared/data and checks ValidateMesh against the table in
// shared/data/SOURCES.md (computed there by an independent script after welding
// bit-identical vertices). Skips with a message when the data is absent.
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <numeric>
#include <optional>
#include <string>
#include <vector>

#include "core/geometry/mesh_io.h"
#include "core/geometry/repair.h"
#include "core/geometry/validation.h"
#include "test_support.h"

namespace imap::geometry {
namespace {

/// One row of SOURCES.md: tris, closed (bnd/nm), parts, genus, bbox size.
struct Expected {
  const char* path;
  int triangles;
  bool closed;
  int boundary_edges;
  int non_manifold_edges;
  int parts;                  ///< SOURCES' "parts": vertex-connected pieces
  std::optional<int> genus;   ///< given only for closed single-part meshes
  std::optional<Eigen::Vector3d> bbox_size;  ///< 4 significant digits; absent for .dae
};

std::vector<Expected> ExpectedTable() {
  using V = Eigen::Vector3d;
  return {
      {"objects/armadillo/armadillo.obj", 29170, true, 0, 0, 1, 0, V(0.8376, 0.9979, 0.7528)},
      {"objects/chair_gothic/ob_chair_gothic.obj", 512, true, 0, 0, 1, 6, V(0.4953, 1.902, 0.6053)},
      {"objects/cube/cube.obj", 12, true, 0, 0, 1, 0, V(1.0, 1.0, 1.0)},
      {"objects/horse/horse_quad.obj", 4796, true, 0, 0, 1, 0, V(0.1829, 0.152, 0.08372)},
      {"objects/shape_sorter/shape_sorter.obj", 200, true, 0, 0, 1, 3, V(0.4, 0.4, 0.4)},
      {"objects/sofa/sofa_03.obj", 8004, false, 1118, 1, 124, std::nullopt, V(2.731, 1.118, 0.9251)},
      {"objects/stanford_bunny/bunny.off", 6966, true, 0, 0, 1, 0, V(0.1558, 0.1544, 0.1208)},
      {"objects/teapot/teapot.obj", 6320, false, 160, 0, 3, std::nullopt, V(6.434, 3.15, 4.0)},
      {"objects/teddy_bear/teddy.obj", 3192, true, 0, 0, 1, 0, V(34.15, 41.79, 28.1)},
      {"objects/teddy_bear/teddy2_VHACD_CHs.obj", 2432, true, 0, 0, 15, std::nullopt, V(0.7608, 0.9319, 0.6274)},
      {"objects/three_holes/3holes.off", 7200, true, 0, 0, 1, 3, V(1.0, 0.4663, 0.3418)},
      {"objects/torus/torus.obj", 1152, true, 0, 0, 1, 1, V(2.5, 0.5, 2.5)},
      {"objects/ycb_003_cracker_box/nontextured.stl", 16384, true, 0, 0, 1, 0, V(0.0718, 0.164, 0.2134)},
      {"objects/ycb_003_cracker_box/textured_vhacd.obj", 244, true, 0, 0, 2, std::nullopt, V(0.07333, 0.165, 0.2147)},
      {"objects/ycb_006_mustard_bottle/nontextured.stl", 16384, false, 0, 1, 1, std::nullopt, V(0.0972, 0.06662, 0.1913)},
      {"objects/ycb_011_banana/nontextured.ply", 16384, true, 0, 0, 1, 0, V(0.1089, 0.1784, 0.03674)},
      {"objects/ycb_024_bowl/nontextured.ply", 16384, false, 0, 3, 1, std::nullopt, V(0.1615, 0.1612, 0.05501)},
      {"objects/ycb_025_mug/nontextured.stl", 16384, false, 0, 3, 1, std::nullopt, V(0.117, 0.09313, 0.0813)},
      {"objects/ycb_025_mug/textured_vhacd.obj", 2078, false, 0, 2, 38, std::nullopt, V(0.1176, 0.09382, 0.08195)},
      {"objects/ycb_048_hammer/nontextured.stl", 16384, true, 0, 0, 1, 0, V(0.1822, 0.3327, 0.03286)},
      {"objects/ycb_065-a_cups/nontextured.stl", 16384, true, 0, 0, 1, 2, V(0.05709, 0.05742, 0.06152)},
      {"robots/bhand_model/meshes/base_link.STL", 8644, false, 672, 0, 1, std::nullopt, V(0.089, 0.1095, 0.09038)},
      {"robots/bhand_model/meshes/finger_1_dist_link.STL", 3290, true, 0, 0, 1, 0, V(0.05718, 0.04979, 0.023)},
      {"robots/bhand_model/meshes/finger_1_med_liink.STL", 894, true, 0, 0, 1, 0, V(0.09192, 0.02745, 0.021)},
      {"robots/bhand_model/meshes/finger_1_prox_link.STL", 1846, false, 74, 0, 1, std::nullopt, V(0.0773, 0.0246, 0.0539)},
      {"robots/bhand_model/meshes/finger_2_dist_link.STL", 3290, true, 0, 0, 1, 0, V(0.05692, 0.05007, 0.023)},
      {"robots/bhand_model/meshes/finger_2_med_link.STL", 894, true, 0, 0, 1, 0, V(0.09189, 0.02777, 0.021)},
      {"robots/bhand_model/meshes/finger_2_prox_link.STL", 1846, false, 74, 0, 1, std::nullopt, V(0.0773, 0.0246, 0.0539)},
      {"robots/bhand_model/meshes/finger_3_dist_link.STL", 3290, true, 0, 0, 1, 0, V(0.05718, 0.04979, 0.023)},
      {"robots/bhand_model/meshes/finger_3_med_link.STL", 894, true, 0, 0, 1, 0, V(0.09192, 0.02745, 0.021)},
      // COLLADA (node transforms applied by us, ignored by SOURCES: bbox not compared).
      {"robots/example-robot-data/robots/panda_description/meshes/visual/finger.dae", 624, true, 0, 0, 4, std::nullopt, std::nullopt},
      {"robots/example-robot-data/robots/panda_description/meshes/visual/hand.dae", 7078, false, 176, 12, 4, std::nullopt, std::nullopt},
      {"robots/example-robot-data/robots/panda_description/meshes/visual/link0.dae", 20483, false, 602, 0, 13, std::nullopt, std::nullopt},
      {"robots/example-robot-data/robots/panda_description/meshes/visual/link1.dae", 12516, true, 0, 0, 1, 0, std::nullopt},
      {"robots/example-robot-data/robots/panda_description/meshes/visual/link2.dae", 12716, true, 0, 0, 1, 0, std::nullopt},
      {"robots/example-robot-data/robots/panda_description/meshes/visual/link3.dae", 14233, false, 245, 0, 4, std::nullopt, std::nullopt},
      {"robots/example-robot-data/robots/panda_description/meshes/visual/link4.dae", 14621, false, 234, 0, 4, std::nullopt, std::nullopt},
      {"robots/example-robot-data/robots/panda_description/meshes/visual/link5.dae", 18327, false, 427, 0, 2, std::nullopt, std::nullopt},
      {"robots/example-robot-data/robots/panda_description/meshes/visual/link6.dae", 21620, false, 2014, 0, 37, std::nullopt, std::nullopt},
      {"robots/example-robot-data/robots/panda_description/meshes/visual/link7.dae", 12082, false, 701, 0, 8, std::nullopt, std::nullopt},
  };
}

/// Vertex-connected pieces (triangles linked through shared vertices), counted here
/// independently of ValidateMesh, which reports face(edge)-connected components.
int CountVertexConnectedParts(const Mesh& mesh) {
  std::vector<int> parent(mesh.vertices.size());
  std::iota(parent.begin(), parent.end(), 0);
  const auto find = [&parent](int x) {
    while (parent[x] != x) x = parent[x] = parent[parent[x]];
    return x;
  };
  std::vector<char> used(mesh.vertices.size(), 0);
  for (const auto& t : mesh.triangles) {
    for (int k = 0; k < 3; ++k) {
      used[t[k]] = 1;
      parent[find(t[k])] = find(t[(k + 1) % 3]);
    }
  }
  int parts = 0;
  for (int v = 0; v < mesh.num_vertices(); ++v) parts += used[v] && find(v) == v ? 1 : 0;
  return parts;
}

class RealMeshTest : public ::testing::TestWithParam<Expected> {};

TEST_P(RealMeshTest, ReportMatchesSourcesTable) {
  IMAP_REQUIRE_SHARED_DATA(data);
  const Expected& e = GetParam();
  const std::filesystem::path file = data / e.path;
  ASSERT_TRUE(std::filesystem::exists(file)) << file;
  const Mesh mesh = LoadMesh(file);
  const MeshReport r = ValidateMesh(mesh);
  SCOPED_TRACE(e.path + std::string(": ") + SummarizeMeshReport(r));
  EXPECT_EQ(r.num_triangles, e.triangles);
  EXPECT_EQ(r.closed, e.closed);
  EXPECT_EQ(r.boundary_edges, e.boundary_edges);
  EXPECT_EQ(r.non_manifold_edges, e.non_manifold_edges);
  EXPECT_EQ(CountVertexConnectedParts(mesh), e.parts);
  EXPECT_GE(r.components, e.parts);  // face-connected pieces refine vertex-connected ones
  if (e.genus) {
    ASSERT_TRUE(r.genus.has_value());
    EXPECT_EQ(*r.genus, *e.genus);
  }
  if (e.closed) {
    EXPECT_TRUE(r.oriented);
    EXPECT_TRUE(r.outward) << "signed volume " << r.signed_volume;
  } else {
    EXPECT_FALSE(r.issues.empty());
  }
  if (e.bbox_size) {
    // SOURCES gives 4 significant digits.
    for (int i = 0; i < 3; ++i) {
      EXPECT_NEAR(r.bbox.size()[i], (*e.bbox_size)[i], 6e-4 * (*e.bbox_size)[i]) << "axis " << i;
    }
  }
  EXPECT_EQ(r.non_finite_vertices, 0);
  EXPECT_EQ(r.invalid_faces, 0);
}

INSTANTIATE_TEST_SUITE_P(SharedData, RealMeshTest, ::testing::ValuesIn(ExpectedTable()),
                         [](const ::testing::TestParamInfo<Expected>& param_info) {
                           const std::filesystem::path p(param_info.param.path);
                           std::string name = p.parent_path().filename().string() + "_" + p.stem().string();
                           for (char& c : name) {
                             if (!std::isalnum(static_cast<unsigned char>(c))) c = '_';
                           }
                           return name;
                         });

TEST(RealMeshesTest, EveryMeshFileUnderSharedDataLoads) {
  IMAP_REQUIRE_SHARED_DATA(data);
  int loaded = 0;
  for (const auto& entry : std::filesystem::recursive_directory_iterator(data)) {
    if (!entry.is_regular_file()) continue;
    std::string ext = entry.path().extension().string();
    std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return std::tolower(c); });
    if (ext != ".stl" && ext != ".obj" && ext != ".ply" && ext != ".off" && ext != ".dae") continue;
    SCOPED_TRACE(entry.path().string());
    Mesh mesh;
    ASSERT_NO_THROW(mesh = LoadMesh(entry.path()));
    EXPECT_GT(mesh.num_triangles(), 0);
    const MeshReport r = ValidateMesh(mesh);
    EXPECT_EQ(r.non_finite_vertices, 0);
    EXPECT_EQ(r.invalid_faces, 0);
    ++loaded;
  }
  EXPECT_GE(loaded, 60);  // 21 objects + 10 Barrett + Panda + PR2 meshes
}

// The YCB scans with non-manifold edges: each one is a zero-thickness flap (two copies of
// a face with opposite orientation) next to triangles that welding collapsed. RepairMesh
// must make them usable solids without changing the enclosed volume.
class YcbRepairTest : public ::testing::TestWithParam<const char*> {};

TEST_P(YcbRepairTest, RepairMakesClosedOutwardSolid) {
  IMAP_REQUIRE_SHARED_DATA(data);
  Mesh mesh = LoadMesh(data / GetParam());
  const RepairReport rep = RepairMesh(mesh);
  SCOPED_TRACE(SummarizeMeshReport(rep.after));
  EXPECT_FALSE(rep.before.closed);
  EXPECT_GT(rep.before.non_manifold_edges, 0);
  EXPECT_TRUE(rep.after.closed);
  EXPECT_TRUE(rep.after.oriented);
  EXPECT_TRUE(rep.after.outward);
  EXPECT_TRUE(rep.after.IsSolid());
  EXPECT_EQ(rep.after.non_manifold_edges, 0);
  EXPECT_EQ(rep.after.degenerate_faces, 0);
  EXPECT_EQ(rep.after.duplicate_faces, 0);
  EXPECT_EQ(rep.after.components, 1);
  EXPECT_TRUE(rep.after.genus.has_value());
  // Flaps and collapsed faces enclose no volume.
  EXPECT_NEAR(rep.after.signed_volume, rep.before.signed_volume, 1e-9 * rep.before.signed_volume);
  EXPECT_EQ(rep.dropped_degenerate, rep.before.degenerate_faces);
  EXPECT_EQ(rep.dropped_duplicate, 2 * rep.before.duplicate_faces);
  EXPECT_EQ(rep.after.num_triangles,
            rep.before.num_triangles - rep.dropped_degenerate - rep.dropped_duplicate);
  EXPECT_EQ(rep.filled_holes, 0);
  EXPECT_EQ(rep.flipped_faces, 0);
  EXPECT_FALSE(rep.inverted);
}

INSTANTIATE_TEST_SUITE_P(SharedData, YcbRepairTest,
                         ::testing::Values("objects/ycb_006_mustard_bottle/nontextured.stl",
                                           "objects/ycb_024_bowl/nontextured.ply",
                                           "objects/ycb_025_mug/nontextured.stl"));

}  // namespace
}  // namespace imap::geometry
