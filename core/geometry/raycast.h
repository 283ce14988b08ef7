#pragma once
/// @file
/// Ray casting and closest-point queries on a triangle mesh, accelerated by an
/// Embree 3 bounding-volume hierarchy (Wald et al., "Embree: A Kernel Framework
/// for Efficient CPU Ray Tracing", SIGGRAPH 2014).
///
/// The grasp planner's hot loop: thesis sec. 3.2, alg. 9 casts rays along the
/// grasp frame's X axis to find the fingertip contacts.
///
/// Precision model. Embree traverses and intersects in single precision; it
/// decides *whether* and *which* triangle is hit (watertight, RTC_SCENE_FLAG_ROBUST).
/// Every reported hit is then recomputed in double on the original triangle
/// (its double plane, or Möller & Trumbore 1997 near edges), so points lie on
/// their triangle's plane to double rounding. Closest-point queries are exact
/// in double (Ericson, "Real-Time Collision Detection" sec. 5.1.5); Embree only
/// prunes the search, and so does a per-face plane bound (precomputed once per
/// mesh), with margins far above double rounding. Meshes of at most 32 faces
/// are scanned face by face instead (a box: cheaper than any traversal).
///
/// Frames and units: all points, directions and distances are in the frame of
/// the mesh given to the constructor (usually the object frame O) [m].

#include <Eigen/Core>
#include <limits>
#include <memory>
#include <optional>
#include <span>
#include <stdexcept>
#include <string>
#include <vector>

#include "core/geometry/mesh.h"

namespace imap::geometry {

/// Thrown when Embree reports an error (device creation, scene build). The
/// message carries Embree's error code and text.
class EmbreeError : public std::runtime_error {
 public:
  explicit EmbreeError(const std::string& what) : std::runtime_error(what) {}
};

/// One intersection of a ray with the mesh surface.
struct RayHit {
  /// Hit point on triangle `face`, refined in double [m]. Lies on the face's
  /// plane to double rounding; see RayCaster::CastRay for edge/vertex hits.
  Eigen::Vector3d point;
  /// Index of the hit triangle in the mesh.
  int face = -1;
  /// Unit outward normal of `face`, from the double mesh (zero if degenerate).
  Eigen::Vector3d normal;
  /// Distance from the ray origin along the unit ray direction [m].
  double distance = 0.0;
  /// True when the ray arrives from the outside (direction · normal < 0).
  bool front_facing = false;
};

/// Closest point on the mesh surface to a query point.
struct ClosestPointResult {
  /// The closest surface point [m].
  Eigen::Vector3d point;
  /// Triangle containing `point` (the lowest index among equally close ones).
  int face = -1;
  /// Euclidean distance from the query point to `point` [m].
  double distance = 0.0;
};

/// Möller–Trumbore ray/triangle intersection in double (Möller & Trumbore,
/// "Fast, Minimum Storage Ray/Triangle Intersection", JGT 1997). Solves
/// origin + t·direction = a + u·(b − a) + v·(c − a). Returns false only when the
/// ray is parallel to the triangle's plane (or the triangle is degenerate);
/// otherwise fills t (in units of |direction|) and the barycentrics u, v, which
/// may lie outside the triangle — the caller decides. Cost: ~20 flops.
bool IntersectRayTrianglePlane(const Eigen::Vector3d& origin, const Eigen::Vector3d& direction,
                               const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                               const Eigen::Vector3d& c, double& t, double& u, double& v);

/// Closest point to p on triangle (a, b, c), by Voronoi regions (Ericson,
/// "Real-Time Collision Detection", sec. 5.1.5). Exact up to double rounding;
/// works for degenerate triangles.
Eigen::Vector3d ClosestPointOnTriangle(const Eigen::Vector3d& p, const Eigen::Vector3d& a,
                                       const Eigen::Vector3d& b, const Eigen::Vector3d& c);

/// Immutable ray-casting model of one mesh: a double copy of the mesh plus an
/// Embree BVH over a single-precision copy (built with RTC_BUILD_QUALITY_HIGH and
/// RTC_SCENE_FLAG_ROBUST). Build once (O(F log F)), then query from any number
/// of threads at once: every query is const and keeps its state on the stack
/// or in caller-owned buffers.
///
/// The float copy is stored relative to the centre of the mesh's bounding box,
/// so single-precision resolution is relative to the mesh size, not to its
/// distance from the origin.
///
/// Non-copyable (the BVH is large), movable; Embree handles are released by the
/// destructor. All casters share one process-wide Embree device.
class RayCaster {
 public:
  static constexpr double kInf = std::numeric_limits<double>::infinity();

