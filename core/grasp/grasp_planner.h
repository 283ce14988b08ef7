#pragma once
/// @file
/// The random grasp planner of thesis chapter 3 (algorithms 7 and 8) for a
/// free-flying hand: candidate frames from the inertial axes, contacts from the
/// end-effector's generator, filters cheapest first (hand limits inside the
/// generator, force closure, hand collision with the object and the obstacles),
/// then Ferrari–Canny quality with the stable-grasp penalty, best first.
///
/// Determinism: candidates are evaluated in a fixed order in fixed-size chunks;
/// the grasps kept are the first `max_grasps` accepted in candidate order, so
/// the result is bit-identical for any number of threads.

#include <Eigen/Geometry>
#include <array>
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "core/common/progress.h"
#include "core/common/stop_token.h"
#include "core/geometry/mass_properties.h"
#include "core/geometry/mesh.h"
#include "core/geometry/raycast.h"
#include "core/grasp/contact.h"
#include "core/grasp/grasp_frames.h"
#include "core/grasp/gripper3.h"
#include "core/grasp/hand_body.h"
#include "core/grasp/multi_finger.h"
#include "core/grasp/quality.h"
#include "core/grasp/stability.h"
#include "core/grasp/wrench_space.h"

namespace imap::grasp {

/// The object to grasp, immutable and shareable between requests and threads.
struct GraspObject {
  geometry::Mesh mesh;                 ///< in the object frame O [m]
  geometry::MassProperties mass;       ///< density 1 unless given
  std::unique_ptr<geometry::RayCaster> caster;
  double extent = 0.0;                 ///< > bounding-box diagonal [m]
  bool closed = true;                  ///< false: mass properties are approximate
};

/// Builds a GraspObject (mass properties, ray caster). `closed` tells whether
/// the mesh is a closed 2-manifold (mass properties exact).
std::shared_ptr<const GraspObject> MakeGraspObject(geometry::Mesh mesh, bool closed, double density = 1.0);

/// End-effector types (the sidecar's `type`).
enum class EndEffectorType { kGripper3, kBarrett, kHumanHand };

/// Name on the wire: "gripper3", "barrett", "human_hand".
const char* ToString(EndEffectorType type);

/// The hand as the planner sees it.
struct HandModel {
  EndEffectorType type = EndEffectorType::kGripper3;
  Gripper3Model gripper3;
  Gripper3BodyModel gripper3_body;
  MultiFingerHandModel multi;   ///< barrett / human_hand
  double palm_size = 0.09;      ///< multi-finger palm box side [m]
  double palm_thickness = 0.03; ///< [m]
  /// Multi-finger hands: the robot's tool frame T in the palm frame H (identity for a free hand).
  Eigen::Isometry3d X_HT = Eigen::Isometry3d::Identity();
};

/// Planner parameters (all have defaults; ranges checked by PlanGrasps).
struct GraspPlannerOptions {
  GraspFrameOptions frames;
  int spread_steps = 3;          ///< Barrett spread samples in [spread_min, spread_max]
  int standoff_steps = 4;        ///< multi-finger palm standoffs: k / steps of the fingers' reach, k <= steps
  int max_grasps = 10;           ///< stop once this many grasps are accepted, >= 1
  double friction = 0.5;         ///< Coulomb mu > 0
  int cone_edges = 8;            ///< m, 3..64
  QualityMetric quality_metric = QualityMetric::kL1;  ///< epsilon's force bound (quality.h)
  /// Stable-grasp penalty (3.5.2) per region of the contact's triangle. Milder than
  /// StabilityWeights' defaults: on triangulated faces a contact at a face's centre can lie
  /// on a triangle edge, so the border region is penalised by a quarter, not zeroed.
  StabilityWeights stability{0.0, 0.1, 0.25};
  double clearance_weight = 0.0; ///< optional term: + w * min(clearance, clearance_cap)
  double clearance_cap = 0.05;   ///< [m]
  std::uint64_t seed = 0;        ///< orders equal-quality ties; reserved for random perturbations
  int threads = 1;               ///< evaluation threads, >= 1; results do not depend on it
  /// Whole-robot planning (robot_grasp.h): hand grasps tried on the robot at most;
  /// 0 = max(4 * max_grasps, 16).
  int robot_attempts = 0;
  double contact_tolerance = 1e-6;  ///< allowed fingertip penetration in the collision test [m]
  /// With a filter: compute the quality terms only for the grasps the filter accepts, after it
  /// (the filter then sees grasps whose `quality` is not filled in yet). The grasps returned
  /// are the same. PlanRobotGrasps sets it for its own hand stage: the whole-robot stage
  /// rejects many hand grasps (unreachable, wrist blocked), and epsilon is the costliest
  /// free-hand term (a 6-D hull).
  bool quality_after_filter = false;
  /// Progress reports (core/common/progress.h): "frames" while the candidate frames are
  /// generated, then "evaluating" (free hand) or "reaching" (with a filter, e.g. the
  /// whole-robot stage) after each chunk of candidates and each filtered grasp; fraction
  /// max(candidates evaluated / candidates, grasps kept / max_grasps). Results do not depend on it.
  Progress progress;
};

/// Quality terms of a grasp; total = epsilon * (1 - stability_penalty) + clearance_term.
struct GraspQuality {
  double epsilon = 0.0;            ///< Ferrari–Canny (L1 or L-infinity), torques scaled by 1 / max_radius
  double stability_penalty = 0.0;  ///< mean region weight of the contacts, thesis 3.5.2
  double clearance = 0.0;          ///< distance hand - obstacles [m]; inf when none or not weighted
  double clearance_term = 0.0;
  double total = 0.0;
};

/// One planned grasp, in the object frame O.
struct Grasp {
  std::vector<Contact> contacts;   ///< inward normals, tangent t1 for recomputing the quality
  Eigen::Isometry3d X_OG;          ///< grasp frame (relocated by the generator)
  Eigen::Isometry3d X_OH;          ///< hand (palm) pose
  std::vector<std::pair<std::string, double>> hand_joints;  ///< finger values by name [m or rad]
  std::vector<Eigen::Vector3d> fingertips;  ///< fingertip sphere centres [m]
  GraspQuality quality;
  /// The hand's collision primitives at this grasp, in O (spheres, capsules, boxes): what the
  /// collision filter tested; used for hand-hand checks of double grasps.
  std::vector<HandPrimitive> body;
  int candidate = -1;              ///< index in the candidate order
  GraspFrame frame;                ///< the candidate frame it came from
};

/// Per-stage statistics.
struct GraspPlanStats {
  int candidates = 0;           ///< frames x spreads available
  int evaluated = 0;            ///< candidates tried
  int contacts_found = 0;       ///< generator succeeded
  int force_closure = 0;        ///< passed the force-closure filter
  int collision_free = 0;       ///< passed the collision filters
  std::vector<std::pair<std::string, int>> rejected;  ///< reason -> count
  double ms_frames = 0, ms_generate = 0, ms_force_closure = 0, ms_collision = 0, ms_quality = 0, ms_total = 0;
};

enum class GraspPlanStatus { kOk, kNoGrasp, kStopped };

/// Outcome: grasps best first (by total quality, ties by candidate index).
struct GraspPlanResult {
  GraspPlanStatus status = GraspPlanStatus::kNoGrasp;
  std::string reason;
  std::vector<Grasp> grasps;
  GraspPlanStats stats;
  double torque_scale = 0.0;  ///< lambda = 1 / max_radius [1/m]
};

/// What a GraspFilter decides about a grasp that passed the hand's filters.
enum class FilterVerdict {
  kAccept,  ///< keep it (counts towards max_grasps)
  kReject,  ///< drop it and go on
  kStop,    ///< drop it and stop planning (e.g. an attempt budget is spent)
};

/// A later stage run on each grasp that passed the hand's filters, on the
/// calling thread, in candidate order — so its decisions are deterministic
/// whatever the thread count. The whole-robot planner is one (robot_grasp.h):
/// it stops the hand planner as soon as it has enough reachable grasps.
using GraspFilter = std::function<FilterVerdict(const Grasp& grasp)>;

/// Plans grasps on `object` with `hand`, avoiding `world`'s obstacles (world
/// may be null: then only the object is checked, through a world built here).
/// With a `filter`, only grasps it accepts are kept and counted. Candidates are
/// evaluated lazily, a chunk at a time, so planning stops as soon as
/// `max_grasps` are kept. Throws InvalidArgument for out-of-range options.
GraspPlanResult PlanGrasps(const GraspObject& object, const HandModel& hand,
                           const GraspPlannerOptions& options, const GraspCollisionWorld* world,
                           const StopToken& stop = {}, const GraspFilter& filter = {});

/// As PlanGrasps, with the candidate frames given instead of generated from the object's
/// inertial axes: the non-convex planner (nonconvex_planner.h) passes the frames of a
/// component and realises them on the whole object. `frames` must be non-empty.
GraspPlanResult PlanGraspsOnFrames(const GraspObject& object, const HandModel& hand,
                                   const GraspPlannerOptions& options, const std::vector<GraspFrame>& frames,
                                   const GraspCollisionWorld* world, const StopToken& stop = {},
                                   const GraspFilter& filter = {});

}  // namespace imap::grasp
