#include "core/decomposition/part_export.h"

#include <gtest/gtest.h>

#include <unistd.h>

#include "core/common/check.h"
#include "core/decomposition/acd.h"
#include "core/geometry/mass_properties.h"
#include "core/geometry/shapes.h"

namespace imap::decomposition {
namespace {

TEST(PartExportTest, WritesOneReadableFilePerPart) {
  const DecompositionResult r = DecomposeApproximateConvex(geometry::MakeLShape(0.1, 0.06, 0.03, 0.2));
  ASSERT_EQ(r.parts.size(), 2u);
  const std::filesystem::path dir =
      std::filesystem::temp_directory_path() / ("imap_part_export_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  const auto files = ExportParts(r, dir, "l", geometry::MeshFormat::kObj);
  ASSERT_EQ(files.size(), 2u);
  for (std::size_t i = 0; i < files.size(); ++i) {
    EXPECT_EQ(files[i].filename().string(), "l_" + std::to_string(i) + ".obj");
    const geometry::Mesh back = geometry::LoadMesh(files[i]);
    // assimp reads coordinates as float32: relative volume error ~1e-7.
    EXPECT_NEAR(geometry::CalcSignedVolume(back), r.parts[i].volume, 1e-6 * r.parts[i].volume);
  }
  EXPECT_THROW(ExportParts(r, dir, "a/b", geometry::MeshFormat::kStl), InvalidArgument);
  EXPECT_THROW(ExportParts(r, dir / "missing", "l", geometry::MeshFormat::kStl), IoError);
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace imap::decomposition
