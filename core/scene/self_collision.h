#pragma once
/// @file
/// Robot collision model (FCL geometry of every link) and the allowed-collision matrix:
/// link pairs never checked against each other because they are adjacent, always in
/// contact, or never in contact over many random configurations -- what MoveIt's setup
/// assistant computes (thesis 3.4.2 filters grasps by collision with the whole robot).
/// The matrix is cached to a file keyed by the model's hash, the sample count and the seed.

#include <cstdint>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "core/robot/ik_analytic.h"
#include "core/robot/robot_model.h"
#include "core/scene/collision_geometry.h"

namespace imap::scene {

/// Why a link pair is not checked (kChecked: it is).
enum class AcmReason : std::uint8_t { kChecked, kAdjacent, kAlways, kNever, kNoGeometry, kUser };

/// Name of a reason as written in the cache file ("adjacent", ...).
const char* AcmReasonName(AcmReason reason);

/// Symmetric link-pair matrix of AcmReason.
class AllowedCollisionMatrix {
 public:
  AllowedCollisionMatrix() = default;
  explicit AllowedCollisionMatrix(int num_links)
      : n_(num_links), reason_(static_cast<std::size_t>(num_links * num_links), AcmReason::kChecked) {}
  int num_links() const { return n_; }
  AcmReason reason(int a, int b) const { return reason_[static_cast<std::size_t>(a * n_ + b)]; }
  bool allowed(int a, int b) const { return reason(a, b) != AcmReason::kChecked; }
  void Set(int a, int b, AcmReason r) {
    reason_[static_cast<std::size_t>(a * n_ + b)] = r;
    reason_[static_cast<std::size_t>(b * n_ + a)] = r;
  }
  /// Pairs (a < b) that are checked.
  std::vector<std::pair<int, int>> CheckedPairs() const;
  bool operator==(const AllowedCollisionMatrix& o) const { return n_ == o.n_ && reason_ == o.reason_; }

 private:
  int n_ = 0;
  std::vector<AcmReason> reason_;
};

/// How the matrix is computed.
struct AcmOptions {
  int samples = 10000;          ///< random configurations
  std::uint64_t seed = 1;       ///< imap::Rng seed
  double always_fraction = 1.0; ///< in contact in at least this fraction of samples -> kAlways
  /// Folder of the cache file; empty: no caching.
  std::filesystem::path cache_dir;
};

/// Collision geometry of a robot's links plus its allowed-collision matrix; immutable.
struct RobotCollisionModel {
  std::shared_ptr<const robot::RobotModel> robot;
  /// By link index: the link's shapes in the link frame.
  std::vector<std::vector<PlacedGeometry>> link_geometry;
  AllowedCollisionMatrix acm;
  /// Checked self pairs (a < b), precomputed from acm.
  std::vector<std::pair<int, int>> self_pairs;
  /// The arm's analytic IK solver, built once, when the sidecar asks for one; null otherwise.
  std::shared_ptr<const robot::SphericalWristIk> ik;
  /// Set when a cache file was found but not trusted ("ignored self-collision cache F: truncated:
  /// 12 of 66 link pairs; recomputed"); the caller logs it.
  std::string cache_warning;
  /// Set when the computed matrix could not be written to the cache (unwritable or full folder).
  std::string cache_write_error;
  /// When the robot has an SRDF and the matrix was computed (not read from the cache): the
  /// link pairs where the automatic matrix and the SRDF's disable_collisions disagree (see
  /// ComputeAllowedCollisionMatrix); empty when they agree. The caller logs it.
  std::string srdf_disagreement = {};
};

/// FCL geometry for every link of `robot` (no matrix yet).
std::vector<std::vector<PlacedGeometry>> MakeLinkGeometry(const robot::RobotModel& robot);

/// Computes the matrix: adjacent links (parent-child, looking through links without geometry),
/// sidecar disabled_collisions, links without geometry, then pairs in contact in every sample
/// (kAlways) or in none (kNever) over options.samples random configurations within limits; last,
/// the SRDF's disable_collisions (kUser), a union with the automatic verdicts. The SRDF's pairs
/// are sampled like the others, and with an SRDF `srdf_disagreement` (when not null) is set to
/// the pairs where the two differ: disabled by the SRDF but in contact in some samples and not
/// always, or disabled automatically (adjacent, always, never) but not listed by the SRDF
/// (pairs without geometry are not compared); empty when they agree.
/// Deterministic for a seed. Cost: samples x (FK + checked pairs).
AllowedCollisionMatrix ComputeAllowedCollisionMatrix(const robot::RobotModel& robot,
                                                     const std::vector<std::vector<PlacedGeometry>>& link_geometry,
                                                     const AcmOptions& options,
                                                     std::string* srdf_disagreement = nullptr);

/// Reads the cached matrix for (robot hash, samples, seed) from options.cache_dir, or computes and
/// writes it atomically (core/common/atomic_file.h). The file is text: "imap-acm 2 <links>", one
/// "<link> <link> <reason>" line for every pair of links, then "end <pairs>". A file that is
/// empty, truncated, of another version, has unknown or repeated pairs, a missing pair, a pair
/// whose reason contradicts the model (no geometry, adjacent, disabled by the sidecar or the SRDF: these
/// are recomputed and compared), or anything after the end line is not trusted: the matrix is recomputed and rewritten, and
/// cache_warning says why. A failed write is not an error (the cache is an optimisation):
/// cache_write_error says why.
std::shared_ptr<const RobotCollisionModel> MakeRobotCollisionModel(std::shared_ptr<const robot::RobotModel> robot,
                                                                   const AcmOptions& options);

/// Cache file name used for `robot` and `options`.
std::filesystem::path AcmCacheFile(const robot::RobotModel& robot, const AcmOptions& options);

}  // namespace imap::scene
