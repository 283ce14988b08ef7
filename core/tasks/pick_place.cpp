#include "core/tasks/pick_place.h"

#include <fmt/format.h>

#include <algorithm>
#include <limits>

#include "core/common/check.h"
#include "core/common/rng.h"
#include "core/grasp/robot_grasp.h"
#include "core/scene/collision_checker.h"
#include "core/tasks/state_machine.h"

namespace imap::tasks {

using Clock = std::chrono::steady_clock;
using Eigen::Isometry3d;
using Eigen::Vector2d;
using Eigen::VectorXd;

int FindRestingSupport(const scene::SceneModel& scene, int object, const Isometry3d& X_WO, double tolerance) {
  IMAP_CHECK_ARG(object >= 0 && object < static_cast<int>(scene.objects().size()),
                 fmt::format("FindRestingSupport: object index {} out of range [0, {})", object, scene.objects().size()));
  const scene::Body& body = scene.objects()[static_cast<std::size_t>(object)];
  IMAP_CHECK_ARG(body.mesh != nullptr && !body.mesh->vertices.empty(),
                 fmt::format("object '{}' has no surface mesh", body.name));
  double z_min = std::numeric_limits<double>::infinity();
  for (const Eigen::Vector3d& v : body.mesh->vertices) z_min = std::min(z_min, (X_WO * v).z());
  const Vector2d xy = X_WO.translation().head<2>();
  for (std::size_t s = 0; s < scene.supports().size(); ++s) {
    const scene::Support& sup = scene.supports()[s];
    if (std::abs(z_min - sup.height) <= tolerance && PolygonContains(sup.polygon_W, xy)) return static_cast<int>(s);
  }
  return -1;
}

TaskGraspResult TaskGrasps(const scene::SceneModel& scene, const scene::SceneState& state, int robot, int object,
                           const grasp::GraspPlannerOptions& options, const std::optional<NonConvexFallback>& fallback,
                           std::optional<decomposition::DecompositionResult>* decomposition, const StopToken& stop) {
  TaskGraspResult out;
  out.grasps = grasp::PlanRobotGrasps(scene, state, robot, object, options, stop);
  out.plain_found = static_cast<int>(out.grasps.grasps.size());
  out.planner = "plain planner";
  if (!out.grasps.grasps.empty() || !fallback || stop.stop_requested()) return out;
  IMAP_CHECK_ARG(decomposition != nullptr, "TaskGrasps: a fallback needs a decomposition slot");
  const std::string plain_reason = out.grasps.reason.empty() ? std::string("none found") : out.grasps.reason;
  const auto target = grasp::PrepareSceneGraspTarget(scene, state, object);
  if (!*decomposition && fallback->precomputed) *decomposition = *fallback->precomputed;
  if (!*decomposition) {
    try {
      *decomposition = decomposition::Decompose(target->grasp_object->mesh, fallback->decomposition, stop);
    } catch (const InvalidArgument& e) {
      out.planner = fmt::format("plain planner (the non-convex fallback could not decompose the object: {})", e.what());
      return out;
    }
  }
  const decomposition::DecompositionResult& parts = **decomposition;
  grasp::NonConvexGraspResult nc;
  grasp::NonConvexOptions nco;
  nco.grasp = options;
  nco.strategy = fallback->strategy;
  nco.try_whole_first = fallback->try_whole_first;
  out.grasps = grasp::PlanRobotGrasps(scene, state, robot, *target, options, stop,
                                      [&](const grasp::HandModel& hand, const grasp::GraspFilter& filter) {
                                        nc = grasp::PlanNonConvexGrasps(*target->grasp_object, parts, hand, nco,
                                                                        target->world.get(), stop, filter);
                                        grasp::GraspPlanResult r;
                                        r.status = nc.status;
                                        r.reason = nc.reason;
                                        r.grasps = nc.grasps;
                                        r.torque_scale = nc.torque_scale;
                                        for (const grasp::ComponentAttempt& a : nc.attempts)
                                          r.stats.evaluated += a.evaluated;
                                        return r;
                                      });
  out.non_convex = true;
  out.planner = fmt::format(
      "non-convex planner ({}; {} components of a {}-part decomposition tried): the plain planner found no grasp ({})",
      grasp::ToString(fallback->strategy), nc.attempts.size(), parts.parts.size(), plain_reason);
  return out;
}

namespace {

enum class State { kGraspSet, kPlacements, kCompatibility, kRegrasp, kReach, kCarry, kRelease, kDone, kFailed };

/// How many times a motion failure sends the controller back to compatibility with the grasp
/// of the failed sequence excluded.
constexpr int kMaxMotionRetries = 3;

struct Context {
  Context(std::shared_ptr<const scene::SceneModel> scene_in, const scene::SceneState& start_in, int robot_in,
          int object_in, const PlaceTarget& target_in, const PickPlaceOptions& options_in, StopToken stop_in,
          Clock::time_point deadline_in, const MotionOptions& motion, PickPlacePlan& plan_in)
      : scene(std::move(scene_in)),
        start(start_in),
        robot(robot_in),
        object(object_in),
        target(target_in),
        options(options_in),
        stop(std::move(stop_in)),
        deadline(deadline_in),
        motions(scene, robot, motion, deadline, stop),
        holding(*scene, robot),
        plan(plan_in),
        q(start.q[static_cast<std::size_t>(robot)]),
        world(start) {}
  std::shared_ptr<const scene::SceneModel> scene;
  const scene::SceneState& start;
  int robot;
  int object;
  const PlaceTarget& target;
  const PickPlaceOptions& options;
  StopToken stop;
  Clock::time_point deadline;  ///< the task's time limit
  MotionPlanner motions;
  HoldingData holding;
  PickPlacePlan& plan;
  Progress grasp_progress;  ///< the grasp_set state's share of options.progress
  /// The object's decomposition for the non-convex fallback, once computed.
  std::optional<decomposition::DecompositionResult> decomposition;
  bool expired() const { return stop.stop_requested() || Clock::now() >= deadline; }

