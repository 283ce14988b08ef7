#include "protocol/types/world.h"

#include "protocol/params.h"

namespace imap::protocol {

using nlohmann::json;

namespace {

const json& RequireObjectAt(const json& j, std::string_view field, std::string_view what) {
  if (!j.is_object()) ThrowParamError(field, std::string("must be an object ") + std::string(what), j);
  return j;
}

WorldAttachment DecodeAttachment(const json& j, std::string_view field) {
  RequireObjectAt(j, field, "{\"robot\": NAME, \"link\"?: NAME, \"X_LO\"?: pose} or null");
  CheckMembers(j, field, {"robot", "link", "X_LO"});
  WorldAttachment a;
  a.robot = GetString(RequireMember(j, field, "robot"), JoinField(field, "robot"));
  a.link = GetStringOpt(j, field, "link");
  if (const json* p = FindMember(j, "X_LO")) a.X_LO = ParsePose(*p, JoinField(field, "X_LO"));
  return a;
}

}  // namespace

World DecodeWorld(const json& j, std::string_view field) {
  RequireObjectAt(j, field, "{\"robots\"?, \"objects\"?, \"attached\"?}");
  CheckMembers(j, field, {"robots", "objects", "attached"});
  World w;
  if (const json* robots = FindMember(j, "robots")) {
    const std::string f = JoinField(field, "robots");
    RequireObjectAt(*robots, f, "keyed by robot name");
    for (const auto& [name, value] : robots->items()) {
      const std::string rf = JoinField(f, name);
      RequireObjectAt(value, rf, "{\"configuration\": {joint: value}}");
      CheckMembers(value, rf, {"configuration"});
      WorldRobot r;
      if (const json* q = FindMember(value, "configuration"))
        r.configuration = ParseConfiguration(*q, JoinField(rf, "configuration"));
      w.robots.emplace(name, std::move(r));
    }
  }
  if (const json* objects = FindMember(j, "objects")) {
    const std::string f = JoinField(field, "objects");
    RequireObjectAt(*objects, f, "keyed by object name");
    for (const auto& [name, value] : objects->items()) {
      const std::string of = JoinField(f, name);
      RequireObjectAt(value, of, "{\"pose\": pose}");
      CheckMembers(value, of, {"pose"});
      WorldObject o;
      o.pose = ParsePose(RequireMember(value, of, "pose"), JoinField(of, "pose"));
      w.objects.emplace(name, std::move(o));
    }
  }
  if (const json* attached = FindMember(j, "attached")) {
    const std::string f = JoinField(field, "attached");
    RequireObjectAt(*attached, f, "keyed by object name");
    for (const auto& [name, value] : attached->items()) {
      if (value.is_null()) {
        w.attached.emplace(name, std::nullopt);
      } else {
        w.attached.emplace(name, DecodeAttachment(value, JoinField(f, name)));
      }
    }
  }
  return w;
}

json Encode(const World& world) {
  json out = json::object();
  if (!world.robots.empty()) {
    json robots = json::object();
    for (const auto& [name, r] : world.robots) robots[name] = {{"configuration", ToJson(r.configuration)}};
    out["robots"] = std::move(robots);
  }
  if (!world.objects.empty()) {
    json objects = json::object();
    for (const auto& [name, o] : world.objects) objects[name] = {{"pose", ToJson(o.pose)}};
    out["objects"] = std::move(objects);
  }
  if (!world.attached.empty()) {
    json attached = json::object();
    for (const auto& [name, a] : world.attached) {
      if (!a) {
        attached[name] = nullptr;
        continue;
      }
      json j = {{"robot", a->robot}};
      if (a->link) j["link"] = *a->link;
      if (a->X_LO) j["X_LO"] = ToJson(*a->X_LO);
      attached[name] = std::move(j);
    }
    out["attached"] = std::move(attached);
  }
  return out;
}

Warning DecodeWarning(const json& j, std::string_view field) {
  RequireObjectAt(j, field, "{\"kind\", \"message\"}");
  Warning w;
  w.kind = GetString(RequireMember(j, field, "kind"), JoinField(field, "kind"));
  w.message = GetString(RequireMember(j, field, "message"), JoinField(field, "message"));
  return w;
}

json Encode(const Warning& warning) { return {{"kind", warning.kind}, {"message", warning.message}}; }

}  // namespace imap::protocol
