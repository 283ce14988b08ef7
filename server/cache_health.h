#pragma once
/// @file
/// Whether imapd's cache folders (self-collision matrices, warm roadmaps) can be written, for
/// the log and Status. A cache that cannot be written is not an error -- every cache is an
/// optimisation and is rebuilt -- but an operator must learn of it: the first failure of a
/// folder is logged as a warning (later ones of the same folder at debug level, until a write
/// succeeds again) and Status shows {"cache": {"writable": false, "reason": ...}}.

#include <filesystem>
#include <map>
#include <mutex>
#include <string>
#include <vector>

namespace imap::server {

/// Write health of the cache folders. Thread-safe.
class CacheHealth {
 public:
  /// One folder as Status reports it.
  struct Folder {
    std::filesystem::path dir;
    bool writable = true;
    std::string reason;  ///< the last failure ("cannot create /c/roadmaps/x.tmp.1.0: Read-only file system")
  };

  /// Records that a write into `dir` failed for `reason`.
  void Failed(const std::filesystem::path& dir, const std::string& reason);
  /// Records that a write into `dir` succeeded.
  void Succeeded(const std::filesystem::path& dir);
  /// Writes and removes a probe file in `dir` (creating the folder), removes stale temporaries
  /// of dead writers there, and records the outcome. Returns true when writable.
  bool Probe(const std::filesystem::path& dir);

  /// Every folder seen so far, by path.
  std::vector<Folder> folders() const;
  /// True when no folder is known to be unwritable.
  bool writable() const;

 private:
  mutable std::mutex mutex_;
  std::map<std::filesystem::path, Folder> folders_;
};

}  // namespace imap::server
