#pragma once
/// @file
/// All parts of a decomposition in ONE glTF 2.0 binary file (Khronos glTF 2.0,
/// "GLB File Format Specification"): one node and one mesh per part, both named
/// part_<i> (i = index into DecompositionResult::parts), so a viewer shows and can
/// hide the parts one by one. Coordinates are float32 in the frame of the input [m]
/// (glTF's unit is the metre; no axis conversion), indices uint32.

#include <filesystem>
#include <string>

#include "core/decomposition/decomposition.h"

namespace imap::decomposition {

/// The GLB bytes of all parts of `result` (see the file comment).
/// Throws InvalidArgument when `result` has no parts, a part has no triangles, a
/// triangle index is out of range or a vertex is not finite (naming the part).
std::string ExportPartsGlbToMemory(const DecompositionResult& result);

/// Writes ExportPartsGlbToMemory(result) to `file` (any extension; .glb is usual).
/// Throws as ExportPartsGlbToMemory, and imap::IoError naming the file when it
/// cannot be written.
void ExportPartsGlb(const DecompositionResult& result, const std::filesystem::path& file);

}  // namespace imap::decomposition
