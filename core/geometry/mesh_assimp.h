#pragma once
/// @file
/// Internal to the mesh loaders: reading a mesh through assimp, for COLLADA (.dae) files
/// and as the reference the tests compare our own parsers with. Not part of the geometry API.

#include <string_view>

#include "core/geometry/mesh.h"
#include "core/geometry/mesh_parse.h"

namespace imap::geometry::mesh_parse {

/// Loads `bytes`, the contents of a mesh file of `format` (an extension without the dot),
/// with assimp and converts it like our parsers do (node transforms applied, polygons fanned
/// from their first corner, FinishMesh). assimp reads nothing but `bytes`: every other file
/// it asks for (a COLLADA reference, an OBJ's .mtl, a glTF buffer) is refused, so such
/// references are ignored or fail the load. Limits and stop token as in `ctx`.
/// Throws IoError as LoadMesh does; assimp's own message follows in parentheses.
Mesh LoadMeshWithAssimp(std::string_view bytes, std::string_view format, const ParseContext& ctx);

}  // namespace imap::geometry::mesh_parse
