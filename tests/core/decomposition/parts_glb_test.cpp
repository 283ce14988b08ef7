#include "core/decomposition/parts_glb.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdint>
#include <cstring>
#include <nlohmann/json.hpp>

#include "core/common/check.h"
#include "core/decomposition/acd.h"
#include "core/geometry/mass_properties.h"
#include "core/geometry/mesh_io.h"
#include "core/geometry/shapes.h"

namespace imap::decomposition {
namespace {

std::uint32_t ReadU32(const std::string& bytes, std::size_t at) {
  std::uint32_t v = 0;
  std::memcpy(&v, bytes.data() + at, 4);
  return v;
}

TEST(PartsGlbTest, OneFileHoldsEveryPartAsItsOwnNamedNodeAndMesh) {
  const DecompositionResult r = DecomposeApproximateConvex(geometry::MakeMug());
  ASSERT_GE(r.parts.size(), 3u);
  const std::string glb = ExportPartsGlbToMemory(r);

  // Container: header, JSON chunk, BIN chunk, lengths consistent and 4-aligned.
  ASSERT_GE(glb.size(), 28u);
  EXPECT_EQ(ReadU32(glb, 0), 0x46546C67u);
  EXPECT_EQ(ReadU32(glb, 4), 2u);
  EXPECT_EQ(ReadU32(glb, 8), glb.size());
  const std::uint32_t json_len = ReadU32(glb, 12);
  EXPECT_EQ(json_len % 4, 0u);
  EXPECT_EQ(ReadU32(glb, 16), 0x4E4F534Au);
  const std::uint32_t bin_len = ReadU32(glb, 20 + json_len);
  EXPECT_EQ(ReadU32(glb, 24 + json_len), 0x004E4942u);
  EXPECT_EQ(28 + json_len + bin_len, glb.size());

  const nlohmann::json j = nlohmann::json::parse(glb.substr(20, json_len));
  ASSERT_EQ(j["nodes"].size(), r.parts.size());
  ASSERT_EQ(j["meshes"].size(), r.parts.size());
  EXPECT_EQ(j["scenes"][0]["nodes"].size(), r.parts.size());
  EXPECT_EQ(j["buffers"][0]["byteLength"].get<std::size_t>(), bin_len);
  for (std::size_t i = 0; i < r.parts.size(); ++i) {
    const std::string name = "part_" + std::to_string(i);
    EXPECT_EQ(j["nodes"][i]["name"], name);
    EXPECT_EQ(j["nodes"][i]["mesh"], i);
    EXPECT_EQ(j["meshes"][i]["name"], name);
    const auto& prim = j["meshes"][i]["primitives"][0];
    const auto& pos = j["accessors"][prim["attributes"]["POSITION"].get<int>()];
    const auto& idx = j["accessors"][prim["indices"].get<int>()];
    EXPECT_EQ(pos["count"].get<int>(), r.parts[i].mesh.num_vertices()) << name;
    EXPECT_EQ(idx["count"].get<int>(), 3 * r.parts[i].num_triangles) << name;
    // Each part's vertices are where its buffer view says: check the first one.
    const auto& view = j["bufferViews"][pos["bufferView"].get<int>()];
    float first[3];
    std::memcpy(first, glb.data() + 28 + json_len + view["byteOffset"].get<std::size_t>(), sizeof(first));
    for (int k = 0; k < 3; ++k) EXPECT_EQ(first[k], static_cast<float>(r.parts[i].mesh.vertices[0][k])) << name;
  }

  // The reader merges all meshes: the triangles and the volume are the parts' sums.
  geometry::MeshLoadOptions load;
  load.weld = false;
  const geometry::Mesh all = geometry::LoadMeshFromMemory(glb.data(), glb.size(), "glb", load);
  int triangles = 0;
  double volume = 0.0;
  for (const Part& p : r.parts) triangles += p.num_triangles, volume += p.volume;
  EXPECT_EQ(all.num_triangles(), triangles);
  EXPECT_NEAR(geometry::CalcSignedVolume(all), volume, 1e-6 * volume);  // float32 coordinates
  EXPECT_NEAR(volume, r.stats.input_volume, 1e-9 * volume);
}

TEST(PartsGlbTest, WritesTheFileAndReportsBadInput) {
  const DecompositionResult r = DecomposeApproximateConvex(geometry::MakeLShape(0.1, 0.06, 0.03, 0.2));
  const std::filesystem::path dir =
      std::filesystem::temp_directory_path() / ("imap_parts_glb_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  ExportPartsGlb(r, dir / "parts.glb");
  const geometry::Mesh back = geometry::LoadMesh(dir / "parts.glb");
  EXPECT_EQ(back.num_triangles(), r.parts[0].num_triangles + r.parts[1].num_triangles);
  EXPECT_NEAR(geometry::CalcSignedVolume(back), r.stats.input_volume, 1e-6 * r.stats.input_volume);
  EXPECT_THROW(ExportPartsGlb(r, dir / "missing" / "parts.glb"), IoError);
  std::filesystem::remove_all(dir);

  DecompositionResult empty;
  try {
    ExportPartsGlbToMemory(empty);
    FAIL();
  } catch (const InvalidArgument& e) {
    EXPECT_STREQ(e.what(), "ExportPartsGlb: the decomposition has no parts");
  }
  DecompositionResult bad = r;
  bad.parts[1].mesh.triangles[0][2] = 1000;
  try {
    ExportPartsGlbToMemory(bad);
    FAIL();
  } catch (const InvalidArgument& e) {
    EXPECT_NE(std::string(e.what()).find("part 1 triangle 0"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace imap::decomposition
