#include "protocol/types/pick_place.h"

#include "protocol/params.h"
#include "protocol/types/result_fields.h"

namespace imap::protocol {

using nlohmann::json;
namespace rf = result_fields;

namespace {

PickPlaceRequest::Place DecodePlace(const json& params) {
  const json& p = RequireObject(RequireMember(params, "params", "place"), "params.place");
  const bool has_pose = FindMember(p, "pose") != nullptr;
  const bool has_place = FindMember(p, "place") != nullptr;
  const bool has_support = FindMember(p, "support") != nullptr;
  const int kinds = static_cast<int>(has_pose) + static_cast<int>(has_place) + static_cast<int>(has_support && !has_pose);
  if (kinds != 1) {
    // No kind at all: a misspelt member is the likeliest cause, named first.
    if (kinds == 0) CheckMembers(p, "params.place", {"pose", "support", "region", "place", "radius"});
    throw ParamError(
        "params.place must have exactly one of \"pose\" (with an optional \"support\"), \"support\" or \"place\"");
  }
  if (has_pose) CheckMembers(p, "params.place", {"pose", "support"}, "params.place (a pose)");
  if (has_place) CheckMembers(p, "params.place", {"place", "radius"}, "params.place (a named place)");
  if (has_support && !has_pose) CheckMembers(p, "params.place", {"support", "region"}, "params.place (a support)");
  PickPlaceRequest::Place t;
  if (const json* r = FindMember(p, "radius")) t.radius = GetPositiveNumberAtMost(*r, "params.place.radius", 5.0);
  if (const json* pose = FindMember(p, "pose")) t.pose = ParsePose(*pose, "params.place.pose");
  if (has_support) t.support = GetString(*FindMember(p, "support"), "params.place.support");
  if (has_place) t.place = GetString(*FindMember(p, "place"), "params.place.place");
  if (const json* region = FindMember(p, "region")) {
    if (!region->is_array() || region->size() < 3)
      throw ParamError("params.place.region must be an array of at least 3 [x, y] points");
    std::vector<std::array<double, 2>> points;
    for (std::size_t i = 0; i < region->size(); ++i) {
      const json& v = (*region)[i];
      const std::string f = IndexField("params.place.region", i);
      if (!v.is_array() || v.size() != 2) throw ParamError(f + " must be [x, y]");
      points.push_back({GetNumberIn(v[0], f + "[0]", -kMaxCoordinate, kMaxCoordinate),
                        GetNumberIn(v[1], f + "[1]", -kMaxCoordinate, kMaxCoordinate)});
    }
    t.region = std::move(points);
  }
  return t;
}

json OrNull(const std::optional<std::string>& s) { return s ? json(*s) : json(nullptr); }

}  // namespace

PickPlaceRequest DecodePickPlaceRequest(const json& params) {
  const json& p = RequireObject(params, "params");
  CheckMembers(p, "params",
               {"robot", "object", "place", "planner", "time_limit", "seed", "resolution", "approach_distance",
                "lift_height", "max_grasps", "place_candidates", "allow_regrasp", "decomposition", "object_poses",
                "world"},
               "PickPlace");
  PickPlaceRequest r;
  r.robot = GetString(RequireMember(p, "params", "robot"), "params.robot");
  r.object = GetString(RequireMember(p, "params", "object"), "params.object");
  DecodeWorldMembers(p, &r.world, &r.object_poses);
  r.place = DecodePlace(p);
  r.motion = DecodeMotionParams(p);
  if (const json* v = FindMember(p, "time_limit")) r.time_limit = GetPositiveNumberAtMost(*v, "params.time_limit", 600.0);
  if (const json* v = FindMember(p, "seed")) r.seed = GetInteger(*v, "params.seed", 0, (1LL << 53));
  if (const json* v = FindMember(p, "max_grasps")) r.max_grasps = GetInteger(*v, "params.max_grasps", 1, 100);
  if (const json* v = FindMember(p, "place_candidates"))
    r.place_candidates = GetInteger(*v, "params.place_candidates", 1, 64);
  if (const json* v = FindMember(p, "allow_regrasp")) r.allow_regrasp = GetBool(*v, "params.allow_regrasp");
  r.decomposition = DecodeTaskDecomposition(p);
  return r;
}

json Encode(const PickPlaceRequest& r) {
  json place = json::object();
  if (r.place.pose) place["pose"] = ToJson(*r.place.pose);
  if (r.place.support) place["support"] = *r.place.support;
  if (r.place.region) {
    json region = json::array();
    for (const auto& v : *r.place.region) region.push_back({v[0], v[1]});
    place["region"] = std::move(region);
  }
  if (r.place.place) place["place"] = *r.place.place;
  if (r.place.radius) place["radius"] = *r.place.radius;
  json j{{"robot", r.robot}, {"object", r.object}, {"place", std::move(place)}};
  EncodeInto(r.motion, j);
  if (r.time_limit) j["time_limit"] = *r.time_limit;
  if (r.seed) j["seed"] = *r.seed;
  if (r.max_grasps) j["max_grasps"] = *r.max_grasps;
  if (r.place_candidates) j["place_candidates"] = *r.place_candidates;
  if (r.allow_regrasp) j["allow_regrasp"] = *r.allow_regrasp;
  EncodeInto(r.decomposition, j);
  EncodeWorldMembers(j, r.world, r.object_poses);
  return j;
}

json Encode(const PickPlaceResult::Stats& s) {
  return {{"planning_time_ms", s.planning_time_ms},
          {"roadmap", s.roadmap},
          {"grasps", s.grasps},
          {"elapsed_ms", s.elapsed_ms}};
}

json Encode(const PickPlaceResult& r) {
  json grasps = json::array();
  for (const HeldGrasp& g : r.grasps) grasps.push_back(Encode(g));
  json placements = json::array();
  for (const auto& p : r.placements)
    placements.push_back({{"role", p.role}, {"pose", ToJson(p.pose)}, {"support", OrNull(p.support)}});
  json out = {{"robot", r.robot},
              {"object", r.object},
              {"joint_names", r.joint_names},
              {"motions", Encode(r.motions)},
              {"grasps", std::move(grasps)},
              {"placements", std::move(placements)},
              {"intermediate_placements", r.intermediate_placements},
              {"final_object_pose", ToJson(r.final_object_pose)},
              {"final_support", OrNull(r.final_support)},
              {"trace", Encode(r.trace)},
              {"final_world", Encode(r.final_world)},
              {"warnings", Encode(r.warnings)},
              {"stats", Encode(r.stats)}};
  rf::EncodeSceneVersion(out, r.scene_version);
  return out;
}

PickPlaceResult DecodePickPlaceResult(const json& result) {
  const json& r = rf::Object(result, "result");
  PickPlaceResult o;
  o.robot = rf::StringAt(r, "result", "robot");
  o.object = rf::StringAt(r, "result", "object");
  o.joint_names = rf::StringsAt(r, "result", "joint_names");
  o.motions = DecodeMotions(rf::Member(r, "result", "motions"), "result.motions");
  const json& grasps = rf::Array(rf::Member(r, "result", "grasps"), "result.grasps");
  for (std::size_t i = 0; i < grasps.size(); ++i) o.grasps.push_back(DecodeHeldGrasp(grasps[i], IndexField("result.grasps", i)));
  const json& placements = rf::Array(rf::Member(r, "result", "placements"), "result.placements");
  for (std::size_t i = 0; i < placements.size(); ++i) {
    const std::string f = IndexField("result.placements", i);
    const json& p = rf::Object(placements[i], f);
    o.placements.push_back({rf::StringAt(p, f, "role"), DecodeResultPose(rf::Member(p, f, "pose"), JoinField(f, "pose")),
                            rf::OptionalStringAt(p, f, "support")});
  }
  o.intermediate_placements = rf::IntegerAt(r, "result", "intermediate_placements");
  o.final_object_pose = DecodeResultPose(rf::Member(r, "result", "final_object_pose"), "result.final_object_pose");
  o.final_support = rf::OptionalStringAt(r, "result", "final_support");
  o.trace = DecodeTrace(rf::Member(r, "result", "trace"), "result.trace");
  o.final_world = DecodeResultWorld(rf::Member(r, "result", "final_world"), "result.final_world");
  o.warnings = DecodeWarnings(rf::Member(r, "result", "warnings"), "result.warnings");
  const char* sf = "result.stats";
  const json& s = rf::Object(rf::Member(r, "result", "stats"), sf);
  o.stats = {rf::NumberAt(s, sf, "planning_time_ms"), rf::StringAt(s, sf, "roadmap"), rf::IntegerAt(s, sf, "grasps"),
             rf::NumberAt(s, sf, "elapsed_ms")};
  o.scene_version = rf::OptionalIntegerAt(r, "result", "scene_version");
  return o;
}

}  // namespace imap::protocol