  /// Builds the BVH. Throws InvalidArgument for an empty mesh, a triangle index
  /// out of range or a non-finite / float-overflowing vertex; EmbreeError when
  /// Embree fails. Degenerate (zero-area) triangles are allowed: rays never
  /// report them (Embree skips them); ClosestPoint treats them as the segment
  /// or point they are.
  explicit RayCaster(const Mesh& mesh);
  ~RayCaster();
  RayCaster(RayCaster&& other) noexcept;
  RayCaster& operator=(RayCaster&& other) noexcept;
  RayCaster(const RayCaster&) = delete;
  RayCaster& operator=(const RayCaster&) = delete;

  /// The double-precision mesh the caster was built from.
  const Mesh& mesh() const;
  /// Unit outward normal of every face (zero for degenerate faces).
  const std::vector<Eigen::Vector3d>& face_normals() const;
  /// Axis-aligned bounding box of the mesh's vertices [m].
  const Aabb& bounding_box() const;

  /// First hit of the ray origin + s·d̂, s in [t_min, t_max], d̂ = direction/|direction|
  /// (direction need not be unit). Returns nullopt on a miss.
  ///
  /// Which face is hit and the [t_min, t_max] cut-off are decided by Embree in
  /// single precision; the hit is then recomputed in double on that face:
  ///  - away from the face's edges (Embree's barycentrics inside by more than
  ///    their float error bound), the ray meets the face's double plane:
  ///    point = origin + distance·d̂, on the plane to double rounding;
  ///  - near an edge or vertex, Möller–Trumbore on the original corners, with
  ///    the barycentrics clamped onto the triangle, so that `point` is on the
  ///    reported face (the face is kept even if the double ray passes just
  ///    beside it) and `distance` is where the ray meets the face's plane.
  /// A grazing ray (sine of the ray/plane angle < 1e-12) keeps Embree's float
  /// distance. A ray that starts inside the mesh reports the inner side
  /// (front_facing == false). Which of several faces meeting at an edge or
  /// vertex is reported is arbitrary but the same for every build and thread.
  ///
  /// Throws InvalidArgument for a zero or non-finite direction, a non-finite
  /// origin, t_min < 0, a NaN t_max or t_max < t_min. Cost: O(log F); ~0.2 µs
  /// on a 10k-triangle mesh (tests/bench/raycast_bench.cpp).
  std::optional<RayHit> CastRay(const Eigen::Vector3d& origin, const Eigen::Vector3d& direction,
                                double t_min = 0.0, double t_max = kInf) const;

  /// Every hit along the ray in [t_min, t_max], sorted by distance (ties by
  /// face index), each face at most once; returns the count. `hits` is cleared
  /// and refilled; it does not allocate once it has enough capacity.
  ///
  /// Where the ray passes through an edge or vertex, each incident face that
  /// Embree's watertight test reports is listed (all at the same distance): at
  /// least one per crossing, never the same face twice. Same precision model and
  /// input checks as CastRay. Cost: O(log F + hits).
  int CastRayAll(const Eigen::Vector3d& origin, const Eigen::Vector3d& direction,
                 std::vector<RayHit>& hits, double t_min = 0.0, double t_max = kInf) const;

  /// True when the ray origin + s·d̂ hits the surface for some s in [0, t_max]
  /// (single-precision decision, no hit record; the cheapest query).
  /// Same input checks as CastRay.
  bool Occluded(const Eigen::Vector3d& origin, const Eigen::Vector3d& direction,
                double t_max = kInf) const;

  /// Closest point of the surface to p, exact in double. Throws
  /// InvalidArgument for a non-finite p. Cost: O(log F) near the surface.
  ClosestPointResult ClosestPoint(const Eigen::Vector3d& p) const;

