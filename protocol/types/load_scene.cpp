#include "protocol/types/load_scene.h"

#include "protocol/params.h"
#include "protocol/types/result_fields.h"
#include "protocol/types/task.h"
#include "protocol/wire_types.h"

namespace imap::protocol {

using nlohmann::json;
namespace rf = result_fields;

LoadSceneRequest DecodeLoadSceneRequest(const json& params) {
  const json& p = RequireObject(params, "params");
  CheckMembers(p, "params", {"file", "scene", "replace"}, "LoadScene");
  const json* file = FindMember(p, "file");
  const json* doc = FindMember(p, "scene");
  if ((file != nullptr) == (doc != nullptr))
    throw ParamError(
        "params must have exactly one of \"file\" (relative to the scenes directory) and \"scene\" (a scene document)");
  LoadSceneRequest r;
  if (const json* v = FindMember(p, "replace")) r.replace = GetBool(*v, "params.replace");
  if (file != nullptr) {
    r.file = GetString(*file, "params.file");
    if (!IsSafeRelativePath(*r.file))
      ThrowParamError("params.file", "must be a path relative to the scenes directory (no absolute path, no \"..\")",
                      *file);
  } else {
    r.scene = RequireObject(*doc, "params.scene");
  }
  return r;
}

json Encode(const LoadSceneRequest& r) {
  json j = json::object();
  if (r.file) j["file"] = *r.file;
  if (r.scene) j["scene"] = *r.scene;
  if (r.replace) j["replace"] = *r.replace;
  return j;
}

json Encode(const LoadSceneResult& r) {
  json out = {{"name", r.name},          {"source", r.source},         {"active", r.active},
              {"robots", r.robots},      {"objects", r.objects},       {"supports", r.supports},
              {"version", r.version},    {"warnings", Encode(r.warnings)},
              {"stats", {{"elapsed_ms", r.elapsed_ms}}}};
  rf::EncodeSceneVersion(out, r.scene_version);
  return out;
}

LoadSceneResult DecodeLoadSceneResult(const json& result) {
  const json& r = rf::Object(result, "result");
  LoadSceneResult o;
  o.name = rf::StringAt(r, "result", "name");
  o.source = rf::StringAt(r, "result", "source");
  o.active = rf::BoolAt(r, "result", "active");
  o.robots = rf::StringsAt(r, "result", "robots");
  o.objects = rf::StringsAt(r, "result", "objects");
  o.supports = rf::StringsAt(r, "result", "supports");
  o.version = rf::IntegerAt(r, "result", "version");
  o.warnings = DecodeWarnings(rf::Member(r, "result", "warnings"), "result.warnings");
  const json& s = rf::Object(rf::Member(r, "result", "stats"), "result.stats");
  o.elapsed_ms = rf::NumberAt(s, "result.stats", "elapsed_ms");
  o.scene_version = rf::OptionalIntegerAt(r, "result", "scene_version");
  return o;
}

}  // namespace imap::protocol
