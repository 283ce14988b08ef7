// HandOver: the hand-over task planner of thesis 2.4 (core/tasks/hand_over.h): double grasp
// through decomposition, exchange configurations of the closed chain, the giver's transit and
// transfer, the receiver's transit, the giver's release; or, when the object is too small for
// two hands, a pick-and-place next to the receiver (fallback: true). The trace is in every
// answer, failures included (error.data.trace).
#include <fmt/format.h>

#include <chrono>

#include "core/common/check.h"
#include "core/tasks/hand_over.h"
#include "protocol/error_codes.h"
#include "protocol/params.h"
#include "protocol/types/world.h"
#include "protocol/wire_types.h"
#include "server/handlers/task_json.h"
#include "server/request_context.h"
#include "server/rpc_error.h"
#include "server/server_state.h"
#include "server/world_state.h"

namespace imap::server::handlers {

namespace {
using nlohmann::json;
using Clock = std::chrono::steady_clock;

json Configuration(const robot::RobotModel& model, const Eigen::VectorXd& q) {
  json out = json::object();
  for (int i = 0; i < model.num_q(); ++i) out[model.q_name(i)] = q[i];
  return out;
}
}  // namespace

json HandleHandOver(RequestContext& ctx) {
  const auto t0 = Clock::now();
  const json& params = protocol::RequireObject(ctx.params, "params");
  protocol::CheckMembers(params, "params",
                         {"giver", "receiver", "object", "planner", "time_limit", "seed", "resolution",
                          "approach_distance", "lift_height", "object_poses", "exchange_region", "allow_fallback", "world"},
                         "HandOver");
  const auto loaded = ctx.scene;
  if (!loaded || !loaded->model) throw RpcError(protocol::kNotFound, "no scene is loaded");
  const std::shared_ptr<const scene::SceneModel>& model = loaded->model;
  const int giver = GetRobotIndex(*model, params, "giver");
  const int receiver = GetRobotIndex(*model, params, "receiver");
  if (giver == receiver) throw protocol::ParamError("params.giver and params.receiver must be different robots");
  const int object = GetObjectIndex(*model, params, "object");
  json warnings;
  const scene::SceneState world = ParseWorld(*loaded, params, &warnings);
  for (const scene::Attachment& a : world.attachments) {
    if (a.object == object && a.robot != giver)
      throw protocol::ParamError(fmt::format("params.object: '{}' is attached to robot '{}', not to the giver",
                                             model->objects()[static_cast<std::size_t>(object)].name,
                                             model->robots()[static_cast<std::size_t>(a.robot)].name));
    if (a.object == object)
      throw protocol::ParamError(fmt::format("params.object: '{}' is attached to the giver; HandOver starts from the "
                                             "object standing free (detach it in params.world or with UpdateScene)",
                                             model->objects()[static_cast<std::size_t>(object)].name));
  }

  tasks::HandOverOptions o;
  o.progress = ctx.progress;  // "progress": true
  std::string giver_roadmap, receiver_roadmap;
  o.giver_motion = ParseMotionOptions(*loaded, giver, params, &giver_roadmap);
  o.receiver_motion = ParseMotionOptions(*loaded, receiver, params, &receiver_roadmap);
  o.time_limit = protocol::GetPositiveNumberAtMostOr(params, "params", "time_limit", 600.0, o.time_limit);
  o.seed = static_cast<std::uint64_t>(protocol::GetIntegerOr(params, "params", "seed", 0, (1LL << 53), 1));
  o.allow_fallback = protocol::GetBoolOr(params, "params", "allow_fallback", o.allow_fallback);
  o.exchange_cache = loaded->exchanges;
  if (const json* region = protocol::FindMember(params, "exchange_region")) {
    const json& r = protocol::RequireObject(*region, "params.exchange_region");
    protocol::CheckMembers(r, "params.exchange_region", {"min", "max"});
    auto xy = [&](const char* key) {
      const json& v = protocol::RequireMember(r, "params.exchange_region", key);
      const std::string f = protocol::JoinField("params.exchange_region", key);
      if (!v.is_array() || v.size() != 2) throw protocol::ParamError(f + " must be [x, y]");
      return Eigen::Vector2d(
          protocol::GetNumberIn(v[0], f + "[0]", -protocol::kMaxCoordinate, protocol::kMaxCoordinate),
          protocol::GetNumberIn(v[1], f + "[1]", -protocol::kMaxCoordinate, protocol::kMaxCoordinate));
    };
    const Eigen::Vector2d lo = xy("min"), hi = xy("max");
    if (!(lo.array() < hi.array()).all())
      throw protocol::ParamError("params.exchange_region.min must be below params.exchange_region.max");
    o.exchange_region = Eigen::AlignedBox2d(lo, hi);
  }

  CheckStartFree(*model, world, giver, "params.world");
  CheckStartFree(*model, world, receiver, "params.world");
  tasks::HandOverPlan plan;
  try {
    plan = tasks::PlanHandOver(model, world, giver, receiver, object, o, ctx.stop);
  } catch (const InvalidArgument& e) {
    throw protocol::ParamError(e.what());
  }
  const json stats = {{"planning_time_ms", 1e3 * plan.planning_time},
                      {"roadmaps", {{"giver", giver_roadmap}, {"receiver", receiver_roadmap}}},
                      {"elapsed_ms", std::chrono::duration<double, std::milli>(Clock::now() - t0).count()}};
  if (!plan.ok()) ThrowTaskFailure(plan.status, plan.trace, ctx.stop, {{"stats", stats}});
  const robot::RobotModel& gm = model->robots()[static_cast<std::size_t>(giver)].model();
  const robot::RobotModel& rm = model->robots()[static_cast<std::size_t>(receiver)].model();
  json exchange = nullptr;
  if (plan.exchange) {
    exchange = {{"object_pose", PoseJson(plan.exchange->X_WO)},
                {"giver_configuration", Configuration(gm, plan.exchange->q_a)},
                {"receiver_configuration", Configuration(rm, plan.exchange->q_b)}};
  }
  json out = {{"giver", model->robots()[static_cast<std::size_t>(giver)].name},
              {"receiver", model->robots()[static_cast<std::size_t>(receiver)].name},
              {"object", model->objects()[static_cast<std::size_t>(object)].name},
              {"joint_names", {{model->robots()[static_cast<std::size_t>(giver)].name, gm.q_names()},
                               {model->robots()[static_cast<std::size_t>(receiver)].name, rm.q_names()}}},
              {"fallback", plan.fallback},
              {"motions", MotionsJson(*model, plan.motions)},
              {"giver_grasp", HeldGraspJson(*model, giver, plan.giver_grasp)},
              {"receiver_grasp", HeldGraspJson(*model, receiver, plan.receiver_grasp)},
              {"exchange", std::move(exchange)},
              {"exchange_source", plan.exchange_source.empty() ? json(nullptr) : json(plan.exchange_source)},
              {"final_object_pose", PoseJson(plan.X_WO_final)},
              {"trace", TraceJson(plan.trace)},
              {"stats", stats}};
  // Where the world ends up: each robot where its last motion ends; the object held by the
  // receiver at the exchange, or, for the fallback, standing where it was placed.
  scene::SceneState final_world = world;
  for (const int r : {giver, receiver}) {
    final_world.q[static_cast<std::size_t>(r)] = FinalConfiguration(plan.motions, r, world.q[static_cast<std::size_t>(r)]);
  }
  final_world.X_WO[static_cast<std::size_t>(object)] = plan.X_WO_final;
  if (!plan.fallback) {
    protocol::World held;
    held.attached[model->objects()[static_cast<std::size_t>(object)].name] =
        protocol::WorldAttachment{model->robots()[static_cast<std::size_t>(receiver)].name, std::nullopt, std::nullopt};
    ApplyWorld(*model, final_world, held, "final_world");
  }
  out["final_world"] = protocol::Encode(DescribeWorld(*model, final_world));
  out["warnings"] = std::move(warnings);
  if (plan.fallback) {
    out["fallback_reason"] = plan.fallback_reason;
    out["receiver_configuration"] = Configuration(rm, plan.q_receiver);
    out["final_support"] = plan.final_support >= 0
                               ? json(model->supports()[static_cast<std::size_t>(plan.final_support)].name)
                               : json(nullptr);
  }
  return out;
}

}  // namespace imap::server::handlers
