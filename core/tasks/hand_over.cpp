#include "core/tasks/hand_over.h"

#include <fmt/format.h>

#include <algorithm>
#include <optional>

#include "core/common/check.h"
#include "core/common/rng.h"
#include "core/grasp/robot_double_grasp.h"
#include "core/grasp/robot_grasp.h"
#include "core/planning/roadmap.h"
#include "core/robot/kinematics.h"
#include "core/scene/collision_checker.h"
#include "core/tasks/state_machine.h"

namespace imap::tasks {

using Clock = std::chrono::steady_clock;
using Eigen::Isometry3d;
using Eigen::Vector2d;
using Eigen::VectorXd;

namespace {

enum class State {
  kDecompose,
  kDoubleGrasp,
  kExchange,
  kCompatibility,
  kGiverReach,
  kGiverTransfer,
  kReceiverReach,
  kGiverRelease,
  kFallbackPlace,
  kFallbackPickPlace,
  kDone,
  kFailed,
};

struct Context {
  Context(std::shared_ptr<const scene::SceneModel> scene_in, const scene::SceneState& start_in, int giver_in,
          int receiver_in, int object_in, const HandOverOptions& options_in, StopToken stop_in,
          Clock::time_point deadline_in, const MotionOptions& giver_motion, const MotionOptions& receiver_motion,
          HandOverPlan& plan_in)
      : scene(std::move(scene_in)),
        start(start_in),
        giver(giver_in),
        receiver(receiver_in),
        object(object_in),
        options(options_in),
        stop(std::move(stop_in)),
        deadline(deadline_in),
        giver_motions(scene, giver, giver_motion, deadline, stop),
        receiver_motions(scene, receiver, receiver_motion, deadline, stop),
        plan(plan_in) {}
  std::shared_ptr<const scene::SceneModel> scene;
  const scene::SceneState& start;
  int giver;
  int receiver;
  int object;
  const HandOverOptions& options;
  StopToken stop;
  Clock::time_point deadline;
  MotionPlanner giver_motions;
  MotionPlanner receiver_motions;
  HandOverPlan& plan;

