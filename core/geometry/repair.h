#pragma once
/// @file
/// Repairs of triangle meshes on request, so that scanned or artist meshes that
/// ValidateMesh rejects can still be used as solids (mass properties, contacts,
/// decomposition). Implemented with CGAL Polygon Mesh Processing (repair_cgal.cpp): a
/// cleaned polygon soup is oriented with orient_polygon_soup (which also splits
/// non-manifold vertices and edges), turned into a halfedge mesh, then stitched, filled
/// and oriented outward. No header of ours includes CGAL.

#include <string>
#include <vector>

#include "core/common/stop_token.h"
#include "core/geometry/mesh.h"
#include "core/geometry/validation.h"

namespace imap::geometry {

/// Which repairs RepairMesh may apply. Every step only runs when the mesh needs it.
struct RepairOptions {
  /// Make the orientation consistent (orient_polygon_soup). Needed for every step below
  /// that works on a halfedge mesh when the input is not already a consistent 2-manifold.
  bool orient = true;
  /// Once closed, orient every component so that the mesh bounds a volume with outward
  /// normals (orient_to_bound_a_volume).
  bool outward = true;
  /// Drop faces that repeat a vertex index, duplicated faces (a pair with opposite
  /// orientation, i.e. a zero-thickness flap, is dropped whole; of a same-orientation
  /// pair one is kept) and zero-area faces (remove_degenerate_faces, which collapses or
  /// flips edges to keep the surface closed).
  bool drop_degenerate = true;
  /// Split non-manifold vertices and edges by duplicating vertices, so each sheet becomes
  /// its own manifold fan (orient_polygon_soup, duplicate_non_manifold_vertices). The copies
  /// keep the original position.
  bool split_non_manifold = true;
  /// Merge pairs of boundary edges with identical end points (stitch_borders).
  bool stitch_borders = true;
  /// Close holes whose boundary has at most max_hole_edges edges (triangulate_hole; adds
  /// faces but no vertices).
  bool fill_holes = true;
  int max_hole_edges = 64;  ///< largest hole filled [edges]; must be >= 3
};

/// What RepairMesh did, with the validation reports before and after.
struct RepairReport {
  int flipped_faces = 0;                ///< faces of the result whose orientation differs from the input
  bool inverted = false;                ///< orientation reversed to make the mesh outward
  int dropped_degenerate = 0;           ///< collapsed (repeated index) faces dropped + zero-area faces fixed
  int dropped_duplicate = 0;            ///< duplicated faces removed
  int dropped_invalid = 0;              ///< faces with an out-of-range index or a non-finite vertex
  int split_non_manifold_vertices = 0;  ///< vertex copies added to split non-manifold vertices/edges
  int stitched_edges = 0;               ///< pairs of boundary edges merged
  int filled_holes = 0;                 ///< holes closed
  int added_faces = 0;                  ///< faces added by hole filling
  /// One line per action taken or skipped, with counts, e.g. "dropped 2 duplicate faces".
  std::vector<std::string> actions;
  MeshReport before;  ///< ValidateMesh of the input
  MeshReport after;   ///< ValidateMesh of the result (== before when stopped)
  /// The caller's StopToken fired: the repair was abandoned and the mesh left unchanged.
  bool stopped = false;
};

/// Repairs `mesh` in place as far as `options` allow and reports what was done. Vertices
/// that no face uses are removed. The result's triangles are re-indexed (order not kept).
/// A mesh that is already a clean closed outward manifold is left unchanged.
/// Throws imap::InvalidArgument when options.max_hole_edges < 3.
/// Cost: O(F log F) plus hole filling, O(h^3) per hole of h edges. Polls `stop` between its
/// steps and before each hole; once it fires, returns with `stopped` set and the mesh
/// unchanged. Results do not depend on `stop` when it does not fire.
RepairReport RepairMesh(Mesh& mesh, const RepairOptions& options = {}, const StopToken& stop = {});

}  // namespace imap::geometry
