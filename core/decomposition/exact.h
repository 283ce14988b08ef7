#pragma once
/// @file
/// Exact convex decomposition (thesis 4.1; Chazelle 1984, Bajaj & Dey 1992) through
/// CGAL's Nef polyhedra: the input becomes a Nef_polyhedron_3 over an exact kernel and
/// CGAL::convex_decomposition_3 splits it into convex pieces (CGAL 5.5 manual,
/// "Convex Decomposition of Polyhedra"). Offered for comparison with IAD and ACD: it
/// makes many small pieces, the thesis's argument for ACD. CGAL stays inside
/// exact_cgal.cpp.

#include "core/decomposition/decomposition.h"
#include "core/geometry/mesh.h"

namespace imap::decomposition {

/// Exact convex decomposition of `solid`, a closed outward mesh. Parts are convex
/// (concavity 0 up to the rounding of the exact coordinates to double), their faces
/// fan-triangulated, their volumes add up to the input's; flat pieces (volume below
/// 1e-12 of the input's once rounded to double) are dropped. The tree is flat (root ->
/// parts). Cost grows fast (exact arithmetic, O(n r) pieces for r notches), hence the limit.
/// Throws InvalidArgument for a mesh that is not solid, options.max_triangles < 4, or a
/// mesh with more than options.max_triangles triangles (the message gives both counts).
DecompositionResult DecomposeExact(const geometry::Mesh& solid, const ExactOptions& options = {});

}  // namespace imap::decomposition
