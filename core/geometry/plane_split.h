#pragma once
/// @file
/// Cutting a closed triangle mesh by a plane into two closed meshes with
/// triangulated caps (thesis 4.3 "SPLIT" of alg. 12 and 4.4.3 / alg. 14, the
/// split used by the inertial-axes and approximate convex decompositions).
///
/// Method, linear in the mesh size plus the section triangulation:
///  1. signed distances d_i = n·x_i - offset; |d_i| <= tol is "on the plane"
///     (tol = snap_tolerance * bounding-box diagonal). Coordinates are never
///     moved, so both halves together are exactly the input surface.
///  2. each edge that crosses the plane (one end strictly below, the other
///     strictly above) gets one new vertex, shared by both neighbours through a
///     small open-addressing hash keyed by the sorted vertex pair;
///  3. each straddling triangle becomes 1 + 2 triangles (or 1 + 1 when one
///     corner is on the plane); triangles lying in the plane (all corners on it)
///     go to the side their normal points away from — a face with normal +n
///     bounds the "below" solid from above — so the cap never duplicates them;
///  4. the section edges (on-plane edges between a below and an above face) are
///     chained into closed loops; signed areas in the plane's 2-D frame give
///     outer boundaries (> 0, counter-clockwise seen from +n) and holes (< 0),
///     each hole belongs to the smallest outer loop containing it;
///  5. each polygon with holes is triangulated (triangulate_polygon.h: ear
///     clipping with hole bridging; collinear boundary points are kept so the
///     caps match the cut faces edge for edge) and the cap goes to both halves,
///     with opposite orientation, so both are closed and outward.

#include <optional>
#include <vector>

#include <Eigen/Core>

#include "core/geometry/mesh.h"

namespace imap::geometry {

/// The plane {x : normal·x = offset} in the mesh frame. `normal` should be unit;
/// SplitMeshByPlane normalises it (offset scaled alike) and refuses a zero one.
struct Plane {
  Eigen::Vector3d normal = Eigen::Vector3d::UnitZ();  ///< unit normal, points to the "above" side
  double offset = 0.0;                                ///< normal·x on the plane [m]

  /// The plane through `point` with normal `normal` (normalised).
  static Plane Through(const Eigen::Vector3d& point, const Eigen::Vector3d& normal);
  /// Signed distance of x from the plane [m], > 0 above.
  double SignedDistance(const Eigen::Vector3d& x) const { return normal.dot(x) - offset; }
};

/// Options for SplitMeshByPlane.
struct PlaneSplitOptions {
  /// Vertices closer to the plane than snap_tolerance * (bounding-box diagonal)
  /// count as on the plane (no slivers, no near-duplicate cap points). >= 0.
  double snap_tolerance = 1e-10;
  /// When set, cut only the section polygon (outer loop with its holes) whose
  /// region contains this point (projected on the plane), or failing that whose
  /// boundary is nearest to it, leaving the rest of the mesh connected across
  /// the plane (thesis alg. 14: the polygon through the notch is cut first).
  std::optional<Eigen::Vector3d> only_loop_through;
  /// With only_loop_through: while the cut polygons do not separate the part,
  /// cut the next polygon (in order of distance from the point) — thesis alg. 14
  /// "SPLIT_UNHANDLE_POLYGONS until P is separated into two". When false, a cut
  /// that does not separate returns kNotSeparated.
  bool cut_until_separated = true;
};

/// One closed loop of the cross-section, as a 3-D polyline on the plane.
struct SectionLoop {
  /// Loop corners in order (first not repeated at the end) [m]: counter-clockwise
  /// seen from +normal for an outer boundary, clockwise for a hole.
  std::vector<Eigen::Vector3d> points;
  bool is_hole = false;  ///< true when the loop bounds a hole of its parent
  int parent = -1;       ///< for a hole, the index of its outer loop in `loops`; else -1
  double area = 0.0;     ///< enclosed area, > 0 [m^2]
  bool cut = true;       ///< false for polygons left uncut (only_loop_through)
};

/// What SplitMeshByPlane produced.
struct PlaneSplitResult {
  enum class Outcome {
    kSplit,         ///< both sides non-empty; `below` and `above` are the two halves
    kAllBelow,      ///< the plane misses the mesh (or only touches it): all in `below`
    kAllAbove,      ///< all in `above`
    kNotSeparated,  ///< only_loop_through without cut_until_separated: the part stays one
                    ///< piece; `below` holds it, slit along the cut polygon(s), `above` empty
  };
  /// The closed part on the normal·x < offset side. With only_loop_through: the
  /// piece holding the lower side of the chosen polygon (it may reach above the plane).
  Mesh below;
  /// The closed part on the normal·x > offset side (with only_loop_through: the rest).
  Mesh above;
  Outcome outcome = Outcome::kAllBelow;
  int section_loops = 0;         ///< number of closed loops in the section (outer + holes)
  double section_area = 0.0;     ///< area of the cut polygons = area of one cap [m^2]
  std::vector<double> loop_areas;  ///< enclosed area of each loop, as in `loops` [m^2]
  std::vector<SectionLoop> loops;  ///< the loops with nesting (all section loops, cut or not)
  /// Section chains that did not close (the input is open where it crosses the
  /// plane); those stretches get no cap, so the halves are open there too.
  int open_chains = 0;
  /// False when open_chains > 0 or a polygon could not be fully triangulated.
  bool caps_complete = true;
};

/// Cuts a closed, outward-oriented mesh by `plane` (thesis 4.3, alg. 14).
/// Both halves are closed 2-manifolds when the input is, outward, share the cap
/// vertices (same coordinates), and their volumes add up to the input's. Unused
/// vertices are dropped. A plane that misses the mesh returns it whole on one side.
/// An open input is cut anyway; `open_chains` / `caps_complete` report the gaps.
/// Throws InvalidArgument for a zero or non-finite normal, a non-finite offset or
/// vertex, a negative snap_tolerance, or triangle indices out of range.
/// Cost O(V + F) plus O(k^2) worst case for a section with k points.
PlaneSplitResult SplitMeshByPlane(const Mesh& mesh, const Plane& plane,
                                  const PlaneSplitOptions& options = {});

/// As above, writing into `result` and reusing its buffers (no fresh pages for
/// the two halves when called repeatedly with the same result). Not re-entrant
/// per thread: the internal scratch is thread-local.
void SplitMeshByPlane(const Mesh& mesh, const Plane& plane, const PlaneSplitOptions& options,
                      PlaneSplitResult& result);

}  // namespace imap::geometry
