#pragma once
/// @file
/// Convex hull of a mesh or a point set (Qhull, Barber et al. 1996), with the
/// hull's planar facets and, for a mesh, the mesh faces lying on each facet —
/// the input the approximate convex decomposition needs to find bridges and
/// pockets (thesis ch. 4, ACD).

#include <Eigen/Core>
#include <vector>

#include "core/geometry/mesh.h"

namespace imap::geometry {

/// A convex hull in the frame of its input [m].
struct ConvexHull {
  /// Closed, outward-oriented triangle mesh of the hull. Its vertices are the
  /// hull's extreme input points (points interior to a facet or to a hull edge
  /// are dropped), in ascending order of their input index; each planar facet is
  /// a fan of its convex outline, so no triangle is degenerate.
  Mesh mesh;
  /// Hull volume [m^3] (> 0).
  double volume = 0.0;
  /// Per planar facet: unit outward normal n (xyz) and offset d (w): n·x <= d
  /// (within `tolerance`) for every input point, n·x = d for the facet's vertices
  /// within a few tolerances (Qhull merges facets whose centrums are within it).
  std::vector<Eigen::Vector4d> planes;
  /// Hull-mesh triangle -> planar facet id (index into `planes`).
  std::vector<int> facet_of_triangle;
  /// Planar facet id -> ids of the source-mesh triangles lying in it (all three
  /// vertices within the tolerance of the plane, normal on the same side, and
  /// centroid inside the facet outline). Each list is ascending; a triangle is
  /// on at most one facet. All lists are empty for a hull of bare points.
  std::vector<std::vector<int>> mesh_faces_on_facet;
  /// The coplanarity tolerance that was used [m].
  double tolerance = 0.0;
};

/// Convex hull of the vertices referenced by `mesh`'s triangles, plus the map
/// from planar hull facets to the mesh faces lying on them. Hull facets closer
/// to coplanar than `coplanar_tolerance` [m] are merged into one planar facet
/// (Qhull pre-merge "C-tol"); a negative value selects 1e-9 * bbox diagonal.
/// Cost: Qhull's O(n log n) plus the face map: a kd-tree over the V mesh vertices
/// (O(V log V)), in which each planar facet visits only the nodes its tolerance slab
/// reaches (far fewer than V), then O(F) for the F mesh faces. Throws
/// InvalidArgument for an empty mesh, an index out of
/// range, non-finite coordinates, or fewer than 4 non-coplanar points.
ConvexHull CalcConvexHull(const Mesh& mesh, double coplanar_tolerance = -1.0);

/// Convex hull of a point set [m] with the default tolerance; the same throws.
/// `mesh_faces_on_facet` holds one empty list per facet.
ConvexHull CalcConvexHull(const std::vector<Eigen::Vector3d>& points);

}  // namespace imap::geometry
