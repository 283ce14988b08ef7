#include "core/geometry/mesh_io.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <string>
#include <vector>

#include "core/common/check.h"
#include "core/common/rng.h"
#include "core/geometry/validation.h"
#include "tests/core/geometry/canonical_faces.h"

namespace imap::geometry {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;

// Unit cube [0,1]^3, outward counter-clockwise triangles (built here, independent of shapes.h).
Mesh UnitCube() {
  Mesh m;
  for (int i = 0; i < 8; ++i) m.vertices.emplace_back(i & 1, (i >> 1) & 1, (i >> 2) & 1);
  const int quads[6][4] = {{0, 2, 3, 1}, {4, 5, 7, 6}, {0, 1, 5, 4}, {2, 6, 7, 3}, {1, 3, 7, 5}, {0, 4, 6, 2}};
  for (const auto& q : quads) {
    m.triangles.emplace_back(q[0], q[1], q[2]);
    m.triangles.emplace_back(q[0], q[2], q[3]);
  }
  return m;
}

using testing::CanonicalFaces;

class MeshIoTest : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    dir_ = fs::temp_directory_path() /
           (std::string("imap_mesh_io_") + info->name() + "_" + std::to_string(::getpid()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }

  fs::path Write(const std::string& name, const std::string& bytes) const {
    const fs::path p = dir_ / name;
    std::ofstream(p, std::ios::binary) << bytes;
    return p;
  }

  /// Expects LoadMesh(file) to throw IoError whose message names the file and has `reason`.
  static void ExpectLoadError(const fs::path& file, const std::string& reason) {
    try {
      LoadMesh(file);
      ADD_FAILURE() << "no exception for " << file;
    } catch (const IoError& e) {
      EXPECT_THAT(e.what(), HasSubstr("cannot load '" + file.string() + "'"));
      EXPECT_THAT(e.what(), HasSubstr(reason));
    }
  }

  fs::path dir_;
};

std::string AsciiStl(const Mesh& m) {
  std::string s = "solid cube\n";
  for (int f = 0; f < m.num_triangles(); ++f) {
    const Eigen::Vector3d n = m.FaceNormal(f);
    s += "facet normal " + std::to_string(n.x()) + " " + std::to_string(n.y()) + " " + std::to_string(n.z()) +
         "\n outer loop\n";
    for (int k = 0; k < 3; ++k) {
      const auto& p = m.corner(f, k);
      s += "  vertex " + std::to_string(p.x()) + " " + std::to_string(p.y()) + " " + std::to_string(p.z()) + "\n";
    }
    s += " endloop\nendfacet\n";
  }
  return s + "endsolid cube\n";
}

template <typename T>
void Append(std::string& s, T v) {
  char b[sizeof(T)];
  std::memcpy(b, &v, sizeof(T));
  s.append(b, sizeof(T));
}

/// Binary STL whose 80-byte header starts with "solid", as many CAD exporters write.
std::string BinaryStl(const Mesh& m) {
  std::string s = "solid exported by a CAD tool";
  s.resize(80, ' ');
  Append(s, static_cast<std::uint32_t>(m.num_triangles()));
  for (int f = 0; f < m.num_triangles(); ++f) {
    for (int i = 0; i < 3; ++i) Append(s, 0.0f);
    for (int k = 0; k < 3; ++k) {
      for (int i = 0; i < 3; ++i) Append(s, static_cast<float>(m.corner(f, k)[i]));
    }
    Append(s, std::uint16_t{0});
  }
  return s;
}

constexpr const char* kCubeObjQuads =
    "# cube\nv 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\nv 0 0 1\nv 1 0 1\nv 0 1 1\nv 1 1 1\n"
    "vn 0 0 1\nvt 0 0\n"
    "f 1 3 4 2\nf 5 6 8 7\nf 1 2 6 5\nf 3 7 8 4\nf 2 4 8 6\nf 1 5 7 3\n";

constexpr const char* kCubeOff =
    "OFF\n8 6 0\n0 0 0\n1 0 0\n0 1 0\n1 1 0\n0 0 1\n1 0 1\n0 1 1\n1 1 1\n"
    "4 0 2 3 1\n4 4 5 7 6\n4 0 1 5 4\n4 2 6 7 3\n4 1 3 7 5\n4 0 4 6 2\n";

std::string AsciiPlyCube() {
  return "ply\nformat ascii 1.0\nelement vertex 8\nproperty float x\nproperty float y\nproperty float z\n"
         "element face 6\nproperty list uchar int vertex_indices\nend_header\n"
         "0 0 0\n1 0 0\n0 1 0\n1 1 0\n0 0 1\n1 0 1\n0 1 1\n1 1 1\n"
         "4 0 2 3 1\n4 4 5 7 6\n4 0 1 5 4\n4 2 6 7 3\n4 1 3 7 5\n4 0 4 6 2\n";
}

void ExpectUnitCube(const Mesh& m) {
  EXPECT_EQ(m.num_vertices(), 8);
  EXPECT_EQ(m.num_triangles(), 12);
  const MeshReport r = ValidateMesh(m);
  EXPECT_TRUE(r.closed) << SummarizeMeshReport(r);
  EXPECT_TRUE(r.outward) << SummarizeMeshReport(r);
  EXPECT_NEAR(r.signed_volume, 1.0, 1e-12);
}

TEST_F(MeshIoTest, AsciiStlCubeWelds36CornersTo8Vertices) {
  const fs::path p = Write("cube.stl", AsciiStl(UnitCube()));
  ExpectUnitCube(LoadMesh(p));
  const Mesh soup = LoadMesh(p, {.scale = 1.0, .weld = false});
  EXPECT_EQ(soup.num_vertices(), 36);
  EXPECT_EQ(soup.num_triangles(), 12);
  EXPECT_EQ(ValidateMesh(soup).boundary_edges, 36);
}

TEST_F(MeshIoTest, BinaryStlWithSolidHeaderLoads) {
  ExpectUnitCube(LoadMesh(Write("cube_bin.STL", BinaryStl(UnitCube()))));
}

TEST_F(MeshIoTest, ObjQuadsAreTriangulatedAndSeamsWelded) {
  ExpectUnitCube(LoadMesh(Write("cube.obj", kCubeObjQuads)));
}

TEST_F(MeshIoTest, AsciiPlyLoads) { ExpectUnitCube(LoadMesh(Write("cube.ply", AsciiPlyCube()))); }

TEST_F(MeshIoTest, BinaryPlyLoads) {
  std::string s =
      "ply\nformat binary_little_endian 1.0\nelement vertex 8\nproperty float x\nproperty float y\n"
      "property float z\nelement face 6\nproperty list uchar int vertex_indices\nend_header\n";
  for (int i = 0; i < 8; ++i) {
    Append(s, static_cast<float>(i & 1));
    Append(s, static_cast<float>((i >> 1) & 1));
    Append(s, static_cast<float>((i >> 2) & 1));
  }
  const int quads[6][4] = {{0, 2, 3, 1}, {4, 5, 7, 6}, {0, 1, 5, 4}, {2, 6, 7, 3}, {1, 3, 7, 5}, {0, 4, 6, 2}};
  for (const auto& q : quads) {
    Append(s, std::uint8_t{4});
    for (int k = 0; k < 4; ++k) Append(s, static_cast<std::int32_t>(q[k]));
  }
  ExpectUnitCube(LoadMesh(Write("cube_bin.ply", s)));
}

TEST_F(MeshIoTest, OffLoads) { ExpectUnitCube(LoadMesh(Write("cube.off", kCubeOff))); }

// Two instances of one triangle-pair square under nodes with their own transforms; the
// file is Z-up with centimetre units, both of which must be kept / applied as in ROS.
constexpr const char* kDae = R"(<?xml version="1.0" encoding="utf-8"?>
<COLLADA xmlns="http://www.collada.org/2005/11/COLLADASchema" version="1.4.1">
  <asset><unit name="centimeter" meter="0.01"/><up_axis>Z_UP</up_axis></asset>
  <library_geometries>
    <geometry id="sq" name="sq"><mesh>
      <source id="sq-pos"><float_array id="sq-pos-array" count="12">0 0 0 1 0 0 1 1 0 0 1 0</float_array>
        <technique_common><accessor source="#sq-pos-array" count="4" stride="3">
          <param name="X" type="float"/><param name="Y" type="float"/><param name="Z" type="float"/>
        </accessor></technique_common></source>
      <vertices id="sq-vtx"><input semantic="POSITION" source="#sq-pos"/></vertices>
      <triangles count="2"><input semantic="VERTEX" source="#sq-vtx" offset="0"/><p>0 1 2 0 2 3</p></triangles>
    </mesh></geometry>
  </library_geometries>
  <library_visual_scenes><visual_scene id="Scene">
    <node id="a"><translate>0 0 5</translate><instance_geometry url="#sq"/></node>
    <node id="b"><translate>10 0 0</translate>
      <node id="c"><scale>2 2 2</scale><instance_geometry url="#sq"/></node></node>
  </visual_scene></library_visual_scenes>
  <scene><instance_visual_scene url="#Scene"/></scene>
</COLLADA>
)";

