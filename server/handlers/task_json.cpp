#include "server/handlers/task_json.h"

#include <fmt/format.h>

#include "core/common/check.h"
#include "protocol/error_codes.h"
#include "protocol/params.h"
#include "protocol/types/world.h"
#include "protocol/wire_types.h"
#include "server/handlers/decomposition_json.h"
#include "server/handlers/object_resolver.h"
#include "server/roadmaps.h"
#include "server/rpc_error.h"
#include "server/server_state.h"
#include "server/world_state.h"

namespace imap::server::handlers {

using nlohmann::json;

tasks::NonConvexFallback ToNonConvexFallback(const protocol::TaskDecomposition& d,
                                             const decomposition::DecompositionOptions& defaults) {
  tasks::NonConvexFallback f;
  f.decomposition = ToCore(d.options);
  if (!d.options.lambda) f.decomposition.acd.lambda = defaults.acd.lambda;
  f.strategy = d.strategy.value_or("iterative") == "complete" ? grasp::DecompositionStrategy::kComplete
                                                             : grasp::DecompositionStrategy::kIterative;
  f.try_whole_first = d.try_whole_first.value_or(false);
  return f;
}

planning::PlannerType ParsePlanner(const std::string& s) {
  if (s == "roadmap") return planning::PlannerType::kRoadmap;
  if (s == "rrt_connect") return planning::PlannerType::kRrtConnect;
  if (s == "rrt") return planning::PlannerType::kRrt;
  if (s == "prm") return planning::PlannerType::kPrm;
  if (s == "visibility_prm") return planning::PlannerType::kVisibilityPrm;
  throw protocol::ParamError(fmt::format(
      "params.planner must be \"roadmap\", \"rrt_connect\", \"rrt\", \"prm\" or \"visibility_prm\", got \"{}\"", s));
}

scene::SceneState ParseWorld(const LoadedScene& loaded, const std::optional<protocol::World>& world,
                             const std::optional<protocol::ObjectPoses>& object_poses,
                             std::vector<protocol::Warning>* warnings) {
  const scene::SceneModel& scene = *loaded.model;
  scene::SceneState state = loaded.world ? *loaded.world : scene::SceneState(scene);
  if (world) ApplyWorld(scene, state, *world, "params.world");
  if (object_poses) {
    protocol::World w;
    for (const auto& [name, pose] : *object_poses) w.objects[name].pose = pose;
    ApplyWorld(scene, state, w, "params.object_poses");
  }
  if (warnings != nullptr) {
    warnings->clear();
    if (world || object_poses) *warnings = ToWire(scene::CheckWorld(scene, state));
  }
  return state;
}

std::vector<protocol::Warning> ToWire(const std::vector<scene::WorldWarning>& warnings) {
  std::vector<protocol::Warning> out;
  for (const scene::WorldWarning& w : warnings) out.push_back({w.kind, w.message});
  return out;
}

Eigen::VectorXd FinalConfiguration(const std::vector<tasks::Motion>& motions, int robot, const Eigen::VectorXd& fallback) {
  for (auto it = motions.rbegin(); it != motions.rend(); ++it) {
    if (it->robot == robot && !it->waypoints.empty()) return it->waypoints.back();
  }
  return fallback;
}

int RobotIndex(const scene::SceneModel& scene, const std::string& name, const std::string& field) {
  const auto r = scene.FindRobot(name);
  if (!r) throw RpcError(protocol::kNotFound, fmt::format("{}: no robot '{}' in scene '{}'", field, name, scene.name()));
  return *r;
}

int ObjectIndex(const scene::SceneModel& scene, const std::string& name, const std::string& field) {
  const auto o = scene.FindObject(name);
  if (!o) throw RpcError(protocol::kNotFound, fmt::format("{}: no object '{}' in scene '{}'", field, name, scene.name()));
  return *o;
}

tasks::MotionOptions ToMotionOptions(const LoadedScene& loaded, int robot, const protocol::MotionParams& params,
                                     std::string* roadmap_state) {
  tasks::MotionOptions o;
  o.planner = ParsePlanner(params.planner.value_or("roadmap"));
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
  o.resolution = params.resolution.value_or(o.resolution);
  o.approach_distance = params.approach_distance.value_or(o.approach_distance);
  o.lift_height = params.lift_height.value_or(o.lift_height);
  return o;
}

protocol::Pose ToWirePose(const Eigen::Isometry3d& X) {
  const Eigen::Quaterniond q(X.linear());
  const Eigen::Vector3d& p = X.translation();
  return protocol::Pose{{p.x(), p.y(), p.z()}, {q.x(), q.y(), q.z(), q.w()}};
}

std::vector<protocol::Motion> ToWire(const scene::SceneModel& scene, const std::vector<tasks::Motion>& motions) {
  std::vector<protocol::Motion> out;
  out.reserve(motions.size());
  for (const tasks::Motion& m : motions) {
    protocol::Motion w;
    w.type = std::string(tasks::ToString(m.kind));
    w.robot = scene.robots()[static_cast<std::size_t>(m.robot)].name;
    if (m.object >= 0) w.object = scene.objects()[static_cast<std::size_t>(m.object)].name;
    w.grasp = m.grasp;
    w.length = m.length;
    for (const Eigen::VectorXd& q : m.waypoints) w.waypoints.emplace_back(q.data(), q.data() + q.size());
    if (m.kind == tasks::MotionKind::kTransit || m.kind == tasks::MotionKind::kTransfer)
      w.solved_by = planning::PlannerTypeName(m.solved_by);
    if (m.support >= 0) w.support = scene.supports()[static_cast<std::size_t>(m.support)].name;
    out.push_back(std::move(w));
  }
  return out;
}

protocol::HeldGrasp ToWire(const scene::SceneModel& scene, int robot, const tasks::HeldGrasp& grasp) {
  const robot::RobotModel& model = scene.robots()[static_cast<std::size_t>(robot)].model();
  protocol::HeldGrasp g;
  g.id = grasp.id;
  g.robot = scene.robots()[static_cast<std::size_t>(robot)].name;
  g.tool_in_object = ToWirePose(grasp.X_OT);
  g.approach = {grasp.approach_T.x(), grasp.approach_T.y(), grasp.approach_T.z()};
  for (const auto& [i, v] : grasp.hand_q) g.hand[model.q_name(i)] = v;
  return g;
}

std::vector<protocol::TraceEntry> ToWire(const tasks::Trace& trace) {
  std::vector<protocol::TraceEntry> out;
  for (const tasks::TraceEntry& e : trace.entries()) {
    out.push_back({e.state, std::string(tasks::ToString(e.op)), std::string(tasks::ToString(e.flag)), e.duration_ms,
                   e.reason});
  }
  return out;
}

protocol::Configuration ToWireConfiguration(const robot::RobotModel& model, const Eigen::VectorXd& q) {
  protocol::Configuration out;
  for (int i = 0; i < model.num_q(); ++i) out[model.q_name(i)] = q[i];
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
  data["trace"] = protocol::Encode(ToWire(trace));
  int code = protocol::kPlanningFailed;
  if (status.flag == tasks::Flag::kStopped) code = protocol::kTimedOut;
  if (status.flag == tasks::Flag::kInvalidInput) code = protocol::kInvalidParams;
  throw RpcError(code, status.reason, std::move(data));
}

}  // namespace imap::server::handlers
