#include "server/handlers/object_resolver.h"

#include <filesystem>
#include <system_error>

#include "core/common/check.h"
#include "core/geometry/mesh_io.h"
#include "core/scene/collision_checker.h"
#include "core/scene/scene_model.h"
#include "protocol/error_codes.h"
#include "protocol/params.h"
#include "server/handlers/shape_factory.h"
#include "server/rpc_error.h"
#include "server/server_state.h"

namespace imap::server {

namespace fs = std::filesystem;
using protocol::ObjectSpec;

Eigen::Isometry3d ToIsometry(const protocol::Pose& pose) {
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  const auto& q = pose.orientation;
  X.linear() = Eigen::Quaterniond(q.w, q.x, q.y, q.z).normalized().toRotationMatrix();
  X.translation() = Eigen::Vector3d(pose.position[0], pose.position[1], pose.position[2]);
  return X;
}

namespace {

// models_root / relative, refusing anything that resolves outside the root (symlinks
// included). The syntax (no "..", not absolute) was checked by the protocol parser.
fs::path ResolveModelPath(const fs::path& root, const std::string& relative, const std::string& field) {
  std::error_code ec;
  const fs::path canonical_root = fs::canonical(root, ec);
  if (ec) throw RpcError(protocol::kNotFound, "the models root " + root.string() + " does not exist");
  const fs::path candidate = canonical_root / relative;
  if (!fs::exists(candidate, ec))
    throw RpcError(protocol::kNotFound, field + ": no file \"" + relative + "\" under the models root",
                   nlohmann::json{{"file", relative}});
  const fs::path resolved = fs::canonical(candidate, ec);
  if (ec) throw RpcError(protocol::kNotFound, field + ": cannot resolve \"" + relative + "\": " + ec.message());
  const auto [root_end, unused] = std::mismatch(canonical_root.begin(), canonical_root.end(), resolved.begin(),
                                                resolved.end());
  if (root_end != canonical_root.end())
    protocol::ThrowParamError(field, "must stay inside the models root (it resolves outside through a link)",
                              relative);
  if (!fs::is_regular_file(resolved, ec))
    protocol::ThrowParamError(field, "must name a regular file", relative);
  return resolved;
}

geometry::Mesh FromWire(const protocol::MeshData& data) {
  geometry::Mesh mesh;
  mesh.vertices.reserve(data.vertices.size());
  for (const auto& v : data.vertices) mesh.vertices.emplace_back(v[0], v[1], v[2]);
  mesh.triangles.reserve(data.triangles.size());
  for (const auto& t : data.triangles) mesh.triangles.emplace_back(t[0], t[1], t[2]);
  return mesh;
}

// Refuses an object with a vertex outside the working range once scaled and posed (non-finite
// included): float ray casting and collision checking are meaningless out there. An inline
// mesh names the vertex by its index in the request.
void CheckWorkingRange(const geometry::Mesh& mesh_W, const ObjectSpec& spec, const std::string& field) {
  for (std::size_t i = 0; i < mesh_W.vertices.size(); ++i) {
    const Eigen::Vector3d& v = mesh_W.vertices[i];
    if ((v.array().abs() <= protocol::kMaxCoordinate).all()) continue;
    const std::string where = spec.kind == ObjectSpec::Kind::kMesh
                                  ? protocol::IndexField(protocol::JoinField(field, "mesh.vertices"), i)
                                  : field + " vertex " + std::to_string(i);
    protocol::ThrowParamError(where,
                              "must be within |x|, |y|, |z| <= " + nlohmann::json(protocol::kMaxCoordinate).dump() +
                                  " m after scale and pose (the working range)",
                              nlohmann::json::array({v.x(), v.y(), v.z()}));
  }
}

}  // namespace

ResolvedObject ResolveObject(const ObjectSpec& spec, const ServerState& state, const std::string& field,
                             const StopToken* stop) {
  ResolvedObject out;
  geometry::MeshLoadOptions load;
  load.scale = spec.scale;
  load.stop = stop;
  load.max_triangles = state.config().max_mesh_triangles;
  load.max_vertices = state.config().max_mesh_vertices;
  bool scaled = false;
  switch (spec.kind) {
    case ObjectSpec::Kind::kSceneObject: {
      const auto scene = state.scene();
      const std::optional<int> index = scene ? scene->model->FindObject(spec.name) : std::nullopt;
      if (!index)
        throw RpcError(protocol::kNotFound,
                       field + ".scene_object: no object \"" + spec.name + "\" in the loaded scene" +
                           (scene ? " '" + scene->name + "'" : " (no scene is loaded)"),
                       nlohmann::json{{"scene_object", spec.name}});
      const scene::Body& body = scene->model->objects()[*index];
      out.mesh_W = *body.mesh;  // in the body frame B
      // Its pose in the scene's current world (edits applied), unless the spec gives one.
      out.X_WO = scene->world ? scene::CalcObjectPose(*scene->model, *scene->world, *index) : body.X_WB;
      out.source = "scene_object:" + spec.name;
      if (spec.scale != 1.0) out.mesh_W.Scale(spec.scale);
      if (spec.pose) out.X_WO = ToIsometry(*spec.pose);
      out.mesh_W.Transform(out.X_WO);
      CheckWorkingRange(out.mesh_W, spec, field);
      return out;
    }
    case ObjectSpec::Kind::kFile: {
      const fs::path path = ResolveModelPath(state.config().models_root, spec.file, field + ".file");
      load.confine_root = state.config().models_root;  // for the files a glTF references
      try {
        out.mesh_W = geometry::LoadMesh(path, load);
      } catch (const IoError&) {
        if (stop != nullptr) ThrowIfStopped(*stop);  // a stopped load answers as stopped
        throw;
      }
      out.source = "file:" + spec.file;
      scaled = true;
      break;
    }
    case ObjectSpec::Kind::kMesh:
      out.mesh_W = FromWire(spec.mesh);
      out.source = "mesh";
      break;
    case ObjectSpec::Kind::kData:
      try {
        out.mesh_W = geometry::LoadMeshFromMemory(spec.data.data(), spec.data.size(), spec.format, load);
      } catch (const IoError&) {
        if (stop != nullptr) ThrowIfStopped(*stop);
        throw;
      }
      out.source = "data:" + spec.format;
      scaled = true;
      break;
    case ObjectSpec::Kind::kShape:
      out.mesh_W = MakeShape(spec.shape, spec.shape_params, field, state.config().max_mesh_triangles);
      out.source = "shape:" + spec.shape;
      break;
  }
  if (!scaled && spec.scale != 1.0) out.mesh_W.Scale(spec.scale);
  if (spec.pose) {
    out.X_WO = ToIsometry(*spec.pose);
    out.mesh_W.Transform(out.X_WO);
  }
  CheckWorkingRange(out.mesh_W, spec, field);
  return out;
}

}  // namespace imap::server