TEST_F(MeshIoTest, ColladaNodeTransformsAndUnitsAreApplied) {
  const Mesh m = LoadMesh(Write("two_squares.dae", kDae));
  ASSERT_EQ(m.num_triangles(), 4);
  ASSERT_EQ(m.num_vertices(), 8);
  const MeshReport r = ValidateMesh(m);
  EXPECT_EQ(r.components, 2);
  // Square a: [0, 0.01]^2 at z = 0.05 m. Square c: [0.1, 0.12] x [0, 0.02] at z = 0.
  EXPECT_TRUE(r.bbox.min.isApprox(Eigen::Vector3d(0, 0, 0), 1e-9)) << r.bbox.min.transpose();
  EXPECT_NEAR(r.bbox.max.x(), 0.12, 1e-7);
  EXPECT_NEAR(r.bbox.max.y(), 0.02, 1e-7);
  EXPECT_NEAR(r.bbox.max.z(), 0.05, 1e-7);
  // Counter-clockwise seen from +Z: normals stay +Z (Z-up not rotated to Y-up).
  for (int f = 0; f < m.num_triangles(); ++f) EXPECT_NEAR(m.FaceNormal(f).z(), 1.0, 1e-9);
}

TEST_F(MeshIoTest, MirroringNodeTransformKeepsOutwardOrientation) {
  std::string dae = kDae;
  dae.replace(dae.find("<scale>2 2 2</scale>"), 20, "<scale>2 2 -2</scale>");
  const Mesh m = LoadMesh(Write("mirrored.dae", dae));
  // Mirroring z keeps the square's vertices on z = 0 and their order seen from +Z, but the
  // reflected surface faces -Z: the loader must swap two corners so the normal follows.
  int down = 0;
  for (int f = 0; f < m.num_triangles(); ++f) down += m.FaceNormal(f).z() < -0.5 ? 1 : 0;
  EXPECT_EQ(down, 2);
}

