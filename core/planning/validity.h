#pragma once
/// @file
/// State and motion validity for one scene robot (thesis 1.1.2: collision-free configurations
/// and local paths). A state is valid when it is within bounds and the whole robot — links
/// against each other, the environment, the movable objects, the other robots and through any
/// attached object (2.3.1) — is collision-free, as selected by a scene::CollisionFilter.
///
/// Motion resolution is physical: a local path q(t) = interpolate(q1, q2, t) is checked at
/// n + 1 evenly spaced configurations such that no point of the robot (attached objects
/// included) moves more than `resolution` metres between two checks. The displacement of any
/// robot point along the segment is bounded by
///     D(q1, q2) = |dxy| + R_root |dyaw| + sum_k r_k |dq_k|
/// where r_k is an upper bound on the distance of any point moved by entry k from its joint
/// axis (the radius of the subtree beyond the joint, over all configurations) and 1 for
/// prismatic entries; n = ceil(D / resolution).
///
/// CheckMotionCertified gives CheckMotion's verdict with fewer collision queries: a valid state
/// of the path whose robot shapes' world boxes are at least g from every obstacle box (and
/// whose self pairs' shapes are apart) certifies the states within |t - t_s| D_l < g of it
/// free, so only the states no certificate covers are checked. D_l is the link's own bound
/// (CalcLinkDisplacementBounds: only the joints above the link move it, each by its distance
/// from the joint times |dq|); a self pair's is their relative bound (only the joints below
/// their common ancestor count), its gap the smallest over their shape pairs, each measured in
/// either shape's own frame as well as in the world.
///
/// Thread safety: IsValid / CheckMotion may run concurrently; each thread lazily gets its own
/// scene::CollisionData and scratch states, reused across calls (no allocation after the first).

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <atomic>
#include <map>
#include <memory>
#include <mutex>
#include <ompl/base/MotionValidator.h>
#include <ompl/base/SpaceInformation.h>
#include <ompl/base/StateValidityChecker.h>
#include <thread>
#include <vector>

#include "core/planning/robot_space.h"
#include "core/robot/kinematics.h"
#include "core/scene/collision_checker.h"
#include "core/scene/scene_model.h"

namespace imap::planning {

/// Filter for roadmaps built against the static environment: self and environment only.
scene::CollisionFilter StaticFilter();
/// Filter for what a static roadmap did not check: movable objects, other robots, attachments.
scene::CollisionFilter DynamicFilter();

/// Upper bound on the distance of any point of the robot from its root link's origin, over all
/// configurations within limits [m] (the subtree radius of validity.h's bound).
double CalcRobotRadius(const robot::RobotModel& model);
/// Extent of a robot at one configuration about its root link's origin R.
struct RobotExtent {
  double radius = 0.0;             ///< bound on |p - p_R| over the collision shapes' points [m]
  /// Bound on the distance of those points from the vertical line through p_R in W (their xy
  /// distance to p_R) [m]; equal to radius when the root's z axis is not vertical in W.
  double horizontal_radius = 0.0;
};
/// Radius of every collision shape of the model about its own frame origin, links in order and
/// each link's shapes in order [m] (the `shape_radii` of CalcRobotExtent).
std::vector<double> CalcShapeRadii(const robot::RobotModel& model);
/// The extent at configuration q (size num_q) with mount pose X_WM, from each shape's centre
/// and radius (`shape_radii`, CalcShapeRadii(model)). With an upright mount the base entries
/// (a translation and a rotation about the vertical) do not change it. `data` is FK scratch
/// for the model (overwritten). No allocation.
RobotExtent CalcRobotExtent(const robot::RobotModel& model, const std::vector<double>& shape_radii,
                            const Eigen::VectorXd& q, const Eigen::Isometry3d& X_WM, robot::RobotData& data);
/// Largest distance of a vertex of `mesh` from its frame's origin [m] (0 for null).
double CalcMeshRadius(const geometry::Mesh* mesh);

/// Validity of states and local paths of robot `robot` in `scene` at `state` (copied).
class RobotValidity {
 public:
  /// `space` must outlive this object. Throws imap::InvalidArgument for a bad robot index, a
  /// robot that does not match the space, or a resolution <= 0.
  RobotValidity(std::shared_ptr<const scene::SceneModel> scene, scene::SceneState state, int robot,
                const RobotSpace& space, const scene::CollisionFilter& filter, double resolution);
  ~RobotValidity();
  RobotValidity(const RobotValidity&) = delete;
  RobotValidity& operator=(const RobotValidity&) = delete;

