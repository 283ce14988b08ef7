// Our own STL/OBJ/PLY/OFF/glTF/GLB parsers (mesh_parse.h) against assimp as the oracle: for
// every valid mesh of those formats in ../shared/data and for small generated ones, both give
// the same welded triangles. Both results pass through the same FinishMesh, so what is
// compared is what each parser read from the bytes.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include "core/geometry/mesh_assimp.h"
#include "core/geometry/mesh_io.h"
#include "core/geometry/mesh_parse.h"
#include "test_support.h"
#include "tests/core/geometry/canonical_faces.h"

namespace imap::geometry {
namespace {

namespace fs = std::filesystem;

std::string Lower(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return s;
}

using testing::CanonicalFaces;

/// Loads `bytes` of `format` with assimp through the same conversion as LoadMesh.
Mesh LoadWithAssimp(const std::string& bytes, const std::string& format) {
  const MeshLoadOptions options;
  const mesh_parse::ParseContext ctx{"<oracle>." + format, &options, {}};
  return mesh_parse::LoadMeshWithAssimp(bytes, format, ctx);
}

/// Expects our parser and assimp to agree on `bytes`: same vertex and triangle counts after
/// welding, and the same faces. Text formats may differ in the last bit of a float32 (assimp
/// parses with its own fast_atof), hence the relative tolerance.
void ExpectSameAsAssimp(const std::string& bytes, const std::string& format) {
  const Mesh ours = LoadMeshFromMemory(bytes.data(), bytes.size(), format);
  const Mesh oracle = LoadWithAssimp(bytes, format);
  ASSERT_EQ(ours.num_triangles(), oracle.num_triangles());
  ASSERT_EQ(ours.num_vertices(), oracle.num_vertices());
  const auto a = CanonicalFaces(ours);
  const auto b = CanonicalFaces(oracle);
  int mismatches = 0;
  for (std::size_t f = 0; f < a.size(); ++f) {
    for (int i = 0; i < 9; ++i) {
      if (std::abs(a[f][i] - b[f][i]) > 1e-6 * std::max(1.0, std::abs(b[f][i]))) {
        if (++mismatches <= 3) ADD_FAILURE() << "face " << f << " coordinate " << i << ": ours " << a[f][i]
                                             << ", assimp " << b[f][i];
      }
    }
  }
  EXPECT_EQ(mismatches, 0);
}

std::string ReadAll(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

TEST(MeshOracleTest, EverySharedMeshLoadsAsAssimpLoadsIt) {
  IMAP_REQUIRE_SHARED_DATA(data);
  int compared = 0;
  for (const char* folder : {"objects", "robots"}) {
    for (const auto& entry : fs::recursive_directory_iterator(data / folder)) {
      if (!entry.is_regular_file()) continue;
      const std::string ext = Lower(entry.path().extension().string());
      if (ext != ".stl" && ext != ".obj" && ext != ".ply" && ext != ".off" && ext != ".glb" && ext != ".gltf") continue;
      SCOPED_TRACE(entry.path().string());
      ExpectSameAsAssimp(ReadAll(entry.path()), ext.substr(1));
      ++compared;
    }
  }
  EXPECT_GE(compared, 20);
}

/// A small mesh with a quad, a pentagon and non-trivial coordinates.
Mesh Sample() {
  Mesh m;
  m.vertices = {{0, 0, 0}, {0.5, 0, 0}, {0, 0.25, 0}, {0, 0, 0.125}, {2, 2, 2}, {3.75, 2, 2}, {2, -1.5, 2}, {2, 2, 1.0625}};
  m.triangles = {{0, 2, 1}, {0, 1, 3}, {0, 3, 2}, {1, 2, 3}, {4, 6, 5}, {4, 5, 7}, {4, 7, 6}, {5, 6, 7}};
  return m;
}

TEST(MeshOracleTest, GeneratedFilesOfEveryFormatLoadAsAssimpLoadsThem) {
  const Mesh m = Sample();
  for (const auto& [format, name] : {std::pair{MeshFormat::kObj, "obj"}, std::pair{MeshFormat::kStl, "stl"},
                                     std::pair{MeshFormat::kPly, "ply"}, std::pair{MeshFormat::kGlb, "glb"}}) {
    SCOPED_TRACE(name);
    ExpectSameAsAssimp(SaveMeshToMemory(m, format), name);
  }
  const std::string obj_polygons =
      "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv 0.5 1.5 0\nv 0 0 1\nvt 0 0\nvn 0 0 1\n"
      "f 1/1/1 2/1/1 3/1/1 5/1/1 4/1/1\nf -6 -1 -5\nf 1//1 4//1 6//1\n";
  SCOPED_TRACE("obj polygons");
  ExpectSameAsAssimp(obj_polygons, "obj");
  const std::string off = "OFF\n# comment\n6 3 0\n0 0 0\n1 0 0\n1 1 0\n0 1 0\n0.5 1.5 0\n0 0 1\n"
                          "5 0 1 2 4 3\n3 0 3 5\n3 1 2 5\n";
  SCOPED_TRACE("off");
  ExpectSameAsAssimp(off, "off");
  const std::string ply_ascii =
      "ply\nformat ascii 1.0\ncomment x\nelement vertex 5\nproperty float x\nproperty float y\nproperty float z\n"
      "property uchar red\nelement face 2\nproperty list uchar int vertex_indices\nend_header\n"
      "0 0 0 1\n1 0 0 2\n1 1 0 3\n0 1 0 4\n0 0 1 5\n4 0 1 2 3\n3 0 1 4\n";
  SCOPED_TRACE("ply ascii");
  ExpectSameAsAssimp(ply_ascii, "ply");
  std::string stl = "solid t\n";
  for (const auto& t : m.triangles) {
    stl += "facet normal 0 0 0\nouter loop\n";
    for (int k = 0; k < 3; ++k) {
      const Eigen::Vector3d& p = m.vertices[t[k]];
      stl += "vertex " + std::to_string(p.x()) + " " + std::to_string(p.y()) + " " + std::to_string(p.z()) + "\n";
    }
    stl += "endloop\nendfacet\n";
  }
  stl += "endsolid t\n";
  SCOPED_TRACE("stl ascii");
  ExpectSameAsAssimp(stl, "stl");
}

}  // namespace
}  // namespace imap::geometry