  /// ClosestPoint(p), seeded with face `hint` (any face; best one near the answer,
  /// e.g. the closest face of a nearby earlier query point, or the face a ray
  /// hit): the same result bit for bit (the same per-face distances, the same
  /// lowest-index tie-break), found in one BVH traversal of the sphere through
  /// the hint's closest point instead of growing spheres from a small one.
  /// The sphere-tracing loops of the contact generators chain it query to query.
  /// Throws InvalidArgument for a non-finite p or a hint out of range.
  /// Cost: O(log F) plus the faces nearer to p than the hint; no allocation.
  ClosestPointResult ClosestPoint(const Eigen::Vector3d& p, int hint) const;

  /// ClosestPoint(p, hint) when the sphere of `radius` [m] at p reaches at most
  /// `tol` [m] into the surface, nullopt when it reaches deeper: exactly when
  /// ClosestPoint(p, hint).distance − radius < −tol (as computed, bit for bit:
  /// the search stops at the first face found whose distance d has
  /// d − radius < −tol, since the closest face is at least as deep). A sphere
  /// tracer's step test. Throws InvalidArgument as ClosestPoint(p, hint), and
  /// for a non-finite radius or tol or tol < 0.
  std::optional<ClosestPointResult> ClosestPointIfClear(const Eigen::Vector3d& p, int hint, double radius,
                                                        double tol) const;

  /// True when some point of the surface lies within `radius` of p: the same
  /// decision as `ClosestPoint(p).distance <= radius`, bit for bit (each face's
  /// distance is computed exactly as ClosestPoint does, and sqrt is monotone),
  /// but cheaper: one BVH traversal of a sphere of that radius that stops at the
  /// first face found inside it. The sphere-overlap test of a fingertip. Throws
  /// InvalidArgument for a non-finite p or a negative or non-finite radius [m].
  /// Cost: O(log F) plus the faces near the sphere; no allocation.
  bool IsWithinDistance(const Eigen::Vector3d& p, double radius) const;

  /// Every face whose distance to p is <= radius (computed exactly as
  /// ClosestPoint does), in BVH order (face order for meshes of <= 32 faces); `faces` is cleared and refilled and does
  /// not allocate once it has enough capacity. With IsWithinDistance(q, r, faces)
  /// below, it answers many overlap queries of nearby points with one traversal.
  /// Same input checks as IsWithinDistance. Cost: O(log F) plus the faces near
  /// the sphere.
  void CollectFacesNear(const Eigen::Vector3d& p, double radius, std::vector<int>& faces) const;

  /// IsWithinDistance(p, radius) restricted to `faces`: true when one of them
  /// lies within `radius` of p (the same per-face computation, so the answer is
  /// the same as the whole-mesh query whenever `faces` holds every face within
  /// `radius` of p, e.g. all faces within radius + |p - c| of some c collected
  /// by CollectFacesNear). Throws InvalidArgument for a face index out of range.
  /// Cost: O(faces.size()); no allocation.
  bool IsWithinDistance(const Eigen::Vector3d& p, double radius, std::span<const int> faces) const;

  /// IsWithinDistance(p, radius, faces), then narrows `faces` for the next
  /// queries of a search closing in on p: removes every examined face farther
  /// than keep_radius (>= radius) from p, and moves the face found within
  /// `radius`, if any, to the front. The answer is the same as without pruning;
  /// the caller guarantees that later query points lie within
  /// keep_radius - radius of p. Cost: O(faces.size()); no allocation.
  bool IsWithinDistancePruning(const Eigen::Vector3d& p, double radius, double keep_radius,
                               std::vector<int>& faces) const;

  /// True when p is inside the closed mesh: crossings are counted along three
  /// fixed, non-axis-aligned rays (coincident crossings of the same sense, as
  /// at an edge, count once), and the majority of the three parities decides.
  /// Meaningful for closed meshes only; a point on the surface may go either
  /// way. `scratch` is caller-owned hit storage (reused, see CastRayAll).
  bool Contains(const Eigen::Vector3d& p, std::vector<RayHit>& scratch) const;
  /// As above with internal storage (allocates per call).
  bool Contains(const Eigen::Vector3d& p) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace imap::geometry
