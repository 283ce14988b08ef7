#pragma once
/// @file
/// The hand-over task planner (thesis 2.4, figure 2.6): the controller's finite-state machine
///   object decomposition (OD_op) -> double grasp (IGP_op, giver + receiver, the receiver a
///   robot or the human model) -> exchange configurations of the closed chain giver - object -
///   receiver - floor (random loop generator, algorithms 4-6) -> compatibility of the giver's
///   grasp with the object's start pose (CT_op) -> giver transit + approach, lift, transfer to
///   the exchange configuration (PP_op) -> receiver transit + approach to it (PP_op) -> the
///   giver releases and retreats.
/// When no double grasp exists (an object too small for two hands, thesis 2.2), the task falls
/// back to a pick-and-place to the place nearest to the receiver where the receiver can grasp
/// the object, and says so (HandOverPlan::fallback).
///
/// The double grasp is planned at the object's start pose, so the giver's grasp comes with a
/// configuration holding it there (its compatibility with the start pose is checked again as a
/// holding configuration); a regrasp before the hand-over is therefore never needed here.

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <memory>
#include <optional>
#include <vector>

#include "core/common/stop_token.h"
#include "core/decomposition/decomposition.h"
#include "core/grasp/nonconvex_planner.h"
#include "core/scene/scene_model.h"
#include "core/tasks/exchange_cache.h"
#include "core/tasks/loop_generator.h"
#include "core/tasks/pick_place.h"
#include "core/tasks/task_motions.h"

namespace imap::tasks {

/// Settings of PlanHandOver.
struct HandOverOptions {
  decomposition::DecompositionOptions decomposition;  ///< for the double grasp (ACD, lambda 1 cm)
  grasp::DoubleGraspOptions double_grasp;
  /// Exchange configurations: `count` are sampled, then tried in order of the robots' base
  /// travel from where they stand (shortest first).
  LoopOptions loop;
  /// Learnt exchange configurations (exchange_cache.h; the server keeps one per scene): when
  /// set, those learnt for the same robots, object, grasps and bounds that are still valid in
  /// the request's world are used; otherwise `learn_count` are sampled and kept.
  std::shared_ptr<ExchangeCache> exchange_cache;
  int learn_count = 12;
  /// Bounds of the exchange (x, y) in W; empty: the bases' bounding box grown by 1 m, within
  /// the environment's bounding box.
  Eigen::AlignedBox2d exchange_region;
  Eigen::Vector2d exchange_height{0.7, 1.4};  ///< bounds of the object's height at the exchange [m]
  MotionOptions giver_motion;     ///< planner, the giver's roadmap, approach, lift
  MotionOptions receiver_motion;  ///< the receiver's roadmap (seed and resolution from giver_motion)
  HoldingOptions holding;
  double time_limit = 30.0;   ///< for the whole task [s]
  std::uint64_t seed = 1;
  bool allow_fallback = true;  ///< pick-and-place near the receiver when no double grasp exists
  PickPlaceOptions fallback;   ///< its settings (time limit: what remains)
  /// When set, the single grasps of the fallback (the receiver's at a placement near it, the
  /// giver's grasp set of the pick-and-place) fall back to the non-convex planner when the
  /// plain planner finds none, on the decomposition of the double grasp (`decomposition`; the
  /// fallback's own decomposition options and `precomputed` are not used).
  std::optional<NonConvexFallback> non_convex;
  int fallback_candidates = 6; ///< placements near the receiver tried for the fallback
  /// Progress reports: the controller's state names as it enters them (decomposition,
  /// double_grasp, exchange_configurations, compatibility, giver_transit, giver_transfer,
  /// receiver_transit, giver_release, fallback_placement, fallback_pick_place); fraction by
  /// state (StateMachine::StateProgress).
  Progress progress;
  HandOverOptions() {
    decomposition.acd.lambda = 0.01;
    loop.count = 3;
  }
};

/// Result of PlanHandOver.
struct HandOverPlan {
  OperatorStatus status;
  Trace trace;
  std::vector<Motion> motions;  ///< in execution order; Motion::robot says whose
  HeldGrasp giver_grasp;
  HeldGrasp receiver_grasp;
  std::optional<ExchangeConfiguration> exchange;
  /// Where the exchange configurations came from: "sampled", "learnt" (sampled and kept in
  /// the cache) or "cache" (learnt by an earlier request, re-checked in this world).
  std::string exchange_source;
  /// No double grasp: the object was placed near the receiver instead (motions are the
  /// giver's pick-and-place, X_WO_final the placement, receiver_grasp a grasp the receiver can
  /// take it with there and q_receiver its configuration).
  bool fallback = false;
  std::string fallback_reason;
  Eigen::VectorXd q_receiver;  ///< fallback: the receiver's grasp configuration at the placement
  Eigen::Isometry3d X_WO_final = Eigen::Isometry3d::Identity();  ///< hand-over: the exchange pose
  int final_support = -1;
  double planning_time = 0.0;  ///< [s]
  bool ok() const { return status.ok(); }
};

/// Plans robot `giver` handing scene object `object` (resting in `state`) to `receiver`.
/// Throws imap::InvalidArgument for bad indices, giver == receiver, an attached object or bad
/// options; planning failures are statuses with the failing operator in the trace.
HandOverPlan PlanHandOver(std::shared_ptr<const scene::SceneModel> scene, const scene::SceneState& state, int giver,
                          int receiver, int object, const HandOverOptions& options = {}, const StopToken& stop = {});

}  // namespace imap::tasks
