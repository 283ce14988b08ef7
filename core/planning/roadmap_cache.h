#pragma once
/// @file
/// Persistence of warm roadmaps. One file per roadmap in a cache folder, named by the robot and
/// the roadmap key (robot model + space + static scene geometry + construction options,
/// Roadmap::key()). Binary, little-endian:
///   magic "IMAPRMAP" (8 bytes) | version u32 | key u64 | dimension u32 | nodes u32 | edges u32
///   | per node: guard u8, dimension x f64 (state reals, RobotSpace::ToReals order)
///   | per edge: a u32, b u32 | checksum u64 (FNV-1a of every preceding byte).
/// Writes go through WriteFileAtomically (core/common/atomic_file.h): every write checked and
/// synced before the rename, so readers see the old file or the new one, never a part; stale
/// temporaries of dead writers are removed. A file that is truncated or padded, has another
/// version or key, a bad checksum, counts beyond bounds, a non-finite state or one outside the
/// joint limits, a guard flag other than 0/1, or bad or repeated edges is rejected with a
/// status and a reason (never trusted, never thrown): the caller logs the reason and rebuilds.

#include <filesystem>
#include <string>

#include "core/common/stop_token.h"
#include "core/planning/roadmap.h"

namespace imap::planning {

/// Outcome of a cache operation.
enum class CacheStatus {
  kLoaded = 0,    ///< a matching file was read
  kSaved = 1,     ///< written
  kBuilt = 2,     ///< LoadOrBuildRoadmap: nothing usable cached; built (and saved if possible)
  kMissing = 3,   ///< no file
  kRejected = 4,  ///< corrupt, truncated or mismatching file (reason says which)
  kIoError = 5,   ///< could not read / write
};

/// Name ("loaded", "saved", ...).
const char* CacheStatusName(CacheStatus status);

/// Result of a cache operation; `warning` is set when a file was ignored.
struct CacheResult {
  CacheStatus status = CacheStatus::kMissing;
  std::string reason;
  std::filesystem::path file;
  std::string warning;  ///< e.g. "ignored corrupt roadmap cache x.bin: checksum mismatch"
  /// LoadOrBuildRoadmap: why the built roadmap could not be saved (an unwritable or full
  /// cache folder); empty when saved or not meant to be.
  std::string save_error;
};

/// The version written by SaveRoadmap.
inline constexpr std::uint32_t kRoadmapCacheVersion = 1;

/// `dir` / "roadmap_<robot>_<key hex>.bin".
std::filesystem::path RoadmapCacheFile(const Roadmap& roadmap, const std::filesystem::path& dir);

/// Writes the roadmap atomically into `dir` (created if needed); kIoError with the reason when
/// the folder cannot be created or a write, sync, close or rename fails.
CacheResult SaveRoadmap(const Roadmap& roadmap, const std::filesystem::path& dir);

/// Reads `file` into `roadmap` if it is valid for it; otherwise leaves the roadmap unchanged.
CacheResult LoadRoadmapFile(Roadmap& roadmap, const std::filesystem::path& file);

/// LoadRoadmapFile(RoadmapCacheFile(roadmap, dir)).
CacheResult LoadRoadmap(Roadmap& roadmap, const std::filesystem::path& dir);

/// Loads a matching cache from `dir`, or builds the roadmap (Roadmap::Build) and saves it
/// (unless stopped). `dir` empty: always build, never save.
CacheResult LoadOrBuildRoadmap(Roadmap& roadmap, const std::filesystem::path& dir, const StopToken& stop = {},
                               const ProgressCallback& progress = {});

}  // namespace imap::planning
