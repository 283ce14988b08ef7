#include "core/decomposition/part_export.h"

#include <fmt/format.h>

#include "core/common/check.h"

namespace imap::decomposition {
namespace {

const char* Extension(geometry::MeshFormat format) {
  switch (format) {
    case geometry::MeshFormat::kObj: return "obj";
    case geometry::MeshFormat::kStl: return "stl";
    case geometry::MeshFormat::kPly: return "ply";
    case geometry::MeshFormat::kGlb: return "glb";
  }
  return "bin";
}

}  // namespace

std::vector<std::filesystem::path> ExportParts(const DecompositionResult& result,
                                               const std::filesystem::path& directory, const std::string& stem,
                                               geometry::MeshFormat format) {
  IMAP_CHECK_ARG(!stem.empty() && stem.find('/') == std::string::npos,
                 fmt::format("ExportParts: stem must be a non-empty file name without '/', got '{}'", stem));
  if (!std::filesystem::is_directory(directory)) {
    throw IoError(fmt::format("ExportParts: directory '{}' does not exist", directory.string()));
  }
  std::vector<std::filesystem::path> files;
  files.reserve(result.parts.size());
  for (std::size_t i = 0; i < result.parts.size(); ++i) {
    files.push_back(directory / fmt::format("{}_{}.{}", stem, i, Extension(format)));
    geometry::SaveMesh(result.parts[i].mesh, files.back(), format);
  }
  return files;
}

}  // namespace imap::decomposition
