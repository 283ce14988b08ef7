#pragma once
/// @file
/// Procedural closed, outward-oriented meshes for tests and the bundled scenes.
/// Every generator is deterministic given its parameters and returns a closed
/// 2-manifold with consistent outward orientation (positive signed volume).
/// Lengths in metres. Unless stated, shapes are centred at the origin with
/// their axis of revolution along +Z; revolution solids stand on z = 0.

#include <vector>

#include "core/geometry/mesh.h"

namespace imap::geometry {

/// Box of full extents (sx, sy, sz) centred at the origin; 12 triangles.
Mesh MakeBox(double sx, double sy, double sz);
/// Axis-aligned unit-style cube of side `side` centred at the origin (12 triangles).
Mesh MakeCube(double side);
/// Tetrahedron with the given corners (oriented outward whatever their order).
Mesh MakeTetrahedron(const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                     const Eigen::Vector3d& c, const Eigen::Vector3d& d);
/// Closed cylinder of radius r and height h along Z, centred; `segments` >= 3 around.
Mesh MakeCylinder(double radius, double height, int segments);
/// Icosphere of radius r, `subdivisions` >= 0 (20 * 4^s triangles).
Mesh MakeIcosphere(double radius, int subdivisions);
/// Torus in the XY plane: tube centre at distance R from Z, tube radius r < R.
Mesh MakeTorus(double major_radius, double minor_radius, int major_segments, int minor_segments);

/// A profile point (radius from the axis, height) for revolution solids.
struct ProfilePoint {
  double radius;
  double z;
};
/// Solid of revolution about Z of a closed profile given from bottom (on the
/// axis, radius 0) to top (on the axis, radius 0) going outward; intermediate
/// points must have radius > 0. `segments` >= 3 around.
Mesh MakeRevolution(const std::vector<ProfilePoint>& profile, int segments);

/// Bottle with a neck: body radius, total height; stands on z = 0.
Mesh MakeBottle(double body_radius = 0.035, double height = 0.25, int segments = 32);
/// Stemmed drinking glass (hollow bowl, stem, foot); stands on z = 0.
Mesh MakeDrinkingGlass(double radius = 0.035, double height = 0.15, int segments = 32);
/// Bowl (hollow hemisphere-like shell with a flat bottom); stands on z = 0.
Mesh MakeBowl(double radius = 0.08, double height = 0.055, double wall = 0.006, int segments = 32);
/// Mug: hollow cylindrical body (open top, closed bottom) plus a handle on +X,
/// one closed genus-1 surface; stands on z = 0.
Mesh MakeMug(double radius = 0.04, double height = 0.1, double wall = 0.005, int segments = 32);
/// Banana-like curved sweep: a circle of varying radius swept along a planar arc
/// in the XY plane, with closed rounded ends; centred near the origin.
Mesh MakeBanana(double length = 0.18, double radius = 0.018, int segments = 24, int rings = 32);
/// L-shaped prism: two boxes of thickness t joined at a corner, arm lengths a (X) and b (Y), height h.
Mesh MakeLShape(double a = 0.1, double b = 0.06, double t = 0.03, double h = 0.03);

}  // namespace imap::geometry