// glTF with the buffer embedded as a base64 data URI and a translated node.
TEST_F(MeshIoTest, GltfWithEmbeddedBufferLoadsFromFileAndMemory) {
  // One triangle (0,0,0) (1,0,0) (0,1,0) as float32 + uint16 indices (padded to 4 bytes).
  std::string bin;
  for (const float v : {0.f, 0.f, 0.f, 1.f, 0.f, 0.f, 0.f, 1.f, 0.f}) Append(bin, v);
  for (const std::uint16_t i : {0, 1, 2, 0}) Append(bin, i);
  static const char* kB64 = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string b64;
  for (std::size_t i = 0; i < bin.size(); i += 3) {
    const auto byte = [&](std::size_t k) { return k < bin.size() ? static_cast<unsigned char>(bin[k]) : 0u; };
    const unsigned n = byte(i) << 16 | byte(i + 1) << 8 | byte(i + 2);
    b64 += kB64[(n >> 18) & 63];
    b64 += kB64[(n >> 12) & 63];
    b64 += i + 1 < bin.size() ? kB64[(n >> 6) & 63] : '=';
    b64 += i + 2 < bin.size() ? kB64[n & 63] : '=';
  }
  const std::string gltf =
      R"({"asset":{"version":"2.0"},"scene":0,"scenes":[{"nodes":[0]}],)"
      R"("nodes":[{"mesh":0,"translation":[0,0,2]}],)"
      R"("meshes":[{"primitives":[{"attributes":{"POSITION":0},"indices":1}]}],)"
      R"("buffers":[{"byteLength":44,"uri":"data:application/octet-stream;base64,)" + b64 + R"("}],)"
      R"("bufferViews":[{"buffer":0,"byteOffset":0,"byteLength":36},{"buffer":0,"byteOffset":36,"byteLength":6}],)"
      R"("accessors":[{"bufferView":0,"componentType":5126,"count":3,"type":"VEC3","min":[0,0,0],"max":[1,1,0]},)"
      R"({"bufferView":1,"componentType":5123,"count":3,"type":"SCALAR"}]})";
  for (const Mesh& m : {LoadMesh(Write("tri.gltf", gltf)), LoadMeshFromMemory(gltf.data(), gltf.size(), "gltf")}) {
    ASSERT_EQ(m.num_triangles(), 1);
    ASSERT_EQ(m.num_vertices(), 3);
    EXPECT_EQ(m.corner(0, 1), Eigen::Vector3d(1, 0, 2));
    EXPECT_NEAR(m.FaceNormal(0).z(), 1.0, 1e-12);
  }
}

