#pragma once
/// @file
/// Grasp planning with object decomposition (thesis 4.5-4.6): the non-convex
/// grasp planner (algorithm 15) and interactive double grasps (algorithm 16).
///
/// A component of the decomposition guides the search — its inertial axes give
/// the candidate frames (3.2) — but every grasp is realised on the *whole*
/// object: contacts are found on the whole object's surface, force closure and
/// quality use the whole object's centre of mass and torque scale, and the hand
/// must be collision-free with the whole object and the obstacles. So a grasp on
/// the neck of a bottle whose body is too wide for the gripper (thesis fig. 4.11)
/// is a real grasp of the bottle.
///
/// Iteration order: the decomposition tree's nodes in creation order, i.e. the
/// two components of the first cut, then those of the second, ... (one
/// decomposition iteration at a time, thesis 4.5.1). A component is the union of
/// the leaf parts below its node.

#include <optional>
#include <string>
#include <vector>

#include "core/common/stop_token.h"
#include "core/decomposition/decomposition.h"
#include "core/grasp/grasp_planner.h"

namespace imap::grasp {

/// Thesis 4.5.1: plan component by component as the decomposition goes, stopping at the first
/// success, or decompose completely and plan on every final part.
enum class DecompositionStrategy {
  kIterative,  ///< components in tree order; stop once max_grasps grasps are found
  kComplete,   ///< every leaf part; the best max_grasps over all of them
};

/// "iterative" / "complete".
const char* ToString(DecompositionStrategy strategy);

/// Options of the non-convex planner.
struct NonConvexOptions {
  GraspPlannerOptions grasp;  ///< per component; grasp.max_grasps = grasps wanted in all
  DecompositionStrategy strategy = DecompositionStrategy::kIterative;
  /// Try the whole object (tree node 0) before its components.
  bool try_whole_first = false;
};

/// One component tried.
struct ComponentAttempt {
  int node = -1;            ///< tree node (0 = the whole object)
  int num_triangles = 0;    ///< of the component mesh
  double volume = 0.0;      ///< [m^3]
  int grasps = 0;           ///< grasps kept from it
  int evaluated = 0;        ///< candidates evaluated on it
  double ms = 0.0;
};

/// Outcome: grasps on the whole object (frame O), best first.
struct NonConvexGraspResult {
  GraspPlanStatus status = GraspPlanStatus::kNoGrasp;
  std::string reason;
  std::vector<Grasp> grasps;
  std::vector<int> grasp_node;              ///< per grasp: the component (tree node) it came from
  std::vector<ComponentAttempt> attempts;   ///< in the order tried
  double torque_scale = 0.0;                ///< of the whole object [1/m]
};

/// The mesh of tree node `node`: its leaf parts appended (internal caps included; it is used
/// for mass properties and frames, which are additive). Throws InvalidArgument for a bad node.
geometry::Mesh ComponentMesh(const decomposition::DecompositionResult& decomposition, int node);

/// Thesis algorithm 15 on `whole` (the object, frame O) decomposed as `decomposition` (in O).
/// `world` holds the whole object and the obstacles (null: the object only). `filter` as in
/// PlanGrasps (e.g. the whole-robot stage). Deterministic; throws InvalidArgument for bad options.
NonConvexGraspResult PlanNonConvexGrasps(const GraspObject& whole,
                                         const decomposition::DecompositionResult& decomposition,
                                         const HandModel& hand, const NonConvexOptions& options,
                                         const GraspCollisionWorld* world, const StopToken& stop = {},
                                         const GraspFilter& filter = {});

/// Options of the double-grasp planner.
struct DoubleGraspOptions {
  GraspPlannerOptions grasp;  ///< per hand and component; max_grasps = candidates kept per side (8)
  int max_tries = 16;         ///< component pairs (decomposition iterations) tried at most, >= 1
  DoubleGraspOptions() { grasp.max_grasps = 8; }
};

/// Two grasps on different components of one object, hands mutually collision-free.
struct DoubleGrasp {
  Grasp first;            ///< by the first hand
  Grasp second;           ///< by the second hand
  int first_node = -1;    ///< component (tree node) of each
  int second_node = -1;
  double quality = 0.0;   ///< min(first.quality.total, second.quality.total)
};

/// Outcome of PlanDoubleGrasps.
struct DoubleGraspResult {
  GraspPlanStatus status = GraspPlanStatus::kNoGrasp;
  std::string reason;
  std::optional<DoubleGrasp> grasp;
  int tries = 0;               ///< component pairs tried
  int pairs_checked = 0;       ///< grasp pairs tested for hand-hand collision
  int pairs_colliding = 0;     ///< of which the hands intersected
  std::vector<ComponentAttempt> attempts;
};

/// Accepts a pair of grasps (e.g. the two whole robots do not collide); empty = always.
using GraspPairFilter = std::function<bool(const Grasp& first, const Grasp& second)>;

/// Thesis algorithm 16: for each cut of the decomposition in order, plan grasps with `first` on
/// one of its two components and with `second` on the other (both assignments), and keep the
/// best pair whose hands do not intersect (HandBodiesIntersect) and that `pair_filter` accepts.
/// Stops at the first cut giving a pair, after options.max_tries cuts, or when the tree is
/// exhausted (stop reason in `reason`). Per-hand filters as in PlanGrasps (robot stages).
DoubleGraspResult PlanDoubleGrasps(const GraspObject& whole, const decomposition::DecompositionResult& decomposition,
                                   const HandModel& first, const HandModel& second,
                                   const DoubleGraspOptions& options, const GraspCollisionWorld* world,
                                   const StopToken& stop = {}, const GraspFilter& first_filter = {},
                                   const GraspFilter& second_filter = {}, const GraspPairFilter& pair_filter = {});

}  // namespace imap::grasp
