#include "server/cache_health.h"

#include <spdlog/spdlog.h>

#include <system_error>

#include "core/common/atomic_file.h"

namespace imap::server {

void CacheHealth::Failed(const std::filesystem::path& dir, const std::string& reason) {
  std::lock_guard lock(mutex_);
  Folder& f = folders_[dir];
  f.dir = dir;
  if (f.writable) {
    spdlog::warn("cache folder {} is not writable: {}; caches there are rebuilt and not kept", dir.string(), reason);
  } else {
    spdlog::debug("cache folder {} is still not writable: {}", dir.string(), reason);
  }
  f.writable = false;
  f.reason = reason;
}

void CacheHealth::Succeeded(const std::filesystem::path& dir) {
  std::lock_guard lock(mutex_);
  Folder& f = folders_[dir];
  if (!f.writable) spdlog::info("cache folder {} is writable again", dir.string());
  f.dir = dir;
  f.writable = true;
  f.reason.clear();
}

bool CacheHealth::Probe(const std::filesystem::path& dir) {
  const std::filesystem::path probe = dir / ".imapd-write-probe";
  const std::string error = WriteFileAtomically(probe, "probe\n");
  if (!error.empty()) {
    Failed(dir, error);
    return false;
  }
  std::error_code ec;
  std::filesystem::remove(probe, ec);
  if (const int removed = RemoveStaleTempFiles(dir); removed > 0)
    spdlog::info("cache folder {}: removed {} temporaries left by writers that died", dir.string(), removed);
  Succeeded(dir);
  return true;
}

std::vector<CacheHealth::Folder> CacheHealth::folders() const {
  std::lock_guard lock(mutex_);
  std::vector<Folder> out;
  for (const auto& [dir, f] : folders_) out.push_back(f);
  return out;
}

bool CacheHealth::writable() const {
  std::lock_guard lock(mutex_);
  for (const auto& [dir, f] : folders_) {
    if (!f.writable) return false;
  }
  return true;
}

}  // namespace imap::server
