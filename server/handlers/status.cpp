// Status: version, protocol, uptime, pool and queue, the loaded scene by name, roadmaps, and
// whether the cache folders can be written.
#include <span>
#include <string_view>

#include "protocol/params.h"
#include "protocol/version.h"
#include "server/cache_health.h"
#include "server/dispatcher.h"
#include "server/roadmaps.h"
#include "server/server_state.h"
#include "server/worker_pool.h"

namespace imap::server::handlers {

nlohmann::json HandleStatus(RequestContext& ctx) {
  protocol::CheckMembers(protocol::RequireObject(ctx.params, "params"), "params", std::span<const std::string_view>(), "Status");
  const ServerState& s = ctx.server;
  nlohmann::json scene{{"name", nullptr}, {"robots", nlohmann::json::array()},
                       {"objects", nlohmann::json::array()}, {"supports", nlohmann::json::array()}};
  nlohmann::json roadmaps = nlohmann::json::array();
  if (const auto loaded = s.scene()) {
    scene = {{"name", loaded->name}, {"source", loaded->source}, {"robots", loaded->robots},
             {"objects", loaded->objects}, {"supports", loaded->supports}};
    if (loaded->roadmaps) {
      for (const SceneRoadmaps::Entry& e : loaded->roadmaps->Status()) {
        roadmaps.push_back({{"robot", e.robot},
                            {"state", e.state},
                            {"progress", e.progress},
                            {"source", e.source},
                            {"message", e.message},
                            {"seconds", e.seconds},
                            {"nodes", e.stats.nodes},
                            {"edges", e.stats.edges},
                            {"components", e.stats.components},
                            {"guards", e.stats.guards},
                            {"revalidated_edges", e.stats.revalidated_edges},
                            {"invalidated_edges", e.stats.invalidated_edges}});
      }
    }
  }
  nlohmann::json folders = nlohmann::json::array();
  bool writable = true;
  std::string reason;
  for (const CacheHealth::Folder& f : s.cache_health().folders()) {
    folders.push_back({{"dir", f.dir.string()}, {"writable", f.writable}, {"reason", f.reason}});
    if (!f.writable && writable) reason = f.reason;
    writable = writable && f.writable;
  }
  nlohmann::json cache{{"writable", writable}, {"folders", std::move(folders)}};
  if (!writable) cache["reason"] = reason;
  return {
      {"version", protocol::kSoftwareVersion},
      {"protocol", protocol::kProtocolVersion},
      {"uptime_s", s.uptime_s()},
      {"workers", s.pool().threads()},
      {"queue", {{"queued", s.pool().queued()}, {"active", s.pool().active()}, {"limit", s.pool().queue_limit()}}},
      {"connections", s.connections.load()},
      {"requests", {{"in_flight", s.requests_in_flight.load()}, {"total", s.requests_total.load()}}},
      {"methods", s.dispatcher().methods()},
      {"scene", std::move(scene)},
      {"roadmaps", std::move(roadmaps)},
      {"roadmap_builds", s.roadmap_builds()->load()},
      {"cache", std::move(cache)},
  };
}

}  // namespace imap::server::handlers
