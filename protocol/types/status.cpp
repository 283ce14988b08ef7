#include "protocol/types/status.h"

#include <span>
#include <string_view>

#include "protocol/params.h"
#include "protocol/types/result_fields.h"

namespace imap::protocol {

using nlohmann::json;
namespace rf = result_fields;

StatusRequest DecodeStatusRequest(const json& params) {
  CheckMembers(RequireObject(params, "params"), "params", std::span<const std::string_view>(), "Status");
  return {};
}

json Encode(const StatusRequest&) { return json::object(); }

StatusResult DecodeStatusResult(const json& result) {
  const json& r = rf::Object(result, "result");
  StatusResult s;
  s.version = rf::StringAt(r, "result", "version");
  s.protocol = rf::StringAt(r, "result", "protocol");
  s.uptime_s = rf::NumberAt(r, "result", "uptime_s");
  s.workers = rf::IntegerAt(r, "result", "workers");
  const json& q = rf::Object(rf::Member(r, "result", "queue"), "result.queue");
  s.queue = {rf::IntegerAt(q, "result.queue", "queued"), rf::IntegerAt(q, "result.queue", "active"),
             rf::IntegerAt(q, "result.queue", "limit")};
  s.connections = rf::IntegerAt(r, "result", "connections");
  const json& rq = rf::Object(rf::Member(r, "result", "requests"), "result.requests");
  s.requests = {rf::IntegerAt(rq, "result.requests", "in_flight"), rf::IntegerAt(rq, "result.requests", "total")};
  s.methods = rf::StringsAt(r, "result", "methods");

  const json& sc = rf::Object(rf::Member(r, "result", "scene"), "result.scene");
  s.scene.name = rf::OptionalStringAt(sc, "result.scene", "name");
  s.scene.source = rf::OptionalStringAt(sc, "result.scene", "source");
  s.scene.robots = rf::StringsAt(sc, "result.scene", "robots");
  s.scene.objects = rf::StringsAt(sc, "result.scene", "objects");
  s.scene.supports = rf::StringsAt(sc, "result.scene", "supports");

  const json& rm = rf::Array(rf::Member(r, "result", "roadmaps"), "result.roadmaps");
  for (std::size_t i = 0; i < rm.size(); ++i) {
    const std::string f = IndexField("result.roadmaps", i);
    const json& e = rf::Object(rm[i], f);
    StatusResult::Roadmap m;
    m.robot = rf::StringAt(e, f, "robot");
    m.state = rf::StringAt(e, f, "state");
    m.progress = rf::NumberAt(e, f, "progress");
    m.source = rf::StringAt(e, f, "source");
    m.message = rf::StringAt(e, f, "message");
    m.seconds = rf::NumberAt(e, f, "seconds");
    m.nodes = rf::IntegerAt(e, f, "nodes");
    m.edges = rf::IntegerAt(e, f, "edges");
    m.components = rf::IntegerAt(e, f, "components");
    m.guards = rf::IntegerAt(e, f, "guards");
    m.revalidated_edges = rf::IntegerAt(e, f, "revalidated_edges");
    m.invalidated_edges = rf::IntegerAt(e, f, "invalidated_edges");
    s.roadmaps.push_back(std::move(m));
  }

  const json& c = rf::Object(rf::Member(r, "result", "cache"), "result.cache");
  s.cache.writable = rf::BoolAt(c, "result.cache", "writable");
  const json& folders = rf::Array(rf::Member(c, "result.cache", "folders"), "result.cache.folders");
  for (std::size_t i = 0; i < folders.size(); ++i) {
    const std::string f = IndexField("result.cache.folders", i);
    const json& e = rf::Object(folders[i], f);
    s.cache.folders.push_back({rf::StringAt(e, f, "dir"), rf::BoolAt(e, f, "writable"), rf::StringAt(e, f, "reason")});
  }
  s.cache.reason = rf::OptionalStringAt(c, "result.cache", "reason");
  s.roadmap_builds = rf::IntegerAt(r, "result", "roadmap_builds");
  s.scene_version = rf::OptionalIntegerAt(r, "result", "scene_version");
  return s;
}

json Encode(const StatusResult& s) {
  json scene{{"name", s.scene.name ? json(*s.scene.name) : json(nullptr)},
             {"robots", s.scene.robots},
             {"objects", s.scene.objects},
             {"supports", s.scene.supports}};
  if (s.scene.source) scene["source"] = *s.scene.source;
  json roadmaps = json::array();
  for (const StatusResult::Roadmap& e : s.roadmaps) {
    roadmaps.push_back({{"robot", e.robot},
                        {"state", e.state},
                        {"progress", e.progress},
                        {"source", e.source},
                        {"message", e.message},
                        {"seconds", e.seconds},
                        {"nodes", e.nodes},
                        {"edges", e.edges},
                        {"components", e.components},
                        {"guards", e.guards},
                        {"revalidated_edges", e.revalidated_edges},
                        {"invalidated_edges", e.invalidated_edges}});
  }
  json folders = json::array();
  for (const StatusResult::CacheFolder& f : s.cache.folders)
    folders.push_back({{"dir", f.dir}, {"writable", f.writable}, {"reason", f.reason}});
  json cache{{"writable", s.cache.writable}, {"folders", std::move(folders)}};
  if (s.cache.reason) cache["reason"] = *s.cache.reason;
  json out = {
      {"version", s.version},
      {"protocol", s.protocol},
      {"uptime_s", s.uptime_s},
      {"workers", s.workers},
      {"queue", {{"queued", s.queue.queued}, {"active", s.queue.active}, {"limit", s.queue.limit}}},
      {"connections", s.connections},
      {"requests", {{"in_flight", s.requests.in_flight}, {"total", s.requests.total}}},
      {"methods", s.methods},
      {"scene", std::move(scene)},
      {"roadmaps", std::move(roadmaps)},
      {"roadmap_builds", s.roadmap_builds},
      {"cache", std::move(cache)},
  };
  rf::EncodeSceneVersion(out, s.scene_version);
  return out;
}

}  // namespace imap::protocol
