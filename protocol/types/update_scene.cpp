#include "protocol/types/update_scene.h"

#include <array>
#include <span>

#include "protocol/params.h"

namespace imap::protocol {

using nlohmann::json;

namespace {

constexpr std::array<std::string_view, 11> kOps = {
    "add_object", "remove_object", "move_object", "set_configuration", "attach", "detach",
    "add_support", "remove_support", "add_obstacle", "remove_obstacle", "set_world"};

std::string Name(const json& j, std::string_view field, std::string_view key) {
  return GetString(RequireMember(j, field, key), JoinField(field, key));
}

}  // namespace

const char* ToString(SceneEdit::Op op) { return kOps[static_cast<std::size_t>(op)].data(); }

SceneEdit DecodeSceneEdit(const json& j, std::string_view field) {
  if (!j.is_object()) ThrowParamError(field, "must be an object {\"op\": NAME, ...}", j);
  const std::string op = Name(j, field, "op");
  SceneEdit e;
  const auto it = std::find(kOps.begin(), kOps.end(), op);
  if (it == kOps.end()) {
    const auto close = ClosestName(op, std::span<const std::string_view>(kOps));
    std::string known;
    for (std::string_view k : kOps) known += (known.empty() ? "" : ", ") + std::string(k);
    throw ParamError(std::string(JoinField(field, "op")) + " \"" + op + "\" is not an edit" +
                     (close ? "; did you mean " + std::string(*close) + "?" : " (known: " + known + ")"));
  }
  e.op = static_cast<SceneEdit::Op>(it - kOps.begin());
  const std::string owner = std::string(field) + " (" + op + ")";
  using Op = SceneEdit::Op;
  switch (e.op) {
    case Op::kAddObject:
    case Op::kAddObstacle:
      if (e.op == Op::kAddObject) {
        CheckMembers(j, field, {"op", "name", "object", "pose", "movable"}, owner);
        e.movable = GetBoolOr(j, field, "movable", true);
      } else {
        CheckMembers(j, field, {"op", "name", "object", "pose"}, owner);
        e.movable = false;
      }
      e.name = Name(j, field, "name");
      e.object = ParseObjectSpec(RequireMember(j, field, "object"), JoinField(field, "object"));
      if (const json* p = FindMember(j, "pose")) e.pose = ParsePose(*p, JoinField(field, "pose"));
      break;
    case Op::kRemoveObject:
    case Op::kRemoveSupport:
    case Op::kRemoveObstacle:
      CheckMembers(j, field, {"op", "name"}, owner);
      e.name = Name(j, field, "name");
      break;
    case Op::kMoveObject:
      CheckMembers(j, field, {"op", "name", "pose"}, owner);
      e.name = Name(j, field, "name");
      e.pose = ParsePose(RequireMember(j, field, "pose"), JoinField(field, "pose"));
      break;
    case Op::kSetConfiguration:
      CheckMembers(j, field, {"op", "robot", "configuration"}, owner);
      e.robot = Name(j, field, "robot");
      e.configuration = ParseConfiguration(RequireMember(j, field, "configuration"), JoinField(field, "configuration"));
      break;
    case Op::kAttach:
      CheckMembers(j, field, {"op", "object", "robot", "link", "X_LO"}, owner);
      e.object_name = Name(j, field, "object");
      e.robot = Name(j, field, "robot");
      e.link = GetStringOpt(j, field, "link");
      if (const json* p = FindMember(j, "X_LO")) e.X_LO = ParsePose(*p, JoinField(field, "X_LO"));
      break;
    case Op::kDetach:
      CheckMembers(j, field, {"op", "object", "pose"}, owner);
      e.object_name = Name(j, field, "object");
      if (const json* p = FindMember(j, "pose")) e.pose = ParsePose(*p, JoinField(field, "pose"));
      break;
    case Op::kAddSupport: {
      CheckMembers(j, field, {"op", "name", "top_of", "polygon", "height", "body", "box", "pose"}, owner);
      e.name = Name(j, field, "name");
      const bool top = FindMember(j, "top_of") != nullptr, poly = FindMember(j, "polygon") != nullptr,
                 box = FindMember(j, "box") != nullptr;
      if (static_cast<int>(top) + static_cast<int>(poly) + static_cast<int>(box) != 1)
        throw ParamError(std::string(field) +
                         " must have exactly one of \"top_of\" (an environment body), \"polygon\" (with \"height\") "
                         "and \"box\" (with an optional \"pose\")");
      if (!poly && (FindMember(j, "height") || FindMember(j, "body")))
        throw ParamError(std::string(field) + ": \"height\" and \"body\" go with \"polygon\" only");
      if (!box && FindMember(j, "pose")) throw ParamError(std::string(field) + ": \"pose\" goes with \"box\" only");
      if (top) e.top_of = Name(j, field, "top_of");
      if (poly) {
        const json& p = *FindMember(j, "polygon");
        const std::string pf = JoinField(field, "polygon");
        if (!p.is_array() || p.size() < 3 || p.size() > 1024)
          ThrowParamError(pf, "must be an array of 3 to 1024 [x, y] points", p);
        for (std::size_t i = 0; i < p.size(); ++i) {
          const std::string vf = IndexField(pf, i);
          if (!p[i].is_array() || p[i].size() != 2) ThrowParamError(vf, "must be [x, y]", p[i]);
          e.polygon.push_back({GetNumberIn(p[i][0], IndexField(vf, 0), -kMaxCoordinate, kMaxCoordinate),
                               GetNumberIn(p[i][1], IndexField(vf, 1), -kMaxCoordinate, kMaxCoordinate)});
        }
        e.height = GetNumberIn(RequireMember(j, field, "height"), JoinField(field, "height"), -kMaxCoordinate,
                               kMaxCoordinate);
        e.body = GetStringOpt(j, field, "body");
      }
      if (box) {
        const std::string bf = JoinField(field, "box");
        const Vec3 size = ParseVec3(*FindMember(j, "box"), bf);
        for (const double s : size)
          if (!(s >= kMinShapeLength && s <= kMaxCoordinate))
            ThrowParamError(bf, "must be [sx, sy, sz] with sizes in [1e-6, 1e4] m", *FindMember(j, "box"));
        e.box = size;
        if (const json* p = FindMember(j, "pose")) e.pose = ParsePose(*p, JoinField(field, "pose"));
      }
      break;
    }
    case Op::kSetWorld:
      CheckMembers(j, field, {"op", "world"}, owner);
      e.world = DecodeWorld(RequireMember(j, field, "world"), JoinField(field, "world"));
      break;
  }
  return e;
}

json Encode(const SceneEdit& e) {
  using Op = SceneEdit::Op;
  json j = {{"op", ToString(e.op)}};
  switch (e.op) {
    case Op::kAddObject:
    case Op::kAddObstacle:
      j["name"] = e.name;
      if (e.object) j["object"] = ToJson(*e.object);
      if (e.pose) j["pose"] = ToJson(*e.pose);
      if (e.op == Op::kAddObject && !e.movable) j["movable"] = false;
      break;
    case Op::kRemoveObject:
    case Op::kRemoveSupport:
    case Op::kRemoveObstacle:
      j["name"] = e.name;
      break;
    case Op::kMoveObject:
      j["name"] = e.name;
      if (e.pose) j["pose"] = ToJson(*e.pose);
      break;
    case Op::kSetConfiguration:
      j["robot"] = e.robot;
      j["configuration"] = ToJson(e.configuration);
      break;
    case Op::kAttach:
      j["object"] = e.object_name;
      j["robot"] = e.robot;
      if (e.link) j["link"] = *e.link;
      if (e.X_LO) j["X_LO"] = ToJson(*e.X_LO);
      break;
    case Op::kDetach:
      j["object"] = e.object_name;
      if (e.pose) j["pose"] = ToJson(*e.pose);
      break;
    case Op::kAddSupport:
      j["name"] = e.name;
      if (e.top_of) j["top_of"] = *e.top_of;
      if (!e.polygon.empty()) {
        json p = json::array();
        for (const auto& v : e.polygon) p.push_back({v[0], v[1]});
        j["polygon"] = std::move(p);
      }
      if (e.height) j["height"] = *e.height;
      if (e.body) j["body"] = *e.body;
      if (e.box) j["box"] = ToJson(*e.box);
      if (e.pose) j["pose"] = ToJson(*e.pose);
      break;
    case Op::kSetWorld:
      j["world"] = Encode(e.world);
      break;
  }
  return j;
}

UpdateSceneRequest DecodeUpdateSceneRequest(const json& params) {
  const json& p = RequireObject(params, "params");
  CheckMembers(p, "params", {"edits", "if_version"}, "UpdateScene");
  UpdateSceneRequest r;
  const json& edits = RequireMember(p, "params", "edits");
  if (!edits.is_array() || edits.size() > kMaxEdits)
    ThrowParamError("params.edits", "must be an array of at most " + std::to_string(kMaxEdits) + " edits", edits);
  r.edits.reserve(edits.size());
  for (std::size_t i = 0; i < edits.size(); ++i) r.edits.push_back(DecodeSceneEdit(edits[i], IndexField("params.edits", i)));
  if (const json* v = FindMember(p, "if_version"))
    r.if_version = static_cast<std::uint64_t>(GetInteger(*v, "params.if_version", 0, (1LL << 53)));
  return r;
}

json Encode(const UpdateSceneRequest& r) {
  json edits = json::array();
  for (const SceneEdit& e : r.edits) edits.push_back(Encode(e));
  json j = {{"edits", std::move(edits)}};
  if (r.if_version) j["if_version"] = *r.if_version;
  return j;
}

UpdateSceneResult DecodeUpdateSceneResult(const json& result) {
  const json& r = RequireObject(result, "result");
  UpdateSceneResult out;
  out.scene = GetString(RequireMember(r, "result", "scene"), "result.scene");
  out.version = static_cast<std::uint64_t>(GetInteger(RequireMember(r, "result", "version"), "result.version", 0, (1LL << 53)));
  out.rebuild = GetBool(RequireMember(r, "result", "rebuild"), "result.rebuild");
  const json& w = RequireMember(r, "result", "warnings");
  if (!w.is_array()) ThrowParamError("result.warnings", "must be an array", w);
  for (std::size_t i = 0; i < w.size(); ++i) out.warnings.push_back(DecodeWarning(w[i], IndexField("result.warnings", i)));
  return out;
}

json Encode(const UpdateSceneResult& r) {
  json warnings = json::array();
  for (const Warning& w : r.warnings) warnings.push_back(Encode(w));
  return {{"scene", r.scene}, {"version", r.version}, {"warnings", std::move(warnings)}, {"rebuild", r.rebuild}};
}

UnloadSceneRequest DecodeUnloadSceneRequest(const json& params) {
  const json& p = RequireObject(params, "params");
  CheckMembers(p, "params", {"name"}, "UnloadScene");
  return {GetString(RequireMember(p, "params", "name"), "params.name")};
}

json Encode(const UnloadSceneRequest& r) { return {{"name", r.name}}; }

UnloadSceneResult DecodeUnloadSceneResult(const json& result) {
  const json& r = RequireObject(result, "result");
  UnloadSceneResult out;
  out.unloaded = GetString(RequireMember(r, "result", "unloaded"), "result.unloaded");
  out.active = GetStringOpt(r, "result", "active");
  return out;
}

json Encode(const UnloadSceneResult& r) {
  return {{"unloaded", r.unloaded}, {"active", r.active ? json(*r.active) : json(nullptr)}};
}

}  // namespace imap::protocol
