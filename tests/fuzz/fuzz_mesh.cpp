// Fuzz target: one mesh format's loader on bytes sent inline ({"data": ..., "format": F}),
// F = IMAP_FUZZ_MESH_FORMAT ("stl", "obj", "ply", "off", "glb", "dae"). The loader either
// returns a mesh (finite vertices, triangle indices in range) or throws imap::IoError.
#include <stdexcept>

#include "core/common/check.h"
#include "core/geometry/mesh_io.h"
#include "fuzz_support.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  try {
    const imap::geometry::Mesh mesh = imap::geometry::LoadMeshFromMemory(data, size, IMAP_FUZZ_MESH_FORMAT);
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
