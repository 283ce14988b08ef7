#pragma once
/// @file
/// Reading triangle meshes and writing them in a few exchange formats.
///
/// STL, OBJ, PLY, OFF and glTF 2.0 / GLB are read by our own bounds-checked parsers
/// (mesh_parse.h): every count a file declares is checked against the bytes present and
/// against the limits below before anything is allocated, so no input crashes, hangs or
/// exhausts memory. COLLADA (.dae) is read through assimp, from files only (assimp is not
/// hardened against hostile bytes; a models root is trusted), after a scan that refuses the
/// malformed counts known to crash it; assimp is given the file's bytes and nothing else:
/// every other file it asks for is refused (mesh_assimp.h).
///
/// Loading flattens the scene graph (every node transform is applied), merges all
/// meshes of a scene into one Mesh, fans polygons into triangles from their first corner and,
/// by default, welds vertices with identical coordinates, so UV/normal seams and
/// STL triangle soups become shared vertices. Faces are kept as stored: degenerate
/// or inside-out faces are not removed or flipped, so that ValidateMesh (validation.h)
/// can report them and RepairMesh (repair.h) fix them on request.
///
/// Coordinates are read as float32, as the formats store them (text formats are rounded to
/// the nearest float32), then widened to double.
///
/// Every failure throws imap::IoError with a message naming the file and the reason
/// ("cannot load 'NAME': reason").

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <string_view>

#include "core/common/confined_file.h"
#include "core/common/stop_token.h"
#include "core/geometry/mesh.h"

namespace imap::geometry {

/// How LoadMesh turns a file into a Mesh.
struct MeshLoadOptions {
  /// Factor applied to every coordinate after node transforms (e.g. 0.001 for a file in
  /// millimetres). Must be finite and > 0.
  double scale = 1.0;
  /// Merge vertices whose coordinates are equal (after transform and scale; -0 equals +0).
  bool weld = true;
  /// Directory every file a mesh file references (glTF buffers and images) must lie in,
  /// after resolving symbolic links; empty means the mesh file's own directory. Referenced
  /// files are resolved relative to the mesh file's directory. The mesh file itself is not
  /// checked against it (confining that path is the caller's job). Unused by
  /// LoadMeshFromMemory, whose data may reference nothing outside itself.
  std::filesystem::path confine_root{};
  /// Largest mesh file or buffer, and largest total of a file and the files it references,
  /// that is read [bytes].
  std::uintmax_t max_file_bytes = kMaxModelFileBytes;
  /// Most triangles the result may have, counted after polygons are fanned and glTF node
  /// instances expanded. Declared face counts above it are refused before reading them.
  long long max_triangles = 2'000'000;
  /// Most vertices a file may store (OBJ `v` lines, PLY/OFF vertex counts, glTF POSITION
  /// counts summed over node instances); STL stores none, its corners are bounded by
  /// max_triangles.
  long long max_vertices = 2'000'000;
  /// Polled while parsing (about every 64k elements); when it fires the load throws
  /// imap::IoError whose reason starts with "stopped". Not owned; null means never stop.
  const StopToken* stop = nullptr;
};

/// Loads the mesh in `file`, format from its extension (case-insensitive): .stl (ascii and
/// binary), .obj, .ply (ascii and binary), .off, .dae, .gltf, .glb.
/// Vertices are in the file's frame times `options.scale` [file units * scale]; only
/// vertices some triangle uses are kept.
/// Only a regular file is read (a FIFO or device is refused without blocking), whole, up to
/// `options.max_file_bytes`. A glTF's external buffers are read under the same rules and must
/// lie inside `options.confine_root`; its image uris are checked the same way but never read
/// (an image file that does not exist is ignored).
/// An OBJ's `mtllib` is never opened.
/// Throws imap::IoError naming the file when it is missing, a directory, not a regular
/// file, empty, too big, of an unsupported extension, unreadable or corrupt, over a limit,
/// references a file outside the root, has no triangles, has non-finite coordinates, or the
/// stop token fired; imap::InvalidArgument for bad options.
Mesh LoadMesh(const std::filesystem::path& file, const MeshLoadOptions& options = {});

/// Loads a mesh from `size` bytes at `data`; `format` is the file extension without the dot
/// ("stl", "obj", "ply", "off", "gltf", "glb"; case-insensitive), at most
/// `options.max_file_bytes`. Nothing outside the data is read: a glTF buffer or image whose
/// uri is not a `data:` URI is refused (IoError naming the uri), an OBJ's `mtllib` is
/// ignored. COLLADA ("dae") is refused: assimp reads it, and it is loaded only from files
/// under a trusted root. Errors as LoadMesh, the message naming "<memory>.<format>".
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
