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
#include "protocol/types/hand_over.h"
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

}  // namespace

json HandleHandOver(RequestContext& ctx) {
  const auto t0 = Clock::now();
  const protocol::HandOverRequest request = protocol::DecodeHandOverRequest(ctx.params);
  const auto loaded = ctx.scene;
  if (!loaded || !loaded->model) throw RpcError(protocol::kNotFound, "no scene is loaded");
  const std::shared_ptr<const scene::SceneModel>& model = loaded->model;
  const int giver = RobotIndex(*model, request.giver, "params.giver");
  const int receiver = RobotIndex(*model, request.receiver, "params.receiver");
  const int object = ObjectIndex(*model, request.object, "params.object");
  protocol::HandOverResult result;
  const scene::SceneState world = ParseWorld(*loaded, request.world, request.object_poses, &result.warnings);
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
  o.giver_motion = ToMotionOptions(*loaded, giver, request.motion, &result.stats.giver_roadmap);
  o.receiver_motion = ToMotionOptions(*loaded, receiver, request.motion, &result.stats.receiver_roadmap);
  o.time_limit = request.time_limit.value_or(o.time_limit);
  o.seed = static_cast<std::uint64_t>(request.seed.value_or(1));
  o.allow_fallback = request.allow_fallback.value_or(o.allow_fallback);
  if (request.decomposition) {
    // The double grasp's decomposition and the single grasps' non-convex fallback.
    o.non_convex = ToNonConvexFallback(*request.decomposition, o.decomposition);
    o.decomposition = o.non_convex->decomposition;
  }
  o.exchange_cache = loaded->exchanges;
  if (const auto& r = request.exchange_region)
    o.exchange_region = Eigen::AlignedBox2d(Eigen::Vector2d(r->min[0], r->min[1]), Eigen::Vector2d(r->max[0], r->max[1]));

  CheckStartFree(*model, world, giver, "params.world");
  CheckStartFree(*model, world, receiver, "params.world");
  tasks::HandOverPlan plan;
  try {
    plan = tasks::PlanHandOver(model, world, giver, receiver, object, o, ctx.stop);
  } catch (const InvalidArgument& e) {
    throw protocol::ParamError(e.what());
  }
  result.stats.planning_time_ms = 1e3 * plan.planning_time;
  result.stats.elapsed_ms = std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
  if (!plan.ok()) ThrowTaskFailure(plan.status, plan.trace, ctx.stop, {{"stats", protocol::Encode(result.stats)}});
  const robot::RobotModel& gm = model->robots()[static_cast<std::size_t>(giver)].model();
  const robot::RobotModel& rm = model->robots()[static_cast<std::size_t>(receiver)].model();
  if (plan.exchange) {
    result.exchange = protocol::HandOverResult::Exchange{ToWirePose(plan.exchange->X_WO),
                                                         ToWireConfiguration(gm, plan.exchange->q_a),
                                                         ToWireConfiguration(rm, plan.exchange->q_b)};
  }
  result.giver = request.giver;
  result.receiver = request.receiver;
  result.object = request.object;
  result.joint_names = {{request.giver, gm.q_names()}, {request.receiver, rm.q_names()}};
  result.fallback = plan.fallback;
  result.motions = ToWire(*model, plan.motions);
  result.giver_grasp = ToWire(*model, giver, plan.giver_grasp);
  result.receiver_grasp = ToWire(*model, receiver, plan.receiver_grasp);
  if (!plan.exchange_source.empty()) result.exchange_source = plan.exchange_source;
  result.final_object_pose = ToWirePose(plan.X_WO_final);
  result.trace = ToWire(plan.trace);
  // Where the world ends up: each robot where its last motion ends; the object held by the
  // receiver at the exchange, or, for the fallback, standing where it was placed.
  scene::SceneState final_world = world;
  for (const int r : {giver, receiver}) {
    final_world.q[static_cast<std::size_t>(r)] = FinalConfiguration(plan.motions, r, world.q[static_cast<std::size_t>(r)]);
  }
  final_world.X_WO[static_cast<std::size_t>(object)] = plan.X_WO_final;
  if (!plan.fallback) {
    protocol::World held;
    held.attached[request.object] = protocol::WorldAttachment{request.receiver, std::nullopt, std::nullopt};
    ApplyWorld(*model, final_world, held, "final_world");
  }
  result.final_world = DescribeWorld(*model, final_world);
  if (plan.fallback) {
    result.fallback_reason = plan.fallback_reason;
    result.receiver_configuration = ToWireConfiguration(rm, plan.q_receiver);
    if (plan.final_support >= 0) result.final_support = model->supports()[static_cast<std::size_t>(plan.final_support)].name;
  }
  return protocol::Encode(result);
}

}  // namespace imap::server::handlers
