#include "core/geometry/mesh_io.h"

#include <fmt/format.h>

#include <algorithm>
#include <array>
#include <bit>
#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <fstream>
#include <limits>
#include <system_error>

#include "core/common/check.h"
#include "core/common/confined_file.h"
#include "core/geometry/mesh_assimp.h"
#include "core/geometry/mesh_file.h"
#include "core/geometry/mesh_parse.h"

namespace imap::geometry {
namespace {

namespace fs = std::filesystem;

constexpr std::array<std::string_view, 7> kLoadFormats = {"stl", "obj",  "ply", "off",
                                                          "dae", "gltf", "glb"};

std::string Lower(std::string_view s) {
  std::string out(s);
  std::transform(out.begin(), out.end(), out.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return out;
}

bool IsLoadFormat(std::string_view ext) {
  return std::find(kLoadFormats.begin(), kLoadFormats.end(), ext) != kLoadFormats.end();
}

[[noreturn]] void ThrowLoad(std::string_view name, std::string_view reason) {
  throw IoError(fmt::format("cannot load '{}': {}", name, reason));
}

void CheckOptions(const MeshLoadOptions& options) {
  IMAP_CHECK_ARG(std::isfinite(options.scale) && options.scale > 0.0,
                 fmt::format("MeshLoadOptions.scale must be finite and > 0, got {}", options.scale));
  IMAP_CHECK_ARG(options.max_triangles > 0 && options.max_triangles <= std::numeric_limits<int>::max() / 3,
                 fmt::format("MeshLoadOptions.max_triangles must be in [1, {}], got {}",
                             std::numeric_limits<int>::max() / 3, options.max_triangles));
  IMAP_CHECK_ARG(options.max_vertices > 0 && options.max_vertices <= std::numeric_limits<int>::max() / 3,
                 fmt::format("MeshLoadOptions.max_vertices must be in [1, {}], got {}",
                             std::numeric_limits<int>::max() / 3, options.max_vertices));
  IMAP_CHECK_ARG(options.max_file_bytes > 0, "MeshLoadOptions.max_file_bytes must be > 0");
}

/// Parses `bytes` of `format` (one of kLoadFormats) with our parsers, or assimp for dae.
Mesh ParseBytes(std::string_view bytes, const std::string& format, const mesh_parse::ParseContext& ctx) {
  mesh_parse::CheckStop(ctx);
  if (format == "dae") return mesh_parse::LoadMeshWithAssimp(bytes, format, ctx);
  mesh_parse::RawMesh raw;
  mesh_parse::MeshBuilder b(ctx, raw);
  if (format == "stl") {
    mesh_parse::ParseStl(bytes, b);
  } else if (format == "obj") {
    mesh_parse::ParseObj(bytes, b);
  } else if (format == "ply") {
    mesh_parse::ParsePly(bytes, b);
  } else if (format == "off") {
    mesh_parse::ParseOff(bytes, b);
  } else {
    mesh_parse::ParseGltf(bytes, format == "glb", b);
  }
  return mesh_parse::FinishMesh(std::move(raw), ctx);
}

// ---------------------------------------------------------------------------------------
// Writers

void CheckWritable(const Mesh& mesh) {
  IMAP_CHECK_ARG(!mesh.triangles.empty(), "SaveMesh: mesh has no triangles");
  const int n = mesh.num_vertices();
  for (int f = 0; f < mesh.num_triangles(); ++f) {
    const Mesh::Triangle& t = mesh.triangles[f];
    IMAP_CHECK_ARG((t.array() >= 0).all() && (t.array() < n).all(),
                   fmt::format("SaveMesh: triangle {} = ({}, {}, {}) has an index outside [0, {})",
                               f, t[0], t[1], t[2], n));
  }
  for (int v = 0; v < n; ++v) {
    IMAP_CHECK_ARG(mesh.vertices[v].allFinite(),
                   fmt::format("SaveMesh: vertex {} has a non-finite coordinate", v));
  }
}

static_assert(std::endian::native == std::endian::little,
              "binary STL/PLY/GLB writers assume a little-endian host");

template <typename T>
void Put(std::string& out, const T& value) {
  const std::size_t n = out.size();
  out.resize(n + sizeof(T));
  std::memcpy(out.data() + n, &value, sizeof(T));
}

void PutVector3f(std::string& out, const Eigen::Vector3d& v) {
  Put(out, static_cast<float>(v.x()));
  Put(out, static_cast<float>(v.y()));
  Put(out, static_cast<float>(v.z()));
}

std::string WriteObj(const Mesh& mesh) {
  fmt::memory_buffer buf;
  fmt::format_to(std::back_inserter(buf), "# IMAP mesh: {} vertices, {} triangles\n",
                 mesh.num_vertices(), mesh.num_triangles());
  // fmt's "{}" prints the shortest text that reads back to the same double.
  for (const auto& v : mesh.vertices) fmt::format_to(std::back_inserter(buf), "v {} {} {}\n", v.x(), v.y(), v.z());
  for (const auto& t : mesh.triangles) {
    fmt::format_to(std::back_inserter(buf), "f {} {} {}\n", t[0] + 1, t[1] + 1, t[2] + 1);
  }
  return fmt::to_string(buf);
}

std::string WriteStl(const Mesh& mesh) {
  std::string out;
  out.reserve(84 + 50 * mesh.triangles.size());
  std::array<char, 80> header{};
  // Must not start with "solid": readers would take the file for ASCII.
  constexpr std::string_view kHeader = "IMAP binary STL";
  std::copy(kHeader.begin(), kHeader.end(), header.begin());
  out.append(header.data(), header.size());
  Put(out, static_cast<std::uint32_t>(mesh.triangles.size()));
  for (int f = 0; f < mesh.num_triangles(); ++f) {
    PutVector3f(out, mesh.FaceNormal(f));
    for (int c = 0; c < 3; ++c) PutVector3f(out, mesh.corner(f, c));
    Put(out, std::uint16_t{0});
  }
  return out;
}

std::string WritePly(const Mesh& mesh) {
  std::string out = fmt::format(
      "ply\nformat binary_little_endian 1.0\ncomment IMAP mesh\nelement vertex {}\n"
      "property float x\nproperty float y\nproperty float z\nelement face {}\n"
      "property list uchar int vertex_indices\nend_header\n",
      mesh.num_vertices(), mesh.num_triangles());
  out.reserve(out.size() + 12 * mesh.vertices.size() + 13 * mesh.triangles.size());
  for (const auto& v : mesh.vertices) PutVector3f(out, v);
  for (const auto& t : mesh.triangles) {
    Put(out, std::uint8_t{3});
    for (int c = 0; c < 3; ++c) Put(out, static_cast<std::int32_t>(t[c]));
  }
  return out;
}

/// glTF 2.0 binary container (Khronos glTF 2.0 spec, "GLB File Format Specification"):
/// one node, one triangle primitive, float32 positions and uint32 indices in one buffer.
std::string WriteGlb(const Mesh& mesh) {
  std::string bin;
  bin.reserve(12 * (mesh.vertices.size() + mesh.triangles.size()));
  Eigen::Vector3f lo = Eigen::Vector3f::Constant(std::numeric_limits<float>::infinity());
  Eigen::Vector3f hi = -lo;
  for (const auto& v : mesh.vertices) {
    const Eigen::Vector3f f = v.cast<float>();
    lo = lo.cwiseMin(f);
    hi = hi.cwiseMax(f);
    PutVector3f(bin, v);
  }
  const std::size_t positions_bytes = bin.size();
  for (const auto& t : mesh.triangles) {
    for (int c = 0; c < 3; ++c) Put(bin, static_cast<std::uint32_t>(t[c]));
  }
  const std::size_t indices_bytes = bin.size() - positions_bytes;
  while (bin.size() % 4 != 0) bin.push_back('\0');

  std::string json = fmt::format(
      R"({{"asset":{{"version":"2.0","generator":"IMAP"}},"scene":0,"scenes":[{{"nodes":[0]}}],)"
      R"("nodes":[{{"mesh":0}}],"meshes":[{{"primitives":[{{"attributes":{{"POSITION":0}},"indices":1,"mode":4}}]}}],)"
      R"("accessors":[{{"bufferView":0,"componentType":5126,"count":{},"type":"VEC3",)"
      R"("min":[{},{},{}],"max":[{},{},{}]}},)"
      R"({{"bufferView":1,"componentType":5125,"count":{},"type":"SCALAR"}}],)"
      R"("bufferViews":[{{"buffer":0,"byteOffset":0,"byteLength":{},"target":34962}},)"
      R"({{"buffer":0,"byteOffset":{},"byteLength":{},"target":34963}}],)"
      R"("buffers":[{{"byteLength":{}}}]}})",
      mesh.num_vertices(), lo.x(), lo.y(), lo.z(), hi.x(), hi.y(), hi.z(),
      3 * mesh.num_triangles(), positions_bytes, positions_bytes, indices_bytes, bin.size());
  while (json.size() % 4 != 0) json.push_back(' ');

  std::string out;
  const auto total = static_cast<std::uint32_t>(12 + 8 + json.size() + 8 + bin.size());
  Put(out, std::uint32_t{0x46546C67});  // "glTF"
  Put(out, std::uint32_t{2});
  Put(out, total);
  Put(out, static_cast<std::uint32_t>(json.size()));
  Put(out, std::uint32_t{0x4E4F534A});  // "JSON"
  out += json;
  Put(out, static_cast<std::uint32_t>(bin.size()));
  Put(out, std::uint32_t{0x004E4942});  // "BIN\0"
  out += bin;
  return out;
}

}  // namespace

Mesh LoadMesh(const fs::path& file, const MeshLoadOptions& options) {
  CheckOptions(options);
  const std::string name = file.string();
  // A first look for the common mistakes' plain messages; what is read is checked again on
  // the open descriptor by ReadRegularFile.
  std::error_code ec;
  const fs::file_status status = fs::status(file, ec);
  if (!fs::exists(status)) ThrowLoad(name, "file does not exist");
  if (fs::is_directory(status)) ThrowLoad(name, "is a directory, not a mesh file");
  if (!fs::is_regular_file(status)) ThrowLoad(name, "is not a regular file (a FIFO, device or socket is never read)");
  const std::string ext = Lower(file.extension().string());
  const std::string format = ext.empty() ? std::string() : ext.substr(1);
  if (!IsLoadFormat(format)) {
    ThrowLoad(name, fmt::format("unsupported extension '{}' (supported: .stl .obj .ply .off .dae "
                                ".gltf .glb)",
                                file.extension().string()));
  }
  std::string bytes;
  try {
    bytes = ReadRegularFile(file, "mesh file", options.max_file_bytes);
  } catch (const IoError& e) {
    ThrowLoad(name, e.what());
  } catch (const InvalidArgument& e) {
    ThrowLoad(name, e.what());
  }
  if (bytes.empty()) ThrowLoad(name, "file is empty");

  // Files a glTF references: confined, regular, and within the byte budget left.
  std::uintmax_t budget = options.max_file_bytes - bytes.size();
  mesh_parse::ParseContext ctx{name, &options, {}};
  ctx.resolve = [&](std::string_view uri, std::string_view what, bool read) -> std::string {
    mesh_parse::CheckStop(ctx);
    try {
      std::string ref = mesh_parse::ReadReferencedFile(file, options.confine_root, uri, std::string(what) + " uri",
                                                       read, budget);
      budget -= std::min<std::uintmax_t>(budget, ref.size());
      return ref;
    } catch (const IoError& e) {
      ThrowLoad(name, e.what());
    } catch (const InvalidArgument& e) {
      ThrowLoad(name, e.what());
    }
  };
  return ParseBytes(bytes, format, ctx);
}

Mesh LoadMeshFromMemory(const void* data, std::size_t size, std::string_view format,
                        const MeshLoadOptions& options) {
  CheckOptions(options);
  const std::string fmt_lower = Lower(format);
  const std::string name = fmt::format("<memory>.{}", fmt_lower);
  // COLLADA is read by assimp, which is not hardened against hostile input (a mutated file
  // can crash it): it is read from files under a trusted root only, never from a request's
  // bytes.
  if (!IsLoadFormat(fmt_lower) || fmt_lower == "dae") {
    ThrowLoad(name, fmt::format("unsupported format '{}' (supported: stl obj ply off gltf glb; COLLADA only "
                                "from files)",
                                format));
  }
  if (data == nullptr || size == 0) ThrowLoad(name, "buffer is empty");
  if (size > options.max_file_bytes) {
    ThrowLoad(name, fmt::format("buffer has {} bytes, more than the limit of {} (MeshLoadOptions::max_file_bytes)",
                                size, options.max_file_bytes));
  }
  const mesh_parse::ParseContext ctx{name, &options, {}};  // no resolver: nothing outside the data
  return ParseBytes(std::string_view(static_cast<const char*>(data), size), fmt_lower, ctx);
}

std::optional<MeshFormat> MeshFormatFromExtension(const fs::path& file) {
  const std::string ext = Lower(file.extension().string());
  if (ext == ".obj") return MeshFormat::kObj;
  if (ext == ".stl") return MeshFormat::kStl;
  if (ext == ".ply") return MeshFormat::kPly;
  if (ext == ".glb") return MeshFormat::kGlb;
  return std::nullopt;
}

std::string SaveMeshToMemory(const Mesh& mesh, MeshFormat format) {
  CheckWritable(mesh);
  switch (format) {
    case MeshFormat::kObj: return WriteObj(mesh);
    case MeshFormat::kStl: return WriteStl(mesh);
    case MeshFormat::kPly: return WritePly(mesh);
    case MeshFormat::kGlb: return WriteGlb(mesh);
  }
  IMAP_CHECK_ARG(false, fmt::format("SaveMeshToMemory: unknown MeshFormat {}", static_cast<int>(format)));
  return {};
}

void SaveMesh(const Mesh& mesh, const fs::path& file, std::optional<MeshFormat> format) {
  if (!format) format = MeshFormatFromExtension(file);
  if (!format) {
    throw IoError(fmt::format("cannot save '{}': unsupported extension '{}' (use .obj, .stl, .ply "
                              "or .glb, or pass a MeshFormat)",
                              file.string(), file.extension().string()));
  }
  const std::string bytes = SaveMeshToMemory(mesh, *format);
  std::ofstream out(file, std::ios::binary | std::ios::trunc);
  if (!out) {
    throw IoError(fmt::format("cannot save '{}': cannot open file for writing ({})", file.string(),
                              std::strerror(errno)));
  }
  out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  out.close();
  if (!out) throw IoError(fmt::format("cannot save '{}': write failed", file.string()));
}

}  // namespace imap::geometry
