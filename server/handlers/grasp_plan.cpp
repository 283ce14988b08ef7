// GraspPlan: the random grasp planner of thesis chapter 3 (core/grasp/grasp_planner.h) for a
// free-flying hand, or for a scene robot (core/grasp/robot_grasp.h: base placement, arm IK,
// whole-robot collision, fingertip placement). Everything on the wire is in the world frame W.
#include <fmt/format.h>

#include <chrono>
#include <cmath>
#include <numbers>

#include "core/geometry/validation.h"
#include "core/grasp/grasp_planner.h"
#include "core/grasp/nonconvex_planner.h"
#include "core/grasp/robot_grasp.h"
#include "core/scene/collision_checker.h"
#include "core/scene/scene_model.h"
#include "protocol/error_codes.h"
#include "protocol/params.h"
#include "protocol/types/grasp_plan.h"
#include "protocol/types/world.h"
#include "protocol/wire_types.h"
#include "server/handlers/decomposition_json.h"
#include "server/handlers/object_resolver.h"
#include "server/request_context.h"
#include "server/rpc_error.h"
#include "server/server_state.h"
#include "server/handlers/task_json.h"
#include "server/world_state.h"

namespace imap::server::handlers {

namespace {
using nlohmann::json;
using Clock = std::chrono::steady_clock;
using Eigen::Isometry3d;
using Eigen::Vector3d;

protocol::Vec3 Vec(const Vector3d& v) { return {v.x(), v.y(), v.z()}; }
double Ms(Clock::time_point a, Clock::time_point b) { return std::chrono::duration<double, std::milli>(b - a).count(); }

grasp::EndEffectorType ParseEndEffector(const std::string& s) {
  if (s == "gripper3") return grasp::EndEffectorType::kGripper3;
  if (s == "barrett") return grasp::EndEffectorType::kBarrett;
  if (s == "human_hand") return grasp::EndEffectorType::kHumanHand;
  throw protocol::ParamError(
      fmt::format("params.end_effector must be \"gripper3\", \"barrett\" or \"human_hand\", got \"{}\"", s));
}

/// The free-flying hand of a given type, with the overrides of params.hand (the decoder
/// admitted the members of that type only, each in range).
grasp::HandModel MakeFreeHand(grasp::EndEffectorType type, const std::map<std::string, double>& h) {
  grasp::HandModel hand;
  hand.type = type;
  auto get = [&](const char* key, double def) {
    const auto it = h.find(key);
    return it != h.end() ? it->second : def;
  };
  if (type == grasp::EndEffectorType::kGripper3) {
    // Defaults: jido's gripper (deploy/models/robots/jido.json).
    hand.gripper3.tip_radius = get("tip_radius", 0.01);
    hand.gripper3.tip_spacing = get("tip_spacing", 0.04);
    hand.gripper3.max_opening = get("max_opening", 0.12);
    hand.gripper3.min_opening = get("min_opening", 0.0);
    if (!(hand.gripper3.min_opening < hand.gripper3.max_opening))
      throw protocol::ParamError(fmt::format("params.hand.min_opening must be < max_opening = {}, got {}",
                                             hand.gripper3.max_opening, hand.gripper3.min_opening));
    hand.gripper3_body.finger_length = get("finger_length", 0.12);
  } else if (type == grasp::EndEffectorType::kBarrett) {
    // Defaults: BH8-280 (the bhand_model URDF): links 0.0699 / 0.0593 m, tau = 0.3217.
    hand.multi = grasp::MakeBarrettHand(get("inner_link_length", 0.069936), get("outer_link_length", 0.0593),
                                        get("coupling", 0.3217213115), get("inner_max", 2.44),
                                        get("spread_max", std::numbers::pi), get("tip_radius", 0.01));
  } else {
    hand.multi = grasp::MakeHumanHand({0.045, 0.025, 0.02}, {0.05, 0.03, 0.022}, {0.04, 0.032, 0.025},
                                      get("coupling", 1.0));
  }
  return hand;
}

/// The planner options of a request: the core's own defaults (GraspPlannerOptions) where absent.
grasp::GraspPlannerOptions ToOptions(const protocol::GraspPlanRequest& r) {
  grasp::GraspPlannerOptions o;
  const auto as_int = [](const std::optional<int64_t>& v, int def) { return v ? static_cast<int>(*v) : def; };
  o.max_grasps = as_int(r.max_grasps, o.max_grasps);
  o.friction = r.friction.value_or(o.friction);
  o.cone_edges = as_int(r.cone_edges, o.cone_edges);
  o.seed = static_cast<std::uint64_t>(r.seed.value_or(0));
  o.threads = as_int(r.threads, o.threads);
  o.spread_steps = as_int(r.spread_steps, o.spread_steps);
  o.standoff_steps = as_int(r.standoff_steps, o.standoff_steps);
  o.robot_attempts = as_int(r.robot_attempts, o.robot_attempts);
  o.clearance_weight = r.clearance_weight.value_or(o.clearance_weight);
  if (r.quality_metric) o.quality_metric = *r.quality_metric == "linf" ? grasp::QualityMetric::kLInf : grasp::QualityMetric::kL1;
  if (const auto& f = r.frames) {
    o.frames.tilt_steps = as_int(f->tilt_steps, o.frames.tilt_steps);
    o.frames.tilt_angle = f->tilt_angle.value_or(o.frames.tilt_angle);
    o.frames.roll_steps = as_int(f->roll_steps, o.frames.roll_steps);
    o.frames.displacement_steps = as_int(f->displacement_steps, o.frames.displacement_steps);
  }
  if (const auto& s = r.stability) {
    o.stability.inner = s->inner.value_or(o.stability.inner);
    o.stability.middle = s->middle.value_or(o.stability.middle);
    o.stability.outer = s->outer.value_or(o.stability.outer);
  }
  return o;
}

using Wire = protocol::GraspPlanResult;

Wire::Grasp ToWire(const grasp::Grasp& g, const Isometry3d& X_WO) {
  Wire::Grasp w;
  for (const grasp::Contact& c : g.contacts)
    w.contacts.push_back({Vec(X_WO * c.point), Vec(X_WO.linear() * c.normal), Vec(X_WO.linear() * c.tangent), c.face});
  for (const Vector3d& t : g.fingertips) w.fingertips.push_back(Vec(X_WO * t));
  for (const auto& [name, value] : g.hand_joints) w.hand_joints[name] = value;
  w.quality = {g.quality.epsilon, g.quality.stability_penalty, g.quality.clearance_term, g.quality.total,
               std::isfinite(g.quality.clearance) ? std::optional<double>(g.quality.clearance) : std::nullopt};
  w.frame = ToWirePose(X_WO * g.X_OG);
  w.hand_pose = ToWirePose(X_WO * g.X_OH);
  w.candidate = g.candidate;
  return w;
}

Wire::Stats ToWire(const grasp::GraspPlanStats& s) {
  Wire::Stats w;
  w.candidates = s.candidates;
  w.evaluated = s.evaluated;
  w.contacts_found = s.contacts_found;
  w.force_closure = s.force_closure;
  w.collision_free = s.collision_free;
  for (const auto& [reason, n] : s.rejected) w.rejected[reason] = n;
  w.frames_ms = s.ms_frames;
  w.generate_ms = s.ms_generate;
  w.force_closure_ms = s.ms_force_closure;
  w.collision_ms = s.ms_collision;
  w.quality_ms = s.ms_quality;
  w.planner_ms = s.ms_total;
  return w;
}

[[noreturn]] void ThrowOutcome(grasp::GraspPlanStatus status, const std::string& reason, const StopToken& stop,
                               int failure_code, const Wire::Stats& stats) {
  if (status == grasp::GraspPlanStatus::kStopped) throw StoppedError(stop.reason());
  json data_stats = protocol::Encode(stats);
  data_stats.erase("elapsed_ms");  // a failed plan's stats stop at the planner
  throw RpcError(failure_code, reason, {{"stats", std::move(data_stats)}});
}

/// GraspPlan's "decomposition" parameter: the non-convex planner (thesis 4.5.1, alg. 15).
struct DecompositionRequest {
  decomposition::DecompositionOptions options;
  grasp::DecompositionStrategy strategy = grasp::DecompositionStrategy::kIterative;
  bool try_whole_first = false;
};

std::optional<DecompositionRequest> ToDecompositionRequest(const std::optional<protocol::GraspPlanRequest::Decompose>& d) {
  if (!d) return std::nullopt;
  DecompositionRequest r;
  r.options = ToCore(d->options);
  r.strategy = d->strategy.value_or("iterative") == "complete" ? grasp::DecompositionStrategy::kComplete
                                                              : grasp::DecompositionStrategy::kIterative;
  r.try_whole_first = d->try_whole_first.value_or(false);
  return r;
}

/// Runs the non-convex planner as a hand stage, remembering its decomposition and components.
struct NonConvexRun {
  decomposition::DecompositionResult decomposition;
  grasp::NonConvexGraspResult result;

