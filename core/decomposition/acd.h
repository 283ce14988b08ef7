#pragma once
/// @file
/// Approximate convex decomposition (thesis 4.4, alg. 13 and 14; Lien & Amato,
/// "Approximate convex decomposition of polyhedra", SPM 2007).
///
/// While some part's concavity exceeds lambda (concavity.h: bridges, pockets,
/// notches, notch concavity = straight-line distance from the notch midpoint to its
/// pocket's bridge), the part of largest concavity is cut:
///  1. its notch of largest concavity is taken (alg. 13);
///  2. candidate planes contain the notch edge: the bisector of its two faces and a
///     fan of rotations about the edge up to the two face planes (cutting_plane.h);
///     they are ranked by cross-section area, smallest first (4.4.2);
///  3. the best candidate is cut with alg. 14 (plane_split.h, only_loop_through the
///     notch midpoint): the section polygon through the notch is cut first, then the
///     next-nearest ones until the part separates, so a cut yields two parts even when
///     the plane crosses the part several times; genus > 0 parts (a mug's handle, a
///     torus) are opened by such cuts and then come apart. In the rare case that the
///     far side of the cut is in several pieces, each is its own part.
///  4. a candidate is rejected when the split does not separate the part, leaves a cap
///     incomplete, or makes a piece smaller than min_part_volume; then the next
///     candidate, then the next notch (up to 8 notches per part) is tried.
/// The part of largest concavity is always cut first, so with max_parts the worst
/// parts have been cut. Deterministic; single-threaded per call.

#include "core/decomposition/decomposition.h"
#include "core/geometry/mesh.h"

namespace imap::decomposition {

/// ACD of `solid`, a closed outward mesh (ValidateMesh().IsSolid(); Decompose repairs
/// inputs that are not); a solid of several components starts from its components.
/// Throws InvalidArgument for a mesh that is not solid or bad options (lambda <= 0 or
/// non-finite, max_parts < 1, min_part_volume < 0, fan_steps outside [0, 32],
/// notch_min_angle outside [0, pi), hull_tolerance <= 0). Polls `stop` before each cut,
/// notch and candidate plane and inside each part analysis (ConcavityOptions::stop); once it
/// fires the parts so far (the pending ones uncut) are returned with stop_reason kStopped.
DecompositionResult DecomposeApproximateConvex(const geometry::Mesh& solid, const AcdOptions& options = {},
                                               const StopToken& stop = {});

namespace internal {
/// DecomposeApproximateConvex without the solid check, for Decompose, which has
/// validated (or repaired) the mesh already; `solid` must pass that check.
/// `progress` as DecompositionOptions::progress.
DecompositionResult DecomposeApproximateConvexOfSolid(const geometry::Mesh& solid, const AcdOptions& options,
                                                      const StopToken& stop = {}, const Progress& progress = {});
}  // namespace internal

}  // namespace imap::decomposition
