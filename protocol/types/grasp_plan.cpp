#include "protocol/types/grasp_plan.h"

#include <numbers>

#include "protocol/params.h"
#include "protocol/types/result_fields.h"
#include "protocol/types/task.h"

namespace imap::protocol {

using nlohmann::json;
namespace rf = result_fields;

namespace {

// Hand dimensions: lengths (0, 1] m, angles (0, 2 pi] rad, couplings (0, 10].
constexpr double kMaxHandLength = 1.0;
constexpr double kMaxHandAngle = 2.0 * std::numbers::pi;
constexpr double kMaxCoupling = 10.0;

std::optional<int64_t> IntegerIn(const json& p, const char* field, const char* key, long long lo, long long hi) {
  const json* v = FindMember(p, key);
  if (v == nullptr) return std::nullopt;
  return GetInteger(*v, JoinField(field, key), lo, hi);
}
std::optional<double> NumberIn(const json& p, const char* field, const char* key, double lo, double hi) {
  const json* v = FindMember(p, key);
  if (v == nullptr) return std::nullopt;
  return GetNumberIn(*v, JoinField(field, key), lo, hi);
}
std::optional<double> PositiveAtMost(const json& p, const char* field, const char* key, double hi) {
  const json* v = FindMember(p, key);
  if (v == nullptr) return std::nullopt;
  return GetPositiveNumberAtMost(*v, JoinField(field, key), hi);
}

/// params.hand for end effector `type` (validated name): its members only, each in range.
std::map<std::string, double> DecodeHand(const json& h, const std::string& type) {
  const char* f = "params.hand";
  std::map<std::string, double> out;
  auto put = [&](const char* key, std::optional<double> v) {
    if (v) out[key] = *v;
  };
  if (type == "gripper3") {
    CheckMembers(h, f, {"tip_radius", "tip_spacing", "max_opening", "min_opening", "finger_length"},
                 "params.hand (gripper3)");
    for (const char* key : {"tip_radius", "tip_spacing", "max_opening", "finger_length"})
      put(key, PositiveAtMost(h, f, key, kMaxHandLength));
    put("min_opening", NumberIn(h, f, "min_opening", 0.0, kMaxHandLength));
    // min_opening < max_opening (with the defaults) is the server's check.
  } else if (type == "barrett") {
    CheckMembers(h, f, {"inner_link_length", "outer_link_length", "coupling", "inner_max", "spread_max", "tip_radius"},
                 "params.hand (barrett)");
    for (const char* key : {"inner_link_length", "outer_link_length"}) put(key, PositiveAtMost(h, f, key, kMaxHandLength));
    put("coupling", PositiveAtMost(h, f, "coupling", kMaxCoupling));
    for (const char* key : {"inner_max", "spread_max"}) put(key, PositiveAtMost(h, f, key, kMaxHandAngle));
    put("tip_radius", PositiveAtMost(h, f, "tip_radius", kMaxHandLength));
  } else {
    CheckMembers(h, f, {"coupling"}, "params.hand (human_hand)");
    put("coupling", PositiveAtMost(h, f, "coupling", kMaxCoupling));
  }
  return out;
}

void CheckEndEffector(const std::string& s) {
  if (s == "gripper3" || s == "barrett" || s == "human_hand") return;
  throw ParamError("params.end_effector must be \"gripper3\", \"barrett\" or \"human_hand\", got \"" + s + "\"");
}

Pose ResultPose(const json& o, const std::string& field, const char* key) {
  return DecodeResultPose(rf::Member(o, field, key), JoinField(field, key));
}

json Encode(const std::vector<GraspPlanResult::ComponentTried>& tried) {
  json out = json::array();
  for (const auto& a : tried) {
    out.push_back({{"node", a.node}, {"triangles", a.triangles}, {"volume", a.volume},
                   {"grasps", a.grasps}, {"evaluated", a.evaluated}, {"ms", a.ms}});
  }
  return out;
}

std::vector<GraspPlanResult::ComponentTried> DecodeComponents(const json& j, const std::string& field) {
  std::vector<GraspPlanResult::ComponentTried> out;
  const json& a = rf::Array(j, field);
  for (std::size_t i = 0; i < a.size(); ++i) {
    const std::string f = IndexField(field, i);
    const json& c = rf::Object(a[i], f);
    out.push_back({rf::IntegerAt(c, f, "node"), rf::IntegerAt(c, f, "triangles"), rf::NumberAt(c, f, "volume"),
                   rf::IntegerAt(c, f, "grasps"), rf::IntegerAt(c, f, "evaluated"), rf::NumberAt(c, f, "ms")});
  }
  return out;
}

}  // namespace

GraspPlanRequest DecodeGraspPlanRequest(const json& params) {
  const json& p = RequireObject(params, "params");
  CheckMembers(p, "params",
               {"object", "end_effector", "robot", "hand", "obstacles", "max_grasps", "friction", "cone_edges", "seed",
                "threads", "frames", "spread_steps", "standoff_steps", "stability", "clearance_weight", "density",
                "quality_metric", "robot_attempts", "decomposition", "world"},
               "GraspPlan");
  GraspPlanRequest r;
  r.object = ParseObjectSpec(RequireMember(p, "params", "object"), "params.object");
  r.max_grasps = IntegerIn(p, "params", "max_grasps", 1, 1000);
  r.friction = PositiveAtMost(p, "params", "friction", 10.0);
  r.cone_edges = IntegerIn(p, "params", "cone_edges", 3, 64);
  r.seed = IntegerIn(p, "params", "seed", 0, (1LL << 53));
  r.threads = IntegerIn(p, "params", "threads", 1, 16);
  r.spread_steps = IntegerIn(p, "params", "spread_steps", 1, 64);
  r.standoff_steps = IntegerIn(p, "params", "standoff_steps", 1, 16);
  r.robot_attempts = IntegerIn(p, "params", "robot_attempts", 0, 10000);
  r.clearance_weight = NumberIn(p, "params", "clearance_weight", 0.0, 1e3);
  if (const json* m = FindMember(p, "quality_metric")) {
    if (!m->is_string() || (*m != "l1" && *m != "linf")) ThrowParamError("params.quality_metric", "must be \"l1\" or \"linf\"", *m);
    r.quality_metric = m->get<std::string>();
  }
  if (const json* fp = FindMember(p, "frames")) {
    const char* ff = "params.frames";
    const json& f = RequireObject(*fp, ff);
    CheckMembers(f, ff, {"tilt_steps", "tilt_angle", "roll_steps", "displacement_steps"});
    r.frames = GraspPlanRequest::Frames{IntegerIn(f, ff, "tilt_steps", 0, 10),
                                        NumberIn(f, ff, "tilt_angle", 0.0, std::numbers::pi / 2.0),
                                        IntegerIn(f, ff, "roll_steps", 1, 64),
                                        IntegerIn(f, ff, "displacement_steps", 0, 64)};
  }
  if (const json* sp = FindMember(p, "stability")) {
    const char* sf = "params.stability";
    const json& s = RequireObject(*sp, sf);
    CheckMembers(s, sf, {"inner", "middle", "outer"});
    r.stability = GraspPlanRequest::Stability{NumberIn(s, sf, "inner", 0.0, 1.0), NumberIn(s, sf, "middle", 0.0, 1.0),
                                              NumberIn(s, sf, "outer", 0.0, 1.0)};
  }
  r.robot = GetStringOpt(p, "params", "robot");
  r.density = PositiveAtMost(p, "params", "density", kMaxDensity);
  if (const json* d = FindMember(p, "decomposition")) {
    std::vector<std::string_view> known(kDecompositionOptionNames.begin(), kDecompositionOptionNames.end());
    known.insert(known.end(), {"strategy", "try_whole_first"});
    CheckMembers(RequireObject(*d, "params.decomposition"), "params.decomposition", known);
    GraspPlanRequest::Decompose dec;
    dec.options = DecodeDecompositionOptions(*d, "params.decomposition");
    dec.strategy = GetStringOpt(*d, "params.decomposition", "strategy");
    if (dec.strategy && *dec.strategy != "iterative" && *dec.strategy != "complete") {
      throw ParamError("params.decomposition.strategy must be \"iterative\" or \"complete\", got \"" + *dec.strategy +
                       "\"");
    }
    if (const json* t = FindMember(*d, "try_whole_first")) dec.try_whole_first = GetBool(*t, "params.decomposition.try_whole_first");
    r.decomposition = std::move(dec);
  }
  if (r.robot) {
    // Whole robot: the scene object as the scene has it, with the robot's own hand.
    if (r.object.kind != ObjectSpec::Kind::kSceneObject)
      throw ParamError("params.object must be {\"scene_object\": NAME} when params.robot is given");
    for (const char* key : {"pose", "scale"}) {
      if (FindMember(p["object"], key))
        throw ParamError(std::string("params.object.") + key +
                         " does not apply with params.robot (the scene object is grasped as the scene has it)");
    }
    for (const char* key : {"hand", "obstacles", "density"}) {
      if (FindMember(p, key))
        throw ParamError(std::string("params.") + key + " applies to the free hand only, not with params.robot");
    }
    r.end_effector = GetStringOpt(p, "params", "end_effector");
    if (r.end_effector) CheckEndEffector(*r.end_effector);
    if (const json* w = FindMember(p, "world")) r.world = DecodeWorld(*w, "params.world");
    return r;
  }
  if (FindMember(p, "world"))
    throw ParamError("params.world applies with params.robot only (the free hand takes the object's "
                     "\"pose\" and \"obstacles\")");
  r.end_effector = GetStringOpt(p, "params", "end_effector");
  if (r.end_effector) CheckEndEffector(*r.end_effector);
  if (const json* hp = FindMember(p, "hand"))
    r.hand = DecodeHand(RequireObject(*hp, "params.hand"), r.end_effector.value_or("gripper3"));
  if (const json* list = FindMember(p, "obstacles")) {
    if (!list->is_array()) throw ParamError("params.obstacles must be an array of object specs");
    std::vector<ObjectSpec> obstacles;
    for (std::size_t i = 0; i < list->size(); ++i)
      obstacles.push_back(ParseObjectSpec((*list)[i], IndexField("params.obstacles", i)));
    r.obstacles = std::move(obstacles);
  }
  return r;
}

json Encode(const GraspPlanRequest& r) {
  json j{{"object", ToJson(r.object)}};
  if (r.end_effector) j["end_effector"] = *r.end_effector;
  if (r.robot) j["robot"] = *r.robot;
  if (r.hand) {
    json h = json::object();
    for (const auto& [k, v] : *r.hand) h[k] = v;
    j["hand"] = std::move(h);
  }
  if (r.obstacles) {
    json list = json::array();
    for (const ObjectSpec& o : *r.obstacles) list.push_back(ToJson(o));
    j["obstacles"] = std::move(list);
  }
  auto put = [&](const char* key, const auto& v) {
    if (v) j[key] = *v;
  };
  put("max_grasps", r.max_grasps);
  put("friction", r.friction);
  put("cone_edges", r.cone_edges);
  put("seed", r.seed);
  put("threads", r.threads);
  put("spread_steps", r.spread_steps);
  put("standoff_steps", r.standoff_steps);
  put("clearance_weight", r.clearance_weight);
  put("density", r.density);
  put("quality_metric", r.quality_metric);
  put("robot_attempts", r.robot_attempts);
  if (r.frames) {
    json f = json::object();
    if (r.frames->tilt_steps) f["tilt_steps"] = *r.frames->tilt_steps;
    if (r.frames->tilt_angle) f["tilt_angle"] = *r.frames->tilt_angle;
    if (r.frames->roll_steps) f["roll_steps"] = *r.frames->roll_steps;
    if (r.frames->displacement_steps) f["displacement_steps"] = *r.frames->displacement_steps;
    j["frames"] = std::move(f);
  }
  if (r.stability) {
    json s = json::object();
    if (r.stability->inner) s["inner"] = *r.stability->inner;
    if (r.stability->middle) s["middle"] = *r.stability->middle;
    if (r.stability->outer) s["outer"] = *r.stability->outer;
    j["stability"] = std::move(s);
  }
  if (r.decomposition) {
    json d = json::object();
    EncodeInto(r.decomposition->options, d);
    if (r.decomposition->strategy) d["strategy"] = *r.decomposition->strategy;
    if (r.decomposition->try_whole_first) d["try_whole_first"] = *r.decomposition->try_whole_first;
    j["decomposition"] = std::move(d);
  }
  if (r.world) j["world"] = Encode(*r.world);
  return j;
}

json Encode(const GraspPlanResult::Stats& s) {
  json rejected = json::object();
  for (const auto& [reason, n] : s.rejected) rejected[reason] = n;
  json out = {{"candidates", s.candidates},         {"evaluated", s.evaluated},
              {"contacts_found", s.contacts_found}, {"force_closure", s.force_closure},
              {"collision_free", s.collision_free}, {"rejected", std::move(rejected)},
              {"frames_ms", s.frames_ms},           {"generate_ms", s.generate_ms},
              {"force_closure_ms", s.force_closure_ms}, {"collision_ms", s.collision_ms},
              {"quality_ms", s.quality_ms},         {"planner_ms", s.planner_ms},
              {"elapsed_ms", s.elapsed_ms}};
  if (s.robot) {
    const auto& r = *s.robot;
    out["robot"] = {{"hand_grasps", r.hand_grasps},         {"unreachable", r.unreachable},
                    {"finger_collision", r.finger_collision}, {"fingers_short", r.fingers_short},
                    {"wrist_blocked", r.wrist_blocked},     {"hand_blocked", r.hand_blocked},
                    {"preshaped", r.preshaped},             {"hand_ms", r.hand_ms},
                    {"robot_ms", r.robot_ms}};
  }
  if (s.components_tried) out["components_tried"] = Encode(*s.components_tried);
  return out;
}

json Encode(const GraspPlanResult& r) {
  json grasps = json::array();
  for (const auto& g : r.grasps) {
    json contacts = json::array();
    for (const auto& c : g.contacts)
      contacts.push_back({{"point", ToJson(c.point)}, {"normal", ToJson(c.normal)}, {"tangent", ToJson(c.tangent)},
                          {"face", c.face}});
    json tips = json::array();
    for (const Vec3& t : g.fingertips) tips.push_back(ToJson(t));
    json joints = json::object();
    for (const auto& [name, value] : g.hand_joints) joints[name] = value;
    json quality{{"epsilon", g.quality.epsilon},
                 {"stability_penalty", g.quality.stability_penalty},
                 {"clearance_term", g.quality.clearance_term},
                 {"total", g.quality.total}};
    if (g.quality.clearance) quality["clearance"] = *g.quality.clearance;
    json j = {{"quality", std::move(quality)}, {"contacts", std::move(contacts)}, {"fingertips", std::move(tips)},
              {"frame", ToJson(g.frame)},      {"hand_pose", ToJson(g.hand_pose)}, {"hand_joints", std::move(joints)},
              {"candidate", g.candidate}};
    if (g.component) j["component"] = *g.component;
    if (g.robot_configuration) j["robot_configuration"] = ToJson(*g.robot_configuration);
    if (g.tool_pose) j["tool_pose"] = ToJson(*g.tool_pose);
    if (g.fingertip_gap) j["fingertip_gap"] = *g.fingertip_gap;
    grasps.push_back(std::move(j));
  }
  json object = {{"pose", ToJson(r.object.pose)},
                 {"center_of_mass", ToJson(r.object.center_of_mass)},
                 {"torque_scale", r.object.torque_scale},
                 {"mass_approximate", r.object.mass_approximate}};
  if (r.object.name) object["name"] = *r.object.name;
  if (r.object.source) object["source"] = *r.object.source;
  json out = {{"friction", r.friction},
              {"cone_edges", r.cone_edges},
              {"quality_metric", r.quality_metric},
              {"grasps", std::move(grasps)},
              {"end_effector", r.end_effector},
              {"object", std::move(object)},
              {"warnings", Encode(r.warnings)},
              {"stats", Encode(r.stats)}};
  if (r.robot) out["robot"] = *r.robot;
  if (r.decomposition) {
    json d = Encode(r.decomposition->decomposition);
    d["strategy"] = r.decomposition->strategy;
    if (r.decomposition->components_tried) d["components_tried"] = Encode(*r.decomposition->components_tried);
    out["decomposition"] = std::move(d);
  }
  rf::EncodeSceneVersion(out, r.scene_version);
  return out;
}

GraspPlanResult DecodeGraspPlanResult(const json& result) {
  const json& r = rf::Object(result, "result");
  GraspPlanResult o;
  o.friction = rf::NumberAt(r, "result", "friction");
  o.cone_edges = rf::IntegerAt(r, "result", "cone_edges");
  o.quality_metric = rf::StringAt(r, "result", "quality_metric");
  const json& grasps = rf::Array(rf::Member(r, "result", "grasps"), "result.grasps");
  for (std::size_t i = 0; i < grasps.size(); ++i) {
    const std::string f = IndexField("result.grasps", i);
    const json& g = rf::Object(grasps[i], f);
    GraspPlanResult::Grasp out;
    const std::string qf = JoinField(f, "quality");
    const json& q = rf::Object(rf::Member(g, f, "quality"), qf);
    out.quality = {rf::NumberAt(q, qf, "epsilon"), rf::NumberAt(q, qf, "stability_penalty"),
                   rf::NumberAt(q, qf, "clearance_term"), rf::NumberAt(q, qf, "total"),
                   rf::OptionalNumberAt(q, qf, "clearance")};
    const std::string cf = JoinField(f, "contacts");
    const json& contacts = rf::Array(rf::Member(g, f, "contacts"), cf);
    for (std::size_t k = 0; k < contacts.size(); ++k) {
      const std::string kf = IndexField(cf, k);
      const json& c = rf::Object(contacts[k], kf);
      out.contacts.push_back({rf::Vector3At(c, kf, "point"), rf::Vector3At(c, kf, "normal"),
                              rf::Vector3At(c, kf, "tangent"), rf::IntegerAt(c, kf, "face")});
    }
    const std::string tf = JoinField(f, "fingertips");
    const json& tips = rf::Array(rf::Member(g, f, "fingertips"), tf);
    for (std::size_t k = 0; k < tips.size(); ++k) out.fingertips.push_back(rf::Vector3(tips[k], IndexField(tf, k)));
    out.frame = ResultPose(g, f, "frame");
    out.hand_pose = ResultPose(g, f, "hand_pose");
    const std::string jf = JoinField(f, "hand_joints");
    for (const auto& [name, v] : rf::Object(rf::Member(g, f, "hand_joints"), jf).items())
      out.hand_joints[name] = rf::Number(v, JoinField(jf, name));
    out.candidate = rf::IntegerAt(g, f, "candidate");
    out.component = rf::OptionalIntegerAt(g, f, "component");
    if (const json* q2 = rf::OptionalMember(g, "robot_configuration")) {
      const std::string rcf = JoinField(f, "robot_configuration");
      Configuration cfg;
      for (const auto& [name, v] : rf::Object(*q2, rcf).items()) cfg[name] = rf::Number(v, JoinField(rcf, name));
      out.robot_configuration = std::move(cfg);
    }
    if (const json* t = rf::OptionalMember(g, "tool_pose")) out.tool_pose = DecodeResultPose(*t, JoinField(f, "tool_pose"));
    out.fingertip_gap = rf::OptionalNumberAt(g, f, "fingertip_gap");
    o.grasps.push_back(std::move(out));
  }
  o.robot = rf::OptionalStringAt(r, "result", "robot");
  o.end_effector = rf::StringAt(r, "result", "end_effector");
  const std::string of = "result.object";
  const json& ob = rf::Object(rf::Member(r, "result", "object"), of);
  o.object = {rf::OptionalStringAt(ob, of, "name"), ResultPose(ob, of, "pose"), rf::Vector3At(ob, of, "center_of_mass"),
              rf::NumberAt(ob, of, "torque_scale"), rf::BoolAt(ob, of, "mass_approximate"),
              rf::OptionalStringAt(ob, of, "source")};
  if (const json* d = rf::OptionalMember(r, "decomposition")) {
    GraspPlanResult::DecompositionSummary s;
    s.decomposition = DecodeDecomposition(*d, "result.decomposition");
    s.strategy = rf::StringAt(*d, "result.decomposition", "strategy");
    if (const json* c = rf::OptionalMember(*d, "components_tried"))
      s.components_tried = DecodeComponents(*c, "result.decomposition.components_tried");
    o.decomposition = std::move(s);
  }
  o.warnings = DecodeWarnings(rf::Member(r, "result", "warnings"), "result.warnings");
  const std::string sf = "result.stats";
  const json& s = rf::Object(rf::Member(r, "result", "stats"), sf);
  GraspPlanResult::Stats& st = o.stats;
  st.candidates = rf::IntegerAt(s, sf, "candidates");
  st.evaluated = rf::IntegerAt(s, sf, "evaluated");
  st.contacts_found = rf::IntegerAt(s, sf, "contacts_found");
  st.force_closure = rf::IntegerAt(s, sf, "force_closure");
  st.collision_free = rf::IntegerAt(s, sf, "collision_free");
  const std::string rjf = JoinField(sf, "rejected");
  for (const auto& [reason, n] : rf::Object(rf::Member(s, sf, "rejected"), rjf).items())
    st.rejected[reason] = rf::Integer(n, JoinField(rjf, reason));
  st.frames_ms = rf::NumberAt(s, sf, "frames_ms");
  st.generate_ms = rf::NumberAt(s, sf, "generate_ms");
  st.force_closure_ms = rf::NumberAt(s, sf, "force_closure_ms");
  st.collision_ms = rf::NumberAt(s, sf, "collision_ms");
  st.quality_ms = rf::NumberAt(s, sf, "quality_ms");
  st.planner_ms = rf::NumberAt(s, sf, "planner_ms");
  st.elapsed_ms = rf::NumberAt(s, sf, "elapsed_ms");
  if (const json* rb = rf::OptionalMember(s, "robot")) {
    const std::string rbf = JoinField(sf, "robot");
    const json& x = rf::Object(*rb, rbf);
    st.robot = GraspPlanResult::RobotStats{
        rf::IntegerAt(x, rbf, "hand_grasps"),   rf::IntegerAt(x, rbf, "unreachable"),
        rf::IntegerAt(x, rbf, "finger_collision"), rf::IntegerAt(x, rbf, "fingers_short"),
        rf::IntegerAt(x, rbf, "wrist_blocked"), rf::IntegerAt(x, rbf, "hand_blocked"),
        rf::IntegerAt(x, rbf, "preshaped"),     rf::NumberAt(x, rbf, "hand_ms"),
        rf::NumberAt(x, rbf, "robot_ms")};
  }
  if (const json* c = rf::OptionalMember(s, "components_tried"))
    st.components_tried = DecodeComponents(*c, "result.stats.components_tried");
  o.scene_version = rf::OptionalIntegerAt(r, "result", "scene_version");
  return o;
}

}  // namespace imap::protocol
