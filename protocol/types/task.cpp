#include "protocol/types/task.h"

#include "protocol/params.h"
#include "protocol/types/result_fields.h"

namespace imap::protocol {

using nlohmann::json;
namespace rf = result_fields;

std::optional<TaskDecomposition> DecodeTaskDecomposition(const json& params) {
  const json* d = FindMember(params, "decomposition");
  if (!d) return std::nullopt;
  std::vector<std::string_view> known(kDecompositionOptionNames.begin(), kDecompositionOptionNames.end());
  known.insert(known.end(), {"strategy", "try_whole_first"});
  CheckMembers(RequireObject(*d, "params.decomposition"), "params.decomposition", known);
  TaskDecomposition r;
  r.options = DecodeDecompositionOptions(*d, "params.decomposition");
  r.strategy = GetStringOpt(*d, "params.decomposition", "strategy");
  if (r.strategy && *r.strategy != "iterative" && *r.strategy != "complete") {
    throw ParamError("params.decomposition.strategy must be \"iterative\" or \"complete\", got \"" + *r.strategy +
                     "\"");
  }
  if (const json* t = FindMember(*d, "try_whole_first"))
    r.try_whole_first = GetBool(*t, "params.decomposition.try_whole_first");
  return r;
}

void EncodeInto(const std::optional<TaskDecomposition>& decomposition, json& params) {
  if (!decomposition) return;
  json d = json::object();
  EncodeInto(decomposition->options, d);
  if (decomposition->strategy) d["strategy"] = *decomposition->strategy;
  if (decomposition->try_whole_first) d["try_whole_first"] = *decomposition->try_whole_first;
  params["decomposition"] = std::move(d);
}

void CheckPlannerName(const std::string& s, std::string_view field) {
  if (s == "roadmap" || s == "rrt_connect" || s == "rrt" || s == "prm" || s == "visibility_prm") return;
  throw ParamError(std::string(field) +
                   " must be \"roadmap\", \"rrt_connect\", \"rrt\", \"prm\" or \"visibility_prm\", got \"" + s + "\"");
}

MotionParams DecodeMotionParams(const json& p) {
  MotionParams m;
  m.planner = GetStringOpt(p, "params", "planner");
  if (m.planner) CheckPlannerName(*m.planner, "params.planner");
  // The motion check step: below 0.1 mm a path costs millions of checks, above 0.5 m it misses obstacles.
  if (const json* v = FindMember(p, "resolution")) m.resolution = GetNumberIn(*v, "params.resolution", 1e-4, 0.5);
  if (const json* v = FindMember(p, "approach_distance"))
    m.approach_distance = GetNumberIn(*v, "params.approach_distance", 0.0, 1.0);
  if (const json* v = FindMember(p, "lift_height")) m.lift_height = GetPositiveNumberAtMost(*v, "params.lift_height", 0.5);
  return m;
}

void EncodeInto(const MotionParams& m, json& p) {
  if (m.planner) p["planner"] = *m.planner;
  if (m.resolution) p["resolution"] = *m.resolution;
  if (m.approach_distance) p["approach_distance"] = *m.approach_distance;
  if (m.lift_height) p["lift_height"] = *m.lift_height;
}

void DecodeWorldMembers(const json& params, std::optional<World>* world, std::optional<ObjectPoses>* object_poses) {
  const json* w = FindMember(params, "world");
  const json* poses = FindMember(params, "object_poses");
  if (w != nullptr && poses != nullptr)
    throw ParamError("params.object_poses is an alias of params.world.objects: give one of them, not both");
  if (w != nullptr) *world = DecodeWorld(*w, "params.world");
  if (poses != nullptr) {
    const json& o = RequireObject(*poses, "params.object_poses");
    ObjectPoses out;
    for (auto it = o.begin(); it != o.end(); ++it)
      out[it.key()] = ParsePose(it.value(), JoinField("params.object_poses", it.key()));
    *object_poses = std::move(out);
  }
}

void EncodeWorldMembers(json& params, const std::optional<World>& world, const std::optional<ObjectPoses>& object_poses) {
  if (world) params["world"] = Encode(*world);
  if (object_poses) {
    json o = json::object();
    for (const auto& [name, pose] : *object_poses) o[name] = ToJson(pose);
    params["object_poses"] = std::move(o);
  }
}

Pose DecodeResultPose(const json& j, std::string_view field) {
  const json& o = rf::Object(j, field);
  Pose p;
  p.position = rf::Vector3At(o, field, "position");
  const std::string of = JoinField(field, "orientation");
  const json& q = rf::Object(rf::Member(o, field, "orientation"), of);
  p.orientation = {rf::NumberAt(q, of, "x"), rf::NumberAt(q, of, "y"), rf::NumberAt(q, of, "z"),
                   rf::NumberAt(q, of, "w")};
  return p;
}

World DecodeResultWorld(const json& j, std::string_view field) {
  const json& o = rf::Object(j, field);
  World w;
  if (const json* robots = rf::OptionalMember(o, "robots")) {
    const std::string f = JoinField(field, "robots");
    for (const auto& [name, value] : rf::Object(*robots, f).items()) {
      const std::string r = JoinField(f, name);
      const std::string qf = JoinField(r, "configuration");
      WorldRobot robot;
      for (const auto& [joint, v] : rf::Object(rf::Member(rf::Object(value, r), r, "configuration"), qf).items())
        robot.configuration[joint] = rf::Number(v, JoinField(qf, joint));
      w.robots.emplace(name, std::move(robot));
    }
  }
  if (const json* objects = rf::OptionalMember(o, "objects")) {
    const std::string f = JoinField(field, "objects");
    for (const auto& [name, value] : rf::Object(*objects, f).items()) {
      const std::string of = JoinField(f, name);
      w.objects[name].pose = DecodeResultPose(rf::Member(rf::Object(value, of), of, "pose"), JoinField(of, "pose"));
    }
  }
  if (const json* attached = rf::OptionalMember(o, "attached")) {
    const std::string f = JoinField(field, "attached");
    for (const auto& [name, value] : rf::Object(*attached, f).items()) {
      if (value.is_null()) {
        w.attached.emplace(name, std::nullopt);
        continue;
      }
      const std::string af = JoinField(f, name);
      const json& a = rf::Object(value, af);
      WorldAttachment att;
      att.robot = rf::StringAt(a, af, "robot");
      att.link = rf::OptionalStringAt(a, af, "link");
      if (const json* x = rf::OptionalMember(a, "X_LO")) att.X_LO = DecodeResultPose(*x, JoinField(af, "X_LO"));
      w.attached.emplace(name, std::move(att));
    }
  }
  return w;
}

json EncodeWaypoints(const std::vector<Waypoint>& waypoints) {
  json out = json::array();
  for (const Waypoint& q : waypoints) out.push_back(q);
  return out;
}

std::vector<Waypoint> DecodeWaypoints(const json& j, std::string_view field) {
  const json& a = rf::Array(j, field);
  std::vector<Waypoint> out;
  out.reserve(a.size());
  for (std::size_t i = 0; i < a.size(); ++i) {
    const std::string f = IndexField(field, i);
    const json& q = rf::Array(a[i], f);
    Waypoint w;
    w.reserve(q.size());
    for (std::size_t k = 0; k < q.size(); ++k) w.push_back(rf::Number(q[k], IndexField(f, k)));
    out.push_back(std::move(w));
  }
  return out;
}

json Encode(const Motion& m) {
  json j = {{"type", m.type},
            {"robot", m.robot},
            {"object", m.object ? json(*m.object) : json(nullptr)},
            {"grasp", m.grasp},
            {"length", m.length},
            {"waypoints", EncodeWaypoints(m.waypoints)}};
  if (m.solved_by) j["solved_by"] = *m.solved_by;
  if (m.support) j["support"] = *m.support;
  return j;
}

Motion DecodeMotion(const json& j, std::string_view field) {
  const json& o = rf::Object(j, field);
  Motion m;
  m.type = rf::StringAt(o, field, "type");
  m.robot = rf::StringAt(o, field, "robot");
  m.object = rf::OptionalStringAt(o, field, "object");
  m.grasp = rf::IntegerAt(o, field, "grasp");
  m.solved_by = rf::OptionalStringAt(o, field, "solved_by");
  m.support = rf::OptionalStringAt(o, field, "support");
  m.length = rf::NumberAt(o, field, "length");
  m.waypoints = DecodeWaypoints(rf::Member(o, field, "waypoints"), JoinField(field, "waypoints"));
  return m;
}

json Encode(const HeldGrasp& g) {
  return {{"id", g.id},
          {"robot", g.robot},
          {"tool_in_object", ToJson(g.tool_in_object)},
          {"approach", ToJson(g.approach)},
          {"hand", ToJson(g.hand)}};
}

HeldGrasp DecodeHeldGrasp(const json& j, std::string_view field) {
  const json& o = rf::Object(j, field);
  HeldGrasp g;
  g.id = rf::IntegerAt(o, field, "id");
  g.robot = rf::StringAt(o, field, "robot");
  g.tool_in_object = DecodeResultPose(rf::Member(o, field, "tool_in_object"), JoinField(field, "tool_in_object"));
  g.approach = rf::Vector3At(o, field, "approach");
  const std::string hf = JoinField(field, "hand");
  const json& hand = rf::Object(rf::Member(o, field, "hand"), hf);
  for (const auto& [joint, v] : hand.items()) g.hand[joint] = rf::Number(v, JoinField(hf, joint));
  return g;
}

json Encode(const TraceEntry& e) {
  return {{"state", e.state},
          {"operator", e.operator_},
          {"flag", e.flag},
          {"duration_ms", e.duration_ms},
          {"reason", e.reason}};
}

TraceEntry DecodeTraceEntry(const json& j, std::string_view field) {
  const json& o = rf::Object(j, field);
  return {rf::StringAt(o, field, "state"), rf::StringAt(o, field, "operator"), rf::StringAt(o, field, "flag"),
          rf::NumberAt(o, field, "duration_ms"), rf::StringAt(o, field, "reason")};
}

json Encode(const std::vector<Motion>& motions) {
  json out = json::array();
  for (const Motion& m : motions) out.push_back(Encode(m));
  return out;
}

json Encode(const std::vector<TraceEntry>& trace) {
  json out = json::array();
  for (const TraceEntry& e : trace) out.push_back(Encode(e));
  return out;
}

json Encode(const std::vector<Warning>& warnings) {
  json out = json::array();
  for (const Warning& w : warnings) out.push_back(Encode(w));
  return out;
}

std::vector<Motion> DecodeMotions(const json& j, std::string_view field) {
  const json& a = rf::Array(j, field);
  std::vector<Motion> out;
  for (std::size_t i = 0; i < a.size(); ++i) out.push_back(DecodeMotion(a[i], IndexField(field, i)));
  return out;
}

std::vector<TraceEntry> DecodeTrace(const json& j, std::string_view field) {
  const json& a = rf::Array(j, field);
  std::vector<TraceEntry> out;
  for (std::size_t i = 0; i < a.size(); ++i) out.push_back(DecodeTraceEntry(a[i], IndexField(field, i)));
  return out;
}

std::vector<Warning> DecodeWarnings(const json& j, std::string_view field) {
  const json& a = rf::Array(j, field);
  std::vector<Warning> out;
  for (std::size_t i = 0; i < a.size(); ++i) out.push_back(DecodeWarning(a[i], IndexField(field, i)));
  return out;
}

}  // namespace imap::protocol
