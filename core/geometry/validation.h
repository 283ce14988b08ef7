#pragma once
/// @file
/// Topological and geometric check of a triangle mesh: is it a closed, consistently and
/// outward oriented 2-manifold that later stages (mass properties, ray casting, grasp
/// contacts, decomposition) can rely on, and if not, what exactly is wrong.
///
/// Conventions (the same as shared/tools/meshcheck.py):
///  - an edge is an unordered vertex pair used by at least one triangle; a boundary edge
///    is used by one triangle, a non-manifold edge by more than two;
///  - closed: every edge used by exactly two triangles (so a non-manifold edge makes a
///    mesh not closed);
///  - oriented: every edge used by two triangles is traversed once in each direction and
///    there are no non-manifold edges;
///  - components are face-connected (two triangles are connected when they share an edge);
///  - a non-manifold vertex is one where two or more fans of triangles that are not
///    connected through edges around the vertex meet (pinch point);
///  - a degenerate face repeats a vertex index or has area <= 1e-12 * (bbox diagonal)^2;
///    a face that repeats an index (collapsed to an edge or a point, e.g. a sliver whose
///    two corners were welded) is left out of the edge topology, components, Euler
///    characteristic and volume, so that it does not turn its edge into a non-manifold one.
/// The check works on indices only: two vertices at the same position are different
/// vertices (LoadMesh welds them by default).

#include <optional>
#include <string>
#include <vector>

#include "core/geometry/mesh.h"

namespace imap::geometry {

/// What ValidateMesh found. Counts are exact; `issues` says in words what is wrong.
struct MeshReport {
  int num_vertices = 0;           ///< mesh.vertices.size()
  int num_triangles = 0;          ///< mesh.triangles.size()
  int num_edges = 0;              ///< distinct undirected edges
  int boundary_edges = 0;         ///< edges used by exactly one triangle
  int non_manifold_edges = 0;     ///< edges used by more than two triangles
  int non_manifold_vertices = 0;  ///< vertices where separate face fans meet
  int inconsistent_edges = 0;     ///< two-triangle edges traversed twice in the same direction
  int duplicate_faces = 0;        ///< non-collapsed triangles with the vertex set of an earlier one
  int degenerate_faces = 0;       ///< repeated index or (near) zero area
  int invalid_faces = 0;          ///< triangles with an index outside [0, num_vertices); ignored
  int non_finite_vertices = 0;    ///< vertices with a NaN or infinite coordinate
  int unreferenced_vertices = 0;  ///< vertices no (valid) triangle uses

  bool closed = false;    ///< non-empty and every edge used by exactly two triangles
  bool oriented = false;  ///< consistent orientation, no non-manifold edge
  /// closed, oriented and signed_volume > 0 (normals point out of the enclosed volume).
  bool outward = false;
  /// Sum over triangles of the signed tetrahedron volumes [m^3]; the enclosed volume for a
  /// closed outward mesh, negative when inside-out, origin-dependent when not closed.
  double signed_volume = 0.0;

  int components = 0;  ///< face-connected components
  /// Signed volume of each component [m^3], indexed like component_genus.
  std::vector<double> component_volumes;
  int euler_characteristic = 0;  ///< V - E + F over valid, non-collapsed triangles
  /// Total genus (sum over components of g_c = (2 - chi_c) / 2); only for closed, oriented
  /// meshes without non-manifold vertices.
  std::optional<int> genus;
  /// Genus of each component, when `genus` is set; components numbered by their first triangle.
  std::vector<int> component_genus;

  Aabb bbox;  ///< bounding box of the referenced, finite vertices [m]

  /// Human-readable problems, each saying what and how many; empty when the mesh is a
  /// clean closed outward 2-manifold without degenerate, duplicate or unused elements.
  std::vector<std::string> issues;

  /// True when the mesh bounds a volume: closed, oriented, outward and without pinch
  /// vertices. Degenerate faces and unreferenced vertices are tolerated.
  bool IsSolid() const { return outward && non_manifold_vertices == 0; }
};

/// Checks `mesh` (see the conventions above). Never throws on bad meshes: out-of-range
/// indices and non-finite coordinates are counted and reported. O(F log F) time (one sort
/// of the 3F half-edges), O(V + F) memory; about 1 ms per 10^4 triangles.
MeshReport ValidateMesh(const Mesh& mesh);

/// One line summarising `report` (counts and flags), for logs and test failure messages.
std::string SummarizeMeshReport(const MeshReport& report);

}  // namespace imap::geometry
