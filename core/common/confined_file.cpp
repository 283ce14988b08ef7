#include "core/common/confined_file.h"

#include <fcntl.h>
#include <fmt/format.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <system_error>

#include "core/common/check.h"

namespace imap {

namespace fs = std::filesystem;

namespace {

/// An open descriptor, closed on scope exit.
class Fd {
 public:
  explicit Fd(int fd) : fd_(fd) {}
  ~Fd() {
    if (fd_ >= 0) ::close(fd_);
  }
  Fd(const Fd&) = delete;
  Fd& operator=(const Fd&) = delete;
  int get() const { return fd_; }

 private:
  int fd_;
};

/// Opens `file` for reading without blocking on a FIFO; fails (errno set) when it cannot.
int OpenNonBlocking(const fs::path& file) { return ::open(file.c_str(), O_RDONLY | O_NONBLOCK | O_CLOEXEC | O_NOCTTY); }

/// Checks on the open descriptor that it is a regular file of at most `max_bytes`.
std::uintmax_t CheckRegular(int fd, const std::string& field, const std::string& spec, std::uintmax_t max_bytes) {
  struct stat st {};
  if (::fstat(fd, &st) != 0) throw IoError(fmt::format("{}: cannot stat \"{}\": {}", field, spec, std::strerror(errno)));
  if (!S_ISREG(st.st_mode)) throw InvalidArgument(fmt::format("{}: \"{}\" must name a regular file", field, spec));
  const auto size = static_cast<std::uintmax_t>(st.st_size);
  if (size > max_bytes)
    throw IoError(fmt::format("{}: \"{}\" is {} bytes, more than the limit of {}", field, spec, size, max_bytes));
  return size;
}

/// True when the canonical `path` is `root` or lies below it (both canonical).
bool IsInside(const fs::path& root, const fs::path& path) {
  const auto [root_end, unused] = std::mismatch(root.begin(), root.end(), path.begin(), path.end());
  return root_end == root.end();
}

std::string OutsideMessage(const std::string& field, const std::string& spec) {
  return fmt::format("{}: \"{}\" resolves outside its root folder (through \"..\" or a link)", field, spec);
}

}  // namespace

bool IsPlainRelativePath(const std::string& path) {
  if (path.empty() || path.find('\0') != std::string::npos) return false;
  const fs::path p(path);
  if (p.is_absolute() || p.has_root_name() || p.has_root_directory()) return false;
  return std::none_of(p.begin(), p.end(), [](const fs::path& part) { return part == ".."; });
}

fs::path ConfineResolvedPath(const fs::path& root, const fs::path& path, const std::string& spec,
                             const std::string& field, std::uintmax_t max_bytes) {
  std::error_code ec;
  const fs::path canonical_root = fs::canonical(root, ec);
  if (ec) throw IoError(fmt::format("{}: the root folder of \"{}\" does not exist", field, spec));
  // Containment is decided before existence, so that a refused path tells nothing about the
  // files outside the root (weakly_canonical follows the links of the part that exists).
  const fs::path weak = fs::weakly_canonical(path, ec);
  if (ec || !IsInside(canonical_root, weak)) throw InvalidArgument(OutsideMessage(field, spec));
  const fs::path resolved = fs::canonical(path, ec);
  if (ec) throw IoError(fmt::format("{}: no file \"{}\"", field, spec));
  if (!IsInside(canonical_root, resolved)) throw InvalidArgument(OutsideMessage(field, spec));
  const Fd fd(OpenNonBlocking(resolved));
  if (fd.get() < 0) throw IoError(fmt::format("{}: cannot open \"{}\": {}", field, spec, std::strerror(errno)));
  CheckRegular(fd.get(), field, spec, max_bytes);
  return resolved;
}

fs::path ResolveConfinedFile(const fs::path& root, const std::string& spec, const std::string& field,
                             std::uintmax_t max_bytes) {
  if (!IsPlainRelativePath(spec))
    throw InvalidArgument(
        fmt::format("{}: \"{}\" must be a relative path inside its root folder (no absolute path, no \"..\")", field,
                    spec));
  return ConfineResolvedPath(root, root / spec, spec, field, max_bytes);
}

std::string ReadRegularFile(const fs::path& file, const std::string& field, std::uintmax_t max_bytes) {
  const std::string spec = file.string();
  const Fd fd(OpenNonBlocking(file));
  if (fd.get() < 0) throw IoError(fmt::format("{}: cannot open \"{}\": {}", field, spec, std::strerror(errno)));
  const std::uintmax_t size = CheckRegular(fd.get(), field, spec, max_bytes);
  std::string out;
  out.reserve(static_cast<std::size_t>(size));
  char buffer[1 << 16];
  for (;;) {
    const ssize_t n = ::read(fd.get(), buffer, sizeof buffer);
    if (n < 0) {
      if (errno == EINTR) continue;
      throw IoError(fmt::format("{}: cannot read \"{}\": {}", field, spec, std::strerror(errno)));
    }
    if (n == 0) break;
    out.append(buffer, static_cast<std::size_t>(n));
    if (out.size() > max_bytes)
      throw IoError(fmt::format("{}: \"{}\" is more than the limit of {} bytes", field, spec, max_bytes));
  }
  return out;
}

}  // namespace imap
