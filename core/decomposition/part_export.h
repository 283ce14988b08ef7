#pragma once
/// @file
/// Writing the parts of a decomposition to files, one file per part, through
/// geometry::SaveMesh (OBJ, STL, PLY or GLB). All parts in one GLB file: parts_glb.h.

#include <filesystem>
#include <string>
#include <vector>

#include "core/decomposition/decomposition.h"
#include "core/geometry/mesh_io.h"

namespace imap::decomposition {

/// Writes part i of `result` to `directory`/`stem`_<i>.<ext> (i from 0, ext from
/// `format`) and returns the paths in part order. The directory must exist.
/// Throws InvalidArgument for an empty stem or one containing '/', imap::IoError when
/// the directory is missing or a file cannot be written.
std::vector<std::filesystem::path> ExportParts(const DecompositionResult& result,
                                               const std::filesystem::path& directory, const std::string& stem,
                                               geometry::MeshFormat format);

}  // namespace imap::decomposition
