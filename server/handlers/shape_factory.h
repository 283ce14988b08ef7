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

/// Most triangles a procedural shape may have unless the caller says otherwise (as
/// MeshLoadOptions::max_triangles for files).
inline constexpr long long kDefaultMaxShapeTriangles = 2'000'000;

/// Builds shape `name`; `field` is the spec's JSON path for error messages. Throws
/// ParamError for an unknown shape or parameter, a value of the wrong type or out of range,
/// or a shape of more than `max_triangles` triangles (counted from its params, before it is
/// built).
geometry::Mesh MakeShape(const std::string& name, const nlohmann::json& params, const std::string& field,
                         long long max_triangles = kDefaultMaxShapeTriangles);

/// The shape names MakeShape knows, sorted.
std::vector<std::string> ShapeNames();

}  // namespace imap::server