TEST_F(MeshIoTest, ScaleOptionMultipliesCoordinates) {
  const Mesh m = LoadMesh(Write("cube.obj", kCubeObjQuads), {.scale = 0.001});
  EXPECT_TRUE(m.CalcBoundingBox().max.isApprox(Eigen::Vector3d::Constant(0.001)));
  EXPECT_NEAR(ValidateMesh(m).signed_volume, 1e-9, 1e-21);
}

/// A mesh with float-representable, non-trivial coordinates: two disjoint tetrahedra.
Mesh TwoTetrahedra() {
  Mesh m;
  m.vertices = {{0, 0, 0}, {0.5, 0, 0}, {0, 0.25, 0}, {0, 0, 0.125},
                {2, 2, 2}, {3.75, 2, 2}, {2, -1.5, 2}, {2, 2, 1.0625}};
  m.triangles = {{0, 2, 1}, {0, 1, 3}, {0, 3, 2}, {1, 2, 3}};
  m.triangles.push_back({4, 6, 5}); m.triangles.push_back({4, 5, 7});
  m.triangles.push_back({4, 7, 6}); m.triangles.push_back({5, 6, 7});
  return m;
}

TEST_F(MeshIoTest, SaveThenLoadRoundTripsEveryFormat) {
  const Mesh original = TwoTetrahedra();
  for (const char* ext : {".obj", ".stl", ".ply", ".glb"}) {
    SCOPED_TRACE(ext);
    const fs::path p = dir_ / (std::string("tets") + ext);
    SaveMesh(original, p);
    const Mesh loaded = LoadMesh(p);
    EXPECT_EQ(loaded.num_vertices(), original.num_vertices());
    EXPECT_EQ(loaded.num_triangles(), original.num_triangles());
    EXPECT_EQ(CanonicalFaces(loaded), CanonicalFaces(original));
  }
}

TEST_F(MeshIoTest, SaveToMemoryThenLoadFromMemoryRoundTrips) {
  const Mesh original = UnitCube();
  const std::pair<MeshFormat, const char*> formats[] = {
      {MeshFormat::kObj, "obj"}, {MeshFormat::kStl, "stl"}, {MeshFormat::kPly, "ply"}, {MeshFormat::kGlb, "glb"}};
  for (const auto& [format, name] : formats) {
    SCOPED_TRACE(name);
    const std::string bytes = SaveMeshToMemory(original, format);
    const Mesh loaded = LoadMeshFromMemory(bytes.data(), bytes.size(), name);
    EXPECT_EQ(CanonicalFaces(loaded), CanonicalFaces(original));
    ExpectUnitCube(loaded);
  }
  // Binary STL: 80-byte header + count + 50 bytes per triangle, header not "solid".
  const std::string stl = SaveMeshToMemory(original, MeshFormat::kStl);
  EXPECT_EQ(stl.size(), 84u + 50u * 12u);
  EXPECT_NE(stl.rfind("solid", 0), 0u);
  EXPECT_EQ(SaveMeshToMemory(original, MeshFormat::kGlb).substr(0, 4), "glTF");
}

TEST_F(MeshIoTest, ObjKeepsFullDoublePrecisionOnDisk) {
  Mesh m = UnitCube();
  m.vertices[7] = Eigen::Vector3d(0.1, 1.0 / 3.0, 1.0 + 1e-12);
  const std::string obj = SaveMeshToMemory(m, MeshFormat::kObj);
  EXPECT_THAT(obj, HasSubstr("v 0.1 0.3333333333333333 1.000000000001\n"));
}

