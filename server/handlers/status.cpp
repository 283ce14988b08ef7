// Status: version, protocol, uptime, pool and queue, the loaded scene by name, roadmaps, and
// whether the cache folders can be written (protocol/types/status.h).
#include "protocol/types/status.h"
#include "protocol/version.h"
#include "server/cache_health.h"
#include "server/dispatcher.h"
#include "server/roadmaps.h"
#include "server/server_state.h"
#include "server/worker_pool.h"

namespace imap::server::handlers {

namespace {

protocol::StatusResult CalcStatus(const ServerState& s) {
  protocol::StatusResult out;
  out.version = protocol::kSoftwareVersion;
  out.protocol = protocol::kProtocolVersion;
  out.uptime_s = s.uptime_s();
  out.workers = s.pool().threads();
  out.queue = {static_cast<int64_t>(s.pool().queued()), static_cast<int64_t>(s.pool().active()),
               static_cast<int64_t>(s.pool().queue_limit())};
  out.connections = s.connections.load();
  out.requests = {s.requests_in_flight.load(), s.requests_total.load()};
  out.methods = s.dispatcher().methods();
  if (const auto loaded = s.scene()) {
    out.scene = {loaded->name, loaded->source, loaded->robots, loaded->objects, loaded->supports};
    if (loaded->roadmaps) {
      for (const SceneRoadmaps::Entry& e : loaded->roadmaps->Status()) {
        out.roadmaps.push_back({e.robot, e.state, e.progress, e.source, e.message, e.seconds, e.stats.nodes,
                                e.stats.edges, e.stats.components, e.stats.guards, e.stats.revalidated_edges,
                                e.stats.invalidated_edges});
      }
    }
  }
  for (const CacheHealth::Folder& f : s.cache_health().folders()) {
    out.cache.folders.push_back({f.dir.string(), f.writable, f.reason});
    if (!f.writable && out.cache.writable) out.cache.reason = f.reason;
    out.cache.writable = out.cache.writable && f.writable;
  }
  out.roadmap_builds = s.roadmap_builds()->load();
  return out;
}

}  // namespace

nlohmann::json HandleStatus(RequestContext& ctx) {
  protocol::DecodeStatusRequest(ctx.params);
  return protocol::Encode(CalcStatus(ctx.server));
}

}  // namespace imap::server::handlers