  std::shared_ptr<const grasp::SceneGraspTarget> target;
  decomposition::DecompositionResult decomposition;
  /// options.non_convex with the double grasp's decomposition (set by RunDecompose).
  std::optional<NonConvexFallback> non_convex;
  std::optional<decomposition::DecompositionResult> fallback_decomposition;  ///< TaskGrasps' slot
  std::string receiver_planner;  ///< the planner of the receiver's fallback grasp
  std::string no_double_grasp;        ///< why the double grasp failed (fallback reason)
  std::vector<ExchangeConfiguration> exchanges;
  std::size_t exchange = 0;           ///< the exchange configuration being tried
  Eigen::VectorXd q_pick;             ///< the giver holding the object at its start pose
  Eigen::VectorXd q_lift;
  PlaceTarget fallback_place;
  /// Placements near the receiver (sampled once, nearest first), and the next one to try: when
  /// the giver cannot take the object to one, the next is tried.
  std::optional<std::vector<Placement>> fallback_candidates;
  std::size_t fallback_next = 0;
  int fallback_tried = 0;
  bool expired() const { return stop.stop_requested() || Clock::now() >= deadline; }
  const std::string& object_name() const { return scene->objects()[static_cast<std::size_t>(object)].name; }
  const std::string& robot_name(int r) const { return scene->robots()[static_cast<std::size_t>(r)].name; }
};

Vector2d BaseXy(const scene::SceneModel& scene, const scene::SceneState& state, int robot) {
  const scene::RobotInstance& ri = scene.robots()[static_cast<std::size_t>(robot)];
  robot::RobotData data(ri.model());
  robot::CalcForwardKinematics(ri.model(), state.q[static_cast<std::size_t>(robot)], data, ri.X_WM);
  return data.X_WL[0].translation().head<2>();
}

OperatorStatus RunDecompose(Context& c) {
  c.target = grasp::PrepareSceneGraspTarget(*c.scene, c.start, c.object);
  c.decomposition = decomposition::Decompose(c.target->grasp_object->mesh, c.options.decomposition, c.stop);
  if (c.decomposition.stop_reason == decomposition::StopReason::kStopped) {
    return {Flag::kStopped, std::string(ToString(c.stop.reason()))};
  }
  if (c.options.non_convex) {
    c.non_convex = *c.options.non_convex;
    c.non_convex->decomposition = c.options.decomposition;
    c.non_convex->precomputed = std::make_shared<const decomposition::DecompositionResult>(c.decomposition);
  }
  if (c.decomposition.parts.size() < 2) {
    c.no_double_grasp = fmt::format("'{}' does not decompose into two parts ({})", c.object_name(),
                                    decomposition::StopReasonName(c.decomposition.stop_reason));
    return {Flag::kNoSolution, c.no_double_grasp};
  }
  return {};
}

OperatorStatus RunDoubleGrasp(Context& c) {
  grasp::DoubleGraspOptions o = c.options.double_grasp;
  o.grasp.seed = Rng::Derive(c.options.seed, 1);
  const grasp::RobotDoubleGraspResult r =
      grasp::PlanRobotDoubleGrasps(*c.scene, c.start, c.giver, c.receiver, *c.target, c.decomposition, o, c.stop);
  if (!r.grasp) {
    c.no_double_grasp = fmt::format("no double grasp of '{}' for '{}' and '{}': {}", c.object_name(),
                                    c.robot_name(c.giver), c.robot_name(c.receiver), r.reason);
    return {c.stop.stop_requested() ? Flag::kStopped : Flag::kNoSolution, c.no_double_grasp};
  }
  const Isometry3d& X_WO = c.target->X_WO;
  c.plan.giver_grasp = MakeHeldGrasp(c.scene->robots()[static_cast<std::size_t>(c.giver)].model(), X_WO,
                                     r.grasp->first, 0);
  c.plan.receiver_grasp = MakeHeldGrasp(c.scene->robots()[static_cast<std::size_t>(c.receiver)].model(), X_WO,
                                        r.grasp->second, 1);
  c.q_pick = r.grasp->first.q;
  return {};
}

OperatorStatus RunExchange(Context& c) {
  LoopProblem p;
  p.object = c.object;
  p.robot_a = c.giver;
  p.grasp_a = c.plan.giver_grasp;
  p.robot_b = c.receiver;
  p.grasp_b = c.plan.receiver_grasp;
  Eigen::AlignedBox2d region = c.options.exchange_region;
  if (region.isEmpty()) {
    region.extend(BaseXy(*c.scene, c.start, c.giver));
    region.extend(BaseXy(*c.scene, c.start, c.receiver));
    region.min().array() -= 1.0;
    region.max().array() += 1.0;
    region = region.intersection(planning::CalcEnvironmentRegion(*c.scene));
  }
  p.xy_lower = region.min();
  p.xy_upper = region.max();
  p.z_bounds = c.options.exchange_height;
  p.keep_upright = true;
  p.R_upright = c.target->X_WO.linear();
  HoldingData da(*c.scene, c.giver), db(*c.scene, c.receiver);
  const std::shared_ptr<ExchangeCache>& cache = c.options.exchange_cache;
  const std::uint64_t key = ExchangeCache::Key(p);
  c.exchanges.clear();
  if (cache) {
    if (const auto learnt = cache->Find(key)) {
      for (const ExchangeConfiguration& x : *learnt)
        if (IsExchangeValid(*c.scene, c.start, p, x, da, db)) c.exchanges.push_back(x);
      c.plan.exchange_source = "cache";
    }
  }
  LoopResult r;
  if (c.exchanges.empty()) {
    LoopOptions lo = c.options.loop;
    lo.seed = Rng::Derive(c.options.seed, 2);
    if (cache) lo.count = std::max(lo.count, c.options.learn_count);
    r = SampleExchangeConfigurations(*c.scene, c.start, p, da, db, lo, c.stop);
    c.exchanges = r.configurations;
    c.plan.exchange_source = cache ? "learnt" : "sampled";
    if (cache && !c.exchanges.empty()) cache->Store(key, c.exchanges);
  }
  c.exchange = 0;
  // Shortest drive first: the exchange whose bases are nearest to where the robots stand.
  const Vector2d giver_xy = BaseXy(*c.scene, c.start, c.giver), receiver_xy = BaseXy(*c.scene, c.start, c.receiver);
  auto travel = [&](const ExchangeConfiguration& x) {
    scene::SceneState s = c.start;
    s.q[static_cast<std::size_t>(c.giver)] = x.q_a;
    s.q[static_cast<std::size_t>(c.receiver)] = x.q_b;
    return (BaseXy(*c.scene, s, c.giver) - giver_xy).norm() + (BaseXy(*c.scene, s, c.receiver) - receiver_xy).norm();
  };
  std::vector<std::pair<double, std::size_t>> order;
  for (std::size_t i = 0; i < c.exchanges.size(); ++i) order.emplace_back(travel(c.exchanges[i]), i);
  std::stable_sort(order.begin(), order.end(), [](const auto& a, const auto& b) { return a.first < b.first; });
  std::vector<ExchangeConfiguration> sorted;
  for (const auto& [d, i] : order) sorted.push_back(c.exchanges[i]);
  c.exchanges = std::move(sorted);
  if (c.exchanges.empty()) {
    return {r.status.ok() ? Flag::kNoSolution : r.status.flag,
            fmt::format("no exchange configuration: {} ({} object poses: {} empty closure, {} colliding, {} without "
                        "arm solution, {} robot pairs colliding)",
                        r.status.reason, r.object_samples, r.closure_empty, r.object_collisions, r.no_chain_solution,
                        r.pair_collisions)};
  }
  return {};
}

OperatorStatus RunCompatibility(Context& c) {
  // The double grasp's configuration of the giver, re-checked as a holding configuration (the
  // object attached, the hand closed on it); otherwise search one.
  scene::SceneState held = c.start;
  AttachHeld(*c.scene, held, c.giver, c.object, c.plan.giver_grasp);
  scene::CollisionData cd(*c.scene);
  if (!IsHoldingInCollision(*c.scene, held, c.giver, c.q_pick, cd)) return {};
  HoldingData data(*c.scene, c.giver);
  HoldingOptions holding = c.options.holding;
  holding.stop = c.stop;
  Rng rng(Rng::Derive(c.options.seed, 3));
  const int support = FindRestingSupport(*c.scene, c.object, c.target->X_WO);
  const HoldingResult h = FindHoldingConfiguration(*c.scene, c.start, c.object, c.plan.giver_grasp, c.target->X_WO,
                                                   SupportBody(*c.scene, support), data, rng, holding);
  if (!h.status.ok()) return {h.status.flag, "the giver's grasp at the start pose: " + h.status.reason};
  c.q_pick = h.q;
  return {};
}

OperatorStatus RunGiverReach(Context& c) {
  return c.giver_motions.Reach(c.start, c.start.q[static_cast<std::size_t>(c.giver)], c.q_pick, c.plan.giver_grasp,
                               c.object, c.plan.motions);
}

OperatorStatus RunGiverTransfer(Context& c) {
  const ExchangeConfiguration& x = c.exchanges[c.exchange];
  const int support = FindRestingSupport(*c.scene, c.object, c.target->X_WO);
  OperatorStatus st =
      c.giver_motions.Lift(c.start, c.q_pick, c.plan.giver_grasp, c.object, support, c.plan.motions, &c.q_lift);
  if (!st.ok()) return st;
  return c.giver_motions.Transfer(c.start, c.q_lift, x.q_a, c.plan.giver_grasp, c.object, c.plan.motions);
}

/// The world at the exchange: the giver at its exchange configuration, the object at the
/// exchange pose (not attached).
scene::SceneState ExchangeWorld(const Context& c) {
  const ExchangeConfiguration& x = c.exchanges[c.exchange];
  scene::SceneState w = c.start;
  w.q[static_cast<std::size_t>(c.giver)] = x.q_a;
  w.X_WO[static_cast<std::size_t>(c.object)] = x.X_WO;
  return w;
}

OperatorStatus RunReceiverReach(Context& c) {
  const ExchangeConfiguration& x = c.exchanges[c.exchange];
  return c.receiver_motions.Reach(ExchangeWorld(c), c.start.q[static_cast<std::size_t>(c.receiver)], x.q_b,
                                  c.plan.receiver_grasp, c.object, c.plan.motions);
}

OperatorStatus RunGiverRelease(Context& c) {
  const ExchangeConfiguration& x = c.exchanges[c.exchange];
  scene::SceneState w = ExchangeWorld(c);
  w.q[static_cast<std::size_t>(c.receiver)] = x.q_b;
  AttachHeld(*c.scene, w, c.receiver, c.object, c.plan.receiver_grasp);
  VectorXd q_end;
  return c.giver_motions.Release(w, x.q_a, c.start.q[static_cast<std::size_t>(c.giver)], c.plan.giver_grasp,
                                 c.object, c.plan.motions, &q_end);
}

/// A motion failed at exchange configuration c.exchange: try the next one from the giver's
/// transit again.
State NextExchange(Context& c) {
  if (c.exchange + 1 >= c.exchanges.size()) return State::kFailed;
  ++c.exchange;
  c.plan.motions.clear();
  return State::kGiverReach;
}

OperatorStatus RunFallbackPlace(Context& c) {
  // Placements on the supports, nearest to the receiver first, where the receiver can grasp
  // the object.
  if (!c.fallback_candidates) {
    const Vector2d base = BaseXy(*c.scene, c.start, c.receiver);
    const geometry::Mesh& mesh = *c.scene->objects()[static_cast<std::size_t>(c.object)].mesh;
    const std::vector<RestingPose> poses = CalcRestingPoses(mesh);
    const int current = FindRestingPose(poses, c.start.X_WO[static_cast<std::size_t>(c.object)]);
    scene::CollisionData cd(*c.scene);
    std::vector<Placement> candidates;
    for (std::size_t s = 0; s < c.scene->supports().size() && !poses.empty(); ++s) {
      PlacementOptions po;
      po.count = 2;
      po.max_samples = 100;
      po.seed = Rng::Derive(c.options.seed, 50 + s);
      if (current >= 0) po.resting = {current};
      // Sample within 1 m of the receiver's base where the support comes that close.
      const PlacementResult r = SamplePlacements(*c.scene, c.start, c.object, static_cast<int>(s), poses, po, cd);
      candidates.insert(candidates.end(), r.placements.begin(), r.placements.end());
    }
    std::stable_sort(candidates.begin(), candidates.end(), [&](const Placement& a, const Placement& b) {
      return (a.X_WO.translation().head<2>() - base).norm() < (b.X_WO.translation().head<2>() - base).norm();
    });
    c.fallback_candidates = std::move(candidates);
  }
  const std::vector<Placement>& candidates = *c.fallback_candidates;
  for (; c.fallback_next < candidates.size(); ++c.fallback_next) {
    if (c.fallback_tried >= c.options.fallback_candidates || c.expired()) break;
    const Placement& p = candidates[c.fallback_next];
    ++c.fallback_tried;
    scene::SceneState at = c.start;
    at.X_WO[static_cast<std::size_t>(c.object)] = p.X_WO;
    grasp::GraspPlannerOptions go = c.options.double_grasp.grasp;
    go.max_grasps = 1;
    go.seed = Rng::Derive(c.options.seed, 60 + static_cast<std::uint64_t>(c.fallback_tried));
    const TaskGraspResult t =
        TaskGrasps(*c.scene, at, c.receiver, c.object, go, c.non_convex, &c.fallback_decomposition, c.stop);
    const grasp::RobotGraspResult& g = t.grasps;
    if (g.grasps.empty()) continue;
    c.receiver_planner = t.planner;
    c.plan.receiver_grasp =
        MakeHeldGrasp(c.scene->robots()[static_cast<std::size_t>(c.receiver)].model(), p.X_WO, g.grasps[0], 1);
    c.plan.q_receiver = g.grasps[0].q;
    c.fallback_place.kind = PlaceTarget::Kind::kPose;
    c.fallback_place.X_WO = p.X_WO;
    c.fallback_place.support = p.support;
    ++c.fallback_next;
    // With a non-convex fallback configured the trace says which planner gave the grasp.
    if (c.non_convex) return {Flag::kSuccess, fmt::format("receiver's grasp: {}", c.receiver_planner)};
    return {};
  }
  return {Flag::kNoSolution, fmt::format("no placement near '{}' where it can grasp '{}' and '{}' can put it ({} of {} "
                                         "tried)",
                                         c.robot_name(c.receiver), c.object_name(), c.robot_name(c.giver),
                                         c.fallback_tried, candidates.size())};
}

OperatorStatus RunFallbackPickPlace(Context& c) {
  PickPlaceOptions o = c.options.fallback;
  o.time_limit = std::max(1e-3, std::chrono::duration<double>(c.deadline - Clock::now()).count());
  o.seed = Rng::Derive(c.options.seed, 4);
  o.motion = c.options.giver_motion;
  o.non_convex = c.non_convex;
  const PickPlacePlan pp = PlanPickPlace(c.scene, c.start, c.giver, c.object, c.fallback_place, o, c.stop);
  for (TraceEntry e : pp.trace.entries()) {
    e.state = "pick_place/" + e.state;
    c.plan.trace.Add(std::move(e));
  }
  if (!pp.ok()) return {pp.status.flag, "pick-and-place near the receiver: " + pp.status.reason};
  c.plan.motions = pp.motions;
  c.plan.giver_grasp = pp.grasps[static_cast<std::size_t>(pp.steps.back().grasp)];
  c.plan.X_WO_final = pp.X_WO_final;
  c.plan.final_support = pp.final_support;
  return {};
}

}  // namespace

HandOverPlan PlanHandOver(std::shared_ptr<const scene::SceneModel> scene, const scene::SceneState& state, int giver,
                          int receiver, int object, const HandOverOptions& options, const StopToken& stop) {
  const auto t0 = Clock::now();
  IMAP_CHECK_ARG(scene != nullptr, "PlanHandOver: scene is null");
  const int nr = static_cast<int>(scene->robots().size());
  IMAP_CHECK_ARG(giver >= 0 && giver < nr, fmt::format("PlanHandOver: giver index {} out of range [0, {})", giver, nr));
  IMAP_CHECK_ARG(receiver >= 0 && receiver < nr,
                 fmt::format("PlanHandOver: receiver index {} out of range [0, {})", receiver, nr));
  IMAP_CHECK_ARG(giver != receiver, "PlanHandOver: the giver and the receiver are the same robot");
  IMAP_CHECK_ARG(object >= 0 && object < static_cast<int>(scene->objects().size()),
                 fmt::format("PlanHandOver: object index {} out of range [0, {})", object, scene->objects().size()));
  IMAP_CHECK_ARG(options.time_limit > 0.0 && std::isfinite(options.time_limit),
                 fmt::format("HandOverOptions.time_limit must be > 0 s, got {}", options.time_limit));
  IMAP_CHECK_ARG(options.fallback_candidates >= 1, "HandOverOptions.fallback_candidates must be >= 1");
  IMAP_CHECK_ARG(options.learn_count >= 1, "HandOverOptions.learn_count must be >= 1");
  for (const scene::Attachment& a : state.attachments) {
    IMAP_CHECK_ARG(a.object != object, fmt::format("PlanHandOver: object '{}' is attached to a robot",
                                                   scene->objects()[static_cast<std::size_t>(object)].name));
  }
  const auto deadline =
      t0 + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(options.time_limit));
  HandOverPlan plan;
  MotionOptions gm = options.giver_motion;
  gm.seed = Rng::Derive(options.seed, 5);
  MotionOptions rm = options.receiver_motion;
  rm.seed = Rng::Derive(options.seed, 6);
  rm.resolution = gm.resolution;
  Context c(scene, state, giver, receiver, object, options, stop, deadline, gm, rm, plan);

