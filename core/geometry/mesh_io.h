#pragma once
/// @file
/// Reading triangle meshes through assimp and writing them in a few exchange formats.
///
/// Loading flattens the scene graph (every node transform is applied), merges all
/// meshes of a scene into one Mesh, fans polygons into triangles from their first corner and,
/// by default, welds vertices with identical coordinates, so UV/normal seams and
/// STL triangle soups become shared vertices. Faces are kept as stored: degenerate
/// or inside-out faces are not removed or flipped, so that ValidateMesh (validation.h)
/// can report them and RepairMesh (repair.h) fix them on request.
///
/// Every failure throws imap::IoError with a message naming the file and the reason.

#include <cstddef>
#include <filesystem>
#include <optional>
#include <string>
#include <string_view>

#include "core/geometry/mesh.h"

namespace imap::geometry {

/// How LoadMesh turns a file into a Mesh.
struct MeshLoadOptions {
  /// Factor applied to every coordinate after node transforms (e.g. 0.001 for a file in
  /// millimetres). Must be finite and > 0.
  double scale = 1.0;
  /// Merge vertices whose coordinates are equal (after transform and scale; -0 equals +0).
  bool weld = true;
};

/// Loads the mesh in `file`, format from its extension (case-insensitive): .stl (ascii and
/// binary), .obj, .ply (ascii and binary), .off, .dae, .gltf, .glb.
/// Vertices are in the file's frame times `options.scale` [file units * scale].
/// Throws imap::IoError naming the file when it is missing, a directory, empty, of an
/// unsupported extension, unreadable or corrupt, has no triangles, or has non-finite
/// coordinates; imap::InvalidArgument for a bad `options.scale`.
Mesh LoadMesh(const std::filesystem::path& file, const MeshLoadOptions& options = {});

/// Loads a mesh from `size` bytes at `data`; `format` is the file extension without the dot
/// ("stl", "obj", "ply", "off", "dae", "gltf", "glb"). Files that reference other files (an
/// OBJ's .mtl, a glTF's external .bin) cannot be resolved from memory; glTF buffers must
/// be embedded. Errors as LoadMesh, the message naming "<memory>.<format>".
Mesh LoadMeshFromMemory(const void* data, std::size_t size, std::string_view format,
                        const MeshLoadOptions& options = {});

/// Formats SaveMesh can write. STL and PLY are written binary (little endian).
enum class MeshFormat { kObj, kStl, kPly, kGlb };

/// Format for a file name's extension (.obj, .stl, .ply, .glb; case-insensitive), or
/// nullopt for any other.
std::optional<MeshFormat> MeshFormatFromExtension(const std::filesystem::path& file);

/// Writes `mesh` to `file` in `format`, or in the format of the file's extension when
/// `format` is empty. Coordinates are written as float32 for STL, PLY and GLB and with 17
/// significant digits for OBJ. Throws imap::IoError when the extension is not a writable
/// format or the file cannot be written; imap::InvalidArgument when a triangle index is out
/// of range.
void SaveMesh(const Mesh& mesh, const std::filesystem::path& file,
              std::optional<MeshFormat> format = {});

/// The bytes SaveMesh would write for `mesh` in `format`.
std::string SaveMeshToMemory(const Mesh& mesh, MeshFormat format);

}  // namespace imap::geometry
