#pragma once
/// @file
/// Crash-safe replacement of a cache file: readers see either the old file or the whole new
/// one, never a part, whatever happens to the writer (kill -9, a full disk, an unwritable
/// folder). The new content goes to "<file>.tmp.<pid>.<n>" in the same folder; every write,
/// the fsync and the close are checked before the rename, and the folder is synced after it.
/// A temporary left by a writer that died is removed by RemoveStaleTempFiles.

#include <chrono>
#include <filesystem>
#include <string>
#include <string_view>

namespace imap {

/// Writes `bytes` to `file` atomically, creating its folder if needed. Returns an empty
/// string on success, otherwise the reason, naming the file ("cannot create the folder
/// /x/y: Not a directory"); on failure `file` is unchanged and no temporary is left behind.
std::string WriteFileAtomically(const std::filesystem::path& file, std::string_view bytes);

/// The moments of WriteFileAtomically at which a fault-injection test may stop the writer:
/// the temporary created (empty), half the bytes written, all written, synced and closed,
/// renamed into place (before the folder is synced).
enum class AtomicWriteStep { kCreated, kHalfWritten, kWritten, kSynced, kRenamed };

/// Test hook called at every AtomicWriteStep of every WriteFileAtomically in this process
/// (tests kill the process from it); null, the default, for none. Set it before writers start.
void SetAtomicWriteHookForTesting(void (*hook)(AtomicWriteStep));

/// True when `name` is a temporary of WriteFileAtomically ("<target>.tmp.<pid>.<n>").
bool IsAtomicTempName(const std::string& name);

/// Removes the temporaries of WriteFileAtomically in `dir` whose writer process is no longer
/// running, or which are older than `max_age` (a live writer finishes in seconds), and the
/// "<target>.tmp<digits>" temporaries of older writers once older than `max_age`. Links are
/// never followed. Returns the number removed; a missing folder removes nothing.
int RemoveStaleTempFiles(const std::filesystem::path& dir,
                         std::chrono::seconds max_age = std::chrono::hours(1));

}  // namespace imap
