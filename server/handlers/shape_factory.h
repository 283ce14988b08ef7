#pragma once
/// @file
/// {"shape": NAME, "params": {...}} -> a procedural mesh (core/geometry/shapes.h). Every
/// parameter is optional with the shapes.h default; unknown names are refused, and sizes
/// are capped so that one request cannot ask for an unbounded mesh.

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "core/geometry/mesh.h"

namespace imap::server {

/// Builds shape `name`; `field` is the spec's JSON path for error messages. Throws
/// ParamError for an unknown shape or parameter, a value of the wrong type or out of range.
geometry::Mesh MakeShape(const std::string& name, const nlohmann::json& params, const std::string& field);

/// The shape names MakeShape knows, sorted.
std::vector<std::string> ShapeNames();

}  // namespace imap::server
