// PickPlace: the pick-and-place task planner of thesis 2.3 (core/tasks/pick_place.h): grasp
// set, placements, compatibility, regrasping, then the motions (transit, approach, lift,
// transfer, lower, release, retreat) on the robot's warm roadmap. The trace of the controller's
// states is in every answer, failures included (error.data.trace).
#include <fmt/format.h>

#include <chrono>

#include "core/common/check.h"
#include "core/tasks/pick_place.h"
#include "protocol/error_codes.h"
#include "protocol/params.h"
#include "protocol/types/world.h"
#include "protocol/wire_types.h"
#include "server/handlers/object_resolver.h"
#include "server/handlers/task_json.h"
#include "server/request_context.h"
#include "server/rpc_error.h"
#include "server/server_state.h"
#include "server/world_state.h"

namespace imap::server::handlers {

namespace {
using nlohmann::json;
using Clock = std::chrono::steady_clock;

int GetSupportIndex(const scene::SceneModel& scene, const json& obj, std::string_view field) {
  const std::string name = protocol::GetString(protocol::RequireMember(obj, field, "support"),
                                               protocol::JoinField(field, "support"));
  const auto s = scene.FindSupport(name);
  if (!s) throw RpcError(protocol::kNotFound, fmt::format("{}.support: no support '{}' in scene '{}'", field, name, scene.name()));
  return *s;
}

/// params.place: {"support": name, "region": [[x, y], ...]} | {"place": name, "radius": m} |
/// {"pose": pose, "support": name (optional)}.
tasks::PlaceTarget ParsePlace(const scene::SceneModel& scene, const json& params) {
  const json& p = protocol::RequireObject(protocol::RequireMember(params, "params", "place"), "params.place");
  tasks::PlaceTarget t;
  const bool has_pose = protocol::FindMember(p, "pose") != nullptr;
  const bool has_place = protocol::FindMember(p, "place") != nullptr;
  const bool has_support = protocol::FindMember(p, "support") != nullptr;
  const int kinds = static_cast<int>(has_pose) + static_cast<int>(has_place) + static_cast<int>(has_support && !has_pose);
  if (kinds != 1) {
    // No kind at all: a misspelt member is the likeliest cause, named first.
    if (kinds == 0) protocol::CheckMembers(p, "params.place", {"pose", "support", "region", "place", "radius"});
    throw protocol::ParamError(
        "params.place must have exactly one of \"pose\" (with an optional \"support\"), \"support\" or \"place\"");
  }
  if (has_pose) protocol::CheckMembers(p, "params.place", {"pose", "support"}, "params.place (a pose)");
  if (has_place) protocol::CheckMembers(p, "params.place", {"place", "radius"}, "params.place (a named place)");
  if (has_support && !has_pose)
    protocol::CheckMembers(p, "params.place", {"support", "region"}, "params.place (a support)");
  // Read before any scene lookup, so a bad value is refused whatever the scene holds.
  const double r = protocol::GetPositiveNumberAtMostOr(p, "params.place", "radius", 5.0, 0.1);
  if (const json* pose = protocol::FindMember(p, "pose")) {
    t.kind = tasks::PlaceTarget::Kind::kPose;
    t.X_WO = ToIsometry(protocol::ParsePose(*pose, "params.place.pose"));
    if (has_support) t.support = GetSupportIndex(scene, p, "params.place");
    return t;
  }
  t.kind = tasks::PlaceTarget::Kind::kSupport;
  if (has_support) {
    t.support = GetSupportIndex(scene, p, "params.place");
    if (const json* region = protocol::FindMember(p, "region")) {
      if (!region->is_array() || region->size() < 3)
        throw protocol::ParamError("params.place.region must be an array of at least 3 [x, y] points");
      for (std::size_t i = 0; i < region->size(); ++i) {
        const json& v = (*region)[i];
        const std::string f = fmt::format("params.place.region[{}]", i);
        if (!v.is_array() || v.size() != 2) throw protocol::ParamError(f + " must be [x, y]");
        t.region_W.emplace_back(
            protocol::GetNumberIn(v[0], f + "[0]", -protocol::kMaxCoordinate, protocol::kMaxCoordinate),
            protocol::GetNumberIn(v[1], f + "[1]", -protocol::kMaxCoordinate, protocol::kMaxCoordinate));
      }
    }
    return t;
  }
  // A named place of the scene: its support, within `radius` of its (x, y).
  const std::string name = protocol::GetString(*protocol::FindMember(p, "place"), "params.place.place");
  const auto pl = scene.FindPlace(name);
  if (!pl) throw RpcError(protocol::kNotFound, fmt::format("params.place.place: no place '{}' in scene '{}'", name, scene.name()));
  const scene::Place& place = scene.places()[static_cast<std::size_t>(*pl)];
  const auto s = scene.FindSupport(place.support);
  if (!s) throw RpcError(protocol::kNotFound, fmt::format("place '{}' has no support", name));
  t.support = *s;
  const Eigen::Vector2d c = place.X_WP.translation().head<2>();
  t.region_W = {c + Eigen::Vector2d(-r, -r), c + Eigen::Vector2d(r, -r), c + Eigen::Vector2d(r, r),
                c + Eigen::Vector2d(-r, r)};
  return t;
}

const char* RoleName(tasks::PlanPlacement::Role r) {
  switch (r) {
    case tasks::PlanPlacement::Role::kPick: return "pick";
    case tasks::PlanPlacement::Role::kIntermediate: return "intermediate";
    case tasks::PlanPlacement::Role::kPlace: return "place";
  }
  return "unknown";
}

}  // namespace

json HandlePickPlace(RequestContext& ctx) {
  const auto t0 = Clock::now();
  const json& params = protocol::RequireObject(ctx.params, "params");
  protocol::CheckMembers(params, "params",
                         {"robot", "object", "place", "planner", "time_limit", "seed", "resolution", "approach_distance",
                          "lift_height", "max_grasps", "place_candidates", "allow_regrasp", "object_poses", "world"},
                         "PickPlace");
  const auto loaded = ctx.scene;
  if (!loaded || !loaded->model) throw RpcError(protocol::kNotFound, "no scene is loaded");
  const std::shared_ptr<const scene::SceneModel>& model = loaded->model;
  const int robot = GetRobotIndex(*model, params, "robot");
  const int object = GetObjectIndex(*model, params, "object");
  json warnings;
  const scene::SceneState world = ParseWorld(*loaded, params, &warnings);
  const tasks::PlaceTarget target = ParsePlace(*model, params);
  for (const scene::Attachment& a : world.attachments) {
    if (a.object == object)
      throw protocol::ParamError(fmt::format("params.object: '{}' is attached to robot '{}'; PickPlace picks a free "
                                             "object (detach it in params.world or with UpdateScene)",
                                             model->objects()[static_cast<std::size_t>(object)].name,
                                             model->robots()[static_cast<std::size_t>(a.robot)].name));
  }

  tasks::PickPlaceOptions o;
  o.progress = ctx.progress;  // "progress": true
  std::string roadmap_state;
  o.motion = ParseMotionOptions(*loaded, robot, params, &roadmap_state);
  o.time_limit = protocol::GetPositiveNumberAtMostOr(params, "params", "time_limit", 600.0, o.time_limit);
  o.seed = static_cast<std::uint64_t>(protocol::GetIntegerOr(params, "params", "seed", 0, (1LL << 53), 1));
  o.grasp.max_grasps = static_cast<int>(protocol::GetIntegerOr(params, "params", "max_grasps", 1, 100, o.grasp.max_grasps));
  o.place_candidates =
      static_cast<int>(protocol::GetIntegerOr(params, "params", "place_candidates", 1, 64, o.place_candidates));
  o.allow_regrasp = protocol::GetBoolOr(params, "params", "allow_regrasp", o.allow_regrasp);

  CheckStartFree(*model, world, robot, "params.world");
  tasks::PickPlacePlan plan;
  try {
    plan = tasks::PlanPickPlace(model, world, robot, object, target, o, ctx.stop);
  } catch (const InvalidArgument& e) {
    throw protocol::ParamError(e.what());
  }
  const json stats = {{"planning_time_ms", 1e3 * plan.planning_time},
                      {"roadmap", roadmap_state},
                      {"grasps", plan.grasps.size()},
                      {"elapsed_ms", std::chrono::duration<double, std::milli>(Clock::now() - t0).count()}};
  if (!plan.ok()) ThrowTaskFailure(plan.status, plan.trace, ctx.stop, {{"stats", stats}});
  json grasps = json::array();
  std::vector<int> used;
  for (const tasks::RegraspStep& s : plan.steps)
    if (std::find(used.begin(), used.end(), s.grasp) == used.end()) used.push_back(s.grasp);
  for (int g : used) grasps.push_back(HeldGraspJson(*model, robot, plan.grasps[static_cast<std::size_t>(g)]));
  json placements = json::array();
  for (const tasks::PlanPlacement& p : plan.placements) {
    placements.push_back({{"role", RoleName(p.role)},
                          {"pose", PoseJson(p.X_WO)},
                          {"support", p.support >= 0 ? json(model->supports()[static_cast<std::size_t>(p.support)].name)
                                                     : json(nullptr)}});
  }
  const robot::RobotModel& rm = model->robots()[static_cast<std::size_t>(robot)].model();
  // Where the world ends up: the robot where its last motion ends, the object placed.
  scene::SceneState final_world = world;
  final_world.q[static_cast<std::size_t>(robot)] =
      FinalConfiguration(plan.motions, robot, world.q[static_cast<std::size_t>(robot)]);
  final_world.X_WO[static_cast<std::size_t>(object)] = plan.X_WO_final;
  return {{"robot", model->robots()[static_cast<std::size_t>(robot)].name},
          {"object", model->objects()[static_cast<std::size_t>(object)].name},
          {"joint_names", rm.q_names()},
          {"motions", MotionsJson(*model, plan.motions)},
          {"grasps", std::move(grasps)},
          {"placements", std::move(placements)},
          {"intermediate_placements", plan.intermediate_placements},
          {"final_object_pose", PoseJson(plan.X_WO_final)},
          {"final_support", plan.final_support >= 0
                                ? json(model->supports()[static_cast<std::size_t>(plan.final_support)].name)
                                : json(nullptr)},
          {"trace", TraceJson(plan.trace)},
          {"final_world", protocol::Encode(DescribeWorld(*model, final_world))},
          {"warnings", std::move(warnings)},
          {"stats", stats}};
}

}  // namespace imap::server::handlers
