#include "protocol/types/hand_over.h"

#include "protocol/params.h"
#include "protocol/types/result_fields.h"

namespace imap::protocol {

using nlohmann::json;
namespace rf = result_fields;

namespace {
json OrNull(const std::optional<std::string>& s) { return s ? json(*s) : json(nullptr); }

Configuration DecodeResultConfiguration(const json& j, const std::string& field) {
  Configuration q;
  for (const auto& [joint, v] : rf::Object(j, field).items()) q[joint] = rf::Number(v, JoinField(field, joint));
  return q;
}
}  // namespace

HandOverRequest DecodeHandOverRequest(const json& params) {
  const json& p = RequireObject(params, "params");
  CheckMembers(p, "params",
               {"giver", "receiver", "object", "planner", "time_limit", "seed", "resolution", "approach_distance",
                "lift_height", "object_poses", "exchange_region", "allow_fallback", "decomposition", "world"},
               "HandOver");
  HandOverRequest r;
  r.giver = GetString(RequireMember(p, "params", "giver"), "params.giver");
  r.receiver = GetString(RequireMember(p, "params", "receiver"), "params.receiver");
  if (r.giver == r.receiver) throw ParamError("params.giver and params.receiver must be different robots");
  r.object = GetString(RequireMember(p, "params", "object"), "params.object");
  DecodeWorldMembers(p, &r.world, &r.object_poses);
  r.motion = DecodeMotionParams(p);
  if (const json* v = FindMember(p, "time_limit")) r.time_limit = GetPositiveNumberAtMost(*v, "params.time_limit", 600.0);
  if (const json* v = FindMember(p, "seed")) r.seed = GetInteger(*v, "params.seed", 0, (1LL << 53));
  if (const json* v = FindMember(p, "allow_fallback")) r.allow_fallback = GetBool(*v, "params.allow_fallback");
  r.decomposition = DecodeTaskDecomposition(p);
  if (const json* region = FindMember(p, "exchange_region")) {
    const json& o = RequireObject(*region, "params.exchange_region");
    CheckMembers(o, "params.exchange_region", {"min", "max"});
    auto xy = [&](const char* key) {
      const json& v = RequireMember(o, "params.exchange_region", key);
      const std::string f = JoinField("params.exchange_region", key);
      if (!v.is_array() || v.size() != 2) throw ParamError(f + " must be [x, y]");
      return std::array<double, 2>{GetNumberIn(v[0], f + "[0]", -kMaxCoordinate, kMaxCoordinate),
                                   GetNumberIn(v[1], f + "[1]", -kMaxCoordinate, kMaxCoordinate)};
    };
    HandOverRequest::Region box{xy("min"), xy("max")};
    if (!(box.min[0] < box.max[0] && box.min[1] < box.max[1]))
      throw ParamError("params.exchange_region.min must be below params.exchange_region.max");
    r.exchange_region = box;
  }
  return r;
}

json Encode(const HandOverRequest& r) {
  json j{{"giver", r.giver}, {"receiver", r.receiver}, {"object", r.object}};
  EncodeInto(r.motion, j);
  if (r.time_limit) j["time_limit"] = *r.time_limit;
  if (r.seed) j["seed"] = *r.seed;
  if (r.allow_fallback) j["allow_fallback"] = *r.allow_fallback;
  EncodeInto(r.decomposition, j);
  if (r.exchange_region) {
    const auto& b = *r.exchange_region;
    j["exchange_region"] = {{"min", {b.min[0], b.min[1]}}, {"max", {b.max[0], b.max[1]}}};
  }
  EncodeWorldMembers(j, r.world, r.object_poses);
  return j;
}

json Encode(const HandOverResult::Stats& s) {
  return {{"planning_time_ms", s.planning_time_ms},
          {"roadmaps", {{"giver", s.giver_roadmap}, {"receiver", s.receiver_roadmap}}},
          {"elapsed_ms", s.elapsed_ms}};
}

json Encode(const HandOverResult& r) {
  json joint_names = json::object();
  for (const auto& [robot, names] : r.joint_names) joint_names[robot] = names;
  json exchange = nullptr;
  if (r.exchange) {
    exchange = {{"object_pose", ToJson(r.exchange->object_pose)},
                {"giver_configuration", ToJson(r.exchange->giver_configuration)},
                {"receiver_configuration", ToJson(r.exchange->receiver_configuration)}};
  }
  json out = {{"giver", r.giver},
              {"receiver", r.receiver},
              {"object", r.object},
              {"joint_names", std::move(joint_names)},
              {"fallback", r.fallback},
              {"motions", Encode(r.motions)},
              {"giver_grasp", Encode(r.giver_grasp)},
              {"receiver_grasp", Encode(r.receiver_grasp)},
              {"exchange", std::move(exchange)},
              {"exchange_source", OrNull(r.exchange_source)},
              {"final_object_pose", ToJson(r.final_object_pose)},
              {"trace", Encode(r.trace)},
              {"stats", Encode(r.stats)},
              {"final_world", Encode(r.final_world)},
              {"warnings", Encode(r.warnings)}};
  if (r.fallback) {
    out["fallback_reason"] = r.fallback_reason.value_or("");
    out["receiver_configuration"] = ToJson(r.receiver_configuration.value_or(Configuration{}));
    out["final_support"] = OrNull(r.final_support);
  }
  rf::EncodeSceneVersion(out, r.scene_version);
  return out;
}

HandOverResult DecodeHandOverResult(const json& result) {
  const json& r = rf::Object(result, "result");
  HandOverResult o;
  o.giver = rf::StringAt(r, "result", "giver");
  o.receiver = rf::StringAt(r, "result", "receiver");
  o.object = rf::StringAt(r, "result", "object");
  const json& names = rf::Object(rf::Member(r, "result", "joint_names"), "result.joint_names");
  for (const auto& [robot, v] : names.items()) o.joint_names[robot] = rf::Strings(v, JoinField("result.joint_names", robot));
  o.fallback = rf::BoolAt(r, "result", "fallback");
  o.motions = DecodeMotions(rf::Member(r, "result", "motions"), "result.motions");
  o.giver_grasp = DecodeHeldGrasp(rf::Member(r, "result", "giver_grasp"), "result.giver_grasp");
  o.receiver_grasp = DecodeHeldGrasp(rf::Member(r, "result", "receiver_grasp"), "result.receiver_grasp");
  if (const json* e = rf::OptionalMember(r, "exchange")) {
    const char* ef = "result.exchange";
    const json& x = rf::Object(*e, ef);
    o.exchange = HandOverResult::Exchange{
        DecodeResultPose(rf::Member(x, ef, "object_pose"), "result.exchange.object_pose"),
        DecodeResultConfiguration(rf::Member(x, ef, "giver_configuration"), "result.exchange.giver_configuration"),
        DecodeResultConfiguration(rf::Member(x, ef, "receiver_configuration"), "result.exchange.receiver_configuration")};
  }
  o.exchange_source = rf::OptionalStringAt(r, "result", "exchange_source");
  o.final_object_pose = DecodeResultPose(rf::Member(r, "result", "final_object_pose"), "result.final_object_pose");
  o.trace = DecodeTrace(rf::Member(r, "result", "trace"), "result.trace");
  o.final_world = DecodeResultWorld(rf::Member(r, "result", "final_world"), "result.final_world");
  o.warnings = DecodeWarnings(rf::Member(r, "result", "warnings"), "result.warnings");
  const char* sf = "result.stats";
  const json& s = rf::Object(rf::Member(r, "result", "stats"), sf);
  const char* mf = "result.stats.roadmaps";
  const json& m = rf::Object(rf::Member(s, sf, "roadmaps"), mf);
  o.stats = {rf::NumberAt(s, sf, "planning_time_ms"), rf::StringAt(m, mf, "giver"), rf::StringAt(m, mf, "receiver"),
             rf::NumberAt(s, sf, "elapsed_ms")};
  o.fallback_reason = rf::OptionalStringAt(r, "result", "fallback_reason");
  if (const json* q = rf::OptionalMember(r, "receiver_configuration"))
    o.receiver_configuration = DecodeResultConfiguration(*q, "result.receiver_configuration");
  o.final_support = rf::OptionalStringAt(r, "result", "final_support");
  o.scene_version = rf::OptionalIntegerAt(r, "result", "scene_version");
  return o;
}

}  // namespace imap::protocol
