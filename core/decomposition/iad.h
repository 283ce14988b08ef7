#pragma once
/// @file
/// Inertial-axis decomposition (thesis 4.3, alg. 12): cutting planes through the
/// centre of mass, each normal to a principal axis of inertia (mass_properties.h);
/// each cut splits a part into exactly two closed parts (plane_split.h, caps
/// triangulated), either of which may consist of several pieces when the plane
/// crosses the part more than once. Fast (one mass-properties pass and one split
/// per cut) and does not aim at convex parts.

#include "core/decomposition/decomposition.h"
#include "core/geometry/mesh.h"

namespace imap::decomposition {

/// IAD of `solid`, a closed outward mesh (ValidateMesh().IsSolid(); Decompose repairs
/// inputs that are not). Parts carry their concavity (concavity.h). A part too thin to
/// be cut (the plane misses it, e.g. a slab at the COM) stays whole.
/// Throws InvalidArgument for a mesh that is not solid or bad options (axes empty, an
/// axis outside [0, 2] or repeated, max_depth < 1, max_parts < 1). Polls `stop` before each
/// cut and each part's concavity analysis; once it fires the parts so far (the pending ones
/// uncut, concavities not measured: 0) are returned with stop_reason kStopped.
/// Reports to `progress` as DecompositionOptions::progress says.
DecompositionResult DecomposeInertialAxes(const geometry::Mesh& solid, const IadOptions& options = {},
                                          const StopToken& stop = {}, const Progress& progress = {});

}  // namespace imap::decomposition
