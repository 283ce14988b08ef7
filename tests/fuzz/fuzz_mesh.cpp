// Fuzz target: one mesh format's loader, F = IMAP_FUZZ_MESH_FORMAT ("stl", "obj", "ply",
// "off", "glb", "dae"). The formats a request may send inline ({"data": ..., "format": F})
// go through LoadMeshFromMemory; COLLADA, which is loaded from files under the models root
// only, is written to a private temporary folder and loaded with LoadMesh confined to it.
// The loader either returns a mesh (finite vertices, triangle indices in range) or throws
// imap::IoError / imap::InvalidArgument.
#include <filesystem>
#include <fstream>
#include <stdexcept>
#include <string>
#include <string_view>

#include "core/common/check.h"
#include "core/geometry/mesh_io.h"
#include "fuzz_support.h"

namespace {
namespace fs = std::filesystem;

const fs::path& PrivateDir() { return imap::fuzz::ScratchDir("mesh"); }

imap::geometry::Mesh Load(const std::uint8_t* data, std::size_t size) {
  constexpr std::string_view kFormat = IMAP_FUZZ_MESH_FORMAT;
  if (kFormat != "dae") return imap::geometry::LoadMeshFromMemory(data, size, IMAP_FUZZ_MESH_FORMAT);
  const fs::path file = PrivateDir() / "input.dae";
  {
    std::ofstream out(file, std::ios::binary | std::ios::trunc);
    out.write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(size));
  }
  imap::geometry::MeshLoadOptions options;
  options.confine_root = PrivateDir();
  return imap::geometry::LoadMesh(file, options);
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  try {
    const imap::geometry::Mesh mesh = Load(data, size);
    const int n = mesh.num_vertices();
    for (const auto& v : mesh.vertices)
      if (!v.allFinite()) throw std::logic_error("loader returned a non-finite vertex");
    for (const auto& t : mesh.triangles)
      if ((t.array() < 0).any() || (t.array() >= n).any()) throw std::logic_error("loader returned a bad index");
  } catch (const imap::IoError&) {
  } catch (const imap::InvalidArgument&) {
  }
  return 0;
}