TEST_F(MeshIoTest, FormatFromExtension) {
  EXPECT_EQ(MeshFormatFromExtension("a/b.OBJ"), MeshFormat::kObj);
  EXPECT_EQ(MeshFormatFromExtension("x.stl"), MeshFormat::kStl);
  EXPECT_EQ(MeshFormatFromExtension("x.ply"), MeshFormat::kPly);
  EXPECT_EQ(MeshFormatFromExtension("x.glb"), MeshFormat::kGlb);
  EXPECT_EQ(MeshFormatFromExtension("x.dae"), std::nullopt);
  EXPECT_EQ(MeshFormatFromExtension("x"), std::nullopt);
}

// ---- errors -----------------------------------------------------------------------------

TEST_F(MeshIoTest, MissingFileThrows) { ExpectLoadError(dir_ / "nope.stl", "file does not exist"); }

TEST_F(MeshIoTest, DirectoryThrows) {
  fs::create_directories(dir_ / "folder.stl");
  ExpectLoadError(dir_ / "folder.stl", "is a directory");
}

TEST_F(MeshIoTest, EmptyFileThrows) { ExpectLoadError(Write("empty.obj", ""), "file is empty"); }

TEST_F(MeshIoTest, UnsupportedExtensionThrows) {
  ExpectLoadError(Write("model.xyz", "1 2 3\n"), "unsupported extension '.xyz'");
  ExpectLoadError(Write("noext", "1 2 3\n"), "unsupported extension ''");
}

TEST_F(MeshIoTest, TextFileNamedStlThrows) {
  ExpectLoadError(Write("notes.stl", "These are my notes, not a mesh.\nSecond line.\n"), "not an ASCII STL");
}

TEST_F(MeshIoTest, TruncatedBinaryStlThrows) {
  std::string stl = SaveMeshToMemory(UnitCube(), MeshFormat::kStl);
  stl.resize(stl.size() - 70);  // count says 12 triangles, 10.6 present
  ExpectLoadError(Write("truncated.stl", stl), "truncated");
  ExpectLoadError(Write("header_only.stl", stl.substr(0, 60)), "cannot load");
}

TEST_F(MeshIoTest, TruncatedFilesOfEveryFormatThrowOrLoadFewerFaces) {
  const Mesh cube = UnitCube();
  for (const auto& [format, name] : {std::pair{MeshFormat::kPly, "ply"}, std::pair{MeshFormat::kGlb, "glb"}}) {
    const std::string full = SaveMeshToMemory(cube, format);
    for (std::size_t keep : {full.size() / 4, full.size() / 2, full.size() - 3}) {
      SCOPED_TRACE(std::string(name) + " cut to " + std::to_string(keep));
      try {
        const Mesh m = LoadMeshFromMemory(full.data(), keep, name);
        EXPECT_LT(m.num_triangles(), 12);  // a reader may accept a prefix, never invent faces
      } catch (const IoError& e) {
        EXPECT_THAT(e.what(), HasSubstr(std::string("cannot load '<memory>.") + name + "'"));
      }
    }
  }
}

TEST_F(MeshIoTest, RandomBytesNeverCrash) {
  Rng rng(20240601);
  for (const char* ext : {"stl", "obj", "ply", "off", "dae", "gltf", "glb"}) {
    for (int trial = 0; trial < 8; ++trial) {
      std::string bytes(16 + rng.UniformIndex(4000), '\0');
      for (char& c : bytes) c = static_cast<char>(rng.UniformIndex(256));
      if (trial % 2 == 1) {  // plausible header, garbage body
        const std::string header = std::string(ext) == "ply" ? "ply\nformat ascii 1.0\n"
                                   : std::string(ext) == "off" ? "OFF\n"
                                   : std::string(ext) == "obj" ? "v 1 2 3\nf 1 2 "
                                   : std::string(ext) == "glb" ? "glTF"
                                                               : "solid x\n";
        bytes.replace(0, header.size(), header);
      }
      SCOPED_TRACE(std::string(ext) + " trial " + std::to_string(trial));
      try {
        const Mesh m = LoadMesh(Write("random." + std::string(ext), bytes));
        // Some readers are lenient: whatever comes out must be a valid indexed mesh.
        const MeshReport r = ValidateMesh(m);
        EXPECT_EQ(r.invalid_faces, 0);
        EXPECT_EQ(r.non_finite_vertices, 0);
      } catch (const IoError& e) {
        EXPECT_THAT(e.what(), HasSubstr("cannot load"));
      }
    }
  }
}