  const scene::SceneModel& scene() const { return *scene_; }
  const scene::SceneState& state() const { return state_; }
  /// Makes this the validity in world `state` — other robots' configurations and movable
  /// objects' poses changed, the same attachments (bit for bit) — as a new RobotValidity
  /// for it would be, keeping its per-thread collision scratch. False, changing nothing, when
  /// the attachments or the sizes differ. Not thread-safe: the caller has it alone.
  bool Retarget(const scene::SceneState& state);
  int robot() const { return robot_; }
  const RobotSpace& space() const { return space_; }
  const scene::CollisionFilter& filter() const { return filter_; }
  /// Maximum displacement of any robot point between two checks of a local path [m].
  double resolution() const { return resolution_; }
  /// r_k per planned entry (state order) [m/rad or m/m]; the base x, y share one Euclidean term.
  const std::vector<double>& radii() const { return radii_; }

  /// True when the planned entries of `s` (others from the space's template) give a valid state.
  bool IsValid(const ompl::base::State* s) const;
  /// True when the full configuration q is valid (bounds and collision).
  bool IsValidConfiguration(const Eigen::VectorXd& q) const;
  /// Upper bound D(s1, s2) on the displacement of any robot point along the local path [m].
  double CalcDisplacementBound(const ompl::base::State* s1, const ompl::base::State* s2) const;
  /// Number of intervals the local path s1 -> s2 is checked with at `resolution` [m].
  int CalcSteps(const ompl::base::State* s1, const ompl::base::State* s2, double resolution) const;
  /// True when the local path s1 -> s2 is valid at `resolution` [m] (s1 assumed valid; s2 and
  /// the intermediate states are checked, in bisection order). `resolution` <= 0: resolution().
  bool CheckMotion(const ompl::base::State* s1, const ompl::base::State* s2, double resolution = 0.0) const;
  /// As CheckMotion, in order from s1; on failure *last_valid_t is the fraction of the last
  /// valid checked state (0 when s1 is the last valid one).
  bool CheckMotionFrom(const ompl::base::State* s1, const ompl::base::State* s2, double* last_valid_t) const;

  /// As IsValid / CheckMotion (at resolution()) with another filter (e.g. DynamicFilter() for
  /// re-validating a static roadmap's edges), sharing this object's per-thread scratch.
  bool IsValidWith(const ompl::base::State* s, const scene::CollisionFilter& filter) const;
  bool CheckMotionWith(const ompl::base::State* s1, const ompl::base::State* s2,
                       const scene::CollisionFilter& filter) const;

  /// Clearance-certified CheckMotion at resolution() (Schwarzer, Saha & Latombe 2005, adaptive
  /// collision checking, applied to the discretised local path): the same verdict as
  /// CheckMotion / CheckMotionWith for a valid s1, with fewer collision queries. After s2 is
  /// checked, a certificate at a valid state s of the path (its clearance bound, CalcFreeSpan)
  /// proves the states of the path within a fraction tau of it free, and those are not
  /// checked; the other states are checked largest-gap first (bisection-like), each one
  /// certifying its own neighbourhood. Falls back to CheckMotion's order for filters it cannot
  /// certify (a link subset, or the robot's own attachments included). `s2_valid`: s2 is
  /// known valid under the filter too (both ends verified by the caller), so not re-checked;
  /// then, for a filter without self and environment (re-validating a static roadmap's edge
  /// against the movable objects and other robots), the ends' certificates come first, and a
  /// path they cover whole costs no collision query.
  bool CheckMotionCertified(const ompl::base::State* s1, const ompl::base::State* s2, bool s2_valid = false) const;
  bool CheckMotionCertifiedWith(const ompl::base::State* s1, const ompl::base::State* s2,
                                const scene::CollisionFilter& filter, bool s2_valid = false) const;
  /// Certificate of the local path s1 -> s2 about its state at fraction t_s in [0, 1], which
  /// must be valid under `filter`: every state at a fraction t with |t - t_s| < tau is free of
  /// what `filter` selects (continuously, not only at the resolution's states). From the world
  /// boxes of the robot's collision shapes at that state (exact for primitives), the boxes of
  /// the environment's shapes, movable objects and other robots, and per-link displacement
  /// bounds |t - t_s| D' (validity.h's bound; links moved by the base alone keep their height
  /// when the mount is upright; self pairs bounded by the arm entries' part). Returns 0 when
  /// nothing can be certified (or the filter is not certifiable), at most 1. Allocation-free
  /// after the first call per thread.
  double CalcFreeSpan(const ompl::base::State* s1, const ompl::base::State* s2, double t_s,
                      const scene::CollisionFilter& filter) const;

