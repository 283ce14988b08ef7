#pragma once
/// @file
/// Stable placements (thesis 2.1.5, operator SP_op of table 2.1): the supports of the object's
/// convex hull it can rest on (clusters of near-coplanar hull facets) -- stable when the centre
/// of mass projects inside the contact polygon with a margin -- and placements of such resting
/// poses on a support surface of the scene, (x, y, yaw) sampled deterministically from a seed,
/// free of collision with what is already there. Frames: O object, S a support surface frame
/// (origin on the surface, z up, axes parallel to W), W world.

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cmath>
#include <cstdint>
#include <vector>

#include "core/geometry/mesh.h"
#include "core/scene/collision_checker.h"
#include "core/scene/scene_model.h"
#include "core/tasks/operator.h"

namespace imap::tasks {

/// Settings of CalcRestingPoses. The defaults work on scanned meshes (the YCB scans, whose flat
/// faces are many hull facets up to a few degrees apart and about a millimetre off one plane).
struct RestingPoseOptions {
  /// A support is stable when the COM projects at least this far inside its contact polygon
  /// [m], finite, >= 0.
  double min_margin = 0.003;
  /// Hull facets whose outward normals are within this angle of a cluster's area-weighted mean
  /// normal join that support [rad], in [0, pi/4].
  double angle_tolerance = 3.0 * M_PI / 180.0;
  /// ... when their vertices all lie within this distance of the cluster's mean plane, as a
  /// fraction of the object's size (the diagonal of its bounding box), in [0, 0.1].
  double distance_tolerance = 0.005;
};

/// One way the object rests on a horizontal plane, at yaw 0: a support of the object, a cluster
/// of near-coplanar hull facets with its support plane (normal n_O, the cluster's area-weighted
/// mean facet normal, through the object's lowest point along n_O).
struct RestingPose {
  Eigen::Matrix3d R_SO = Eigen::Matrix3d::Identity();  ///< orientation of O in S (n_O -> -z)
  double z_SO = 0.0;                                   ///< height of O's origin above the surface [m]
  Eigen::Vector3d n_O = -Eigen::Vector3d::UnitZ();     ///< outward unit normal of the support plane in O
  /// Contact polygon (x, y) in S, counter-clockwise [m]: the convex hull of the cluster's hull
  /// vertices projected along n_O onto the surface.
  std::vector<Eigen::Vector2d> polygon_S;
  Eigen::Vector2d p_SC_xy = Eigen::Vector2d::Zero();  ///< COM projection (x, y) in S [m]
  double com_height = 0.0;                            ///< height of the COM above the surface [m]
  double margin = 0.0;  ///< distance from the COM projection to the polygon's boundary [m]
  /// margin / com_height: the tangent of the angle the object must be tilted about the nearest
  /// polygon edge before its COM passes over that edge and it topples (dimensionless, > 0).
  double stability = 0.0;
  /// True when the object is open above this support: the vertical through the COM meets the
  /// mesh's surface above the COM and none below it (a bowl or a cup on its rim, the COM over
  /// the opening). Such supports are ranked after the others.
  bool over_opening = false;
  /// Pose of O in S at (0, 0, yaw = 0): rotation R_SO, translation (0, 0, z_SO).
  Eigen::Isometry3d X_SO() const;
};

/// Stable resting poses of a closed mesh in its frame O with centre of mass p_OC_O. The facets
/// of its convex hull are clustered into supports, grown from the largest facet not yet taken
/// over edge-connected facets whose normals are within options.angle_tolerance of the
/// cluster's area-weighted mean normal and whose vertices are within
/// options.distance_tolerance (times the bounding-box diagonal) of its mean plane. A support
/// is kept when the COM projects at least options.min_margin inside its contact polygon.
/// Order: supports not over an opening first, each group most stable first (largest
/// `stability` = margin / com_height), ties by larger margin, then lower COM. The lowest point
/// of the posed mesh is exactly on the surface. Deterministic. Cost: one hull, O(F log F) for
/// its F facets, O(V + T) per kept support (V vertices, T triangles of the mesh).
/// Throws imap::InvalidArgument for a mesh the hull rejects (empty, flat, non-finite), a
/// non-finite COM, or an option out of its range.
std::vector<RestingPose> CalcRestingPoses(const geometry::Mesh& mesh_O, const Eigen::Vector3d& p_OC_O,
                                          const RestingPoseOptions& options = {});
/// As above with the COM of the uniform-density solid (geometry::CalcMassProperties).
std::vector<RestingPose> CalcRestingPoses(const geometry::Mesh& mesh_O, const RestingPoseOptions& options = {});

/// Index of the resting pose that `X_WO` shows: the one whose support normal is nearest to
/// straight down, -1 when none is within `max_angle` [rad] of it (the first on ties).
int FindRestingPose(const std::vector<RestingPose>& poses, const Eigen::Isometry3d& X_WO,
                    double max_angle = 3.0 * M_PI / 180.0);

/// Pose of O in W for `pose` on `support` with O's origin above (x, y) [m] and yaw [rad] about +z.
Eigen::Isometry3d CalcPlacementPose(const RestingPose& pose, const scene::Support& support, double x, double y,
                                    double yaw);

/// A collision-free stable placement of a scene object.
struct Placement {
  Eigen::Isometry3d X_WO = Eigen::Isometry3d::Identity();
  int support = -1;                    ///< index into scene.supports()
  int resting = -1;                    ///< index into the resting poses given
  double x = 0.0, y = 0.0, yaw = 0.0;  ///< [m, m, rad]
  double margin = 0.0;                 ///< the resting pose's margin [m]
  double stability = 0.0;              ///< the resting pose's stability (RestingPose::stability)
};

/// Why a placement is rejected.
enum class PlacementCheck { kValid, kOutsideSupport, kOutsideRegion, kInCollision };

/// Settings of SamplePlacements and CheckPlacement.
struct PlacementOptions {
  int count = 8;           ///< placements wanted
  int max_samples = 400;   ///< (x, y, yaw) samples at most
  std::uint64_t seed = 1;  ///< sampling seed
  /// Restricts O's origin to this polygon (x, y in W, counter-clockwise); empty: whole support.
  std::vector<Eigen::Vector2d> region_W;
  /// Resting poses to use (indices into the list given); empty: all.
  std::vector<int> resting;
  /// Besides touching only the support body, the object lifted by this much must touch
  /// nothing at all (catches e.g. the board above a shelf, part of the same body) [m].
  double clearance = 1e-3;
};

/// Checks a placement: the contact polygon and the COM projection inside the support polygon,
/// O's origin inside options.region_W when given, and the object free of collision with the
/// environment (the support's body touching only from below), the other movable objects and
/// the robots at their state configurations.
PlacementCheck CheckPlacement(const scene::SceneModel& scene, const scene::SceneState& state, int object, int support,
                              const RestingPose& pose, const Eigen::Isometry3d& X_WO, const PlacementOptions& options,
                              scene::CollisionData& data);

/// Result of SamplePlacements.
struct PlacementResult {
  OperatorStatus status;
  std::vector<Placement> placements;  ///< in sampling order
  int samples = 0;
  int outside = 0;       ///< rejected: off the support or the region
  int in_collision = 0;  ///< rejected: collision
};

/// Samples placements of scene object `object` on support `support`: (x, y) uniform in the
/// support polygon's (or region's) bounding box, yaw uniform in [-pi, pi), the resting poses
/// taken in turn; keeps those passing CheckPlacement until options.count are found or
/// options.max_samples drawn. kNoSolution when none is found. Deterministic for a seed.
/// Throws imap::InvalidArgument for bad indices, empty `poses`, a resting index out of range,
/// count < 1 or max_samples < 1.
PlacementResult SamplePlacements(const scene::SceneModel& scene, const scene::SceneState& state, int object,
                                 int support, const std::vector<RestingPose>& poses, const PlacementOptions& options,
                                 scene::CollisionData& data);

/// True when (x, y) is inside the simple polygon (crossing rule; boundary counts as inside).
bool PolygonContains(const std::vector<Eigen::Vector2d>& polygon, const Eigen::Vector2d& p);

}  // namespace imap::tasks
