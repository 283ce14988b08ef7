#pragma once
/// @file
/// Cutting-plane candidates through a notch and their cross-section areas (thesis
/// 4.4.2, after Lien & Amato): every candidate contains the notch edge; the fan runs
/// from one face plane of the notch through the bisector of the two faces to the
/// other face plane, i.e. over exactly the planes that pass through the outside
/// wedge of the notch and therefore remove it; the candidate whose cross-section
/// has the smallest area is cut first.

#include <vector>

#include <Eigen/Core>

#include "core/decomposition/concavity.h"
#include "core/geometry/mesh.h"
#include "core/geometry/plane_split.h"

namespace imap::decomposition {

/// A candidate cutting plane and the area of the part's cross-section with it.
struct CuttingPlane {
  geometry::Plane plane;  ///< contains the notch edge
  double angle = 0.0;     ///< rotation about the notch edge from the bisector [rad]
  double section_area = 0.0;  ///< [m^2], CalcSectionArea
};

/// The 2 * fan_steps + 1 planes through `notch` of `mesh` (fan_steps >= 0): the
/// bisector (angle 0) and fan_steps planes on each side, evenly spaced up to the two
/// face planes at +-(pi - bend) / 2. Section areas are filled, and the list sorted by
/// increasing area (ties: smaller |angle| first, then the negative side).
/// Throws InvalidArgument for fan_steps < 0 or a degenerate notch (zero-length edge
/// or zero-area face).
std::vector<CuttingPlane> CalcNotchCuttingPlanes(const geometry::Mesh& mesh, const Notch& notch, int fan_steps);

/// Area of the section of the closed, outward `mesh` by `plane` [m^2] (thesis 4.4.2:
/// the sum over the faces the plane crosses of the signed triangles from a fixed
/// point to their section segments; holes count negative, so the result is the area
/// of solid ∩ plane). Vertices on the plane are counted once as above and once as
/// below it (symbolic perturbation, no special cases) and the smaller area is returned:
/// with faces in the plane, the cut is only where the solid lies on both sides.
/// O(V + F), no allocation after warm-up.
double CalcSectionArea(const geometry::Mesh& mesh, const geometry::Plane& plane);

}  // namespace imap::decomposition
