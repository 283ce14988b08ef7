#include "core/geometry/mesh_assimp.h"

#include <assimp/IOSystem.hpp>
#include <assimp/MemoryIOWrapper.h>
#include <assimp/config.h>
#include <assimp/scene.h>
#include <fmt/format.h>

#include <algorithm>
#include <assimp/Importer.hpp>
#include <cctype>
#include <cstdint>
#include <string>

#include "core/common/rejected_texts.h"

namespace imap::geometry::mesh_parse {
namespace {

std::string Lower(std::string_view s) {
  std::string out(s);
  std::transform(out.begin(), out.end(), out.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return out;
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

/// An assimp file system holding one file, served from memory; any other name does not
/// exist, so assimp can read nothing else.
class SingleFileIoSystem : public Assimp::IOSystem {
 public:
  SingleFileIoSystem(std::string name, std::string_view bytes) : name_(std::move(name)), bytes_(bytes) {}

  bool Exists(const char* file) const override { return file != nullptr && name_ == file; }
  char getOsSeparator() const override { return '/'; }
  Assimp::IOStream* Open(const char* file, const char* mode) override {
    if (!Exists(file) || mode == nullptr || mode[0] != 'r') return nullptr;
    return new Assimp::MemoryIOStream(reinterpret_cast<const std::uint8_t*>(bytes_.data()), bytes_.size());
  }
  void Close(Assimp::IOStream* stream) override { delete stream; }

 private:
  std::string name_;
  std::string_view bytes_;
};

Eigen::Matrix4d ToEigen(const aiMatrix4x4& m) {
  Eigen::Matrix4d out;
  out << m.a1, m.a2, m.a3, m.a4, m.b1, m.b2, m.b3, m.b4, m.c1, m.c2, m.c3, m.c4, m.d1, m.d2,
      m.d3, m.d4;
  return out;
}

/// Appends every mesh instance below `node` with its world transform X_WN applied.
void AppendNode(const aiScene& scene, const aiNode& node, const Eigen::Matrix4d& X_WP, int depth,
                MeshBuilder& b) {
  const ParseContext& ctx = b.ctx();
  if (depth > 1000) Fail(ctx, "file is corrupt (node tree deeper than 1000)");
  const Eigen::Matrix4d X_WN = X_WP * ToEigen(node.mTransformation);
  const Eigen::Matrix3d A = X_WN.topLeftCorner<3, 3>();
  const Eigen::Vector3d t = X_WN.topRightCorner<3, 1>();
  // A mirroring transform turns counter-clockwise faces clockwise; swap two corners so
  // that the stored orientation survives.
  const bool mirrored = A.determinant() < 0.0;
  if (node.mNumMeshes > 0 && node.mMeshes == nullptr) Fail(ctx, "file is corrupt (node without mesh list)");
  std::vector<int> corners;
  for (unsigned k = 0; k < node.mNumMeshes; ++k) {
    const unsigned mesh_index = node.mMeshes[k];
    if (mesh_index >= scene.mNumMeshes || scene.mMeshes[mesh_index] == nullptr) {
      Fail(ctx, fmt::format("file is corrupt (node references missing mesh {})", mesh_index));
    }
    const aiMesh& m = *scene.mMeshes[mesh_index];
    if (m.mNumVertices > 0 && m.mVertices == nullptr) Fail(ctx, "file is corrupt (mesh without vertex positions)");
    b.ExpectVertices(m.mNumVertices, false);
    const int offset = b.num_vertices();
    for (unsigned v = 0; v < m.mNumVertices; ++v) {
      const aiVector3D& p = m.mVertices[v];
      b.AddVertex(A * Eigen::Vector3d(p.x, p.y, p.z) + t);
    }
    if (m.mNumFaces > 0 && m.mFaces == nullptr) Fail(ctx, "file is corrupt (mesh without faces)");
    for (unsigned f = 0; f < m.mNumFaces; ++f) {
      const aiFace& face = m.mFaces[f];
      if (face.mNumIndices < 3) {
        b.SkipPrimitive();
        continue;
      }
      if (face.mIndices == nullptr) Fail(ctx, fmt::format("file is corrupt (face {} without indices)", f));
      corners.clear();
      for (unsigned c = 0; c < face.mNumIndices; ++c) {
        if (face.mIndices[c] >= m.mNumVertices) {
          Fail(ctx, fmt::format("file is corrupt (face {} has vertex index {} >= {})", f, face.mIndices[c],
                                m.mNumVertices));
        }
        corners.push_back(offset + static_cast<int>(face.mIndices[c]));
      }
      b.AddPolygon(corners, mirrored);
    }
  }
  for (unsigned c = 0; c < node.mNumChildren; ++c) {
    if (node.mChildren[c] != nullptr) AppendNode(scene, *node.mChildren[c], X_WN, depth + 1, b);
  }
}

// No post-processing at all. Faces are kept as stored: no JoinIdenticalVertices (we weld
// positions ourselves), no FindDegenerates, no FixInfacingNormals. No Triangulate: on
// the inconsistent scenes a corrupt file yields, assimp 5.2 (Debian builds keep ai_assert)
// aborts the process, so polygons are fanned in AppendNode. No ValidateDataStructure: it
// rejects a whole file for one empty mesh; AppendNode checks every pointer and index it
// follows instead.
constexpr unsigned kImportFlags = 0;

/// Texts assimp rejected: it leaks what it parsed of them (core/common/rejected_texts.h).
RejectedTexts& Rejected() {
  static RejectedTexts rejected;
  return rejected;
}

}  // namespace

Mesh LoadMeshWithAssimp(std::string_view bytes, std::string_view format, const ParseContext& ctx) {
  const std::string fmt_lower = Lower(format);
  const std::string file = "mesh." + fmt_lower;
  if (fmt_lower == "dae") CheckColladaForAssimp(bytes, ctx);
  const std::uint64_t key = RejectedTexts::Key(bytes);
  if (Rejected().Contains(key)) Fail(ctx, "the " + fmt_lower + " importer rejected this file before");
  Assimp::Importer importer;
  // Robotics convention (ROS, URDF): keep COLLADA Z-up geometry as stored instead of
  // rotating it to assimp's Y-up. <unit meter=…> is still applied.
  importer.SetPropertyBool(AI_CONFIG_IMPORT_COLLADA_IGNORE_UP_DIRECTION, true);
  importer.SetIOHandler(new SingleFileIoSystem(file, bytes));  // the importer owns it
  const aiScene* scene = nullptr;
  try {
    scene = importer.ReadFile(file, kImportFlags);
  } catch (const std::exception& e) {
    Rejected().Add(key);
    Fail(ctx, DescribeAssimpError(fmt_lower, e.what()));
  }
  if (scene == nullptr) {
    Rejected().Add(key);
    Fail(ctx, DescribeAssimpError(fmt_lower, importer.GetErrorString()));
  }
  RawMesh raw;
  MeshBuilder b(ctx, raw);
  if (scene->mRootNode != nullptr) AppendNode(*scene, *scene->mRootNode, Eigen::Matrix4d::Identity(), 0, b);
  return FinishMesh(std::move(raw), ctx);
}

}  // namespace imap::geometry::mesh_parse
