#pragma once
/// @file
/// Mass properties of a closed triangle mesh (Mirtich 1996, "Fast and accurate
/// computation of polyhedral mass properties"; thesis 3.2.2). Linear in faces.

#include <Eigen/Core>

#include "core/geometry/mesh.h"

namespace imap::geometry {

/// Mass properties in the mesh frame O, for a uniform density [kg/m^3].
struct MassProperties {
  double volume = 0.0;                                   ///< signed volume [m^3] (> 0 when outward)
  double mass = 0.0;                                     ///< density * volume [kg]
  Eigen::Vector3d center_of_mass = Eigen::Vector3d::Zero();  ///< p_OC_O [m]
  /// Inertia tensor about the COM, expressed in O [kg m^2]. Off-diagonals are
  /// the negated products of inertia (Mirtich's volInt, MeshLab).
  Eigen::Matrix3d inertia = Eigen::Matrix3d::Zero();
  /// Principal moments, ascending [kg m^2].
  Eigen::Vector3d principal_moments = Eigen::Vector3d::Zero();
  /// Columns are the principal axes (unit, matching principal_moments), a
  /// right-handed frame: R_OP, the rotation of the principal frame P in O.
  /// Signs are deterministic: the largest-magnitude component of columns 0 and 1
  /// is positive (first index on ties), column 2 = column 0 x column 1. Axes of
  /// repeated moments (sphere, cube) are any orthonormal basis of their eigenspace.
  Eigen::Matrix3d principal_axes = Eigen::Matrix3d::Identity();
  /// Largest distance from the COM to a vertex [m] (the r of Ferrari–Canny's torque scale).
  double max_radius = 0.0;
};

/// Computes mass properties for `density` > 0 [kg/m^3]. Exact for a closed,
/// consistently oriented polyhedron (signed-tetrahedron form of Mirtich's
/// divergence-theorem integrals, about the bounding-box centre for precision);
/// O(F). A consistently inward mesh (negative `volume`) gives the properties of
/// the same solid (mass > 0). For an open mesh the result is that of the surface
/// closed by a cone to the box centre (meaningless in general). Throws
/// InvalidArgument for an empty mesh, a triangle index out of range, a
/// non-finite vertex, density <= 0 or non-finite, or a zero volume
/// (|V| <= 1e-12 * bbox_diagonal^3).
MassProperties CalcMassProperties(const Mesh& mesh, double density = 1.0);

/// The signed volume alone [m^3] (> 0 for an outward closed mesh), one pass;
/// 0 for an empty mesh. Throws InvalidArgument for a triangle index out of range.
double CalcSignedVolume(const Mesh& mesh);

}  // namespace imap::geometry
