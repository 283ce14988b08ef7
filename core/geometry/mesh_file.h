#pragma once
/// @file
/// Internal to the mesh loaders: reading a mesh file, and the files it references, safely.
/// Not part of the geometry API.

#include <cstdint>
#include <filesystem>
#include <string>
#include <string_view>

namespace imap::geometry::mesh_parse {

/// The bytes of a regular file, or why it cannot be read.
struct FileBytes {
  std::string bytes;
  std::string error;  ///< empty on success: "file does not exist", "is not a regular file", ...
  bool ok() const { return error.empty(); }
};

/// Reads all of `path` if it is a regular file of at most `max_bytes` bytes. The file is
/// opened with O_NONBLOCK (a FIFO or device neither blocks the open nor is read) and
/// checked with fstat on the opened descriptor, so what is checked is what is read.
FileBytes ReadRegularFile(const std::filesystem::path& path, std::uintmax_t max_bytes);

/// The path a relative uri reference (RFC 3986, percent-encoded, '/' separated) written in
/// `mesh_file` names, after checking that it stays inside `root` (empty: the mesh file's
/// directory) once symbolic links are resolved; on refusal `error` says why ("absolute
/// uri", "escapes the confinement root ...", "does not exist").
std::filesystem::path ResolveConfinedUri(const std::filesystem::path& mesh_file, const std::filesystem::path& root,
                                         std::string_view uri, std::string& error);

}  // namespace imap::geometry::mesh_parse
