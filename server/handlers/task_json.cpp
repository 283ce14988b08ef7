#include "server/handlers/task_json.h"

#include <fmt/format.h>

#include "core/common/check.h"
#include "protocol/error_codes.h"
#include "protocol/params.h"
#include "protocol/types/world.h"
#include "protocol/wire_types.h"
#include "server/handlers/object_resolver.h"
#include "server/roadmaps.h"
#include "server/rpc_error.h"
#include "server/server_state.h"
#include "server/world_state.h"

namespace imap::server::handlers {

using nlohmann::json;

planning::PlannerType ParsePlanner(const std::string& s) {
  if (s == "roadmap") return planning::PlannerType::kRoadmap;
  if (s == "rrt_connect") return planning::PlannerType::kRrtConnect;
  if (s == "rrt") return planning::PlannerType::kRrt;
  if (s == "prm") return planning::PlannerType::kPrm;
  if (s == "visibility_prm") return planning::PlannerType::kVisibilityPrm;
  throw protocol::ParamError(fmt::format(
      "params.planner must be \"roadmap\", \"rrt_connect\", \"rrt\", \"prm\" or \"visibility_prm\", got \"{}\"", s));
}

scene::SceneState ParseWorld(const LoadedScene& loaded, const json& params, json* warnings) {
  const scene::SceneModel& scene = *loaded.model;
  scene::SceneState state = loaded.world ? *loaded.world : scene::SceneState(scene);
  const json* world = protocol::FindMember(params, "world");
  const json* poses = protocol::FindMember(params, "object_poses");
  if (world != nullptr && poses != nullptr)
    throw protocol::ParamError("params.object_poses is an alias of params.world.objects: give one of them, not both");
  if (world != nullptr) ApplyWorld(scene, state, protocol::DecodeWorld(*world, "params.world"), "params.world");
  if (poses != nullptr) {
    const json& o = protocol::RequireObject(*poses, "params.object_poses");
    protocol::World w;
    for (auto it = o.begin(); it != o.end(); ++it) {
      w.objects[it.key()].pose = protocol::ParsePose(it.value(), protocol::JoinField("params.object_poses", it.key()));
    }
    ApplyWorld(scene, state, w, "params.object_poses");
  }
  if (warnings != nullptr) {
    *warnings = json::array();
    if (world != nullptr || poses != nullptr) *warnings = WarningsJson(scene::CheckWorld(scene, state));
  }
  return state;
}

Eigen::VectorXd FinalConfiguration(const std::vector<tasks::Motion>& motions, int robot, const Eigen::VectorXd& fallback) {
  for (auto it = motions.rbegin(); it != motions.rend(); ++it) {
    if (it->robot == robot && !it->waypoints.empty()) return it->waypoints.back();
  }
  return fallback;
}

int GetRobotIndex(const scene::SceneModel& scene, const json& params, const std::string& key) {
  const std::string field = "params." + key;
  const std::string name = protocol::GetString(protocol::RequireMember(params, "params", key), field);
  const auto r = scene.FindRobot(name);
  if (!r) throw RpcError(protocol::kNotFound, fmt::format("{}: no robot '{}' in scene '{}'", field, name, scene.name()));
  return *r;
}

int GetObjectIndex(const scene::SceneModel& scene, const json& params, const std::string& key) {
  const std::string field = "params." + key;
  const std::string name = protocol::GetString(protocol::RequireMember(params, "params", key), field);
  const auto o = scene.FindObject(name);
  if (!o) throw RpcError(protocol::kNotFound, fmt::format("{}: no object '{}' in scene '{}'", field, name, scene.name()));
  return *o;
}

tasks::MotionOptions ParseMotionOptions(const LoadedScene& loaded, int robot, const json& params,
                                        std::string* roadmap_state) {
  tasks::MotionOptions o;
  o.planner = ParsePlanner(protocol::GetStringOpt(params, "params", "planner").value_or("roadmap"));
  *roadmap_state = "none";
  if (o.planner == planning::PlannerType::kRoadmap) {
    o.roadmap = loaded.roadmaps ? loaded.roadmaps->Ready(robot) : nullptr;
    if (!o.roadmap) {
      o.planner = planning::PlannerType::kRrtConnect;
      *roadmap_state = "not_ready";
    } else {
      *roadmap_state = "ready";
    }
  }
  // The motion check step: below 0.1 mm a path costs millions of checks, above 0.5 m it misses obstacles.
  o.resolution = protocol::GetNumberInOr(params, "params", "resolution", 1e-4, 0.5, o.resolution);
  o.approach_distance = protocol::GetNumberInOr(params, "params", "approach_distance", 0.0, 1.0, o.approach_distance);
  o.lift_height = protocol::GetPositiveNumberAtMostOr(params, "params", "lift_height", 0.5, o.lift_height);
  return o;
}

json PoseJson(const Eigen::Isometry3d& X) {
  const Eigen::Quaterniond q(X.linear());
  const Eigen::Vector3d& p = X.translation();
  return {{"position", {p.x(), p.y(), p.z()}}, {"orientation", {{"x", q.x()}, {"y", q.y()}, {"z", q.z()}, {"w", q.w()}}}};
}

json MotionsJson(const scene::SceneModel& scene, const std::vector<tasks::Motion>& motions) {
  json out = json::array();
  for (const tasks::Motion& m : motions) {
    json waypoints = json::array();
    for (const Eigen::VectorXd& q : m.waypoints) waypoints.push_back(std::vector<double>(q.data(), q.data() + q.size()));
    json j = {{"type", std::string(tasks::ToString(m.kind))},
              {"robot", scene.robots()[static_cast<std::size_t>(m.robot)].name},
              {"object", m.object >= 0 ? json(scene.objects()[static_cast<std::size_t>(m.object)].name) : json(nullptr)},
              {"grasp", m.grasp},
              {"length", m.length},
              {"waypoints", std::move(waypoints)}};
    if (m.kind == tasks::MotionKind::kTransit || m.kind == tasks::MotionKind::kTransfer)
      j["solved_by"] = planning::PlannerTypeName(m.solved_by);
    if (m.support >= 0) j["support"] = scene.supports()[static_cast<std::size_t>(m.support)].name;
    out.push_back(std::move(j));
  }
  return out;
}

json HeldGraspJson(const scene::SceneModel& scene, int robot, const tasks::HeldGrasp& grasp) {
  const robot::RobotModel& model = scene.robots()[static_cast<std::size_t>(robot)].model();
  json hand = json::object();
  for (const auto& [i, v] : grasp.hand_q) hand[model.q_name(i)] = v;
  const Eigen::Vector3d& a = grasp.approach_T;
  return {{"id", grasp.id},
          {"robot", scene.robots()[static_cast<std::size_t>(robot)].name},
          {"tool_in_object", PoseJson(grasp.X_OT)},
          {"approach", {a.x(), a.y(), a.z()}},
          {"hand", std::move(hand)}};
}

json TraceJson(const tasks::Trace& trace) {
  json out = json::array();
  for (const tasks::TraceEntry& e : trace.entries()) {
    out.push_back({{"state", e.state},
                   {"operator", std::string(tasks::ToString(e.op))},
                   {"flag", std::string(tasks::ToString(e.flag))},
                   {"duration_ms", e.duration_ms},
                   {"reason", e.reason}});
  }
  return out;
}

void ThrowTaskFailure(const tasks::OperatorStatus& status, const tasks::Trace& trace, const StopToken& stop,
                      json data) {
  if (stop.stop_requested() && stop.reason() != StopReason::kDeadline) throw StoppedError(stop.reason());
  data["flag"] = std::string(tasks::ToString(status.flag));
  if (const tasks::TraceEntry* f = trace.LastFailure()) {
    data["failed_state"] = f->state;
    data["failed_operator"] = std::string(tasks::ToString(f->op));
  }
  data["trace"] = TraceJson(trace);
  int code = protocol::kPlanningFailed;
  if (status.flag == tasks::Flag::kStopped) code = protocol::kTimedOut;
  if (status.flag == tasks::Flag::kInvalidInput) code = protocol::kInvalidParams;
  throw RpcError(code, status.reason, std::move(data));
}

}  // namespace imap::server::handlers
