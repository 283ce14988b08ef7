#include "core/common/atomic_file.h"

#include <fcntl.h>
#include <fmt/format.h>
#include <signal.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <cstring>
#include <system_error>

namespace imap {

namespace fs = std::filesystem;

namespace {

constexpr std::string_view kTempTag = ".tmp.";

std::atomic<void (*)(AtomicWriteStep)> g_hook{nullptr};

void Step(AtomicWriteStep step) {
  if (auto* hook = g_hook.load()) hook(step);
}

std::string Errno() { return std::strerror(errno); }

/// Writes all of `bytes` to `fd`, retrying short writes and EINTR.
bool WriteAll(int fd, std::string_view bytes) {
  std::size_t done = 0;
  while (done < bytes.size()) {
    const ssize_t n = ::write(fd, bytes.data() + done, bytes.size() - done);
    if (n < 0) {
      if (errno == EINTR) continue;
      return false;
    }
    if (n == 0) {
      errno = ENOSPC;
      return false;
    }
    done += static_cast<std::size_t>(n);
  }
  return true;
}

/// The pid in "<target>.tmp.<pid>.<n>", or -1.
long TempPid(const std::string& name) {
  const std::size_t tag = name.rfind(kTempTag);
  if (tag == std::string::npos || tag == 0) return -1;
  const std::string rest = name.substr(tag + kTempTag.size());
  const std::size_t dot = rest.find('.');
  if (dot == std::string::npos || dot == 0 || dot + 1 == rest.size()) return -1;
  for (std::size_t i = 0; i < rest.size(); ++i) {
    if (i != dot && (rest[i] < '0' || rest[i] > '9')) return -1;
  }
  if (dot > 9) return -1;
  return std::stol(rest.substr(0, dot));
}

/// True for "<target>.tmp<digits>", the temporaries of writers before WriteFileAtomically.
bool IsLegacyTempName(const std::string& name) {
  const std::size_t tag = name.rfind(".tmp");
  if (tag == std::string::npos || tag == 0 || tag + 4 == name.size()) return false;
  return std::all_of(name.begin() + static_cast<std::ptrdiff_t>(tag + 4), name.end(),
                     [](char c) { return c >= '0' && c <= '9'; });
}

}  // namespace

void SetAtomicWriteHookForTesting(void (*hook)(AtomicWriteStep)) { g_hook.store(hook); }

bool IsAtomicTempName(const std::string& name) { return TempPid(name) > 0; }

std::string WriteFileAtomically(const fs::path& file, std::string_view bytes) {
  const fs::path dir = file.parent_path().empty() ? fs::path(".") : file.parent_path();
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec) return fmt::format("cannot create the folder {}: {}", dir.string(), ec.message());
  static std::atomic<unsigned> counter{0};
  const fs::path tmp = file.string() + fmt::format("{}{}.{}", kTempTag, ::getpid(), counter.fetch_add(1));
  const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0644);
  if (fd < 0) return fmt::format("cannot create {}: {}", tmp.string(), Errno());
  Step(AtomicWriteStep::kCreated);
  std::string error;
  const std::size_t half = bytes.size() / 2;
  if (!WriteAll(fd, bytes.substr(0, half))) {
    error = fmt::format("cannot write {}: {}", tmp.string(), Errno());
  } else if (Step(AtomicWriteStep::kHalfWritten); !WriteAll(fd, bytes.substr(half))) {
    error = fmt::format("cannot write {}: {}", tmp.string(), Errno());
  } else if (Step(AtomicWriteStep::kWritten); ::fsync(fd) != 0) {
    error = fmt::format("cannot sync {}: {}", tmp.string(), Errno());
  }
  if (::close(fd) != 0 && error.empty()) error = fmt::format("cannot close {}: {}", tmp.string(), Errno());
  if (error.empty()) Step(AtomicWriteStep::kSynced);
  if (error.empty() && ::rename(tmp.c_str(), file.c_str()) != 0)
    error = fmt::format("cannot rename {} to {}: {}", tmp.string(), file.string(), Errno());
  if (!error.empty()) {
    ::unlink(tmp.c_str());
    return error;
  }
  Step(AtomicWriteStep::kRenamed);
  // The rename is durable once the folder is synced; a failure here loses only the cache.
  if (const int dfd = ::open(dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC); dfd >= 0) {
    ::fsync(dfd);
    ::close(dfd);
  }
  return {};
}

int RemoveStaleTempFiles(const fs::path& dir, std::chrono::seconds max_age) {
  std::error_code ec;
  fs::directory_iterator it(dir, ec);
  if (ec) return 0;
  int removed = 0;
  const auto now = fs::file_time_type::clock::now();
  for (; !ec && it != fs::directory_iterator(); it.increment(ec)) {
    const fs::directory_entry& entry = *it;
    std::error_code item_ec;
    const std::string name = entry.path().filename().string();
    const long pid = TempPid(name);
    const bool legacy = pid <= 0 && IsLegacyTempName(name);
    if ((pid <= 0 && !legacy) || entry.is_symlink(item_ec) || !entry.is_regular_file(item_ec)) continue;
    const bool dead = !legacy && ::kill(static_cast<pid_t>(pid), 0) != 0 && errno == ESRCH;
    const fs::file_time_type written = entry.last_write_time(item_ec);
    const bool old = !item_ec && now - written > max_age;
    if ((dead || old) && fs::remove(entry.path(), item_ec)) ++removed;
  }
  return removed;
}

}  // namespace imap