  ObjectPose pick;
  std::vector<ObjectPose> places;
  std::vector<char> excluded;  ///< per grasp: a motion with it failed
  int retries = 0;
  std::size_t step = 0;          ///< the step being carried out
  VectorXd q;                    ///< the robot's configuration after the motions so far
  scene::SceneState world;       ///< the world after the motions so far (object resting)
  const robot::RobotModel& model() const { return scene->robots()[static_cast<std::size_t>(robot)].model(); }
  const HeldGrasp& grasp_of(std::size_t s) const {
    return plan.grasps[static_cast<std::size_t>(plan.steps[s].grasp)];
  }
};

const std::string& ObjectName(const Context& c) { return c.scene->objects()[static_cast<std::size_t>(c.object)].name; }

/// Appends `more` to the grasp set, skipping grasps whose tool pose in O is within 1 mm and
/// 0.01 rad of one already there.
void AddGrasps(const robot::RobotModel& model, const Isometry3d& X_WO, const std::vector<grasp::RobotGrasp>& more,
               std::vector<HeldGrasp>& grasps) {
  for (const grasp::RobotGrasp& rg : more) {
    HeldGrasp h = MakeHeldGrasp(model, X_WO, rg, static_cast<int>(grasps.size()));
    bool seen = false;
    for (const HeldGrasp& g : grasps) {
      const Eigen::AngleAxisd d(g.X_OT.linear().transpose() * h.X_OT.linear());
      if ((g.X_OT.translation() - h.X_OT.translation()).norm() < 1e-3 && std::abs(d.angle()) < 1e-2) seen = true;
    }
    if (!seen) grasps.push_back(std::move(h));
  }
}

OperatorStatus RunGraspSet(Context& c) {
  grasp::GraspPlannerOptions go = c.options.grasp;
  go.seed = Rng::Derive(c.options.seed, 1);
  go.progress = c.grasp_progress;
  const TaskGraspResult t = TaskGrasps(*c.scene, c.start, c.robot, c.object, go, c.options.non_convex, &c.decomposition,
                                       c.stop);
  const grasp::RobotGraspResult& r = t.grasps;
  if (c.stop.stop_requested()) return {Flag::kStopped, "grasp planning stopped"};
  if (r.grasps.empty()) {
    return {Flag::kNoSolution,
            fmt::format("no grasp of '{}' reachable by the robot at the pick pose: {}{}", ObjectName(c),
                        r.reason.empty() ? std::string("none found") : r.reason,
                        t.non_convex ? fmt::format(" (tried: {})", t.planner) : std::string())};
  }
  AddGrasps(c.model(), c.pick.X_WO, r.grasps, c.plan.grasps);
  c.excluded.assign(c.plan.grasps.size(), 0);
  // With a fallback configured the trace says which planner gave the grasps.
  if (c.options.non_convex) return {Flag::kSuccess, fmt::format("{}: {} grasps", t.planner, r.grasps.size())};
  return {};
}

OperatorStatus RunPlacements(Context& c) {
  const PlaceTarget& t = c.target;
  if (t.kind == PlaceTarget::Kind::kPose) {
    const int support = t.support >= 0 ? t.support : FindRestingSupport(*c.scene, c.object, t.X_WO);
    if (support < 0)
      return {Flag::kInvalidInput, "the place pose does not rest on any support of the scene (lowest point within 2 mm "
                                   "of a support's height, origin inside its polygon)"};
    c.places = {{t.X_WO, support}};
    return {};
  }
  const geometry::Mesh& mesh = *c.scene->objects()[static_cast<std::size_t>(c.object)].mesh;
  const std::vector<RestingPose> poses = CalcRestingPoses(mesh);
  if (poses.empty()) return {Flag::kNoSolution, fmt::format("'{}' has no stable resting face", ObjectName(c))};
  scene::CollisionData cd(*c.scene);
  PlacementOptions po;
  po.count = c.options.place_candidates;
  po.seed = Rng::Derive(c.options.seed, 2);
  po.region_W = t.region_W;
  // The way the object rests now first (a glass stays upright), then any stable way.
  const int current = FindRestingPose(poses, c.pick.X_WO);
  PlacementResult r;
  if (current >= 0) {
    po.resting = {current};
    r = SamplePlacements(*c.scene, c.start, c.object, t.support, poses, po, cd);
  }
  if (r.placements.empty()) {
    po.resting.clear();
    r = SamplePlacements(*c.scene, c.start, c.object, t.support, poses, po, cd);
  }
  if (r.placements.empty()) {
    return {Flag::kNoSolution,
            fmt::format("no free stable placement of '{}' on '{}' ({} samples: {} outside, {} in collision)",
                        ObjectName(c), c.scene->supports()[static_cast<std::size_t>(t.support)].name, r.samples,
                        r.outside, r.in_collision)};
  }
  c.places.clear();
  for (const Placement& p : r.placements) c.places.push_back({p.X_WO, p.support});
  return {};
}

OperatorStatus RunCompatibility(Context& c) {
  c.plan.steps.clear();
  int pick_ok = 0, tested = 0;
  Flag worst = Flag::kUnreachable;
  for (std::size_t g = 0; g < c.plan.grasps.size(); ++g) {
    if (c.excluded[g]) continue;
    for (std::size_t p = 0; p < c.places.size(); ++p) {
      if (c.expired()) return {Flag::kStopped, "compatibility: time limit reached"};
      CompatibilityOptions co;
      co.holding = c.options.holding;
      co.holding.stop = c.stop;
      co.seed = Rng::Derive(c.options.seed, 1000 + g * c.places.size() + p);
      const CompatibilityResult r =
          CheckCompatibility(*c.scene, c.start, c.object, c.plan.grasps[g], c.pick, c.places[p], c.holding, co);
      ++tested;
      if (r.failed == FailedPose::kPick) break;  // this grasp cannot even pick
      if (p == 0) ++pick_ok;
      if (r.compatible()) {
        RegraspStep a{RegraspMove::kStart, 0, c.pick.X_WO, c.pick.support, static_cast<int>(g), r.q_pick};
        RegraspStep b{RegraspMove::kTransfer, 1, c.places[p].X_WO, c.places[p].support, static_cast<int>(g),
                      r.q_place};
        c.plan.steps = {a, b};
        return {};
      }
      if (r.status.flag == Flag::kInCollision) worst = Flag::kInCollision;
    }
  }
  return {worst, fmt::format("no grasp is compatible with both poses ({} grasps, {} can pick, {} pairs tested)",
                             c.plan.grasps.size(), pick_ok, tested)};
}

OperatorStatus RunRegrasp(Context& c) {
  // Grasps reachable at the place poses join the set (the graph needs grasps that only work
  // there), then intermediate placements on every support.
  for (std::size_t p = 0; p < std::min<std::size_t>(2, c.places.size()); ++p) {
    scene::SceneState at_place = c.start;
    at_place.X_WO[static_cast<std::size_t>(c.object)] = c.places[p].X_WO;
    grasp::GraspPlannerOptions go = c.options.grasp;
    go.seed = Rng::Derive(c.options.seed, 10 + p);
    const grasp::RobotGraspResult r =
        TaskGrasps(*c.scene, at_place, c.robot, c.object, go, c.options.non_convex, &c.decomposition, c.stop).grasps;
    AddGrasps(c.model(), c.places[p].X_WO, r.grasps, c.plan.grasps);
  }
  c.excluded.resize(c.plan.grasps.size(), 0);
  RegraspProblem problem;
  problem.object = c.object;
  for (std::size_t g = 0; g < c.plan.grasps.size(); ++g)
    if (!c.excluded[g]) problem.grasps.push_back(c.plan.grasps[g]);
  if (problem.grasps.empty()) return {Flag::kNoSolution, "every grasp failed in a motion"};
  problem.pick = c.pick;
  const geometry::Mesh& mesh = *c.scene->objects()[static_cast<std::size_t>(c.object)].mesh;
  const std::vector<RestingPose> poses = CalcRestingPoses(mesh);
  scene::CollisionData cd(*c.scene);
  for (std::size_t s = 0; s < c.scene->supports().size() && !poses.empty(); ++s) {
    PlacementOptions po;
    po.count = c.options.intermediate_per_support;
    po.max_samples = 100;
    po.seed = Rng::Derive(c.options.seed, 100 + s);
    const PlacementResult r = SamplePlacements(*c.scene, c.start, c.object, static_cast<int>(s), poses, po, cd);
    problem.intermediate.insert(problem.intermediate.end(), r.placements.begin(), r.placements.end());
  }
  RegraspResult best;
  best.status = {Flag::kNoSolution, "no place candidate"};
  for (std::size_t p = 0; p < c.places.size(); ++p) {
    problem.place = c.places[p];
    RegraspOptions ro;
    ro.holding = c.options.holding;
    ro.seed = Rng::Derive(c.options.seed, 2000 + p);
    RegraspResult r = PlanRegrasp(*c.scene, c.start, problem, c.holding, ro, c.stop);
    if (r.status.ok()) {
      best = std::move(r);
      break;
    }
    if (p == 0 || r.status.flag == Flag::kStopped) best = std::move(r);
    if (best.status.flag == Flag::kStopped) break;
  }
  if (!best.status.ok()) {
    return {best.status.flag, fmt::format("{} ({} grasps, {} intermediate placements)", best.status.reason,
                                          problem.grasps.size(), problem.intermediate.size())};
  }
  // Map the problem's grasp indices back to the grasp set.
  for (RegraspStep& s : best.steps) s.grasp = problem.grasps[static_cast<std::size_t>(s.grasp)].id;
  c.plan.steps = std::move(best.steps);
  return {};
}

OperatorStatus RunReach(Context& c) {
  const RegraspStep& s = c.plan.steps[c.step];
  const OperatorStatus st = c.motions.Reach(c.world, c.q, s.q, c.grasp_of(c.step), c.object, c.plan.motions);
  if (st.ok()) c.q = s.q;
  return st;
}

OperatorStatus RunCarry(Context& c) {
  const RegraspStep& from = c.plan.steps[c.step];
  const RegraspStep& to = c.plan.steps[c.step + 1];
  const HeldGrasp& g = c.grasp_of(c.step);
  VectorXd q_lift;
  OperatorStatus st = c.motions.Lift(c.world, c.q, g, c.object, from.support, c.plan.motions, &q_lift);
  if (!st.ok()) return st;
  std::vector<VectorXd> lowering;
  if (!c.motions.CalcLowering(to.q, lowering))
    return {Flag::kUnreachable, "lower: no arm IK solution above the destination"};
  st = c.motions.Transfer(c.world, q_lift, lowering.front(), g, c.object, c.plan.motions);
  if (!st.ok()) return st;
  c.world.X_WO[static_cast<std::size_t>(c.object)] = to.X_WO;
  st = c.motions.Lower(c.world, std::move(lowering), g, c.object, to.support, c.plan.motions);
  if (!st.ok()) return st;
  c.q = to.q;
  ++c.step;
  return {};
}

OperatorStatus RunRelease(Context& c) {
  VectorXd q_end;
  const OperatorStatus st =
      c.motions.Release(c.world, c.q, c.start.q[static_cast<std::size_t>(c.robot)], c.grasp_of(c.step), c.object,
                        c.plan.motions, &q_end);
  if (st.ok()) c.q = q_end;
  return st;
}

/// After a failed motion: exclude the sequence's grasps and start the motions again.
State RetryOrFail(Context& c) {
  if (c.retries >= kMaxMotionRetries) return State::kFailed;
  ++c.retries;
  for (const RegraspStep& s : c.plan.steps) c.excluded[static_cast<std::size_t>(s.grasp)] = 1;
  c.plan.motions.clear();
  c.plan.steps.clear();
  c.step = 0;
  c.q = c.start.q[static_cast<std::size_t>(c.robot)];
  c.world = c.start;
  return State::kCompatibility;
}

}  // namespace

PickPlacePlan PlanPickPlace(std::shared_ptr<const scene::SceneModel> scene, const scene::SceneState& state, int robot,
                            int object, const PlaceTarget& place, const PickPlaceOptions& options,
                            const StopToken& stop) {
  const auto t0 = Clock::now();
  IMAP_CHECK_ARG(scene != nullptr, "PlanPickPlace: scene is null");
  IMAP_CHECK_ARG(robot >= 0 && robot < static_cast<int>(scene->robots().size()),
                 fmt::format("PlanPickPlace: robot index {} out of range [0, {})", robot, scene->robots().size()));
  IMAP_CHECK_ARG(object >= 0 && object < static_cast<int>(scene->objects().size()),
                 fmt::format("PlanPickPlace: object index {} out of range [0, {})", object, scene->objects().size()));
  IMAP_CHECK_ARG(options.time_limit > 0.0 && std::isfinite(options.time_limit),
                 fmt::format("PickPlaceOptions.time_limit must be > 0 s, got {}", options.time_limit));
  IMAP_CHECK_ARG(options.place_candidates >= 1, "PickPlaceOptions.place_candidates must be >= 1");
  IMAP_CHECK_ARG(options.intermediate_per_support >= 1, "PickPlaceOptions.intermediate_per_support must be >= 1");
  const int num_supports = static_cast<int>(scene->supports().size());
  IMAP_CHECK_ARG(place.support >= (place.kind == PlaceTarget::Kind::kSupport ? 0 : -1) && place.support < num_supports,
                 fmt::format("PlaceTarget.support {} out of range [0, {})", place.support, num_supports));
  for (const scene::Attachment& a : state.attachments) {
    IMAP_CHECK_ARG(a.object != object, fmt::format("PlanPickPlace: object '{}' is attached to a robot",
                                                   scene->objects()[static_cast<std::size_t>(object)].name));
  }
  const auto deadline = t0 + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(options.time_limit));
  // The caller's token carries cancellation (and the request's deadline); the task's own time
  // limit bounds every motion planning call and is checked before each state.
  const StopToken& task_stop = stop;

