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

/// {joint: value} over `defaults` (the robot's current configuration).
Eigen::VectorXd ParseConfiguration(const json& j, const std::string& field, const robot::RobotModel& model,
                                   const Eigen::VectorXd& defaults) {
  const json& o = protocol::RequireObject(j, field);
  std::vector<std::pair<std::string, double>> named;
  for (auto it = o.begin(); it != o.end(); ++it) {
    named.emplace_back(it.key(), protocol::GetNumberIn(it.value(), protocol::JoinField(field, it.key()),
                                                       -protocol::kMaxJointValue, protocol::kMaxJointValue));
  }
  try {
    return robot::ConfigurationFromNamed(model, named, &defaults);
  } catch (const InvalidArgument& e) {
    throw protocol::ParamError(fmt::format("{}: {}", field, e.what()));
  }
}

// The motion check step [m]: below 0.1 mm a path costs millions of checks, above 0.5 m the
// check misses obstacles.
constexpr double kMinResolution = 1e-4;
constexpr double kMaxResolution = 0.5;

int FailureCode(planning::PlanStatus s) {
  switch (s) {
    case planning::PlanStatus::kInvalidStart: return protocol::kStartInCollision;
    case planning::PlanStatus::kInvalidGoal: return protocol::kGoalInCollision;
    case planning::PlanStatus::kTimeout: return protocol::kTimedOut;
    case planning::PlanStatus::kCancelled: return protocol::kCancelled;
    default: return protocol::kPlanningFailed;
  }
}

/// The object `robot` carries in `state` (the first attached to it), or null.
json AttachedTo(const scene::SceneModel& model, const scene::SceneState& state, int robot) {
  for (const scene::Attachment& a : state.attachments)
    if (a.robot == robot) return model.objects()[static_cast<std::size_t>(a.object)].name;
  return nullptr;
}

}  // namespace