  auto or_fallback = [](State next) {
    return [next](Flag f, const Context& cx) {
      if (f == Flag::kSuccess) return next;
      if (f != Flag::kStopped && cx.options.allow_fallback) return State::kFallbackPlace;
      return State::kFailed;
    };
  };
  auto after_motion = [](State next) {
    return [next](Flag f, const Context& cx) {
      if (f == Flag::kSuccess) return next;
      if (f == Flag::kStopped) return State::kFailed;
      return NextExchange(const_cast<Context&>(cx));
    };
  };
  StateMachine<State, Context> m(State::kDone, "done", State::kFailed, "failed");
  m.AddState(State::kDecompose, "decomposition", OperatorKind::kObjectDecomposition, TimeLimited(RunDecompose),
             or_fallback(State::kDoubleGrasp));
  m.AddState(State::kDoubleGrasp, "double_grasp", OperatorKind::kInteractiveGrasp, TimeLimited(RunDoubleGrasp),
             or_fallback(State::kExchange));
  m.AddState(State::kExchange, "exchange_configurations", OperatorKind::kLoopGenerator, TimeLimited(RunExchange),
             {{Flag::kSuccess, State::kCompatibility}}, State::kFailed);
  m.AddState(State::kCompatibility, "compatibility", OperatorKind::kCompatibility, TimeLimited(RunCompatibility),
             {{Flag::kSuccess, State::kGiverReach}}, State::kFailed);
  m.AddState(State::kGiverReach, "giver_transit", OperatorKind::kPathPlanner, TimeLimited(RunGiverReach),
             {{Flag::kSuccess, State::kGiverTransfer}}, State::kFailed);
  m.AddState(State::kGiverTransfer, "giver_transfer", OperatorKind::kPathPlanner, TimeLimited(RunGiverTransfer),
             after_motion(State::kReceiverReach));
  m.AddState(State::kReceiverReach, "receiver_transit", OperatorKind::kPathPlanner, TimeLimited(RunReceiverReach),
             after_motion(State::kGiverRelease));
  m.AddState(State::kGiverRelease, "giver_release", OperatorKind::kRelease, TimeLimited(RunGiverRelease),
             after_motion(State::kDone));
  m.AddState(State::kFallbackPlace, "fallback_placement", OperatorKind::kStablePlacements, TimeLimited(RunFallbackPlace),
             {{Flag::kSuccess, State::kFallbackPickPlace}}, State::kFailed);
  // A placement the giver cannot reach: the next one near the receiver.
  m.AddState(State::kFallbackPickPlace, "fallback_pick_place", OperatorKind::kPathPlanner, TimeLimited(RunFallbackPickPlace),
             [](Flag f, const Context&) {
               if (f == Flag::kSuccess) return State::kDone;
               return f == Flag::kStopped ? State::kFailed : State::kFallbackPlace;
             });
  const MachineResult run = m.Run(State::kDecompose, c, plan.trace, stop, 64, options.progress);
  if (run.succeeded) {
    plan.status = {};
    plan.fallback = !c.no_double_grasp.empty();
    plan.fallback_reason = c.no_double_grasp;
    if (!plan.fallback) {
      plan.exchange = c.exchanges[c.exchange];
      plan.X_WO_final = plan.exchange->X_WO;
      plan.final_support = -1;
    }
  } else {
    plan.status = plan.trace.FailureStatus("hand-over failed");
    plan.motions.clear();
  }
  plan.planning_time = std::chrono::duration<double>(Clock::now() - t0).count();
  return plan;
}

}  // namespace imap::tasks
