#include "core/geometry/mesh_io.h"

#include <assimp/config.h>
#include <assimp/scene.h>
#include <fmt/format.h>

#include <algorithm>
#include <array>
#include <assimp/Importer.hpp>
#include <bit>
#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <fstream>
#include <limits>
#include <system_error>
#include <unordered_map>

#include "core/common/check.h"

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

/// Turns assimp's error text into a reason a person can act on; the original text follows
/// in parentheses because it often names the offending line or element.
std::string DescribeAssimpError(std::string_view format, const std::string& assimp_message) {
  const std::string m = Lower(assimp_message);
  std::string reason;
  const auto has = [&m](std::string_view s) { return m.find(s) != std::string::npos; };
  if (has("too small") || has("truncat") || has("unexpected end") || has("end of file") ||
      has("eof") || has("premature") || has("out of range") || has("overflow")) {
    reason = "file is truncated or corrupt";
  } else if (has("contains no faces") || has("no meshes")) {
    reason = "file contains no triangles";
  } else if (has("no suitable reader")) {
    reason = fmt::format("content is not a readable {} file", format);
  } else {
    reason = fmt::format("file is corrupt or not a valid {} file", format);
  }
  return fmt::format("{} (assimp: {})", reason, assimp_message.empty() ? "no message" : assimp_message);
}

/// Hash of a position's bit pattern; -0 has been normalised to +0 by the caller.
struct PositionHash {
  std::size_t operator()(const std::array<std::uint64_t, 3>& k) const noexcept {
    std::uint64_t h = 0x9E3779B97F4A7C15ull;
    for (const std::uint64_t w : k) {
      h ^= w + 0x9E3779B97F4A7C15ull + (h << 6) + (h >> 2);
    }
    return static_cast<std::size_t>(h ^ (h >> 31));
  }
};

/// Merges vertices with equal coordinates; triangles are re-indexed, order of first
/// occurrence kept (deterministic).
void WeldIdentical(Mesh& mesh) {
  std::unordered_map<std::array<std::uint64_t, 3>, int, PositionHash> index;
  index.reserve(mesh.vertices.size());
  std::vector<int> remap(mesh.vertices.size());
  std::vector<Eigen::Vector3d> welded;
  welded.reserve(mesh.vertices.size());
  for (std::size_t i = 0; i < mesh.vertices.size(); ++i) {
    const Eigen::Vector3d p = mesh.vertices[i] + Eigen::Vector3d::Zero();  // -0 -> +0
    const std::array<std::uint64_t, 3> key = {std::bit_cast<std::uint64_t>(p.x()),
                                              std::bit_cast<std::uint64_t>(p.y()),
                                              std::bit_cast<std::uint64_t>(p.z())};
    const auto [it, inserted] = index.try_emplace(key, static_cast<int>(welded.size()));
    if (inserted) welded.push_back(p);
    remap[i] = it->second;
  }
  for (auto& t : mesh.triangles) t = Mesh::Triangle(remap[t[0]], remap[t[1]], remap[t[2]]);
  mesh.vertices = std::move(welded);
}

Eigen::Matrix4d ToEigen(const aiMatrix4x4& m) {
  Eigen::Matrix4d out;
  out << m.a1, m.a2, m.a3, m.a4, m.b1, m.b2, m.b3, m.b4, m.c1, m.c2, m.c3, m.c4, m.d1, m.d2,
      m.d3, m.d4;
  return out;
}

/// Counts of what ConvertScene skipped, for the "no triangles" message.
struct SceneStats {
  long skipped_primitives = 0;  ///< points and lines
};

