#include "core/planning/motion_planner.h"

#include <fmt/format.h>

#include <chrono>
#include <ompl/base/ProblemDefinition.h>
#include <ompl/base/ScopedState.h>
#include <ompl/geometric/planners/prm/PRM.h>
#include <ompl/geometric/planners/rrt/RRT.h>
#include <ompl/geometric/planners/rrt/RRTConnect.h>

#include "core/common/check.h"
#include "core/planning/path_tools.h"
#include "core/planning/vis_prm.h"
#include "core/robot/ik_numeric.h"
#include "core/robot/kinematics.h"

namespace imap::planning {

namespace ob = ompl::base;
namespace og = ompl::geometric;
using Clock = std::chrono::steady_clock;

const char* PlannerTypeName(PlannerType type) {
  switch (type) {
    case PlannerType::kRrt: return "rrt";
    case PlannerType::kRrtConnect: return "rrt_connect";
    case PlannerType::kPrm: return "prm";
    case PlannerType::kVisibilityPrm: return "visibility_prm";
    case PlannerType::kRoadmap: return "roadmap";
  }
  return "?";
}

const char* PlanStatusName(PlanStatus status) {
  switch (status) {
    case PlanStatus::kSuccess: return "success";
    case PlanStatus::kInvalidStart: return "invalid_start";
    case PlanStatus::kInvalidGoal: return "invalid_goal";
    case PlanStatus::kNoPath: return "no_path";
    case PlanStatus::kTimeout: return "timeout";
    case PlanStatus::kCancelled: return "cancelled";
  }
  return "?";
}

namespace {

double SecondsSince(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

std::string DescribeCollision(const scene::SceneModel& scene, const scene::SceneState& state, int robot,
                              const Eigen::VectorXd& q) {
  scene::CollisionData data(scene);
  const auto pairs = scene::FindCollisions(scene, state, robot, q, data, {}, 3);
  std::string s;
  for (const auto& p : pairs) s += fmt::format("{}{} - {}", s.empty() ? "" : ", ", p.a, p.b);
  return s.empty() ? std::string("out of bounds") : s;
}

void CheckRequest(const PathRequest& r) {
  IMAP_CHECK_ARG(r.scene != nullptr, "PathRequest.scene is null");
  IMAP_CHECK_ARG(r.robot >= 0 && r.robot < static_cast<int>(r.scene->robots().size()),
                 fmt::format("PathRequest.robot {} out of range [0, {})", r.robot, r.scene->robots().size()));
  const robot::RobotModel& model = r.scene->robots()[static_cast<std::size_t>(r.robot)].model();
  model.CheckConfiguration(r.start, "PathRequest.start");
  model.CheckConfiguration(r.goal, "PathRequest.goal");
  IMAP_CHECK_ARG(model.WithinLimits(r.start, 1e-9), "PathRequest.start is outside the joint limits");
  IMAP_CHECK_ARG(model.WithinLimits(r.goal, 1e-9), "PathRequest.goal is outside the joint limits");
  IMAP_CHECK_ARG(r.time_limit > 0.0 && std::isfinite(r.time_limit),
                 fmt::format("PathRequest.time_limit must be > 0 s, got {}", r.time_limit));
  IMAP_CHECK_ARG(r.resolution > 0.0 && std::isfinite(r.resolution),
                 fmt::format("PathRequest.resolution must be > 0 m, got {}", r.resolution));
  IMAP_CHECK_ARG(r.shortcut_attempts >= 0,
                 fmt::format("PathRequest.shortcut_attempts must be >= 0, got {}", r.shortcut_attempts));
  if (r.planner == PlannerType::kRoadmap) {
    IMAP_CHECK_ARG(r.roadmap != nullptr, "PathRequest.roadmap is null but planner is 'roadmap'");
    IMAP_CHECK_ARG(&r.roadmap->scene() == r.scene.get() && r.roadmap->robot() == r.robot,
                   "PathRequest.roadmap was built for another scene or robot");
  }
}

std::unique_ptr<ob::Planner> MakePlanner(PlannerType type, const ob::SpaceInformationPtr& si, const RobotSpace& space,
                                         const RobotValidity& validity, const PathRequest& r) {
  switch (type) {
    case PlannerType::kRrt: return std::make_unique<og::RRT>(si);
    case PlannerType::kPrm: return std::make_unique<og::PRM>(si);
    case PlannerType::kVisibilityPrm: {
      auto p = std::make_unique<VisibilityPrm>(si, space, validity, Rng::Derive(r.seed, 3));
      p->set_vis_params(r.vis_prm);
      return p;
    }
    case PlannerType::kRrtConnect:
    case PlannerType::kRoadmap: break;
  }
  return std::make_unique<og::RRTConnect>(si);
}

/// The query objects of one request (Roadmap::QueryContext): for kRoadmap the roadmap's kept
/// context for the request's fixed entries and world (given back on destruction), otherwise
/// built for the request (the roadmap's space options and resolution when one is given, else
/// r.space, its base region defaulting to the environment's, and r.resolution).
struct ContextLease {
  ContextLease(const PathRequest& r, const scene::SceneState& state)
      : roadmap(r.planner == PlannerType::kRoadmap ? r.roadmap.get() : nullptr) {
    if (roadmap != nullptr) {
      context = roadmap->TakeContext(r.start, state);
      return;
    }
    const scene::RobotInstance& ri = r.scene->robots()[static_cast<std::size_t>(r.robot)];
    SpaceOptions so = r.roadmap ? r.roadmap->options().space : r.space;
    if (so.base_region.isEmpty()) so.base_region = CalcEnvironmentRegion(*r.scene);
    const double resolution = r.roadmap ? r.roadmap->options().resolution : r.resolution;
    context = std::make_unique<Roadmap::QueryContext>();
    context->space = std::make_unique<RobotSpace>(ri.collision->robot, r.start, so);
    context->validity = std::make_unique<RobotValidity>(r.scene, state, r.robot, *context->space,
                                                        scene::CollisionFilter{}, resolution);
    context->si = MakeSpaceInformation(*context->validity);
  }
  ~ContextLease() {
    if (roadmap != nullptr) roadmap->ReturnContext(std::move(context));
  }
  ContextLease(const ContextLease&) = delete;
  ContextLease& operator=(const ContextLease&) = delete;
  Roadmap* roadmap;
  std::unique_ptr<Roadmap::QueryContext> context;
};

PlanStatus StopStatus(const StopToken& stop) {
  if (stop.stop_requested() && stop.reason() != StopReason::kDeadline) return PlanStatus::kCancelled;
  return PlanStatus::kTimeout;
}

}  // namespace

PathResult PlanPath(const PathRequest& r) {
  const auto t0 = Clock::now();
  CheckRequest(r);
  const scene::SceneModel& scene = *r.scene;
  const scene::RobotInstance& ri = scene.robots()[static_cast<std::size_t>(r.robot)];
  const robot::RobotModel& model = ri.model();
  PathResult out;
  out.joint_names = model.q_names();
  out.solved_by = r.planner;

  const scene::SceneState state = r.state ? *r.state : scene::SceneState(scene);
  // The space, validity and SpaceInformation: a warm roadmap's context for this world (kept
  // across requests, given back when `lease` goes, after every state allocated from it), or
  // this request's own.
  ContextLease lease(r, state);
  const RobotSpace& space = *lease.context->space;
  const RobotValidity& validity = *lease.context->validity;
  const ob::SpaceInformationPtr& si = lease.context->si;
  const long checks0 = validity.num_checks();
  const int mismatch = space.FirstTemplateMismatch(r.goal);
  IMAP_CHECK_ARG(mismatch < 0, fmt::format("PathRequest.goal entry '{}' = {} differs from the start's {} but is not "
                                           "planned (SpaceOptions.plan_base / plan_hand)",
                                           mismatch < 0 ? "" : model.q_name(mismatch), mismatch < 0 ? 0.0 : r.goal[mismatch],
                                           mismatch < 0 ? 0.0 : r.start[mismatch]));
  const double resolution = validity.resolution();
  SetSamplerSeed(space, Rng::Derive(r.seed, 1));
  auto finish = [&](PlanStatus status, std::string reason) {
    out.status = status;
    out.reason = std::move(reason);
    out.planning_time = SecondsSince(t0);
    out.collision_checks = validity.num_checks() - checks0;
    if (r.roadmap) out.roadmap = r.roadmap->stats();
    return out;
  };

  const Progress& progress = r.progress;
  progress.Report("checking", 0.0, "checking the start and the goal");
  if (!validity.IsValidConfiguration(r.start))
    return finish(PlanStatus::kInvalidStart, "start in collision: " + DescribeCollision(scene, state, r.robot, r.start));
  if (!validity.IsValidConfiguration(r.goal))
    return finish(PlanStatus::kInvalidGoal, "goal in collision: " + DescribeCollision(scene, state, r.robot, r.goal));

  const auto deadline = std::min(t0 + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(r.time_limit)),
                                 r.stop.deadline());
  const StopToken& stop = r.stop;
  // Progress while a planner searches, from its termination condition (evaluated every
  // iteration, by OMPL's PRM also on its helper thread). `growing` is set while our
  // Visibility-PRM searches: it is single-threaded, so its graph may be read there.
  const VisibilityPrm* growing = nullptr;
  const char* searching_with = "";
  const double budget = std::max(1e-9, std::chrono::duration<double>(deadline - t0).count());
  auto report_search = [&] {
    if (!progress.due()) return;
    const double f = 0.1 + 0.7 * std::min(1.0, SecondsSince(t0) / budget);
    if (growing != nullptr) {
      progress.Report("searching", f,
                      fmt::format("visibility_prm roadmap: {} nodes, {} components", growing->graph().num_nodes(),
                                  growing->graph().num_components()));
    } else {
      progress.Report("searching", f, searching_with);
    }
  };
  const ob::PlannerTerminationCondition ptc([&] {
    report_search();
    return Clock::now() >= deadline || stop.stop_requested();
  });