  grasp::GraspPlanResult Plan(const grasp::GraspObject& object, const grasp::HandModel& hand,
                              const DecompositionRequest& request, const grasp::GraspPlannerOptions& options,
                              const grasp::GraspCollisionWorld* world, const StopToken& stop,
                              const grasp::GraspFilter& filter) {
    grasp::NonConvexOptions o;
    o.grasp = options;
    o.strategy = request.strategy;
    o.try_whole_first = request.try_whole_first;
    result = grasp::PlanNonConvexGrasps(object, decomposition, hand, o, world, stop, filter);
    grasp::GraspPlanResult r;
    r.status = result.status;
    r.reason = result.reason;
    r.grasps = result.grasps;
    r.torque_scale = result.torque_scale;
    for (const grasp::ComponentAttempt& a : result.attempts) r.stats.evaluated += a.evaluated;
    return r;
  }

  std::vector<Wire::ComponentTried> Components() const {
    std::vector<Wire::ComponentTried> tried;
    for (const grasp::ComponentAttempt& a : result.attempts)
      tried.push_back({a.node, a.num_triangles, a.volume, a.grasps, a.evaluated, a.ms});
    return tried;
  }
};

}  // namespace

json HandleGraspPlan(RequestContext& ctx) {
  const auto t0 = Clock::now();
  const protocol::GraspPlanRequest request = protocol::DecodeGraspPlanRequest(ctx.params);
  const protocol::ObjectSpec& spec = request.object;
  grasp::GraspPlannerOptions options = ToOptions(request);
  options.progress = ctx.progress;  // "progress": true
  const std::optional<DecompositionRequest> decompose = ToDecompositionRequest(request.decomposition);
  NonConvexRun non_convex;

  Wire result;
  result.friction = options.friction;
  result.cone_edges = options.cone_edges;
  result.quality_metric = grasp::ToString(options.quality_metric);

  if (request.robot) {
    // Whole robot: the scene object as the scene has it (the decoder refused pose, scale, hand,
    // obstacles and density), with the robot's own hand.
    const std::string& robot_name = *request.robot;
    const auto loaded = ctx.scene;
    if (!loaded || !loaded->model) throw RpcError(protocol::kNotFound, "no scene is loaded");
    const scene::SceneModel& model = *loaded->model;
    const auto r = model.FindRobot(robot_name);
    if (!r) throw RpcError(protocol::kNotFound, fmt::format("params.robot: no robot '{}' in scene '{}'", robot_name, model.name()));
    const auto o = model.FindObject(spec.name);
    if (!o) throw RpcError(protocol::kNotFound, fmt::format("params.object: no object '{}' in scene '{}'", spec.name, model.name()));
    const grasp::EndEffectorType robot_hand = grasp::MakeHandModel(model.robots()[*r].model()).type;
    if (request.end_effector && ParseEndEffector(*request.end_effector) != robot_hand) {
      throw protocol::ParamError(fmt::format("params.end_effector \"{}\" does not match robot '{}', which has a {}",
                                             *request.end_effector, robot_name, grasp::ToString(robot_hand)));
    }
    const scene::SceneState state = ParseWorld(*loaded, request.world, std::nullopt, &result.warnings);
    for (const scene::Attachment& a : state.attachments) {
      if (a.object == *o)
        throw protocol::ParamError(fmt::format("params.object: '{}' is attached to robot '{}'; grasps are planned for "
                                               "a free object", spec.name, model.robots()[static_cast<std::size_t>(a.robot)].name));
    }
    CheckStartFree(model, state, *r, "params.world");
    const auto target = grasp::PrepareSceneGraspTarget(model, state, *o);
    if (decompose) {
      non_convex.decomposition = decomposition::Decompose(target->grasp_object->mesh, decompose->options, ctx.stop);
      ThrowIfStopped(ctx.stop);  // a stopped decomposition is incomplete
    }
    const grasp::RobotGraspResult res =
        decompose ? grasp::PlanRobotGrasps(model, state, *r, *target, options, ctx.stop,
                                           [&](const grasp::HandModel& hand, const grasp::GraspFilter& filter) {
                                             return non_convex.Plan(*target->grasp_object, hand, *decompose, options,
                                                                    target->world.get(), ctx.stop, filter);
                                           })
                  : grasp::PlanRobotGrasps(model, state, *r, *target, options, ctx.stop);
    ThrowIfStopped(ctx.stop);  // grasps found before the stop are not an answer
    const Isometry3d X_WO = target->X_WO;
    result.stats = ToWire(res.hand_stats);
    const grasp::RobotGraspStats& rs = res.robot_stats;
    result.stats.robot = Wire::RobotStats{rs.hand_grasps,   rs.unreachable,  rs.finger_collision, rs.fingers_short,
                                          rs.wrist_blocked, rs.hand_blocked, rs.preshaped,        rs.ms_hand,
                                          rs.ms_robot};
    if (res.grasps.empty()) {
      const bool hand_ok = res.hand_stats.collision_free > 0;
      ThrowOutcome(res.status, res.reason, ctx.stop, hand_ok ? protocol::kNoIkSolution : protocol::kPlanningFailed,
                   result.stats);
    }
    const robot::RobotModel& rm = model.robots()[*r].model();
    for (const grasp::RobotGrasp& g : res.grasps) {
      Wire::Grasp w = ToWire(g.grasp, X_WO);
      if (decompose) {
        for (std::size_t k = 0; k < non_convex.result.grasps.size(); ++k) {
          const grasp::Grasp& h = non_convex.result.grasps[k];
          if (h.candidate == g.grasp.candidate && h.X_OG.isApprox(g.grasp.X_OG, 0.0)) {
            w.component = non_convex.result.grasp_node[k];
          }
        }
      }
      protocol::Configuration q;
      for (int i = 0; i < static_cast<int>(g.q.size()); ++i) q[rm.q_names()[static_cast<std::size_t>(i)]] = g.q[i];
      w.robot_configuration = std::move(q);
      w.tool_pose = ToWirePose(g.X_WT);
      w.fingertip_gap = g.fingertip_gap;
      result.grasps.push_back(std::move(w));
    }
    result.robot = robot_name;
    result.end_effector = grasp::ToString(robot_hand);
    const geometry::MassProperties& mp = target->grasp_object->mass;
    result.object = {spec.name, ToWirePose(X_WO), Vec(X_WO * mp.center_of_mass), res.torque_scale, false, std::nullopt};
    if (decompose) {
      result.decomposition = Wire::DecompositionSummary{handlers::ToWire(non_convex.decomposition, X_WO, false),
                                                        std::string(grasp::ToString(decompose->strategy)),
                                                        non_convex.Components()};
    }
    result.stats.elapsed_ms = Ms(t0, Clock::now());
    return protocol::Encode(result);
  }

  // Free-flying hand on any object spec; scene objects keep their scene neighbours as obstacles.
  const grasp::EndEffectorType type = ParseEndEffector(request.end_effector.value_or("gripper3"));
  const grasp::HandModel hand = MakeFreeHand(type, request.hand.value_or(std::map<std::string, double>{}));
  const ResolvedObject object = ResolveObject(spec, ctx.server, "params.object", &ctx.stop);
  ThrowIfStopped(ctx.stop);
  // Plan in the object frame: the mesh back in O (the pose is reapplied on output).
  const Isometry3d X_WO = object.X_WO;
  geometry::Mesh mesh_O = geometry::Transformed(object.mesh_W, X_WO.inverse());
  const geometry::MeshReport report = geometry::ValidateMesh(mesh_O);
  if (report.non_finite_vertices > 0) throw protocol::ParamError("params.object: mesh has non-finite vertices");
  const bool exact = report.IsSolid();
  if (!(std::abs(geometry::CalcSignedVolume(mesh_O)) > 0.0)) {
    throw protocol::ParamError("params.object: the mesh encloses no volume; grasp planning needs a solid");
  }
  const auto gobj = grasp::MakeGraspObject(std::move(mesh_O), exact, request.density.value_or(1.0));
  std::vector<geometry::Mesh> obstacles;
  if (request.obstacles) {
    for (std::size_t i = 0; i < request.obstacles->size(); ++i) {
      const std::string field = fmt::format("params.obstacles[{}]", i);
      const ResolvedObject ob = ResolveObject((*request.obstacles)[i], ctx.server, field, &ctx.stop);
      obstacles.push_back(geometry::Transformed(ob.mesh_W, X_WO.inverse()));
    }
  }
  const grasp::GraspCollisionWorld world(gobj->mesh, obstacles);
  if (decompose) {
    non_convex.decomposition = decomposition::Decompose(gobj->mesh, decompose->options, ctx.stop);
    ThrowIfStopped(ctx.stop);  // a stopped decomposition is incomplete
  }
  const grasp::GraspPlanResult res =
      decompose ? non_convex.Plan(*gobj, hand, *decompose, options, &world, ctx.stop, {})
                : grasp::PlanGrasps(*gobj, hand, options, &world, ctx.stop);
  ThrowIfStopped(ctx.stop);  // grasps found before the stop are not an answer
  result.stats = ToWire(res.stats);
  if (decompose) result.stats.components_tried = non_convex.Components();
  if (res.grasps.empty()) ThrowOutcome(res.status, res.reason, ctx.stop, protocol::kPlanningFailed, result.stats);
  for (std::size_t k = 0; k < res.grasps.size(); ++k) {
    Wire::Grasp w = ToWire(res.grasps[k], X_WO);
    if (decompose) w.component = non_convex.result.grasp_node[k];
    result.grasps.push_back(std::move(w));
  }
  if (decompose) {
    result.decomposition = Wire::DecompositionSummary{handlers::ToWire(non_convex.decomposition, X_WO, false),
                                                      std::string(grasp::ToString(decompose->strategy)), std::nullopt};
  }
  result.end_effector = grasp::ToString(type);
  result.object = {std::nullopt, ToWirePose(X_WO), Vec(X_WO * gobj->mass.center_of_mass), res.torque_scale, !exact,
                   object.source};
  if (!exact) {
    result.warnings.push_back(
        {"approximate_mass", "the mesh is not a closed, outward solid: mass properties are approximate"});
  }
  result.stats.elapsed_ms = Ms(t0, Clock::now());
  return protocol::Encode(result);
}

}  // namespace imap::server::handlers
