#pragma once
/// @file
/// Procedural closed, outward-oriented meshes for tests and the bundled scenes.
/// Every generator is deterministic given its parameters and returns one closed,
/// connected 2-manifold with consistent outward orientation (positive signed
/// volume) and no degenerate triangle. Lengths in metres. Unless stated, shapes
/// are centred at the origin with their axis of revolution along +Z; revolution
/// solids stand on z = 0. Around an axis, column 0 lies exactly on +X, so a
/// revolution solid of largest radius r has bbox max x = r exactly (and min x = -r
/// for an even segment count). Bad parameters throw InvalidArgument naming them.

#include <vector>

#include "core/geometry/mesh.h"

namespace imap::geometry {

/// Box of full extents (sx, sy, sz) > 0 centred at the origin; 8 vertices, 12 triangles.
Mesh MakeBox(double sx, double sy, double sz);
/// Axis-aligned unit-style cube of side `side` centred at the origin (12 triangles).
Mesh MakeCube(double side);
/// Tetrahedron with the given corners (oriented outward whatever their order);
/// throws when they are coplanar (|6 V| <= 1e-12 * longest edge from a ^3).
Mesh MakeTetrahedron(const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                     const Eigen::Vector3d& c, const Eigen::Vector3d& d);
/// Closed cylinder of radius r and height h along Z, centred (z in [-h/2, h/2]);
/// `segments` >= 3 around; 4 * segments triangles (fanned caps). Its volume is
/// the prism's, segments/2 r^2 sin(2 pi / segments) h.
Mesh MakeCylinder(double radius, double height, int segments);
/// Icosphere of radius r (all vertices at distance r), `subdivisions` in [0, 9]
/// (20 * 4^s triangles, 10 * 4^s + 2 vertices).
Mesh MakeIcosphere(double radius, int subdivisions);
/// Torus in the XY plane: tube centre at distance R from Z, tube radius r < R;
/// both segment counts >= 3. Genus 1; bbox [-(R+r), R+r]^2 x [-r, r] (inscribed).
Mesh MakeTorus(double major_radius, double minor_radius, int major_segments, int minor_segments);

/// A profile point (radius from the axis, height) for revolution solids.
struct ProfilePoint {
  double radius;
  double z;
};
/// Solid of revolution about Z of a closed profile given from bottom (on the
/// axis, radius 0) to top (on the axis, radius 0) going outward; intermediate
/// points must have radius > 0, consecutive points distinct, and the closed
/// polygon counter-clockwise in (radius, z). `segments` >= 3 around. The mesh
/// volume is segments sin(2 pi / segments) * int radius dA over the profile.
Mesh MakeRevolution(const std::vector<ProfilePoint>& profile, int segments);

/// Solid bottle: cylindrical body of `body_radius` up to 0.6 h, cosine shoulder
/// to a neck of 0.35 radius, small lip; genus 0, bbox [-R, R]^2 x [0, height].
Mesh MakeBottle(double body_radius = 0.035, double height = 0.25, int segments = 32);
/// Stemmed drinking glass: foot of 0.8 radius, stem, hollow elliptic bowl with
/// rim `radius` at z = height and wall 0.05 radius; genus 0 (open-top cavity),
/// bbox [-R, R]^2 x [0, height].
Mesh MakeDrinkingGlass(double radius = 0.035, double height = 0.15, int segments = 32);
/// Bowl: flat bottom out to 0.45 radius, elliptic outer wall up to the rim at
/// (radius, height), concentric inner wall `wall` thick; wall < height/2 and
/// < 0.275 radius. Genus 0, bbox [-R, R]^2 x [0, height].
Mesh MakeBowl(double radius = 0.08, double height = 0.055, double wall = 0.006, int segments = 32);
/// Mug: hollow cylindrical body (open top, bottom and side `wall` thick) plus a
/// handle on +X, one closed genus-1 surface; stands on z = 0. The handle is a
/// tube along a half circle of radius height/4 centred on the wall at z = h/2,
/// its ends stitched into windows cut from the outer-wall grid; its tube radius
/// b is a whole number of wall columns (2 pi radius / segments) closest to
/// 0.06 height. bbox within [-R, R + height/4 + b] x [-R, R] x [0, height],
/// reaching x = R + height/4 + b, z = 0 and z = height.
/// Requires segments >= 8 with b <= 0.15 height, wall < radius/2, < height/4.
Mesh MakeMug(double radius = 0.04, double height = 0.1, double wall = 0.005, int segments = 32);
/// Banana-like curved sweep: a circle of varying radius swept along a planar arc
/// in the XY plane, with closed rounded ends. The spine is an arc of radius
/// `length` over 60 degrees (chord = length along X, bulging to +Y), the tube
/// radius is radius * sqrt(1 - |2t - 1|^4) (t in [0, 1] along the spine), the
/// spine's bbox is centred at the origin. Genus 0; x within +-(length/2 + radius),
/// |z| <= radius. radius < length / 4, segments >= 3, rings >= 2.
Mesh MakeBanana(double length = 0.18, double radius = 0.018, int segments = 24, int rings = 32);
/// L-shaped prism: two boxes of thickness t joined at a corner, arm lengths a (X)
/// and b (Y), height h, t < a and t < b; 20 triangles, volume h (a t + t (b - t)).
/// Bbox centred at the origin: [-a/2, a/2] x [-b/2, b/2] x [-h/2, h/2], the outer
/// corner at (-a/2, -b/2).
Mesh MakeLShape(double a = 0.1, double b = 0.06, double t = 0.03, double h = 0.03);

}  // namespace imap::geometry