TEST_F(MeshIoTest, FileWithoutTrianglesThrows) {
  ExpectLoadError(Write("points.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\n"), "no triangles");
  ExpectLoadError(Write("line.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nl 1 2\n"), "no triangles");
}

TEST_F(MeshIoTest, NonFiniteCoordinateThrows) {
  std::string stl = SaveMeshToMemory(UnitCube(), MeshFormat::kStl);
  const float nan = std::numeric_limits<float>::quiet_NaN();
  std::memcpy(stl.data() + 84 + 12 + 4, &nan, sizeof(float));  // y of face 0, corner 0
  ExpectLoadError(Write("nan.stl", stl), "non-finite coordinate");
  const float inf = std::numeric_limits<float>::infinity();
  std::memcpy(stl.data() + 84 + 12 + 4, &inf, sizeof(float));
  ExpectLoadError(Write("inf.stl", stl), "non-finite coordinate");
}

TEST_F(MeshIoTest, BadScaleThrowsInvalidArgument) {
  const fs::path p = Write("cube.obj", kCubeObjQuads);
  for (const double s : {0.0, -1.0, std::numeric_limits<double>::infinity(), std::nan("")}) {
    try {
      LoadMesh(p, {.scale = s});
      ADD_FAILURE() << "scale " << s;
    } catch (const InvalidArgument& e) {
      EXPECT_THAT(e.what(), HasSubstr("MeshLoadOptions.scale must be finite and > 0"));
    }
  }
}

TEST_F(MeshIoTest, MemoryErrorsNameTheFormat) {
  const std::string obj = kCubeObjQuads;
  try {
    LoadMeshFromMemory(obj.data(), obj.size(), "3ds");
    ADD_FAILURE();
  } catch (const IoError& e) {
    EXPECT_THAT(e.what(), HasSubstr("cannot load '<memory>.3ds': unsupported format '3ds'"));
  }
  try {
    LoadMeshFromMemory(obj.data(), 0, "obj");
    ADD_FAILURE();
  } catch (const IoError& e) {
    EXPECT_THAT(e.what(), HasSubstr("cannot load '<memory>.obj': buffer is empty"));
  }
  ExpectUnitCube(LoadMeshFromMemory(obj.data(), obj.size(), "OBJ"));
}

TEST_F(MeshIoTest, SaveErrors) {
  const Mesh cube = UnitCube();
  try {
    SaveMesh(cube, dir_ / "cube.dae");
    ADD_FAILURE();
  } catch (const IoError& e) {
    EXPECT_THAT(e.what(), HasSubstr("cannot save '" + (dir_ / "cube.dae").string() + "': unsupported extension '.dae'"));
  }
  try {
    SaveMesh(cube, dir_ / "no_such_dir" / "cube.obj");
    ADD_FAILURE();
  } catch (const IoError& e) {
    EXPECT_THAT(e.what(), HasSubstr("cannot open file for writing"));
  }
  // An explicit format overrides the extension.
  SaveMesh(cube, dir_ / "cube.bin", MeshFormat::kStl);
  EXPECT_EQ(fs::file_size(dir_ / "cube.bin"), 84u + 50u * 12u);

  Mesh bad = cube;
  bad.triangles[3] = Mesh::Triangle(0, 1, 8);
  try {
    SaveMeshToMemory(bad, MeshFormat::kObj);
    ADD_FAILURE();
  } catch (const InvalidArgument& e) {
    EXPECT_THAT(e.what(), HasSubstr("SaveMesh: triangle 3 = (0, 1, 8) has an index outside [0, 8)"));
  }
  try {
    SaveMeshToMemory(Mesh{}, MeshFormat::kStl);
    ADD_FAILURE();
  } catch (const InvalidArgument& e) {
    EXPECT_THAT(e.what(), HasSubstr("SaveMesh: mesh has no triangles"));
  }
  Mesh nan = cube;
  nan.vertices[2].x() = std::nan("");
  try {
    SaveMeshToMemory(nan, MeshFormat::kGlb);
    ADD_FAILURE();
  } catch (const InvalidArgument& e) {
    EXPECT_THAT(e.what(), HasSubstr("SaveMesh: vertex 2 has a non-finite coordinate"));
  }
}

}  // namespace
}  // namespace imap::geometry
