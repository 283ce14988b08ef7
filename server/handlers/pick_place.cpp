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
#include "protocol/types/pick_place.h"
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

int SupportIndex(const scene::SceneModel& scene, const std::string& name) {
  const auto s = scene.FindSupport(name);
  if (!s) throw RpcError(protocol::kNotFound, fmt::format("params.place.support: no support '{}' in scene '{}'", name, scene.name()));
  return *s;
}

/// The place target of params.place (its kind checked by the decoder): a pose (with an
/// optional support), a support (with an optional region) or a named place within `radius`.
tasks::PlaceTarget ToPlaceTarget(const scene::SceneModel& scene, const protocol::PickPlaceRequest::Place& p) {
  tasks::PlaceTarget t;
  if (p.pose) {
    t.kind = tasks::PlaceTarget::Kind::kPose;
    t.X_WO = ToIsometry(*p.pose);
    if (p.support) t.support = SupportIndex(scene, *p.support);
    return t;
  }
  t.kind = tasks::PlaceTarget::Kind::kSupport;
  if (p.support) {
    t.support = SupportIndex(scene, *p.support);
    if (p.region)
      for (const auto& v : *p.region) t.region_W.emplace_back(v[0], v[1]);
    return t;
  }
  // A named place of the scene: its support, within `radius` of its (x, y).
  const std::string& name = p.place.value();
  const double r = p.radius.value_or(0.1);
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
  const protocol::PickPlaceRequest request = protocol::DecodePickPlaceRequest(ctx.params);
  const auto loaded = ctx.scene;
  if (!loaded || !loaded->model) throw RpcError(protocol::kNotFound, "no scene is loaded");
  const std::shared_ptr<const scene::SceneModel>& model = loaded->model;
  const int robot = RobotIndex(*model, request.robot, "params.robot");
  const int object = ObjectIndex(*model, request.object, "params.object");
  protocol::PickPlaceResult result;
  const scene::SceneState world = ParseWorld(*loaded, request.world, request.object_poses, &result.warnings);
  const tasks::PlaceTarget target = ToPlaceTarget(*model, request.place);
  for (const scene::Attachment& a : world.attachments) {
    if (a.object == object)
      throw protocol::ParamError(fmt::format("params.object: '{}' is attached to robot '{}'; PickPlace picks a free "
                                             "object (detach it in params.world or with UpdateScene)",
                                             model->objects()[static_cast<std::size_t>(object)].name,
                                             model->robots()[static_cast<std::size_t>(a.robot)].name));
  }

  tasks::PickPlaceOptions o;
  o.progress = ctx.progress;  // "progress": true
  o.motion = ToMotionOptions(*loaded, robot, request.motion, &result.stats.roadmap);
  o.time_limit = request.time_limit.value_or(o.time_limit);
  o.seed = static_cast<std::uint64_t>(request.seed.value_or(1));
  o.grasp.max_grasps = static_cast<int>(request.max_grasps.value_or(o.grasp.max_grasps));
  o.place_candidates = static_cast<int>(request.place_candidates.value_or(o.place_candidates));
  o.allow_regrasp = request.allow_regrasp.value_or(o.allow_regrasp);
  if (request.decomposition) o.non_convex = ToNonConvexFallback(*request.decomposition);

  CheckStartFree(*model, world, robot, "params.world");
  tasks::PickPlacePlan plan;
  try {
    plan = tasks::PlanPickPlace(model, world, robot, object, target, o, ctx.stop);
  } catch (const InvalidArgument& e) {
    throw protocol::ParamError(e.what());
  }
  result.stats.planning_time_ms = 1e3 * plan.planning_time;
  result.stats.grasps = static_cast<int64_t>(plan.grasps.size());
  result.stats.elapsed_ms = std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
  if (!plan.ok()) ThrowTaskFailure(plan.status, plan.trace, ctx.stop, {{"stats", protocol::Encode(result.stats)}});
  std::vector<int> used;
  for (const tasks::RegraspStep& s : plan.steps)
    if (std::find(used.begin(), used.end(), s.grasp) == used.end()) used.push_back(s.grasp);
  for (int g : used) result.grasps.push_back(ToWire(*model, robot, plan.grasps[static_cast<std::size_t>(g)]));
  const auto support_name = [&](int s) -> std::optional<std::string> {
    if (s < 0) return std::nullopt;
    return model->supports()[static_cast<std::size_t>(s)].name;
  };
  for (const tasks::PlanPlacement& p : plan.placements)
    result.placements.push_back({RoleName(p.role), ToWirePose(p.X_WO), support_name(p.support)});
  const robot::RobotModel& rm = model->robots()[static_cast<std::size_t>(robot)].model();
  // Where the world ends up: the robot where its last motion ends, the object placed.
  scene::SceneState final_world = world;
  final_world.q[static_cast<std::size_t>(robot)] =
      FinalConfiguration(plan.motions, robot, world.q[static_cast<std::size_t>(robot)]);
  final_world.X_WO[static_cast<std::size_t>(object)] = plan.X_WO_final;
  result.robot = request.robot;
  result.object = request.object;
  result.joint_names = rm.q_names();
  result.motions = ToWire(*model, plan.motions);
  result.intermediate_placements = plan.intermediate_placements;
  result.final_object_pose = ToWirePose(plan.X_WO_final);
  result.final_support = support_name(plan.final_support);
  result.trace = ToWire(plan.trace);
  result.final_world = DescribeWorld(*model, final_world);
  return protocol::Encode(result);
}

}  // namespace imap::server::handlers
