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

json Vec(const Vector3d& v) { return json::array({v.x(), v.y(), v.z()}); }
double Ms(Clock::time_point a, Clock::time_point b) { return std::chrono::duration<double, std::milli>(b - a).count(); }

grasp::EndEffectorType ParseEndEffector(const std::string& s) {
  if (s == "gripper3") return grasp::EndEffectorType::kGripper3;
  if (s == "barrett") return grasp::EndEffectorType::kBarrett;
  if (s == "human_hand") return grasp::EndEffectorType::kHumanHand;
  throw protocol::ParamError(
      fmt::format("params.end_effector must be \"gripper3\", \"barrett\" or \"human_hand\", got \"{}\"", s));
}

// Hand dimensions: lengths (0, 1] m, angles (0, 2 pi] rad, couplings (0, 10].
constexpr double kMaxHandLength = 1.0;
constexpr double kMaxHandAngle = 2.0 * std::numbers::pi;
constexpr double kMaxCoupling = 10.0;

/// The free-flying hand of a given type, with optional overrides in params.hand (the members
/// of that type only).
grasp::HandModel MakeFreeHand(grasp::EndEffectorType type, const json& params) {
  grasp::HandModel hand;
  hand.type = type;
  const json empty = json::object();
  const json* hp = protocol::FindMember(params, "hand");
  const json& h = hp ? protocol::RequireObject(*hp, "params.hand") : empty;
  const char* f = "params.hand";
  auto length = [&](const char* key, double def) {
    return protocol::GetPositiveNumberAtMostOr(h, f, key, kMaxHandLength, def);
  };
  if (type == grasp::EndEffectorType::kGripper3) {
    protocol::CheckMembers(h, f, {"tip_radius", "tip_spacing", "max_opening", "min_opening", "finger_length"},
                           "params.hand (gripper3)");
    // Defaults: jido's gripper (deploy/models/robots/jido.json).
    hand.gripper3.tip_radius = length("tip_radius", 0.01);
    hand.gripper3.tip_spacing = length("tip_spacing", 0.04);
    hand.gripper3.max_opening = length("max_opening", 0.12);
    hand.gripper3.min_opening = protocol::GetNumberInOr(h, f, "min_opening", 0.0, kMaxHandLength, 0.0);
    if (!(hand.gripper3.min_opening < hand.gripper3.max_opening))
      throw protocol::ParamError(fmt::format("params.hand.min_opening must be < max_opening = {}, got {}",
                                             hand.gripper3.max_opening, hand.gripper3.min_opening));
    hand.gripper3_body.finger_length = length("finger_length", 0.12);
  } else if (type == grasp::EndEffectorType::kBarrett) {
    protocol::CheckMembers(h, f,
                           {"inner_link_length", "outer_link_length", "coupling", "inner_max", "spread_max", "tip_radius"},
                           "params.hand (barrett)");
    // Defaults: BH8-280 (the bhand_model URDF): links 0.0699 / 0.0593 m, tau = 0.3217.
    hand.multi = grasp::MakeBarrettHand(length("inner_link_length", 0.069936), length("outer_link_length", 0.0593),
                                        protocol::GetPositiveNumberAtMostOr(h, f, "coupling", kMaxCoupling, 0.3217213115),
                                        protocol::GetPositiveNumberAtMostOr(h, f, "inner_max", kMaxHandAngle, 2.44),
                                        protocol::GetPositiveNumberAtMostOr(h, f, "spread_max", kMaxHandAngle, std::numbers::pi),
                                        length("tip_radius", 0.01));
  } else {
    protocol::CheckMembers(h, f, {"coupling"}, "params.hand (human_hand)");
    hand.multi = grasp::MakeHumanHand({0.045, 0.025, 0.02}, {0.05, 0.03, 0.022}, {0.04, 0.032, 0.025},
                                      protocol::GetPositiveNumberAtMostOr(h, f, "coupling", kMaxCoupling, 1.0));
  }
  return hand;
}

