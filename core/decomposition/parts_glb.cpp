#include "core/decomposition/parts_glb.h"

#include <fmt/format.h>

#include <bit>
#include <cerrno>
#include <cstdint>
#include <cstring>
#include <fstream>
#include <iterator>
#include <limits>

#include "core/common/check.h"

namespace imap::decomposition {
namespace {

static_assert(std::endian::native == std::endian::little, "the GLB writer assumes a little-endian host");

template <typename T>
void Put(std::string& out, const T& value) {
  const std::size_t n = out.size();
  out.resize(n + sizeof(T));
  std::memcpy(out.data() + n, &value, sizeof(T));
}

void CheckPart(const geometry::Mesh& mesh, std::size_t part) {
  IMAP_CHECK_ARG(!mesh.triangles.empty(), fmt::format("ExportPartsGlb: part {} has no triangles", part));
  const int n = mesh.num_vertices();
  for (int f = 0; f < mesh.num_triangles(); ++f) {
    const auto& t = mesh.triangles[f];
    IMAP_CHECK_ARG((t.array() >= 0).all() && (t.array() < n).all(),
                   fmt::format("ExportPartsGlb: part {} triangle {} = ({}, {}, {}) indexes outside [0, {})", part,
                               f, t[0], t[1], t[2], n));
  }
  for (int v = 0; v < n; ++v) {
    IMAP_CHECK_ARG(mesh.vertices[v].allFinite(),
                   fmt::format("ExportPartsGlb: part {} vertex {} has a non-finite coordinate", part, v));
  }
}

}  // namespace

std::string ExportPartsGlbToMemory(const DecompositionResult& result) {
  IMAP_CHECK_ARG(!result.parts.empty(), "ExportPartsGlb: the decomposition has no parts");
  std::string bin;
  fmt::memory_buffer nodes, meshes, accessors, views;
  auto sep = [](fmt::memory_buffer& b) {
    if (b.size() > 0) b.push_back(',');
  };
  for (std::size_t i = 0; i < result.parts.size(); ++i) {
    const geometry::Mesh& mesh = result.parts[i].mesh;
    CheckPart(mesh, i);
    // Part i: accessors 2i (positions) and 2i + 1 (indices), buffer views likewise.
    const std::size_t positions_offset = bin.size();
    Eigen::Vector3f lo = Eigen::Vector3f::Constant(std::numeric_limits<float>::infinity()), hi = -lo;
    for (const auto& v : mesh.vertices) {
      const Eigen::Vector3f f = v.cast<float>();
      lo = lo.cwiseMin(f);
      hi = hi.cwiseMax(f);
      for (int k = 0; k < 3; ++k) Put(bin, f[k]);
    }
    const std::size_t indices_offset = bin.size();
    for (const auto& t : mesh.triangles) {
      for (int k = 0; k < 3; ++k) Put(bin, static_cast<std::uint32_t>(t[k]));
    }
    const std::size_t end = bin.size();  // a multiple of 4: every element is 4 bytes
    sep(nodes);
    fmt::format_to(std::back_inserter(nodes), R"({{"name":"part_{}","mesh":{}}})", i, i);
    sep(meshes);
    fmt::format_to(std::back_inserter(meshes),
                   R"({{"name":"part_{}","primitives":[{{"attributes":{{"POSITION":{}}},"indices":{},"mode":4}}]}})",
                   i, 2 * i, 2 * i + 1);
    sep(accessors);
    fmt::format_to(std::back_inserter(accessors),
                   R"({{"bufferView":{},"componentType":5126,"count":{},"type":"VEC3","min":[{},{},{}],)"
                   R"("max":[{},{},{}]}},{{"bufferView":{},"componentType":5125,"count":{},"type":"SCALAR"}})",
                   2 * i, mesh.num_vertices(), lo.x(), lo.y(), lo.z(), hi.x(), hi.y(), hi.z(), 2 * i + 1,
                   3 * mesh.num_triangles());
    sep(views);
    fmt::format_to(std::back_inserter(views),
                   R"({{"buffer":0,"byteOffset":{},"byteLength":{},"target":34962}},)"
                   R"({{"buffer":0,"byteOffset":{},"byteLength":{},"target":34963}})",
                   positions_offset, indices_offset - positions_offset, indices_offset, end - indices_offset);
  }
  fmt::memory_buffer scene_nodes;
  for (std::size_t i = 0; i < result.parts.size(); ++i) {
    sep(scene_nodes);
    fmt::format_to(std::back_inserter(scene_nodes), "{}", i);
  }
  std::string json = fmt::format(
      R"({{"asset":{{"version":"2.0","generator":"IMAP decomposition"}},"scene":0,"scenes":[{{"nodes":[{}]}}],)"
      R"("nodes":[{}],"meshes":[{}],"accessors":[{}],"bufferViews":[{}],"buffers":[{{"byteLength":{}}}]}})",
      fmt::to_string(scene_nodes), fmt::to_string(nodes), fmt::to_string(meshes), fmt::to_string(accessors),
      fmt::to_string(views), bin.size());
  while (json.size() % 4 != 0) json.push_back(' ');  // chunks are 4-byte aligned

  std::string out;
  out.reserve(28 + json.size() + bin.size());
  Put(out, std::uint32_t{0x46546C67});  // "glTF"
  Put(out, std::uint32_t{2});
  Put(out, static_cast<std::uint32_t>(12 + 8 + json.size() + 8 + bin.size()));
  Put(out, static_cast<std::uint32_t>(json.size()));
  Put(out, std::uint32_t{0x4E4F534A});  // "JSON"
  out += json;
  Put(out, static_cast<std::uint32_t>(bin.size()));
  Put(out, std::uint32_t{0x004E4942});  // "BIN\0"
  out += bin;
  return out;
}

void ExportPartsGlb(const DecompositionResult& result, const std::filesystem::path& file) {
  const std::string bytes = ExportPartsGlbToMemory(result);
  std::ofstream out(file, std::ios::binary | std::ios::trunc);
  if (!out) {
    throw IoError(fmt::format("ExportPartsGlb: cannot open '{}' for writing ({})", file.string(),
                              std::strerror(errno)));
  }
  out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  out.close();
  if (!out) throw IoError(fmt::format("ExportPartsGlb: writing '{}' failed", file.string()));
}

}  // namespace imap::decomposition
