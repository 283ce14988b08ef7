// PlanPath: a collision-free path for one scene robot (core/planning/motion_planner.h) —
// transit, transfer (an object attached at the start) or approach to a grasp configuration —
// on the scene's warm roadmap (thesis 2.1.6) or with a single-query planner. Waypoints are full
// configurations, by joint name order `joint_names`.
#include <fmt/format.h>

#include <chrono>

#include "core/common/check.h"
#include "core/planning/motion_planner.h"
#include "core/robot/robot_model.h"
#include "core/scene/collision_checker.h"
#include "core/scene/scene_model.h"
#include "protocol/error_codes.h"
#include "protocol/params.h"
#include "protocol/types/plan_path.h"
#include "protocol/types/world.h"
#include "protocol/wire_types.h"
#include "server/handlers/object_resolver.h"
#include "server/handlers/task_json.h"
#include "server/request_context.h"
#include "server/roadmaps.h"
#include "server/rpc_error.h"
#include "server/server_state.h"
#include "server/world_state.h"

namespace imap::server::handlers {

namespace {
using nlohmann::json;
using Clock = std::chrono::steady_clock;

/// The named configuration `q` over `defaults` (the robot's current configuration).
Eigen::VectorXd ToVector(const protocol::Configuration& q, const std::string& field, const robot::RobotModel& model,
                         const Eigen::VectorXd& defaults) {
  const std::vector<std::pair<std::string, double>> named(q.begin(), q.end());
  try {
    return robot::ConfigurationFromNamed(model, named, &defaults);
  } catch (const InvalidArgument& e) {
    throw protocol::ParamError(fmt::format("{}: {}", field, e.what()));
  }
}

int FailureCode(planning::PlanStatus s) {
  switch (s) {
    case planning::PlanStatus::kInvalidStart: return protocol::kStartInCollision;
    case planning::PlanStatus::kInvalidGoal: return protocol::kGoalInCollision;
    case planning::PlanStatus::kTimeout: return protocol::kTimedOut;
    case planning::PlanStatus::kCancelled: return protocol::kCancelled;
    default: return protocol::kPlanningFailed;
  }
}

/// The object `robot` carries in `state` (the first attached to it), or none.
std::optional<std::string> AttachedTo(const scene::SceneModel& model, const scene::SceneState& state, int robot) {
  for (const scene::Attachment& a : state.attachments)
    if (a.robot == robot) return model.objects()[static_cast<std::size_t>(a.object)].name;
  return std::nullopt;
}

}  // namespace

json HandlePlanPath(RequestContext& ctx) {
  const auto t0 = Clock::now();
  const protocol::PlanPathRequest request = protocol::DecodePlanPathRequest(ctx.params);
  const auto loaded = ctx.scene;
  if (!loaded || !loaded->model) throw RpcError(protocol::kNotFound, "no scene is loaded");
  const std::shared_ptr<const scene::SceneModel>& model = loaded->model;
  const auto robot = model->FindRobot(request.robot);
  if (!robot) {
    throw RpcError(protocol::kNotFound,
                   fmt::format("params.robot: no robot '{}' in scene '{}'", request.robot, model->name()));
  }
  const robot::RobotModel& rm = model->robots()[static_cast<std::size_t>(*robot)].model();

  // The world: the scene's start state, objects moved as asked.
  auto state = std::make_shared<scene::SceneState>(ParseWorld(*loaded, request.world, request.object_poses, nullptr));
  const Eigen::VectorXd current = state->q[static_cast<std::size_t>(*robot)];
  planning::PathRequest req;
  req.scene = model;
  req.robot = *robot;
  req.start = request.start ? ToVector(*request.start, "params.start", rm, current) : current;
  req.goal = ToVector(request.goal, "params.goal", rm, req.start);
  state->q[static_cast<std::size_t>(*robot)] = req.start;

  // Transfer: the object rides with the robot from the start configuration (thesis 2.3.1).
  if (request.attach) {
    const auto obj = model->FindObject(request.attach->object);
    if (!obj)
      throw RpcError(protocol::kNotFound, fmt::format("params.attach.object: no object '{}'", request.attach->object));
    const std::string link = request.attach->link.value_or(rm.description().tool.link);
    try {
      scene::AttachInPlace(*model, *state, *obj, *robot, link);
    } catch (const InvalidArgument& e) {
      throw protocol::ParamError(fmt::format("params.attach: {}", e.what()));
    }
  }
  req.state = state;
  protocol::PlanPathResult result;
  // Warnings of the world the request describes (its start and attachment included).
  if (request.start || request.world || request.object_poses) result.warnings = ToWire(scene::CheckWorld(*model, *state));
  CheckStartFree(*model, *state, *robot, request.start ? "params.start" : "params.world");

  req.planner = ParsePlanner(request.planner.value_or("roadmap"));
  std::string roadmap_state = "none";
  if (req.planner == planning::PlannerType::kRoadmap) {
    req.roadmap = loaded->roadmaps ? loaded->roadmaps->Ready(*robot) : nullptr;
    if (!req.roadmap) {
      // Not ready (still building, disabled or failed): a cold RRT-Connect solve, said so.
      req.planner = planning::PlannerType::kRrtConnect;
      roadmap_state = "not_ready";
    } else {
      roadmap_state = "ready";
    }
  }
  req.time_limit = request.time_limit.value_or(req.time_limit);
  req.resolution = request.resolution.value_or(req.resolution);
  req.seed = static_cast<std::uint64_t>(request.seed.value_or(1));
  req.simplify = request.simplify.value_or(req.simplify);
  req.stop = ctx.stop;
  req.progress = ctx.progress;  // "progress": true

  // Approach: resolved in full before any planning.
  std::optional<planning::ApproachRequest> approach;
  if (request.approach) {
    approach.emplace();
    approach->distance = request.approach->distance.value_or(approach->distance);
    if (const auto& d = request.approach->direction) approach->approach_T = Eigen::Vector3d((*d)[0], (*d)[1], (*d)[2]);
    if (const auto& obj = request.approach->object) {
      const auto o = model->FindObject(*obj);
      if (!o) throw RpcError(protocol::kNotFound, fmt::format("params.approach.object: no object '{}'", *obj));
      approach->object = *o;
    }
  }

  planning::PathResult res;
  try {
    if (approach) {
      approach->path = req;
      res = planning::PlanApproach(*approach);
    } else {
      res = planning::PlanPath(req);
    }
  } catch (const InvalidArgument& e) {
    throw protocol::ParamError(e.what());
  }
  protocol::PlanPathResult::Stats& stats = result.stats;
  stats.planning_time_ms = 1e3 * res.planning_time;
  stats.collision_checks = res.collision_checks;
  stats.revalidated_edges = res.revalidated_edges;
  stats.roadmap = {roadmap_state, res.roadmap.nodes, res.roadmap.edges, res.roadmap.components, res.roadmap.guards};
  stats.elapsed_ms = std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
  if (!res.ok()) {
    if (res.status == planning::PlanStatus::kCancelled) throw StoppedError(ctx.stop.reason());
    throw RpcError(FailureCode(res.status), res.reason,
                   {{"status", planning::PlanStatusName(res.status)}, {"stats", protocol::Encode(stats)}});
  }
  result.robot = request.robot;
  result.planner = planning::PlannerTypeName(req.planner);
  result.solved_by = planning::PlannerTypeName(res.solved_by);
  result.joint_names = res.joint_names;
  for (const Eigen::VectorXd& q : res.waypoints) result.waypoints.emplace_back(q.data(), q.data() + q.size());
  result.length = res.length;
  result.attached = AttachedTo(*model, *state, *robot);
  // Where the world ends up: the robot at the goal, what it carries with it.
  scene::SceneState final_world = *state;
  if (!res.waypoints.empty()) final_world.q[static_cast<std::size_t>(*robot)] = res.waypoints.back();
  result.final_world = DescribeWorld(*model, final_world);
  return protocol::Encode(result);
}

}  // namespace imap::server::handlers
