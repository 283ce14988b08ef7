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

/// Refuses (IoError) a COLLADA document whose declared counts assimp would trust past the
/// data: malformed markup, a count/stride/offset/set attribute that is not a plain number, an
/// array holding fewer values than its count, an accessor reading past its array.
/// LoadMeshWithAssimp runs it on every "dae".
void CheckColladaForAssimp(std::string_view xml, const ParseContext& ctx);

}  // namespace imap::geometry::mesh_parse
