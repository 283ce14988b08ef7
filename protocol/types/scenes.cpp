#include "protocol/types/scenes.h"

#include <span>
#include <string_view>

#include "protocol/params.h"
#include "protocol/types/result_fields.h"

namespace imap::protocol {

using nlohmann::json;
namespace rf = result_fields;

ScenesRequest DecodeScenesRequest(const json& params) {
  CheckMembers(RequireObject(params, "params"), "params", std::span<const std::string_view>(), "Scenes");
  return {};
}

json Encode(const ScenesRequest&) { return json::object(); }

ScenesResult DecodeScenesResult(const json& result) {
  const json& r = rf::Object(result, "result");
  ScenesResult out;
  const json& list = rf::Array(rf::Member(r, "result", "scenes"), "result.scenes");
  for (std::size_t i = 0; i < list.size(); ++i) {
    const std::string f = IndexField("result.scenes", i);
    const json& s = rf::Object(list[i], f);
    out.scenes.push_back({rf::StringAt(s, f, "name"), rf::StringAt(s, f, "source"), rf::BoolAt(s, f, "active"),
                          rf::StringsAt(s, f, "robots"), rf::StringsAt(s, f, "objects"),
                          rf::StringsAt(s, f, "supports"), rf::IntegerAt(s, f, "version")});
  }
  out.active = rf::OptionalStringAt(r, "result", "active");
  out.scene_version = rf::OptionalIntegerAt(r, "result", "scene_version");
  return out;
}

json Encode(const ScenesResult& result) {
  json list = json::array();
  for (const ScenesResult::Scene& s : result.scenes) {
    list.push_back({{"name", s.name},     {"source", s.source},   {"active", s.active},
                    {"robots", s.robots}, {"objects", s.objects}, {"supports", s.supports},
                    {"version", s.version}});
  }
  json out = {{"scenes", std::move(list)}, {"active", result.active ? json(*result.active) : json(nullptr)}};
  rf::EncodeSceneVersion(out, result.scene_version);
  return out;
}

}  // namespace imap::protocol
