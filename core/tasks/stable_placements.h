#pragma once
/// @file
/// Stable placements (thesis 2.1.5, operator SP_op of table 2.1): the faces of the object's
/// convex hull it can rest on -- stable when the centre of mass projects inside the contact
/// polygon with a margin -- and placements of such resting poses on a support surface of the
/// scene, (x, y, yaw) sampled deterministically from a seed, free of collision with what is
/// already there. Frames: O object, S a support surface frame (origin on the surface, z up,
/// axes parallel to W), W world.

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstdint>
#include <vector>

#include "core/geometry/mesh.h"
#include "core/scene/collision_checker.h"
#include "core/scene/scene_model.h"
#include "core/tasks/operator.h"

namespace imap::tasks {

/// Settings of CalcRestingPoses.
struct RestingPoseOptions {
  /// A face is stable when the COM projects at least this far inside its contact polygon [m].
  double min_margin = 0.003;
  /// Hull facets whose unit normals differ by less than this (norm of the difference) and whose
  /// offsets differ by less than this [m] are merged into one resting face.
  double coplanar_tolerance = 1e-6;
};

/// One way the object rests on a horizontal plane, at yaw 0.
struct RestingPose {
  Eigen::Matrix3d R_SO = Eigen::Matrix3d::Identity();  ///< orientation of O in S (the face's normal -> -z)
  double z_SO = 0.0;                                   ///< height of O's origin above the surface [m]
  Eigen::Vector3d n_O = -Eigen::Vector3d::UnitZ();     ///< outward unit normal of the resting face in O
  std::vector<Eigen::Vector2d> polygon_S;              ///< contact polygon (x, y) in S, counter-clockwise [m]
  Eigen::Vector2d p_SC_xy = Eigen::Vector2d::Zero();   ///< COM projection (x, y) in S [m]
  double com_height = 0.0;                             ///< height of the COM above the surface [m]
  double margin = 0.0;  ///< distance from the COM projection to the polygon's boundary [m]
  /// Pose of O in S at (0, 0, yaw = 0): rotation R_SO, translation (0, 0, z_SO).
  Eigen::Isometry3d X_SO() const;
};

/// Stable resting poses of a closed mesh in its frame O with centre of mass p_OC_O, from the
/// planar facets of its convex hull (coplanar facets merged), most stable (largest margin)
/// first; ties by lower COM. The lowest point of the posed mesh is exactly on the surface.
/// Cost: one hull, O(V) per facet. Throws imap::InvalidArgument for a mesh the hull rejects
/// (empty, flat, non-finite) or a negative min_margin.
std::vector<RestingPose> CalcRestingPoses(const geometry::Mesh& mesh_O, const Eigen::Vector3d& p_OC_O,
                                          const RestingPoseOptions& options = {});
/// As above with the COM of the uniform-density solid (geometry::CalcMassProperties).
std::vector<RestingPose> CalcRestingPoses(const geometry::Mesh& mesh_O, const RestingPoseOptions& options = {});

/// Index of the resting pose that `X_WO` shows (the one whose face points down), -1 when none
/// does (within 1e-3 in the face normal).
int FindRestingPose(const std::vector<RestingPose>& poses, const Eigen::Isometry3d& X_WO);

/// Pose of O in W for `pose` on `support` with O's origin above (x, y) [m] and yaw [rad] about +z.
Eigen::Isometry3d CalcPlacementPose(const RestingPose& pose, const scene::Support& support, double x, double y,
                                    double yaw);

/// A collision-free stable placement of a scene object.
struct Placement {
  Eigen::Isometry3d X_WO = Eigen::Isometry3d::Identity();
  int support = -1;                    ///< index into scene.supports()
  int resting = -1;                    ///< index into the resting poses given
  double x = 0.0, y = 0.0, yaw = 0.0;  ///< [m, m, rad]
  double margin = 0.0;                 ///< the resting pose's stability margin [m]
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
