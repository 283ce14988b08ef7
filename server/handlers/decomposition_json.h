#pragma once
/// @file
/// Wire <-> core for object decomposition (core/decomposition/decomposition.h), shared by
/// Decompose and by GraspPlan's "decomposition" parameter.

#include <Eigen/Geometry>
#include <array>
#include <nlohmann/json.hpp>
#include <string_view>

#include "core/decomposition/decomposition.h"

namespace imap::server::handlers {

/// The keys ParseDecompositionOptions reads; the caller refuses the others (with its own
/// keys added: Decompose's object, output, export; GraspPlan's strategy, try_whole_first).
inline constexpr std::array<std::string_view, 10> kDecompositionOptionNames = {
    "method", "lambda", "lambda_mode", "max_parts", "min_part_volume", "relative_min_volume",
    "fan_steps", "iad", "max_triangles", "repair"};

/// Options from the object at `field` (every key optional; defaults are the core's):
/// method "acd" | "iad" | "exact"; lambda, lambda_mode "relative" | "absolute", max_parts,
/// min_part_volume, relative_min_volume, fan_steps (ACD); iad {mode "per_axis" | "recursive",
/// axes, max_depth, max_parts}; max_triangles (exact); repair (bool).
/// Throws protocol::ParamError naming the field.
decomposition::DecompositionOptions ParseDecompositionOptions(const nlohmann::json& obj, std::string_view field);

/// The result in the world frame (parts posed by X_WO): method, stop_reason, parts (volume,
/// hull_volume, concavity, triangles, node, partition and, with `meshes`, vertices and
/// triangles), tree (parent, children, part, depth, volume, cut plane, section area, notch),
/// stats and, when the input was repaired, the repairs.
nlohmann::json DecompositionJson(const decomposition::DecompositionResult& result, const Eigen::Isometry3d& X_WO,
                                 bool meshes);

}  // namespace imap::server::handlers