/// Appends every mesh instance below `node` with its world transform X_WN applied.
void AppendNode(const aiScene& scene, const aiNode& node, const Eigen::Matrix4d& X_WP,
                std::string_view name, Mesh& out, SceneStats& stats) {
  const Eigen::Matrix4d X_WN = X_WP * ToEigen(node.mTransformation);
  const Eigen::Matrix3d A = X_WN.topLeftCorner<3, 3>();
  const Eigen::Vector3d t = X_WN.topRightCorner<3, 1>();
  // A mirroring transform turns counter-clockwise faces clockwise; swap two corners so
  // that the stored orientation survives.
  const bool mirrored = A.determinant() < 0.0;
  if (node.mNumMeshes > 0 && node.mMeshes == nullptr) ThrowLoad(name, "file is corrupt (node without mesh list)");
  for (unsigned k = 0; k < node.mNumMeshes; ++k) {
    const unsigned mesh_index = node.mMeshes[k];
    if (mesh_index >= scene.mNumMeshes || scene.mMeshes[mesh_index] == nullptr) {
      ThrowLoad(name, fmt::format("file is corrupt (node references missing mesh {})", mesh_index));
    }
    const aiMesh& m = *scene.mMeshes[mesh_index];
    if (m.mNumVertices > 0 && m.mVertices == nullptr) {
      ThrowLoad(name, "file is corrupt (mesh without vertex positions)");
    }
    const long long offset = out.num_vertices();
    if (offset + m.mNumVertices > std::numeric_limits<int>::max()) {
      ThrowLoad(name, "file has too many vertices");
    }
    for (unsigned v = 0; v < m.mNumVertices; ++v) {
      const aiVector3D& p = m.mVertices[v];
      const Eigen::Vector3d q = A * Eigen::Vector3d(p.x, p.y, p.z) + t;
      out.vertices.push_back(q);
    }
    if (m.mNumFaces > 0 && m.mFaces == nullptr) ThrowLoad(name, "file is corrupt (mesh without faces)");
    for (unsigned f = 0; f < m.mNumFaces; ++f) {
      const aiFace& face = m.mFaces[f];
      if (face.mNumIndices < 3) {
        ++stats.skipped_primitives;
        continue;
      }
      if (face.mIndices == nullptr) ThrowLoad(name, fmt::format("file is corrupt (face {} without indices)", f));
      for (unsigned c = 0; c < face.mNumIndices; ++c) {
        if (face.mIndices[c] >= m.mNumVertices) {
          ThrowLoad(name, fmt::format("file is corrupt (face {} has vertex index {} >= {})", f,
                                      face.mIndices[c], m.mNumVertices));
        }
      }
      // Polygons are fanned from their first corner (as SOURCES.md counts them).
      for (unsigned c = 1; c + 1 < face.mNumIndices; ++c) {
        Mesh::Triangle tri(static_cast<int>(offset + face.mIndices[0]),
                           static_cast<int>(offset + face.mIndices[c]),
                           static_cast<int>(offset + face.mIndices[c + 1]));
        if (mirrored) std::swap(tri[1], tri[2]);
        out.triangles.push_back(tri);
      }
    }
  }
  for (unsigned c = 0; c < node.mNumChildren; ++c) {
    if (node.mChildren[c] != nullptr) AppendNode(scene, *node.mChildren[c], X_WN, name, out, stats);
  }
}

Mesh ConvertScene(const aiScene& scene, std::string_view name, const MeshLoadOptions& options) {
  Mesh mesh;
  SceneStats stats;
  if (scene.mRootNode != nullptr) {
    AppendNode(scene, *scene.mRootNode, Eigen::Matrix4d::Identity(), name, mesh, stats);
  }
  if (mesh.triangles.empty()) {
    ThrowLoad(name, stats.skipped_primitives > 0
                        ? fmt::format("file contains no triangles (only {} points/lines)",
                                      stats.skipped_primitives)
                        : std::string("file contains no triangles"));
  }
  if (options.scale != 1.0) mesh.Scale(options.scale);
  for (int v = 0; v < mesh.num_vertices(); ++v) {
    if (!mesh.vertices[v].allFinite()) {
      ThrowLoad(name, fmt::format("vertex {} has a non-finite coordinate ({}, {}, {})", v,
                                  mesh.vertices[v].x(), mesh.vertices[v].y(), mesh.vertices[v].z()));
    }
  }
  if (options.weld) WeldIdentical(mesh);
  return mesh;
}

void CheckOptions(const MeshLoadOptions& options) {
  IMAP_CHECK_ARG(std::isfinite(options.scale) && options.scale > 0.0,
                 fmt::format("MeshLoadOptions.scale must be finite and > 0, got {}", options.scale));
}

/// Bytes of a PLY file searched for the end of the header.
constexpr std::size_t kPlyHeaderLimit = 1 << 20;

/// Checks that `head` (the first bytes of a PLY file) holds a complete header. assimp 5.2's
/// PLY reader loops forever on a header cut short, so such input never reaches it.
void CheckPlyHeader(std::string_view head, std::string_view name) {
  if (head.substr(0, 3) != "ply" || head.size() < 4 || (head[3] != '\n' && head[3] != '\r')) {
    ThrowLoad(name, "file is corrupt or not a valid ply file (does not start with 'ply')");
  }
  const std::size_t end = head.find("end_header");
  if (end == std::string_view::npos || end + 10 >= head.size() ||
      (head[end + 10] != '\n' && head[end + 10] != '\r')) {
    ThrowLoad(name, "file is truncated or corrupt (PLY header has no end_header line)");
  }
}

