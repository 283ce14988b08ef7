#pragma once
/// @file
/// Internal to the mesh loaders: reading the files a mesh file references (glTF buffers and
/// images) under the confinement rules of core/common/confined_file.h. Not part of the
/// geometry API.

#include <cstdint>
#include <filesystem>
#include <string>
#include <string_view>

namespace imap::geometry::mesh_parse {

/// The bytes of the file that `uri`, a relative uri reference (RFC 3986, percent-encoded,
/// '/' separated) written in `mesh_file`, names; resolved against the mesh file's directory.
/// It must resolve, symbolic links included, to a regular file of at most `max_bytes` inside
/// `root` (empty: the mesh file's directory); read with imap::ReadRegularFile (non-blocking,
/// checked on the open descriptor). When `read` is false the file is only checked and ""
/// returned, and a reference to a file that does not exist is accepted (nothing is read).
/// Throws imap::IoError or imap::InvalidArgument whose message starts with `field` when the
/// uri names a scheme, is absolute, escapes `root`, is not a regular file, is too large or
/// (when `read`) does not exist or cannot be read.
std::string ReadReferencedFile(const std::filesystem::path& mesh_file, const std::filesystem::path& root,
                               std::string_view uri, const std::string& field, bool read,
                               std::uintmax_t max_bytes);

}  // namespace imap::geometry::mesh_parse