  PickPlacePlan plan;
  MotionOptions mo = options.motion;
  mo.seed = Rng::Derive(options.seed, 3);
  Context c(scene, state, robot, object, place, options, task_stop, deadline, mo, plan);
  c.pick.X_WO = state.X_WO[static_cast<std::size_t>(object)];
  c.pick.support = FindRestingSupport(*scene, object, c.pick.X_WO);

  StateMachine<State, Context> m(State::kDone, "done", State::kFailed, "failed");
  m.AddState(State::kGraspSet, "grasp_set", OperatorKind::kGraspSet, TimeLimited(RunGraspSet), {{Flag::kSuccess, State::kPlacements}},
             State::kFailed);
  m.AddState(State::kPlacements, "placements", OperatorKind::kStablePlacements, TimeLimited(RunPlacements),
             {{Flag::kSuccess, State::kCompatibility}}, State::kFailed);
  m.AddState(State::kCompatibility, "compatibility", OperatorKind::kCompatibility, TimeLimited(RunCompatibility),
             [](Flag f, const Context& cx) {
               if (f == Flag::kSuccess) return State::kReach;
               if ((f == Flag::kUnreachable || f == Flag::kInCollision) && cx.options.allow_regrasp)
                 return State::kRegrasp;
               return State::kFailed;
             });
  m.AddState(State::kRegrasp, "regrasp", OperatorKind::kRegrasp, TimeLimited(RunRegrasp), {{Flag::kSuccess, State::kReach}},
             State::kFailed);
  auto after_motion = [](State next) {
    return [next](Flag f, const Context& cx) {
      if (f == Flag::kSuccess) return next;
      if (f == Flag::kStopped) return State::kFailed;
      return RetryOrFail(const_cast<Context&>(cx));
    };
  };
  m.AddState(State::kReach, "transit_to_grasp", OperatorKind::kPathPlanner, TimeLimited(RunReach), after_motion(State::kCarry));
  m.AddState(State::kCarry, "transfer", OperatorKind::kPathPlanner, TimeLimited(RunCarry), after_motion(State::kRelease));
  m.AddState(State::kRelease, "release", OperatorKind::kRelease, TimeLimited(RunRelease), [](Flag f, const Context& cx) {
    if (f == Flag::kStopped) return State::kFailed;
    if (f != Flag::kSuccess) return RetryOrFail(const_cast<Context&>(cx));
    if (cx.step + 1 < cx.plan.steps.size()) {
      ++const_cast<Context&>(cx).step;  // a regrasp: the next step grasps again
      return State::kReach;
    }
    return State::kDone;
  });
  c.grasp_progress = m.StateProgress(State::kGraspSet, options.progress);
  const MachineResult run = m.Run(State::kGraspSet, c, plan.trace, c.stop, 96, options.progress);
  if (run.succeeded) {
    plan.status = {};
    for (std::size_t i = 0; i < plan.steps.size(); ++i) {
      PlanPlacement p;
      p.X_WO = plan.steps[i].X_WO;
      p.support = plan.steps[i].support;
      p.role = i == 0 ? PlanPlacement::Role::kPick
                      : (i + 1 == plan.steps.size() ? PlanPlacement::Role::kPlace : PlanPlacement::Role::kIntermediate);
      if (i > 0 && plan.steps[i].move == RegraspMove::kTransit) continue;  // same placement again
      plan.placements.push_back(p);
    }
    plan.X_WO_final = plan.steps.back().X_WO;
    plan.final_support = plan.steps.back().support;
    int transfers = 0;
    for (const RegraspStep& s : plan.steps) transfers += s.move == RegraspMove::kTransfer;
    plan.intermediate_placements = transfers - 1;
  } else {
    plan.status = plan.trace.FailureStatus("pick-and-place failed");
    plan.motions.clear();
  }
  plan.planning_time = std::chrono::duration<double>(Clock::now() - t0).count();
  return plan;
}

}  // namespace imap::tasks
