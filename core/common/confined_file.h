#pragma once
/// @file
/// Reading the files a scene, a robot sidecar or a URDF names, confined to a trusted root (the
/// models root, the scenes directory): the one place that decides whether a path written in a
/// document may be opened. A confined path resolves, symlinks included, to a regular file
/// inside the root and no larger than a limit; FIFOs, devices, directories and anything
/// outside the root are refused before a byte is read. Messages name the field and the path
/// as written, never the file's content.

#include <cstdint>
#include <filesystem>
#include <string>

namespace imap {

/// Largest scene, sidecar or URDF text read by default [bytes].
inline constexpr std::uintmax_t kMaxDocumentBytes = std::uintmax_t{16} << 20;
/// Largest mesh file a scene or URDF may name [bytes].
inline constexpr std::uintmax_t kMaxModelFileBytes = std::uintmax_t{512} << 20;

/// True when `path` is non-empty, relative, and has no ".." component (and no NUL byte).
bool IsPlainRelativePath(const std::string& path);

/// The canonical path of `spec`, a path relative to `root` as written in a document (field
/// `field`, e.g. "default.json: objects[3].mesh"). Throws imap::InvalidArgument naming the
/// field when `spec` is not a plain relative path (absolute, "..", empty), resolves outside
/// `root` through a link, or is not a regular file; imap::IoError when it does not exist, or is
/// larger than `max_bytes`.
std::filesystem::path ResolveConfinedFile(const std::filesystem::path& root, const std::string& spec,
                                          const std::string& field, std::uintmax_t max_bytes = kMaxModelFileBytes);

/// As ResolveConfinedFile for a path already joined to its base folder (a URDF's relative mesh
/// reference, a sidecar's "urdf"): `path` may hold ".." as long as its canonical form stays
/// inside `root`. `spec` is the reference as written, used in messages.
std::filesystem::path ConfineResolvedPath(const std::filesystem::path& root, const std::filesystem::path& path,
                                          const std::string& spec, const std::string& field,
                                          std::uintmax_t max_bytes = kMaxModelFileBytes);

/// The whole content of `file`, opened non-blocking and checked to be a regular file of at
/// most `max_bytes` on the open descriptor (no FIFO hang, no race with a swapped file).
/// Throws, naming `field` and the path, imap::InvalidArgument when it is not a regular file,
/// imap::IoError when it cannot be opened or read or is larger than `max_bytes`.
std::string ReadRegularFile(const std::filesystem::path& file, const std::string& field,
                            std::uintmax_t max_bytes = kMaxDocumentBytes);

}  // namespace imap