json HandlePlanPath(RequestContext& ctx) {
  const auto t0 = Clock::now();
  const json& params = protocol::RequireObject(ctx.params, "params");
  protocol::CheckMembers(params, "params",
                         {"robot", "goal", "start", "planner", "time_limit", "resolution", "seed", "simplify",
                          "object_poses", "attach", "approach", "world"},
                         "PlanPath");
  const auto loaded = ctx.scene;
  if (!loaded || !loaded->model) throw RpcError(protocol::kNotFound, "no scene is loaded");
  const std::shared_ptr<const scene::SceneModel>& model = loaded->model;
  const std::string robot_name = protocol::GetString(protocol::RequireMember(params, "params", "robot"), "params.robot");
  const auto robot = model->FindRobot(robot_name);
  if (!robot) {
    throw RpcError(protocol::kNotFound, fmt::format("params.robot: no robot '{}' in scene '{}'", robot_name, model->name()));
  }
  const robot::RobotModel& rm = model->robots()[static_cast<std::size_t>(*robot)].model();

  // The world: the scene's start state, objects moved as asked.
  auto state = std::make_shared<scene::SceneState>(ParseWorld(*loaded, params, nullptr));
  const Eigen::VectorXd current = state->q[static_cast<std::size_t>(*robot)];
  planning::PathRequest req;
  req.scene = model;
  req.robot = *robot;
  const json* start = protocol::FindMember(params, "start");
  req.start = start ? ParseConfiguration(*start, "params.start", rm, current) : current;
  req.goal = ParseConfiguration(protocol::RequireMember(params, "params", "goal"), "params.goal", rm, req.start);
  state->q[static_cast<std::size_t>(*robot)] = req.start;

  // Transfer: the object rides with the robot from the start configuration (thesis 2.3.1).
  std::string attached;
  if (const json* at = protocol::FindMember(params, "attach")) {
    const json& a = protocol::RequireObject(*at, "params.attach");
    protocol::CheckMembers(a, "params.attach", {"object", "link"});
    attached = protocol::GetString(protocol::RequireMember(a, "params.attach", "object"), "params.attach.object");
    const auto obj = model->FindObject(attached);
    if (!obj) throw RpcError(protocol::kNotFound, fmt::format("params.attach.object: no object '{}'", attached));
    const std::string link =
        protocol::GetStringOpt(a, "params.attach", "link").value_or(rm.description().tool.link);
    try {
      scene::AttachInPlace(*model, *state, *obj, *robot, link);
    } catch (const InvalidArgument& e) {
      throw protocol::ParamError(fmt::format("params.attach: {}", e.what()));
    }
  }
  req.state = state;
  // Warnings of the world the request describes (its start and attachment included).
  json warnings = json::array();
  if (start != nullptr || protocol::FindMember(params, "world") || protocol::FindMember(params, "object_poses"))
    warnings = WarningsJson(scene::CheckWorld(*model, *state));
  CheckStartFree(*model, *state, *robot, start != nullptr ? "params.start" : "params.world");

  const std::string planner = protocol::GetStringOpt(params, "params", "planner").value_or("roadmap");
  req.planner = ParsePlanner(planner);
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
  req.time_limit = protocol::GetPositiveNumberAtMostOr(params, "params", "time_limit", 600.0, req.time_limit);
  req.resolution = protocol::GetNumberInOr(params, "params", "resolution", kMinResolution, kMaxResolution, req.resolution);
  req.seed = static_cast<std::uint64_t>(protocol::GetIntegerOr(params, "params", "seed", 0, (1LL << 53), 1));
  req.simplify = protocol::GetBoolOr(params, "params", "simplify", req.simplify);
  req.stop = ctx.stop;
  req.progress = ctx.progress;  // "progress": true

  // Approach: parsed in full before any planning.
  std::optional<planning::ApproachRequest> approach;
  if (const json* ap = protocol::FindMember(params, "approach")) {
    const char* af = "params.approach";
    const json& a = protocol::RequireObject(*ap, af);
    protocol::CheckMembers(a, af, {"distance", "direction", "object"});
    approach.emplace();
    approach->distance = protocol::GetNumberInOr(a, af, "distance", 0.0, 1.0, approach->distance);
    if (const json* d = protocol::FindMember(a, "direction")) {
      const protocol::Vec3 v = protocol::ParseVec3(*d, "params.approach.direction");
      approach->approach_T = Eigen::Vector3d(v[0], v[1], v[2]);
      const double n = approach->approach_T.norm();
      if (!(n > 1e-9 && n <= 1e4))
        protocol::ThrowParamError("params.approach.direction", "must be a vector of length in (1e-9, 1e4]", *d);
    }
    if (const auto obj = protocol::GetStringOpt(a, af, "object")) {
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
  json stats = {{"planning_time_ms", 1e3 * res.planning_time},
                {"collision_checks", res.collision_checks},
                {"revalidated_edges", res.revalidated_edges},
                {"roadmap",
                 {{"state", roadmap_state},
                  {"nodes", res.roadmap.nodes},
                  {"edges", res.roadmap.edges},
                  {"components", res.roadmap.components},
                  {"guards", res.roadmap.guards}}},
                {"elapsed_ms", std::chrono::duration<double, std::milli>(Clock::now() - t0).count()}};
  if (!res.ok()) {
    if (res.status == planning::PlanStatus::kCancelled) throw StoppedError(ctx.stop.reason());
    throw RpcError(FailureCode(res.status), res.reason,
                   {{"status", planning::PlanStatusName(res.status)}, {"stats", stats}});
  }
  json waypoints = json::array();
  for (const Eigen::VectorXd& q : res.waypoints) waypoints.push_back(std::vector<double>(q.data(), q.data() + q.size()));
  // Where the world ends up: the robot at the goal, what it carries with it.
  scene::SceneState final_world = *state;
  if (!res.waypoints.empty()) final_world.q[static_cast<std::size_t>(*robot)] = res.waypoints.back();
  return {{"robot", robot_name},
          {"planner", planning::PlannerTypeName(req.planner)},
          {"solved_by", planning::PlannerTypeName(res.solved_by)},
          {"joint_names", res.joint_names},
          {"waypoints", std::move(waypoints)},
          {"length", res.length},
          {"attached", AttachedTo(*model, *state, *robot)},
          {"final_world", protocol::Encode(DescribeWorld(*model, final_world))},
          {"warnings", std::move(warnings)},
          {"stats", std::move(stats)}};
}

}  // namespace imap::server::handlers