grasp::GraspPlannerOptions ParseOptions(const json& p) {
  // Every default is the core's own (GraspPlannerOptions), never a copy of it.
  const grasp::GraspPlannerOptions d;
  grasp::GraspPlannerOptions o;
  o.max_grasps = static_cast<int>(protocol::GetIntegerOr(p, "params", "max_grasps", 1, 1000, d.max_grasps));
  o.friction = protocol::GetPositiveNumberAtMostOr(p, "params", "friction", 10.0, d.friction);
  o.cone_edges = static_cast<int>(protocol::GetIntegerOr(p, "params", "cone_edges", 3, 64, d.cone_edges));
  o.seed = static_cast<std::uint64_t>(protocol::GetIntegerOr(p, "params", "seed", 0, (1LL << 53), 0));
  o.threads = static_cast<int>(protocol::GetIntegerOr(p, "params", "threads", 1, 16, d.threads));
  o.spread_steps = static_cast<int>(protocol::GetIntegerOr(p, "params", "spread_steps", 1, 64, d.spread_steps));
  o.standoff_steps = static_cast<int>(protocol::GetIntegerOr(p, "params", "standoff_steps", 1, 16, d.standoff_steps));
  o.robot_attempts = static_cast<int>(protocol::GetIntegerOr(p, "params", "robot_attempts", 0, 10000, d.robot_attempts));
  o.clearance_weight = protocol::GetNumberInOr(p, "params", "clearance_weight", 0.0, 1e3, d.clearance_weight);
  if (const json* m = protocol::FindMember(p, "quality_metric")) {
    if (!m->is_string() || (*m != "l1" && *m != "linf"))
      protocol::ThrowParamError("params.quality_metric", "must be \"l1\" or \"linf\"", *m);
    o.quality_metric = *m == "linf" ? grasp::QualityMetric::kLInf : grasp::QualityMetric::kL1;
  }
  if (const json* fp = protocol::FindMember(p, "frames")) {
    const char* ff = "params.frames";
    const json& f = protocol::RequireObject(*fp, ff);
    protocol::CheckMembers(f, ff, {"tilt_steps", "tilt_angle", "roll_steps", "displacement_steps"});
    o.frames.tilt_steps = static_cast<int>(protocol::GetIntegerOr(f, ff, "tilt_steps", 0, 10, d.frames.tilt_steps));
    o.frames.tilt_angle = protocol::GetNumberInOr(f, ff, "tilt_angle", 0.0, std::numbers::pi / 2.0, d.frames.tilt_angle);
    o.frames.roll_steps = static_cast<int>(protocol::GetIntegerOr(f, ff, "roll_steps", 1, 64, d.frames.roll_steps));
    o.frames.displacement_steps =
        static_cast<int>(protocol::GetIntegerOr(f, ff, "displacement_steps", 0, 64, d.frames.displacement_steps));
  }
  if (const json* sp = protocol::FindMember(p, "stability")) {
    const char* sf = "params.stability";
    const json& s = protocol::RequireObject(*sp, sf);
    protocol::CheckMembers(s, sf, {"inner", "middle", "outer"});
    o.stability.inner = protocol::GetNumberInOr(s, sf, "inner", 0.0, 1.0, d.stability.inner);
    o.stability.middle = protocol::GetNumberInOr(s, sf, "middle", 0.0, 1.0, d.stability.middle);
    o.stability.outer = protocol::GetNumberInOr(s, sf, "outer", 0.0, 1.0, d.stability.outer);
  }
  return o;
}

json GraspJson(const grasp::Grasp& g, const Isometry3d& X_WO) {
  json contacts = json::array();
  for (const grasp::Contact& c : g.contacts) {
    contacts.push_back({{"point", Vec(X_WO * c.point)},
                        {"normal", Vec(X_WO.linear() * c.normal)},
                        {"tangent", Vec(X_WO.linear() * c.tangent)},
                        {"face", c.face}});
  }
  json tips = json::array();
  for (const Vector3d& t : g.fingertips) tips.push_back(Vec(X_WO * t));
  json joints = json::object();
  for (const auto& [name, value] : g.hand_joints) joints[name] = value;
  json quality{{"epsilon", g.quality.epsilon},
               {"stability_penalty", g.quality.stability_penalty},
               {"clearance_term", g.quality.clearance_term},
               {"total", g.quality.total}};
  if (std::isfinite(g.quality.clearance)) quality["clearance"] = g.quality.clearance;
  return {{"quality", quality},
          {"contacts", contacts},
          {"fingertips", tips},
          {"frame", PoseJson(X_WO * g.X_OG)},
          {"hand_pose", PoseJson(X_WO * g.X_OH)},
          {"hand_joints", joints},
          {"candidate", g.candidate}};
}

