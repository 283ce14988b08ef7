#include "core/geometry/mesh_file.h"

#include <fmt/format.h>

#include <limits>
#include <system_error>

#include "core/common/check.h"
#include "core/common/confined_file.h"

namespace imap::geometry::mesh_parse {
namespace {

namespace fs = std::filesystem;

int HexValue(char c) {
  if (c >= '0' && c <= '9') return c - '0';
  if (c >= 'a' && c <= 'f') return c - 'a' + 10;
  if (c >= 'A' && c <= 'F') return c - 'A' + 10;
  return -1;
}

/// `uri` with its %XX escapes decoded.
std::string PercentDecode(std::string_view uri) {
  std::string decoded;
  for (std::size_t i = 0; i < uri.size(); ++i) {
    if (uri[i] == '%' && i + 2 < uri.size() && HexValue(uri[i + 1]) >= 0 && HexValue(uri[i + 2]) >= 0) {
      decoded.push_back(static_cast<char>(HexValue(uri[i + 1]) * 16 + HexValue(uri[i + 2])));
      i += 2;
    } else {
      decoded.push_back(uri[i]);
    }
  }
  return decoded;
}

}  // namespace

std::string ReadReferencedFile(const fs::path& mesh_file, const fs::path& root, std::string_view uri,
                               const std::string& field, bool read, std::uintmax_t max_bytes) {
  const std::string shown = uri.size() <= 200 ? std::string(uri) : std::string(uri.substr(0, 200)) + "...";
  const std::string decoded = PercentDecode(uri);
  if (decoded.empty() || decoded.find('\0') != std::string::npos || decoded.find('\\') != std::string::npos) {
    throw InvalidArgument(fmt::format("{}: \"{}\" is not a relative file reference", field, shown));
  }
  const std::size_t colon = decoded.find(':');
  if (colon != std::string::npos && decoded.find('/') > colon) {
    throw InvalidArgument(
        fmt::format("{}: \"{}\" names a uri scheme; only relative file references and data: uris are read",
                    field, shown));
  }
  if (decoded.front() == '/') {
    throw InvalidArgument(fmt::format("{}: \"{}\" is an absolute path; only paths relative to the mesh file are read",
                                      field, shown));
  }
  const fs::path base = mesh_file.parent_path().empty() ? fs::path(".") : mesh_file.parent_path();
  const fs::path target = base / decoded;
  if (!read) {
    std::error_code ec;
    if (!fs::exists(fs::symlink_status(target, ec)) || !fs::exists(target, ec)) return {};
    ConfineResolvedPath(root.empty() ? base : root, target, shown, field,
                        std::numeric_limits<std::uintmax_t>::max());
    return {};
  }
  const fs::path resolved = ConfineResolvedPath(root.empty() ? base : root, target, shown, field, max_bytes);
  return ReadRegularFile(resolved, field, max_bytes);
}

}  // namespace imap::geometry::mesh_parse
