#include "protocol/types/inspect.h"

#include "protocol/params.h"
#include "protocol/types/result_fields.h"

namespace imap::protocol {

using nlohmann::json;
namespace rf = result_fields;

namespace {
template <typename T>
json OrNull(const std::optional<T>& v) {
  return v ? json(*v) : json(nullptr);
}
json OrNull(const std::optional<Vec3>& v) { return v ? ToJson(*v) : json(nullptr); }
json OrNull(const std::optional<Mat3>& v) { return v ? rf::ToJson(*v) : json(nullptr); }
}  // namespace

InspectRequest DecodeInspectRequest(const json& params) {
  const json& p = RequireObject(params, "params");
  CheckMembers(p, "params", {"object", "density"}, "Inspect");
  InspectRequest r;
  r.object = ParseObjectSpec(RequireMember(p, "params", "object"), "params.object");
  if (const json* d = FindMember(p, "density")) r.density = GetPositiveNumberAtMost(*d, "params.density", kMaxDensity);
  return r;
}

json Encode(const InspectRequest& request) {
  json j{{"object", ToJson(request.object)}};
  if (request.density) j["density"] = *request.density;
  return j;
}

InspectResult DecodeInspectResult(const json& result) {
  const json& r = rf::Object(result, "result");
  InspectResult o;
  o.closed = rf::BoolAt(r, "result", "closed");
  o.oriented = rf::BoolAt(r, "result", "oriented");
  o.outward = rf::BoolAt(r, "result", "outward");
  o.components = rf::IntegerAt(r, "result", "components");
  o.genus = rf::OptionalIntegerAt(r, "result", "genus");
  o.triangles = rf::IntegerAt(r, "result", "triangles");
  o.vertices = rf::IntegerAt(r, "result", "vertices");
  const json& b = rf::Object(rf::Member(r, "result", "bbox"), "result.bbox");
  o.bbox = {rf::Vector3At(b, "result.bbox", "min"), rf::Vector3At(b, "result.bbox", "max")};
  o.signed_volume = rf::NumberAt(r, "result", "signed_volume");
  o.density = rf::NumberAt(r, "result", "density");
  o.volume = rf::OptionalNumberAt(r, "result", "volume");
  o.mass = rf::OptionalNumberAt(r, "result", "mass");
  o.center_of_mass = rf::OptionalVector3At(r, "result", "center_of_mass");
  o.inertia = rf::OptionalMatrix3At(r, "result", "inertia");
  o.principal_moments = rf::OptionalVector3At(r, "result", "principal_moments");
  o.principal_axes = rf::OptionalMatrix3At(r, "result", "principal_axes");
  o.hull_volume = rf::NumberAt(r, "result", "hull_volume");
  o.issues = rf::StringsAt(r, "result", "issues");
  o.source = rf::StringAt(r, "result", "source");
  const json& s = rf::Object(rf::Member(r, "result", "stats"), "result.stats");
  o.stats = {rf::NumberAt(s, "result.stats", "elapsed_ms"), rf::NumberAt(s, "result.stats", "load_ms"),
             rf::NumberAt(s, "result.stats", "validate_ms"), rf::NumberAt(s, "result.stats", "mass_ms"),
             rf::NumberAt(s, "result.stats", "hull_ms")};
  o.scene_version = rf::OptionalIntegerAt(r, "result", "scene_version");
  return o;
}

json Encode(const InspectResult& r) {
  json out = {
      {"closed", r.closed},
      {"oriented", r.oriented},
      {"outward", r.outward},
      {"components", r.components},
      {"genus", OrNull(r.genus)},
      {"triangles", r.triangles},
      {"vertices", r.vertices},
      {"bbox", {{"min", ToJson(r.bbox.min)}, {"max", ToJson(r.bbox.max)}}},
      {"signed_volume", r.signed_volume},
      {"density", r.density},
      {"volume", OrNull(r.volume)},
      {"mass", OrNull(r.mass)},
      {"center_of_mass", OrNull(r.center_of_mass)},
      {"inertia", OrNull(r.inertia)},
      {"principal_moments", OrNull(r.principal_moments)},
      {"principal_axes", OrNull(r.principal_axes)},
      {"hull_volume", r.hull_volume},
      {"issues", r.issues},
      {"source", r.source},
      {"stats",
       {{"elapsed_ms", r.stats.elapsed_ms},
        {"load_ms", r.stats.load_ms},
        {"validate_ms", r.stats.validate_ms},
        {"mass_ms", r.stats.mass_ms},
        {"hull_ms", r.stats.hull_ms}}},
  };
  rf::EncodeSceneVersion(out, r.scene_version);
  return out;
}

}  // namespace imap::protocol
