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
  Eigen::Matrix3d principal_axes = Eigen::Matrix3d::Identity();
  /// Largest distance from the COM to a vertex [m] (the r of Ferrari–Canny's torque scale).
  double max_radius = 0.0;
};

/// Computes mass properties for `density` > 0 [kg/m^3]. Exact for a closed,
/// consistently oriented polyhedron; for an open mesh the result is the one of
/// the surface closed by the origin cone (approximate). Throws InvalidArgument
/// for an empty mesh, density <= 0, or a zero volume.
MassProperties CalcMassProperties(const Mesh& mesh, double density = 1.0);

/// The signed volume alone [m^3], cheap (one pass).
double CalcSignedVolume(const Mesh& mesh);

}  // namespace imap::geometry