// No post-processing at all. Faces are kept as stored: no JoinIdenticalVertices (we weld
// positions ourselves), no FindDegenerates, no FixInfacingNormals. No Triangulate: on
// the inconsistent scenes a corrupt file yields, assimp 5.2 (Debian builds keep ai_assert)
// aborts the process, so polygons are fanned in AppendNode. No ValidateDataStructure: it
// rejects a whole file for one empty mesh; AppendNode checks every pointer and index it
// follows instead.
constexpr unsigned kImportFlags = 0;

void ConfigureImporter(Assimp::Importer& importer) {
  // Robotics convention (ROS, URDF): keep COLLADA Z-up geometry as stored instead of
  // rotating it to assimp's Y-up. <unit meter=…> is still applied.
  importer.SetPropertyBool(AI_CONFIG_IMPORT_COLLADA_IGNORE_UP_DIRECTION, true);
}

const aiScene* RunImporter(Assimp::Importer& importer, std::string_view name,
                           std::string_view format, const auto& read) {
  const aiScene* scene = nullptr;
  try {
    scene = read();
  } catch (const std::exception& e) {
    ThrowLoad(name, DescribeAssimpError(format, e.what()));
  }
  if (scene == nullptr) ThrowLoad(name, DescribeAssimpError(format, importer.GetErrorString()));
  return scene;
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
  std::error_code ec;
  const fs::file_status status = fs::status(file, ec);
  if (!fs::exists(status)) ThrowLoad(name, "file does not exist");
  if (fs::is_directory(status)) ThrowLoad(name, "is a directory, not a mesh file");
  if (!fs::is_regular_file(status)) ThrowLoad(name, "is not a regular file");
  const std::string ext = Lower(file.extension().string());
  const std::string format = ext.empty() ? std::string() : ext.substr(1);
  if (!IsLoadFormat(format)) {
    ThrowLoad(name, fmt::format("unsupported extension '{}' (supported: .stl .obj .ply .off .dae "
                                ".gltf .glb)",
                                file.extension().string()));
  }
  const auto size = fs::file_size(file, ec);
  if (ec) ThrowLoad(name, fmt::format("cannot read file ({})", ec.message()));
  if (size == 0) ThrowLoad(name, "file is empty");
  {
    std::ifstream probe(file, std::ios::binary);
    if (!probe) ThrowLoad(name, "cannot open file for reading");
  }

  if (format == "ply") {
    std::string head(std::min<std::uintmax_t>(size, kPlyHeaderLimit), '\0');
    std::ifstream in(file, std::ios::binary);
    in.read(head.data(), static_cast<std::streamsize>(head.size()));
    head.resize(static_cast<std::size_t>(std::max<std::streamsize>(in.gcount(), 0)));
    CheckPlyHeader(head, name);
  }

  Assimp::Importer importer;
  ConfigureImporter(importer);
  const aiScene* scene = RunImporter(importer, name, format, [&] {
    return importer.ReadFile(file.string(), kImportFlags);
  });
  return ConvertScene(*scene, name, options);
}

Mesh LoadMeshFromMemory(const void* data, std::size_t size, std::string_view format,
                        const MeshLoadOptions& options) {
  CheckOptions(options);
  const std::string fmt_lower = Lower(format);
  const std::string name = fmt::format("<memory>.{}", fmt_lower);
  if (!IsLoadFormat(fmt_lower)) {
    ThrowLoad(name, fmt::format("unsupported format '{}' (supported: stl obj ply off dae gltf glb)",
                                format));
  }
  if (data == nullptr || size == 0) ThrowLoad(name, "buffer is empty");
  if (fmt_lower == "ply") {
    CheckPlyHeader(std::string_view(static_cast<const char*>(data), std::min(size, kPlyHeaderLimit)), name);
  }
  Assimp::Importer importer;
  ConfigureImporter(importer);
  const aiScene* scene = RunImporter(importer, name, fmt_lower, [&] {
    return importer.ReadFileFromMemory(data, size, kImportFlags, fmt_lower.c_str());
  });
  return ConvertScene(*scene, name, options);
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