json StatsJson(const grasp::GraspPlanStats& s) {
  json rejected = json::object();
  for (const auto& [reason, n] : s.rejected) rejected[reason] = n;
  return {{"candidates", s.candidates},         {"evaluated", s.evaluated},
          {"contacts_found", s.contacts_found}, {"force_closure", s.force_closure},
          {"collision_free", s.collision_free}, {"rejected", rejected},
          {"frames_ms", s.ms_frames},           {"generate_ms", s.ms_generate},
          {"force_closure_ms", s.ms_force_closure}, {"collision_ms", s.ms_collision},
          {"quality_ms", s.ms_quality},         {"planner_ms", s.ms_total}};
}

[[noreturn]] void ThrowOutcome(grasp::GraspPlanStatus status, const std::string& reason, const StopToken& stop,
                               int failure_code, const json& stats) {
  if (status == grasp::GraspPlanStatus::kStopped) throw StoppedError(stop.reason());
  throw RpcError(failure_code, reason, {{"stats", stats}});
}

/// GraspPlan's "decomposition" parameter: the non-convex planner (thesis 4.5.1, alg. 15).
struct DecompositionRequest {
  decomposition::DecompositionOptions options;
  grasp::DecompositionStrategy strategy = grasp::DecompositionStrategy::kIterative;
  bool try_whole_first = false;
};

std::optional<DecompositionRequest> ParseDecompositionRequest(const json& params) {
  const json* d = protocol::FindMember(params, "decomposition");
  if (!d) return std::nullopt;
  std::vector<std::string_view> known(kDecompositionOptionNames.begin(), kDecompositionOptionNames.end());
  known.insert(known.end(), {"strategy", "try_whole_first"});
  protocol::CheckMembers(protocol::RequireObject(*d, "params.decomposition"), "params.decomposition", known);
  DecompositionRequest r;
  r.options = ParseDecompositionOptions(*d, "params.decomposition");
  const std::string strategy = protocol::GetStringOpt(*d, "params.decomposition", "strategy").value_or("iterative");
  if (strategy != "iterative" && strategy != "complete") {
    throw protocol::ParamError(fmt::format(
        "params.decomposition.strategy must be \"iterative\" or \"complete\", got \"{}\"", strategy));
  }
  r.strategy = strategy == "complete" ? grasp::DecompositionStrategy::kComplete
                                      : grasp::DecompositionStrategy::kIterative;
  r.try_whole_first = protocol::GetBoolOr(*d, "params.decomposition", "try_whole_first", false);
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

  json ComponentsJson() const {
    json tried = json::array();
    for (const grasp::ComponentAttempt& a : result.attempts) {
      tried.push_back({{"node", a.node}, {"triangles", a.num_triangles}, {"volume", a.volume},
                       {"grasps", a.grasps}, {"evaluated", a.evaluated}, {"ms", a.ms}});
    }
    return tried;
  }
};

}  // namespace

