#include "core/geometry/mesh_file.h"

#include <fcntl.h>
#include <fmt/format.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <system_error>

namespace imap::geometry::mesh_parse {
namespace {

namespace fs = std::filesystem;

/// Closes a descriptor on scope exit.
struct Fd {
  int fd;
  ~Fd() {
    if (fd >= 0) ::close(fd);
  }
};

int HexValue(char c) {
  if (c >= '0' && c <= '9') return c - '0';
  if (c >= 'a' && c <= 'f') return c - 'a' + 10;
  if (c >= 'A' && c <= 'F') return c - 'A' + 10;
  return -1;
}

/// True when `p` equals `root` or lies below it (both canonical).
bool IsInside(const fs::path& p, const fs::path& root) {
  auto r = root.begin();
  auto q = p.begin();
  for (; r != root.end(); ++r, ++q) {
    if (r->empty()) continue;  // a trailing separator
    if (q == p.end() || *q != *r) return false;
  }
  return true;
}

}  // namespace

FileBytes ReadRegularFile(const fs::path& path, std::uintmax_t max_bytes) {
  FileBytes out;
  const Fd fd{::open(path.c_str(), O_RDONLY | O_NONBLOCK | O_CLOEXEC | O_NOCTTY)};
  if (fd.fd < 0) {
    const int e = errno;
    out.error = e == ENOENT || e == ENOTDIR ? "file does not exist"
                                            : fmt::format("cannot open file for reading ({})", std::strerror(e));
    return out;
  }
  struct stat st {};
  if (::fstat(fd.fd, &st) != 0) {
    out.error = fmt::format("cannot read file ({})", std::strerror(errno));
    return out;
  }
  if (S_ISDIR(st.st_mode)) {
    out.error = "is a directory, not a mesh file";
    return out;
  }
  if (!S_ISREG(st.st_mode)) {
    out.error = "is not a regular file";
    return out;
  }
  const auto size = static_cast<std::uintmax_t>(st.st_size);
  if (size > max_bytes) {
    out.error = fmt::format("file has {} bytes, more than the limit of {} (MeshLoadOptions::max_file_bytes)", size,
                            max_bytes);
    return out;
  }
  out.bytes.resize(static_cast<std::size_t>(size));
  std::size_t got = 0;
  while (got < out.bytes.size()) {
    const ssize_t n = ::read(fd.fd, out.bytes.data() + got, out.bytes.size() - got);
    if (n < 0 && errno == EINTR) continue;
    if (n < 0) {
      out.error = fmt::format("cannot read file ({})", std::strerror(errno));
      return out;
    }
    if (n == 0) break;  // shrank while reading: keep what is there
    got += static_cast<std::size_t>(n);
  }
  out.bytes.resize(got);
  return out;
}

fs::path ResolveConfinedUri(const fs::path& mesh_file, const fs::path& root, std::string_view uri,
                            std::string& error) {
  error.clear();
  std::string decoded;
  for (std::size_t i = 0; i < uri.size(); ++i) {
    if (uri[i] == '%' && i + 2 < uri.size() && HexValue(uri[i + 1]) >= 0 && HexValue(uri[i + 2]) >= 0) {
      decoded.push_back(static_cast<char>(HexValue(uri[i + 1]) * 16 + HexValue(uri[i + 2])));
      i += 2;
    } else {
      decoded.push_back(uri[i]);
    }
  }
  if (decoded.empty() || decoded.find('\0') != std::string::npos || decoded.find('\\') != std::string::npos) {
    error = "is not a relative file reference";
    return {};
  }
  const std::size_t colon = decoded.find(':');
  if (colon != std::string::npos && decoded.find('/') > colon) {
    error = "names a uri scheme; only relative file references and data: uris are read";
    return {};
  }
  if (decoded.front() == '/') {
    error = "is an absolute path; only paths relative to the mesh file are read";
    return {};
  }
  std::error_code ec;
  const fs::path base = mesh_file.parent_path().empty() ? fs::path(".") : mesh_file.parent_path();
  const fs::path confine = fs::canonical(root.empty() ? base : root, ec);
  if (ec) {
    error = fmt::format("cannot be checked: the confinement root '{}' cannot be resolved ({})",
                        (root.empty() ? base : root).string(), ec.message());
    return {};
  }
  const fs::path target = fs::canonical(base / decoded, ec);
  if (ec) {
    error = "does not exist";
    return {};
  }
  if (!IsInside(target, confine)) {
    error = fmt::format("escapes the confinement root '{}'", confine.string());
    return {};
  }
  return target;
}

}  // namespace imap::geometry::mesh_parse
