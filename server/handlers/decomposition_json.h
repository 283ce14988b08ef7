#pragma once
/// @file
/// Wire <-> core for object decomposition (core/decomposition/decomposition.h), shared by
/// Decompose and by GraspPlan's "decomposition" parameter. The wire types and their strict
/// codecs are protocol/types/decompose.h; these convert them to and from the core's.

#include <Eigen/Geometry>
#include <array>
#include <nlohmann/json.hpp>
#include <string_view>

#include "core/decomposition/decomposition.h"
#include "protocol/types/decompose.h"

namespace imap::server::handlers {

/// The keys ParseDecompositionOptions reads; the caller refuses the others (with its own
/// keys added: Decompose's object, output, export; GraspPlan's strategy, try_whole_first).
using protocol::kDecompositionOptionNames;

/// The core's options for the wire options: the core's defaults where a member is absent
/// (method acd, lambda_mode relative).
decomposition::DecompositionOptions ToCore(const protocol::DecompositionOptions& options);

/// Options from the object at `field`: protocol::DecodeDecompositionOptions, then ToCore.
/// Throws protocol::ParamError naming the field.
decomposition::DecompositionOptions ParseDecompositionOptions(const nlohmann::json& obj, std::string_view field);

/// The result in the world frame (parts posed by X_WO): method, stop_reason, parts (with
/// `meshes`, each part's mesh in W), tree (cut planes and notches in W), stats (no
/// elapsed_ms) and, when the input was repaired, the repairs.
protocol::Decomposition ToWire(const decomposition::DecompositionResult& result, const Eigen::Isometry3d& X_WO,
                               bool meshes);

/// protocol::Encode(ToWire(result, X_WO, meshes)).
nlohmann::json DecompositionJson(const decomposition::DecompositionResult& result, const Eigen::Isometry3d& X_WO,
                                 bool meshes);

}  // namespace imap::server::handlers
