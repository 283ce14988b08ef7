#pragma once
/// @file
/// Wire object spec -> core mesh, shared by every method that takes an object
/// (Inspect now; GraspPlan, Decompose later). The result is in the world frame W: the
/// spec's scale is applied first, then its pose X_WO.

#include <Eigen/Geometry>
#include <nlohmann/json.hpp>
#include <string>

#include "core/common/stop_token.h"
#include "core/geometry/mesh.h"
#include "protocol/wire_types.h"

namespace imap::server {

class ServerState;

/// A resolved object.
struct ResolvedObject {
  geometry::Mesh mesh_W;                             ///< vertices in the world frame [m]
  Eigen::Isometry3d X_WO = Eigen::Isometry3d::Identity();  ///< the object's pose
  std::string source;                                ///< e.g. "file:objects/mug.stl", "shape:mug"
};

/// Resolves `spec` (parsed at `field`). Throws RpcError kNotFound for an unknown scene
/// object or a missing file, ParamError for a path escaping the models root or bad shape
/// params, IoError for an unreadable mesh. A mesh being loaded polls `stop` (when not null)
/// and ends with the RpcError of ThrowIfStopped once it fires.
ResolvedObject ResolveObject(const protocol::ObjectSpec& spec, const ServerState& state, const std::string& field,
                             const StopToken* stop = nullptr);

/// X_WO from a wire pose.
Eigen::Isometry3d ToIsometry(const protocol::Pose& pose);

}  // namespace imap::server