  /// The per-link and per-self-pair displacement bounds certificates use for the local path
  /// s1 -> s2 (tighter than CalcDisplacementBound's D, which bounds them all): link_d[l]
  /// bounds the path length of every point of link l (size num_links) and pair_d[p] the change
  /// of the distance between any point of one link of self pair p (RobotCollisionModel's
  /// self_pairs order) and any point of the other [m]; both scale with |t - t'| between the
  /// path's states at fractions t, t'. The robot's own attached objects are not covered.
  void CalcLinkDisplacementBounds(const ompl::base::State* s1, const ompl::base::State* s2,
                                  std::vector<double>& link_d, std::vector<double>& pair_d) const;

  /// True when the local path s1 -> s2 is certainly blocked by the environment, proven without
  /// a collision query: at one of the states CheckMotion checks — the middle one (checked
  /// first, as CheckMotionCertified does), then about 8 more evenly spread — an upright box or
  /// cylinder of the robot's root link overlaps an upright box of the environment near the
  /// root's path by more than 1 mm in every direction (exact box and disc tests), so
  /// CheckMotion rejects the path too. False when it cannot tell (or the filter leaves the
  /// environment out, or the base is not planned or its mount not upright). A cheap pre-test
  /// for candidates that are often blocked (shortcuts across walls); costs no collision query.
  bool ProvesBlocked(const ompl::base::State* s1, const ompl::base::State* s2) const;

  /// Number of collision queries run so far (all threads).
  long num_checks() const { return checks_.load(std::memory_order_relaxed); }
  /// Number of clearance certificates computed so far (CheckMotionCertified, CalcFreeSpan).
  long num_certificates() const { return certificates_.load(std::memory_order_relaxed); }

 private:
  struct Scratch;
  Scratch& scratch() const;
  bool IsValidScratch(const ompl::base::State* s, Scratch& sc, const scene::CollisionFilter& filter) const;
  bool CheckMotionImpl(const ompl::base::State* s1, const ompl::base::State* s2, double resolution,
                       const scene::CollisionFilter& filter) const;

  // Clearance certificates: the robot's shapes and the obstacles' world boxes, built once.
  struct CertShape {
    int link = 0;
    Eigen::Isometry3d X_LG = Eigen::Isometry3d::Identity();  // shape frame in the link frame
    Eigen::Vector3d c_G = Eigen::Vector3d::Zero();           // local box centre in G [m]
    Eigen::Vector3d e_G = Eigen::Vector3d::Zero();           // local box half extents [m]
    // Footprint of a box or cylinder whose axis G_z is vertical in W (a rectangle of half
    // extents e_G.xy about G's origin along G_x, G_y, or a disc of radius e_G.x): its xy
    // distance to an obstacle box bounds the shape's gap better than its world box's.
    enum class Footprint { kNone, kBox, kCylinder } footprint = Footprint::kNone;
  };
  struct Motion;  // displacement bounds of one local path (validity.cpp)
  void BuildCertificateData() const;
  // The certificates' boxes of what moves between worlds: other robots, movable objects.
  void BuildWorldBoxes() const;
  mutable bool cert_built_ = false;  // BuildCertificateData ran (under cert_once_)
  bool Certifiable(const scene::CollisionFilter& filter) const;
  Motion CalcMotion(const ompl::base::State* s1, const ompl::base::State* s2, Scratch& sc) const;
  struct ShapePose;  // the robot's shapes at one state (validity.cpp)
  void PoseShapes(const ompl::base::State* s, Scratch& sc, ShapePose& out) const;
  void PoseShapesAt(const std::vector<Eigen::Isometry3d>& X_WL, ShapePose& out) const;
  const std::vector<Eigen::Isometry3d>& CheckedLinkPoses(Scratch& sc) const;
  void SelectNear(const Motion& m, const Eigen::AlignedBox3d& ends_box, const scene::CollisionFilter& filter,
                  Scratch& sc) const;
  double Certify(const Motion& m, const scene::CollisionFilter& filter, double tau_min, double tau_max,
                 const ShapePose& p, const Eigen::AlignedBox3d& robot_box, const Scratch& sc) const;
  bool CheckMotionCertifiedImpl(const ompl::base::State* s1, const ompl::base::State* s2,
                                const scene::CollisionFilter& filter, bool s2_valid) const;
  bool BisectMotion(const ompl::base::State* s1, const ompl::base::State* s2, int n, Scratch& sc,
                    const scene::CollisionFilter& filter) const;