  ob::ScopedState<> s(si), g(si);
  space.ToState(r.start, s.get());
  space.ToState(r.goal, g.get());
  std::unique_ptr<og::PathGeometric> path;

  if (r.planner == PlannerType::kRoadmap) {
    RoadmapQueryOptions qo;
    qo.shortcut_attempts = r.simplify ? r.shortcut_attempts : 0;
    qo.feed_back = r.feed_back;
    qo.endpoints_valid = true;  // checked above in this world
    progress.Report("connecting", 0.05, "connecting start and goal to the warm roadmap");
    RoadmapQuery q = r.roadmap->Query(si, space, validity, r.start, r.goal, qo, stop);
    out.revalidated_edges = q.revalidated_edges;
    if (q.found) {
      path = std::move(q.path);
    } else if (ptc()) {
      return finish(StopStatus(stop), "roadmap query: " + q.reason);
    } else {
      out.solved_by = PlannerType::kRrtConnect;  // fallback within the remaining time
    }
  }
  if (!path) {
    const PlannerType type = r.planner == PlannerType::kRoadmap ? PlannerType::kRrtConnect : r.planner;
    auto pdef = std::make_shared<ob::ProblemDefinition>(si);
    pdef->setStartAndGoalStates(s, g);
    std::unique_ptr<ob::Planner> planner = MakePlanner(type, si, space, validity, r);
    planner->setProblemDefinition(pdef);
    planner->setup();
    searching_with = PlannerTypeName(type);
    if (type == PlannerType::kVisibilityPrm) growing = static_cast<const VisibilityPrm*>(planner.get());
    progress.Report("searching", 0.1, searching_with);
    const ob::PlannerStatus status = planner->solve(ptc);
    growing = nullptr;
    if (status != ob::PlannerStatus::EXACT_SOLUTION || !pdef->hasExactSolution()) {
      if (type == PlannerType::kVisibilityPrm) {
        const auto& vp = static_cast<const VisibilityPrm&>(*planner);
        out.roadmap.nodes = vp.graph().num_nodes();
        out.roadmap.edges = vp.graph().num_edges();
        out.roadmap.components = vp.graph().num_components();
        out.roadmap.guards = vp.graph().num_guards();
      }
      if (ptc()) return finish(StopStatus(stop), fmt::format("{}: no path within the time limit", PlannerTypeName(type)));
      if (type != PlannerType::kVisibilityPrm)
        return finish(PlanStatus::kNoPath, fmt::format("{}: planner gave up without a path", PlannerTypeName(type)));
      return finish(PlanStatus::kNoPath,
                    fmt::format("{}: roadmap covers the free space (coverage > 1 - 1/{}) without joining start and goal",
                                PlannerTypeName(type), r.vis_prm.max_failures));
    }
    if (type == PlannerType::kVisibilityPrm) {
      const auto& vp = static_cast<const VisibilityPrm&>(*planner);
      out.roadmap.nodes = vp.graph().num_nodes();
      out.roadmap.edges = vp.graph().num_edges();
      out.roadmap.components = vp.graph().num_components();
      out.roadmap.guards = vp.graph().num_guards();
    }
    path = std::make_unique<og::PathGeometric>(*pdef->getSolutionPath()->as<og::PathGeometric>());
    // The planner's first / last states are copies of s and g; make them exact.
    si->copyState(path->getState(0), s.get());
    si->copyState(path->getState(path->getStateCount() - 1), g.get());
  }

