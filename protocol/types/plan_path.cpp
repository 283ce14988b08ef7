#include "protocol/types/plan_path.h"

#include <cmath>

#include "protocol/params.h"
#include "protocol/types/result_fields.h"

namespace imap::protocol {

using nlohmann::json;
namespace rf = result_fields;

PlanPathRequest DecodePlanPathRequest(const json& params) {
  const json& p = RequireObject(params, "params");
  CheckMembers(p, "params",
               {"robot", "goal", "start", "planner", "time_limit", "resolution", "seed", "simplify", "object_poses",
                "attach", "approach", "world"},
               "PlanPath");
  PlanPathRequest r;
  r.robot = GetString(RequireMember(p, "params", "robot"), "params.robot");
  DecodeWorldMembers(p, &r.world, &r.object_poses);
  if (const json* s = FindMember(p, "start")) r.start = ParseConfiguration(RequireObject(*s, "params.start"), "params.start");
  r.goal = ParseConfiguration(RequireObject(RequireMember(p, "params", "goal"), "params.goal"), "params.goal");
  if (const json* a = FindMember(p, "attach")) {
    const json& o = RequireObject(*a, "params.attach");
    CheckMembers(o, "params.attach", {"object", "link"});
    PlanPathRequest::Attach at;
    at.object = GetString(RequireMember(o, "params.attach", "object"), "params.attach.object");
    at.link = GetStringOpt(o, "params.attach", "link");
    r.attach = std::move(at);
  }
  r.planner = GetStringOpt(p, "params", "planner");
  if (r.planner) CheckPlannerName(*r.planner, "params.planner");
  if (const json* t = FindMember(p, "time_limit")) r.time_limit = GetPositiveNumberAtMost(*t, "params.time_limit", 600.0);
  // The motion check step: below 0.1 mm a path costs millions of checks, above 0.5 m it misses obstacles.
  if (const json* v = FindMember(p, "resolution")) r.resolution = GetNumberIn(*v, "params.resolution", 1e-4, 0.5);
  if (const json* v = FindMember(p, "seed")) r.seed = GetInteger(*v, "params.seed", 0, (1LL << 53));
  if (const json* v = FindMember(p, "simplify")) r.simplify = GetBool(*v, "params.simplify");
  if (const json* ap = FindMember(p, "approach")) {
    const char* af = "params.approach";
    const json& a = RequireObject(*ap, af);
    CheckMembers(a, af, {"distance", "direction", "object"});
    PlanPathRequest::Approach out;
    if (const json* d = FindMember(a, "distance")) out.distance = GetNumberIn(*d, "params.approach.distance", 0.0, 1.0);
    if (const json* d = FindMember(a, "direction")) {
      const Vec3 v = ParseVec3(*d, "params.approach.direction");
      const double n = std::sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
      if (!(n > 1e-9 && n <= 1e4)) ThrowParamError("params.approach.direction", "must be a vector of length in (1e-9, 1e4]", *d);
      out.direction = v;
    }
    out.object = GetStringOpt(a, af, "object");
    r.approach = std::move(out);
  }
  return r;
}

json Encode(const PlanPathRequest& r) {
  json j{{"robot", r.robot}, {"goal", ToJson(r.goal)}};
  if (r.start) j["start"] = ToJson(*r.start);
  if (r.planner) j["planner"] = *r.planner;
  if (r.time_limit) j["time_limit"] = *r.time_limit;
  if (r.resolution) j["resolution"] = *r.resolution;
  if (r.seed) j["seed"] = *r.seed;
  if (r.simplify) j["simplify"] = *r.simplify;
  EncodeWorldMembers(j, r.world, r.object_poses);
  if (r.attach) {
    json a{{"object", r.attach->object}};
    if (r.attach->link) a["link"] = *r.attach->link;
    j["attach"] = std::move(a);
  }
  if (r.approach) {
    json a = json::object();
    if (r.approach->distance) a["distance"] = *r.approach->distance;
    if (r.approach->direction) a["direction"] = ToJson(*r.approach->direction);
    if (r.approach->object) a["object"] = *r.approach->object;
    j["approach"] = std::move(a);
  }
  return j;
}

json Encode(const PlanPathResult::Stats& s) {
  return {{"planning_time_ms", s.planning_time_ms},
          {"collision_checks", s.collision_checks},
          {"revalidated_edges", s.revalidated_edges},
          {"roadmap",
           {{"state", s.roadmap.state},
            {"nodes", s.roadmap.nodes},
            {"edges", s.roadmap.edges},
            {"components", s.roadmap.components},
            {"guards", s.roadmap.guards}}},
          {"elapsed_ms", s.elapsed_ms}};
}

json Encode(const PlanPathResult& r) {
  json out = {{"robot", r.robot},
              {"planner", r.planner},
              {"solved_by", r.solved_by},
              {"joint_names", r.joint_names},
              {"waypoints", EncodeWaypoints(r.waypoints)},
              {"length", r.length},
              {"attached", r.attached ? json(*r.attached) : json(nullptr)},
              {"final_world", Encode(r.final_world)},
              {"warnings", Encode(r.warnings)},
              {"stats", Encode(r.stats)}};
  rf::EncodeSceneVersion(out, r.scene_version);
  return out;
}

PlanPathResult DecodePlanPathResult(const json& result) {
  const json& r = rf::Object(result, "result");
  PlanPathResult o;
  o.robot = rf::StringAt(r, "result", "robot");
  o.planner = rf::StringAt(r, "result", "planner");
  o.solved_by = rf::StringAt(r, "result", "solved_by");
  o.joint_names = rf::StringsAt(r, "result", "joint_names");
  o.waypoints = DecodeWaypoints(rf::Member(r, "result", "waypoints"), "result.waypoints");
  o.length = rf::NumberAt(r, "result", "length");
  o.attached = rf::OptionalStringAt(r, "result", "attached");
  o.final_world = DecodeResultWorld(rf::Member(r, "result", "final_world"), "result.final_world");
  o.warnings = DecodeWarnings(rf::Member(r, "result", "warnings"), "result.warnings");
  const char* sf = "result.stats";
  const json& s = rf::Object(rf::Member(r, "result", "stats"), sf);
  o.stats.planning_time_ms = rf::NumberAt(s, sf, "planning_time_ms");
  o.stats.collision_checks = rf::IntegerAt(s, sf, "collision_checks");
  o.stats.revalidated_edges = rf::IntegerAt(s, sf, "revalidated_edges");
  const char* mf = "result.stats.roadmap";
  const json& m = rf::Object(rf::Member(s, sf, "roadmap"), mf);
  o.stats.roadmap = {rf::StringAt(m, mf, "state"), rf::IntegerAt(m, mf, "nodes"), rf::IntegerAt(m, mf, "edges"),
                     rf::IntegerAt(m, mf, "components"), rf::IntegerAt(m, mf, "guards")};
  o.stats.elapsed_ms = rf::NumberAt(s, sf, "elapsed_ms");
  o.scene_version = rf::OptionalIntegerAt(r, "result", "scene_version");
  return o;
}

}  // namespace imap::protocol