json HandleGraspPlan(RequestContext& ctx) {
  const auto t0 = Clock::now();
  const json& params = protocol::RequireObject(ctx.params, "params");
  protocol::CheckMembers(params, "params",
                         {"object", "end_effector", "robot", "hand", "obstacles", "max_grasps", "friction", "cone_edges",
                          "seed", "threads", "frames", "spread_steps", "standoff_steps", "stability", "clearance_weight",
                          "density", "quality_metric", "robot_attempts", "decomposition", "world"},
                         "GraspPlan");
  const protocol::ObjectSpec spec =
      protocol::ParseObjectSpec(protocol::RequireMember(params, "params", "object"), "params.object");
  grasp::GraspPlannerOptions options = ParseOptions(params);
  options.progress = ctx.progress;  // "progress": true
  const std::optional<std::string> robot_name = protocol::GetStringOpt(params, "params", "robot");
  const double density = protocol::GetPositiveNumberAtMostOr(params, "params", "density", protocol::kMaxDensity, 1.0);
  const std::optional<DecompositionRequest> decompose = ParseDecompositionRequest(params);
  NonConvexRun non_convex;

  json result;
  result["friction"] = options.friction;
  result["cone_edges"] = options.cone_edges;
  result["quality_metric"] = grasp::ToString(options.quality_metric);

  if (robot_name) {
    // Whole robot: the object must be a scene object of the loaded scene.
    if (spec.kind != protocol::ObjectSpec::Kind::kSceneObject) {
      throw protocol::ParamError("params.object must be {\"scene_object\": NAME} when params.robot is given");
    }
    // The robot grasps the scene object where the scene has it, with its own hand.
    for (const char* key : {"pose", "scale"}) {
      if (protocol::FindMember(params["object"], key))
        throw protocol::ParamError(fmt::format("params.object.{} does not apply with params.robot (the scene object "
                                               "is grasped as the scene has it)", key));
    }
    for (const char* key : {"hand", "obstacles", "density"}) {
      if (protocol::FindMember(params, key))
        throw protocol::ParamError(fmt::format("params.{} applies to the free hand only, not with params.robot", key));
    }
    const auto loaded = ctx.scene;
    if (!loaded || !loaded->model) throw RpcError(protocol::kNotFound, "no scene is loaded");
    const scene::SceneModel& model = *loaded->model;
    const auto r = model.FindRobot(*robot_name);
    if (!r) throw RpcError(protocol::kNotFound, fmt::format("params.robot: no robot '{}' in scene '{}'", *robot_name, model.name()));
    const auto o = model.FindObject(spec.name);
    if (!o) throw RpcError(protocol::kNotFound, fmt::format("params.object: no object '{}' in scene '{}'", spec.name, model.name()));
    const grasp::EndEffectorType robot_hand = grasp::MakeHandModel(model.robots()[*r].model()).type;
    if (const auto want = protocol::GetStringOpt(params, "params", "end_effector")) {
      if (ParseEndEffector(*want) != robot_hand) {
        throw protocol::ParamError(fmt::format("params.end_effector \"{}\" does not match robot '{}', which has a {}",
                                               *want, *robot_name, grasp::ToString(robot_hand)));
      }
    }
    json warnings;
    const scene::SceneState state = ParseWorld(*loaded, params, &warnings);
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
    json stats = StatsJson(res.hand_stats);
    stats["robot"] = {{"hand_grasps", res.robot_stats.hand_grasps},
                      {"unreachable", res.robot_stats.unreachable},
                      {"finger_collision", res.robot_stats.finger_collision},
                      {"fingers_short", res.robot_stats.fingers_short},
                      {"wrist_blocked", res.robot_stats.wrist_blocked},
                      {"hand_blocked", res.robot_stats.hand_blocked},
                      {"preshaped", res.robot_stats.preshaped},
                      {"hand_ms", res.robot_stats.ms_hand},
                      {"robot_ms", res.robot_stats.ms_robot}};
    if (res.grasps.empty()) {
      const bool hand_ok = res.hand_stats.collision_free > 0;
      ThrowOutcome(res.status, res.reason, ctx.stop, hand_ok ? protocol::kNoIkSolution : protocol::kPlanningFailed, stats);
    }
    const robot::RobotModel& rm = model.robots()[*r].model();
    json grasps = json::array();
    for (const grasp::RobotGrasp& g : res.grasps) {
      json j = GraspJson(g.grasp, X_WO);
      if (decompose) {
        for (std::size_t k = 0; k < non_convex.result.grasps.size(); ++k) {
          const grasp::Grasp& h = non_convex.result.grasps[k];
          if (h.candidate == g.grasp.candidate && h.X_OG.isApprox(g.grasp.X_OG, 0.0)) {
            j["component"] = non_convex.result.grasp_node[k];
          }
        }
      }
      json q = json::object();
      for (int i = 0; i < static_cast<int>(g.q.size()); ++i) q[rm.q_names()[static_cast<std::size_t>(i)]] = g.q[i];
      j["robot_configuration"] = q;
      j["tool_pose"] = PoseJson(g.X_WT);
      j["fingertip_gap"] = g.fingertip_gap;
      grasps.push_back(std::move(j));
    }
    result["grasps"] = grasps;
    result["robot"] = *robot_name;
    result["end_effector"] = grasp::ToString(robot_hand);
    const geometry::MassProperties& mp = target->grasp_object->mass;
    result["object"] = {{"name", spec.name},
                        {"pose", PoseJson(X_WO)},
                        {"center_of_mass", Vec(X_WO * mp.center_of_mass)},
                        {"torque_scale", res.torque_scale},
                        {"mass_approximate", false}};
    if (decompose) {
      result["decomposition"] = DecompositionJson(non_convex.decomposition, X_WO, false);
      result["decomposition"]["strategy"] = grasp::ToString(decompose->strategy);
      result["decomposition"]["components_tried"] = non_convex.ComponentsJson();
    }
    stats["elapsed_ms"] = Ms(t0, Clock::now());
    result["warnings"] = std::move(warnings);
    result["stats"] = stats;
    return result;
  }
  if (protocol::FindMember(params, "world"))
    throw protocol::ParamError("params.world applies with params.robot only (the free hand takes the object's "
                               "\"pose\" and \"obstacles\")");

  // Free-flying hand on any object spec; scene objects keep their scene neighbours as obstacles.
  const grasp::EndEffectorType type =
      ParseEndEffector(protocol::GetStringOpt(params, "params", "end_effector").value_or("gripper3"));
  const grasp::HandModel hand = MakeFreeHand(type, params);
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
  const auto gobj = grasp::MakeGraspObject(std::move(mesh_O), exact, density);
  std::vector<geometry::Mesh> obstacles;
  if (const json* obstacle_specs = protocol::FindMember(params, "obstacles")) {
    const json& list = *obstacle_specs;
    if (!list.is_array()) throw protocol::ParamError("params.obstacles must be an array of object specs");
    for (std::size_t i = 0; i < list.size(); ++i) {
      const std::string field = fmt::format("params.obstacles[{}]", i);
      const ResolvedObject ob = ResolveObject(protocol::ParseObjectSpec(list[i], field), ctx.server, field, &ctx.stop);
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
  json stats = StatsJson(res.stats);
  if (decompose) stats["components_tried"] = non_convex.ComponentsJson();
  if (res.grasps.empty()) ThrowOutcome(res.status, res.reason, ctx.stop, protocol::kPlanningFailed, stats);
  json grasps = json::array();
  for (std::size_t k = 0; k < res.grasps.size(); ++k) {
    json j = GraspJson(res.grasps[k], X_WO);
    if (decompose) j["component"] = non_convex.result.grasp_node[k];
    grasps.push_back(std::move(j));
  }
  if (decompose) {
    result["decomposition"] = DecompositionJson(non_convex.decomposition, X_WO, false);
    result["decomposition"]["strategy"] = grasp::ToString(decompose->strategy);
  }
  result["grasps"] = grasps;
  result["end_effector"] = grasp::ToString(type);
  result["object"] = {{"pose", PoseJson(X_WO)},
                      {"center_of_mass", Vec(X_WO * gobj->mass.center_of_mass)},
                      {"torque_scale", res.torque_scale},
                      {"mass_approximate", !exact},
                      {"source", object.source}};
  result["warnings"] = json::array();
  if (!exact) {
    result["warnings"].push_back(protocol::Encode(protocol::Warning{
        "approximate_mass", "the mesh is not a closed, outward solid: mass properties are approximate"}));
  }
  stats["elapsed_ms"] = Ms(t0, Clock::now());
  result["stats"] = stats;
  return result;
}

}  // namespace imap::server::handlers
