#pragma once
/// @file
/// Concavity of a closed polyhedron for the approximate convex decomposition
/// (thesis 4.4.1, after Lien & Amato, "Approximate convex decomposition of
/// polyhedra", SPM 2007 / TR 2005).
///
///  - Convex hull C_H of the part (hull.h, Qhull) with its planar facets.
///  - Pockets: mesh faces not lying on a hull facet (all three corners within the
///    hull tolerance of the facet plane, normal on the same side, centroid inside the
///    facet: the distance and orientation test of 4.4.1), grouped into edge-connected
///    components.
///  - Bridges: hull facets not covered by mesh faces (covered area < facet area).
///    A pocket's bridges are the bridge facets its rim touches: a corner of the facet is
///    a vertex of the pocket, or a rim vertex of the pocket (an end of an edge between a
///    pocket face and a face on the hull) lies within 4 hull tolerances of its plane.
///  - Notches: reflex edges, dihedral angle inside the solid > 180 deg (here: a bend
///    larger than AcdOptions::notch_min_angle).
///  - Concavity of a notch: the straight-line (Euclidean) distance from the notch
///    midpoint to the nearest point of its pocket's bridges (the thesis's measure,
///    fig. 4.7b, with the nearest point of the bridge polygon rather than its plane).
///    When a pocket touches no bridge facet (possible only through tolerances), the
///    nearest bridge of the whole hull is used, and with no bridge at all the distance
///    from the midpoint to the hull boundary. The part's concavity is the largest
///    notch concavity; a part without notches has concavity 0.
///
/// Cost: the hull (O(n log n) plus hull.h's face map), O(V + F) for adjacency,
/// notches and pockets, and for the N notches a nearest-bridge search in a box tree
/// over each pocket's bridge facets (box_tree.h): O(B log B) to build for B bridges,
/// about O(log B) per notch, instead of O(N * B).

#include <string>
#include <vector>

#include <Eigen/Core>

#include "core/common/stop_token.h"
#include "core/geometry/hull.h"
#include "core/geometry/mesh.h"

namespace imap::decomposition {

/// A reflex edge (notch) of a closed mesh.
struct Notch {
  int v0 = -1, v1 = -1;        ///< edge end vertices, v0 -> v1 as traversed by face0
  int face0 = -1, face1 = -1;  ///< the two faces sharing the edge
  double bend = 0.0;           ///< angle between the face normals [rad], in (0, pi)
  int pocket = -1;             ///< pocket id (see ConcavityAnalysis::pocket_of_face)
  double concavity = 0.0;      ///< distance from the midpoint to the pocket's bridges [m]
};

/// Bridges, pockets, notches and concavity of one closed part.
struct ConcavityAnalysis {
  geometry::ConvexHull hull;
  /// Per mesh face: pocket id, or -1 when the face lies on a hull facet.
  std::vector<int> pocket_of_face;
  int num_pockets = 0;
  int num_pocket_faces = 0;
  /// Hull facet ids (into hull.planes) that are bridges.
  std::vector<int> bridges;
  /// All notches, with their concavities.
  std::vector<Notch> notches;
  /// Notch indices in decreasing concavity (ties: increasing index).
  std::vector<int> order;
  /// The part's concavity [m]: notches[order[0]].concavity, or 0 without notches.
  double concavity = 0.0;
};

/// Options of AnalyzeConcavity.
struct ConcavityOptions {
  double hull_tolerance = 1e-7;  ///< fraction of the bbox diagonal (hull facet merging, face map)
  double notch_min_angle = 1e-6;  ///< [rad] smaller bends are not notches
  /// Polled between the analysis' stages (not inside the hull) and every 256 notches; once
  /// it fires TryAnalyzeConcavity returns false with error "stopped" (AnalyzeConcavity
  /// throws). The default never stops.
  StopToken stop;
};

/// Analyses `mesh`, a closed, outward, edge-manifold mesh (every edge in exactly two
/// faces, traversed once each way). Throws InvalidArgument when the mesh is empty,
/// is not such a mesh (an edge without exactly one opposite half-edge), or has no
/// 3-D hull. Reuses `out`'s buffers.
void AnalyzeConcavity(const geometry::Mesh& mesh, const ConcavityOptions& options,
                      ConcavityAnalysis& out);

/// As AnalyzeConcavity, but returns false (the reason in *error when given) instead of
/// throwing when `mesh` is not a closed oriented 2-manifold; still throws for an empty
/// mesh, a bad hull_tolerance or a mesh without a 3-D hull.
bool TryAnalyzeConcavity(const geometry::Mesh& mesh, const ConcavityOptions& options, ConcavityAnalysis& out,
                         std::string* error = nullptr);

/// Convenience form of AnalyzeConcavity.
ConcavityAnalysis AnalyzeConcavity(const geometry::Mesh& mesh, const ConcavityOptions& options = {});

/// Twin half-edge table of a closed mesh: twin[3 f + k] = 3 g + j when edge k of face f
/// (from corner k to corner k+1) is edge j of face g traversed the other way.
/// Throws InvalidArgument when an edge has no unique twin. O(V + F).
void BuildTwins(const geometry::Mesh& mesh, std::vector<int>& twin);

/// As BuildTwins, returning false (and the reason in *error when given) instead of throwing.
bool TryBuildTwins(const geometry::Mesh& mesh, std::vector<int>& twin, std::string* error = nullptr);

}  // namespace imap::decomposition