  mutable std::once_flag cert_once_;
  mutable std::vector<CertShape> cert_shapes_;
  mutable std::vector<char> link_arm_moved_;  // per link: moved by a planned non-base entry
  // Per-link and per-self-pair displacement coefficients (BuildCertificateData): link l's
  // points move relative to the root by at most sum_k link_coef_[l * dim + k] |dq_k| (planned
  // non-base entries k, state order) and, by the base, by |dxy| + link_yaw_radius_[l] |dyaw|;
  // the two links of self pair p move relative to each other by at most
  // sum_k pair_coef_[p * dim + k] |dq_k| (only the joints below their common ancestor count).
  mutable std::vector<double> link_coef_, link_yaw_radius_, pair_coef_;
  // ProvesBlocked: the environment's upright boxes (centre, x axis and half extents in xy,
  // height range, world box) and the root link's upright shapes (CertShape indices).
  struct UprightBox {
    Eigen::Vector2d c, u, e;
    double z0 = 0.0, z1 = 0.0;
    Eigen::AlignedBox3d box;
  };
  mutable std::vector<UprightBox> upright_env_;
  mutable std::vector<int> upright_root_shapes_;
  // Only the base planned (the rest rigid at the template): each link's pose in the root
  // frame (PoseShapes composes them with the root's pose instead of running FK); else empty.
  mutable std::vector<Eigen::Isometry3d> X_RL_rigid_;
  mutable std::vector<int> link_shapes_;  // link l's shapes are cert_shapes_[link_shapes_[l], link_shapes_[l + 1])
  // Lower bound on the distance between links a and b at pose p from their shapes [m].
  double ShapePairGap(int a, int b, const ShapePose& p, double enough) const;
  mutable std::vector<Eigen::AlignedBox3d> env_boxes_, object_boxes_, robot_boxes_;
  mutable bool base_upright_ = false;
  mutable bool own_attachments_ = false;
  mutable std::atomic<long> certificates_{0};

  std::shared_ptr<const scene::SceneModel> scene_;
  scene::SceneState state_;
  int robot_;
  const RobotSpace& space_;
  scene::CollisionFilter filter_;
  double resolution_;
  std::vector<double> radii_;
  double radius_yaw_ = 0.0;
  std::uint64_t serial_;
  mutable std::mutex mutex_;
  mutable std::map<std::thread::id, std::unique_ptr<Scratch>> pool_;
  mutable std::atomic<long> checks_{0};
};

/// OMPL adaptor: StateValidityChecker over a RobotValidity (which must outlive it).
class StateValidity : public ompl::base::StateValidityChecker {
 public:
  StateValidity(const ompl::base::SpaceInformationPtr& si, const RobotValidity& validity)
      : ompl::base::StateValidityChecker(si), validity_(validity) {}
  bool isValid(const ompl::base::State* state) const override { return validity_.IsValid(state); }

 private:
  const RobotValidity& validity_;
};

/// OMPL adaptor: MotionValidator at the RobotValidity's physical resolution. checkMotion(s1, s2)
/// is RobotValidity::CheckMotionCertified (CheckMotion's verdict, fewer queries); the variant
/// reporting the last valid state checks in order from s1 (CheckMotionFrom).
class MotionValidity : public ompl::base::MotionValidator {
 public:
  MotionValidity(const ompl::base::SpaceInformationPtr& si, const RobotValidity& validity)
      : ompl::base::MotionValidator(si), validity_(validity) {}
  bool checkMotion(const ompl::base::State* s1, const ompl::base::State* s2) const override;
  bool checkMotion(const ompl::base::State* s1, const ompl::base::State* s2,
                   std::pair<ompl::base::State*, double>& last_valid) const override;

 private:
  const RobotValidity& validity_;
};

/// A SpaceInformation for `validity` with the two adaptors installed and set up.
ompl::base::SpaceInformationPtr MakeSpaceInformation(const RobotValidity& validity);

}  // namespace imap::planning