  const bool from_roadmap = r.planner == PlannerType::kRoadmap && out.solved_by == PlannerType::kRoadmap;
  if (r.simplify && !from_roadmap) {
    progress.Report("shortcutting", 0.8, "shortcutting the path");
    Rng rng(Rng::Derive(r.seed, 2));
    ShortcutPath(*path, validity, rng, r.shortcut_attempts, stop);
  }
  // Never trust a planner: the returned path is re-checked at the validator's resolution.
  progress.Report("validating", 0.9, "re-checking the path at the motion resolution");
  int bad = -1;
  if ((!from_roadmap || r.recheck_roadmap_paths) && !ValidatePath(*path, validity, resolution, &bad))
    return finish(PlanStatus::kNoPath, fmt::format("re-validation of the path failed at segment {}", bad));
  // A fallback solution, verified in this world, feeds the roadmap (valid statically too when
  // the robot is the roadmap's and nothing is attached).
  if (r.planner == PlannerType::kRoadmap && out.solved_by == PlannerType::kRrtConnect && r.feed_back &&
      space.MatchesTemplate(r.roadmap->space().q_template()) && state.attachments.empty()) {
    r.roadmap->AddPath(*path, &validity);
  }
  out.waypoints = PathToConfigurations(*path, space, r.start, r.goal);
  out.length = CalcPathLength(*path);
  return finish(PlanStatus::kSuccess, "");
}

PrevalidationResult PrevalidateRoadmap(Roadmap& roadmap, std::shared_ptr<const scene::SceneState> state,
                                       const StopToken& stop) {
  const auto t0 = Clock::now();
  const scene::SceneModel& scene = roadmap.scene();
  const scene::RobotInstance& ri = scene.robots()[static_cast<std::size_t>(roadmap.robot())];
  const Eigen::VectorXd& q = ri.q_start;
  // The world's context stays with the roadmap: the first queries in this world reuse it.
  std::unique_ptr<Roadmap::QueryContext> context = roadmap.TakeContext(q, state ? *state : scene::SceneState(scene));
  const RobotSpace& space = *context->space;
  const RobotValidity& validity = *context->validity;
  const long checks0 = validity.num_checks();
  RoadmapQueryOptions qo;
  qo.shortcut_attempts = 0;
  qo.feed_back = false;
  qo.validate_all = true;
  RoadmapQuery res = roadmap.Query(context->si, space, validity, q, q, qo, stop);
  PrevalidationResult out;
  out.revalidated_edges = res.revalidated_edges;
  out.invalidated_edges = res.invalidated_edges;
  out.collision_checks = validity.num_checks() - checks0;
  res.path.reset();  // lives in the context's space
  roadmap.ReturnContext(std::move(context));
  out.seconds = SecondsSince(t0);
  return out;
}

PathResult PlanApproach(const ApproachRequest& a) {
  const auto t0 = Clock::now();
  const PathRequest& r = a.path;
  CheckRequest(r);
  IMAP_CHECK_ARG(a.approach_T.norm() > 1e-9, "ApproachRequest.approach_T must be a non-zero direction");
  IMAP_CHECK_ARG(a.distance >= 0.0 && std::isfinite(a.distance),
                 fmt::format("ApproachRequest.distance must be >= 0 m, got {}", a.distance));
  IMAP_CHECK_ARG(a.steps >= 1, fmt::format("ApproachRequest.steps must be >= 1, got {}", a.steps));
  IMAP_CHECK_ARG(a.object >= -1 && a.object < static_cast<int>(r.scene->objects().size()),
                 fmt::format("ApproachRequest.object {} out of range [-1, {})", a.object, r.scene->objects().size()));
  const scene::SceneModel& scene = *r.scene;
  const scene::RobotInstance& ri = scene.robots()[static_cast<std::size_t>(r.robot)];
  const robot::RobotModel& model = ri.model();

  SpaceOptions so = r.roadmap ? r.roadmap->options().space : r.space;
  if (so.base_region.isEmpty()) so.base_region = CalcEnvironmentRegion(scene);
  RobotSpace space(ri.collision->robot, r.start, so);
  // The straight part: from the grasp back along the approach axis, the non-planned entries
  // (the open hand) at the start's values.
  Eigen::VectorXd q_line = r.goal;
  {
    std::vector<bool> planned(static_cast<std::size_t>(model.num_q()), false);
    for (int i : space.planned()) planned[static_cast<std::size_t>(i)] = true;
    for (int i = 0; i < model.num_q(); ++i)
      if (!planned[static_cast<std::size_t>(i)]) q_line[i] = r.start[i];
  }
  const robot::IkChain chain = robot::MakeArmChain(model);
  robot::RobotData data(model);
  robot::CalcForwardKinematics(model, q_line, data, ri.X_WM);
  const Eigen::Isometry3d X_WT = robot::CalcToolPose(model, data);
  const Eigen::Vector3d a_W = X_WT.linear() * a.approach_T.normalized();
  std::vector<Eigen::VectorXd> line{q_line};  // grasp first, pre-grasp last
  Rng rng(Rng::Derive(r.seed, 7));
  robot::NumericIkOptions ik;
  ik.max_restarts = 0;
  for (int k = 1; k <= a.steps; ++k) {
    Eigen::Isometry3d X_WTk = X_WT;
    X_WTk.translation() -= a_W * (a.distance * k / a.steps);
    Eigen::VectorXd q = line.back();
    const robot::NumericIkResult res = robot::SolveIkNumeric(model, chain, X_WTk, q, data, rng, ik, ri.X_WM);
    if (!res.solved || !model.WithinLimits(q, 1e-9)) {
      PathResult out;
      out.joint_names = model.q_names();
      out.status = PlanStatus::kNoPath;
      out.reason = fmt::format("approach: no IK solution {:.3f} m back along the approach axis", a.distance * k / a.steps);
      out.planning_time = SecondsSince(t0);
      return out;
    }
    line.push_back(q);
  }
  // The straight approach and the closing may touch the grasped object: check them in a world
  // where it is out of the way.
  scene::SceneState line_state = r.state ? *r.state : scene::SceneState(scene);
  if (a.object >= 0)
    line_state.X_WO[static_cast<std::size_t>(a.object)] = Eigen::Translation3d(1e4, 1e4, 1e4) * Eigen::Isometry3d::Identity();
  RobotSpace line_space(ri.collision->robot, q_line, so);
  SpaceOptions so_all = so;
  so_all.plan_hand = true;
  RobotSpace close_space(ri.collision->robot, r.goal, so_all);
  const double resolution = r.roadmap ? r.roadmap->options().resolution : r.resolution;
  RobotValidity line_validity(r.scene, line_state, r.robot, line_space, scene::CollisionFilter{}, resolution);
  RobotValidity close_validity(r.scene, line_state, r.robot, close_space, scene::CollisionFilter{}, resolution);
  auto fail = [&](std::string reason) {
    PathResult out;
    out.joint_names = model.q_names();
    out.status = PlanStatus::kNoPath;
    out.reason = std::move(reason);
    out.planning_time = SecondsSince(t0);
    out.collision_checks = line_validity.num_checks() + close_validity.num_checks();
    return out;
  };
  ob::ScopedState<> sa(line_space.space()), sb(line_space.space());
  for (std::size_t i = 0; i < line.size(); ++i) {
    line_space.ToState(line[i], sa.get());
    if (!line_validity.IsValid(sa.get())) return fail(fmt::format("approach: straight segment blocked at {} of {}", i, a.steps));
    if (i > 0) {
      line_space.ToState(line[i - 1], sb.get());
      if (!line_validity.CheckMotion(sa.get(), sb.get()))
        return fail(fmt::format("approach: straight segment blocked between {} and {}", i - 1, i));
    }
  }
  const bool closes = !(q_line.array() == r.goal.array()).all();
  if (closes) {
    ob::ScopedState<> ca(close_space.space()), cb(close_space.space());
    close_space.ToState(q_line, ca.get());
    close_space.ToState(r.goal, cb.get());
    if (!close_validity.CheckMotion(ca.get(), cb.get())) return fail("approach: closing the hand collides");
  }

  // Transit to the pre-grasp in the real world, within the remaining time.
  PathRequest transit = r;
  transit.goal = line.back();
  transit.time_limit = std::max(1e-3, r.time_limit - SecondsSince(t0));
  PathResult out = PlanPath(transit);
  if (!out.ok()) {
    out.reason = "approach: transit to the pre-grasp failed: " + out.reason;
    out.planning_time = SecondsSince(t0);
    return out;
  }
  for (std::size_t i = line.size() - 1; i-- > 0;) {
    line_space.ToState(line[i + 1], sa.get());
    line_space.ToState(line[i], sb.get());
    out.length += line_space.space()->distance(sa.get(), sb.get());
    out.waypoints.push_back(line[i]);
  }
  if (closes) {
    ob::ScopedState<> ca(close_space.space()), cb(close_space.space());
    close_space.ToState(q_line, ca.get());
    close_space.ToState(r.goal, cb.get());
    out.length += close_space.space()->distance(ca.get(), cb.get());
    out.waypoints.push_back(r.goal);
  }
  out.collision_checks += line_validity.num_checks() + close_validity.num_checks();
  out.planning_time = SecondsSince(t0);
  return out;
}

}  // namespace imap::planning
