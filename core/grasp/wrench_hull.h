#pragma once
/// @file
/// Exact distance from the origin to the boundary of the convex hull of a set of 6-D wrenches
/// (the Ferrari-Canny epsilon, thesis 1.4.3 / 3.5.1) by a best-first incremental hull:
/// an expanding-polytope (EPA-style) search that only builds the hull facets it needs.
///
/// Method. Start from a full-dimensional 6-simplex of the points (greedy: each next vertex is
/// the point farthest from the affine hull of the chosen ones; if none is farther than the
/// tolerance the points span < 6 dimensions and the origin cannot be interior). Keep the
/// facets of the current polytope P' (a subset of the true hull P) with outward unit normals
/// n_F, offsets b_F = n_F . x on F (signed distance of the origin to F's plane, positive when
/// the origin is on the inner side) and their 6 neighbours. Repeatedly pop the facet F with the
/// smallest b_F and query the support value h = max_i n_F . w_i:
///  - h <= tol: the hyperplane n_F . x = h weakly separates the origin -> not force closure;
///  - h - b_F <= tol: F's plane supports all points, so F lies on the true hull. Every facet
///    of P' has b >= b_F, so the origin is inside P' and eps(P) >= eps(P') = b_F; and
///    eps(P) <= h. Hence eps = b_F exactly (to tol);
///  - otherwise the support point lies beyond F: insert it (beneath-beyond: the facets visible
///    from it are replaced by cones from the point to the horizon ridges).
/// Each point is inserted at most once. Coplanar points (within tol) are never inserted, so
/// duplicated contacts and the planar octagons of m-edge cones cost nothing. If the incremental
/// structure ever becomes inconsistent (a numerically degenerate ridge), the call falls back to
/// Qhull and says so in the result.
///
/// Cost: O(number of facets built x 6^2); typically ~25 us CPU for 24 wrenches (3 contacts,
/// m = 8), ~150x faster than a full Qhull hull (tests/bench/grasp_quality_bench.cpp). The
/// force-closure-only mode stops as soon as the origin is strictly inside P' (~15 us).

#include <array>
#include <cstdint>
#include <span>
#include <utility>
#include <vector>

#include "core/grasp/wrench_space.h"

namespace imap::grasp {

/// What CalcWrenchHullMargin computes.
enum class HullMode {
  kEpsilon,           ///< exact distance from the origin to the nearest hull facet
  kForceClosureOnly,  ///< only whether the origin is strictly interior (stops early)
};

/// Outcome of a hull query.
struct HullMargin {
  bool force_closure = false;  ///< origin strictly inside the hull (epsilon > kHullTolerance)
  /// kEpsilon: Ferrari-Canny epsilon, the distance from the origin to the nearest facet, 0
  /// when not force closure. kForceClosureOnly: a lower bound on it (> 0 iff force closure).
  double epsilon = 0.0;
  /// kEpsilon and force closure: unit outward normal of the nearest facet, the wrench
  /// direction the grasp resists worst. Otherwise zero.
  Wrench worst_direction = Wrench::Zero();
  int num_facets = 0;         ///< facets built (cost diagnostic)
  bool used_fallback = false; ///< true if Qhull had to be used (numerical degeneracy)
};

/// Absolute tolerance on distances in wrench space (wrenches are O(1) with lambda = 1/r).
inline constexpr double kHullTolerance = 1e-10;

/// Per-thread scratch for CalcWrenchHullMargin; reused across calls so that the hot loop does
/// not allocate once the buffers have grown to the largest problem seen.
class WrenchHullData {
 public:
  WrenchHullData();

 private:
  friend HullMargin CalcWrenchHullMargin(std::span<const Wrench>, HullMode, WrenchHullData&);
  struct Facet {
    Wrench n;                 // outward unit normal
    double b;                 // offset: n . x = b on the facet
    std::array<int, 6> v;     // vertex (point) indices
    std::array<int, 6> adj;   // adj[k]: facet across the ridge opposite v[k]
    std::uint32_t stamp;      // visibility stamp of the current insertion
    bool visible;
    bool alive;
  };
  struct RidgeKey {
    std::uint64_t key;
    int facet;
    int slot;
  };
  std::vector<Facet> facets_;
  std::vector<std::pair<double, int>> heap_;  // (-b, facet): max-heap on -b
  std::vector<int> stack_, visible_;
  std::vector<std::pair<int, int>> horizon_;  // (visible facet, slot)
  std::vector<int> new_facets_;
  std::vector<RidgeKey> keys_;
  /// Open-addressing table pairing the new facets' ridge keys: (insertion stamp, key index);
  /// a slot holds an entry of this insertion only when its stamp matches.
  std::vector<std::pair<std::uint32_t, int>> ridge_table_;
  std::vector<bool> paired_;
  std::uint32_t stamp_ = 0;
};

/// Distance from the origin to the boundary of conv(w), or whether the origin is strictly
/// inside it (see the file comment). Any number of wrenches (0 gives "not force closure").
HullMargin CalcWrenchHullMargin(std::span<const Wrench> w, HullMode mode, WrenchHullData& data);

}  // namespace imap::grasp
