#pragma once
/// @file
/// Status (PROTOCOL.md, "Status"): the server's version, pool, connections, active scene,
/// warm roadmaps and cache folders. Request decoding is strict (unknown members refused);
/// result decoding checks the type of every member it knows and ignores the others, which a
/// newer server may add.

#include <cstdint>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

namespace imap::protocol {

/// Status takes no params.
struct StatusRequest {
  bool operator==(const StatusRequest&) const = default;
};

/// The reply of Status.
struct StatusResult {
  /// The planning queue of the worker pool.
  struct Queue {
    int64_t queued = 0;  ///< requests waiting for a worker
    int64_t active = 0;  ///< requests running on a worker
    int64_t limit = 0;   ///< most requests that may wait (--queue-limit)
    bool operator==(const Queue&) const = default;
  };
  /// Requests of every connection.
  struct Requests {
    int64_t in_flight = 0;  ///< accepted and not yet answered
    int64_t total = 0;      ///< accepted since the start
    bool operator==(const Requests&) const = default;
  };
  /// The active scene, by name.
  struct Scene {
    std::optional<std::string> name;    ///< null when no scene is loaded
    std::optional<std::string> source;  ///< the file it came from or "<request>"; absent without a scene
    std::vector<std::string> robots;    ///< robot names, scene order
    std::vector<std::string> objects;   ///< movable object names, scene order
    std::vector<std::string> supports;  ///< support names, scene order
    bool operator==(const Scene&) const = default;
  };
  /// One warm roadmap of the active scene (core/planning), one per robot.
  struct Roadmap {
    std::string robot;       ///< the robot's name in the scene
    std::string state;       ///< "queued", "building", "ready", "failed", "stopped" or "disabled"
    double progress = 0.0;   ///< build progress in [0, 1]
    std::string source;      ///< "cache" or "built" once ready, else ""
    std::string message;     ///< cache warning or failure reason, else ""
    double seconds = 0.0;    ///< load or build time [s]
    int64_t nodes = 0;       ///< roadmap vertices
    int64_t edges = 0;       ///< roadmap edges
    int64_t components = 0;  ///< connected components
    int64_t guards = 0;      ///< Visibility-PRM guards (0 for PRM)
    int64_t revalidated_edges = 0;  ///< edges re-checked by queries since the build or load
    int64_t invalidated_edges = 0;  ///< of those, found blocked
    bool operator==(const Roadmap&) const = default;
  };
  /// One cache folder (roadmaps, ...).
  struct CacheFolder {
    std::string dir;        ///< its path on the server
    bool writable = true;   ///< false once a write into it failed
    std::string reason;     ///< the last failure, "" when writable
    bool operator==(const CacheFolder&) const = default;
  };
  /// Whether the caches can be kept (else they are rebuilt on every start).
  struct Cache {
    bool writable = true;                ///< every folder writable
    std::vector<CacheFolder> folders;
    std::optional<std::string> reason;   ///< the first unwritable folder's reason; absent when writable
    bool operator==(const Cache&) const = default;
  };

  std::string version;         ///< software version, "0.1.0"
  std::string protocol;        ///< protocol version, "imap/1"
  double uptime_s = 0.0;       ///< since the start [s]
  int64_t workers = 0;         ///< planning threads
  Queue queue;                 ///< the planning queue
  int64_t connections = 0;     ///< open connections
  Requests requests;           ///< requests of every connection
  std::vector<std::string> methods;  ///< the offered methods, sorted
  Scene scene;                 ///< the active scene
  std::vector<Roadmap> roadmaps;     ///< the active scene's, one per robot; empty without roadmaps
  Cache cache;                 ///< the cache folders
  int64_t roadmap_builds = 0;  ///< roadmap sets whose background work started (loads, static edits)
  /// The version of the active scene the request used (PROTOCOL.md, "Scene versions"); the
  /// dispatcher adds it to every reply, null when no scene is loaded.
  std::optional<int64_t> scene_version;
  bool operator==(const StatusResult&) const = default;
};

/// Strict: `params` must be absent, null or {} (every member is refused, -32602 via ParamError).
StatusRequest DecodeStatusRequest(const nlohmann::json& params);
/// {} (what a client sends as params).
nlohmann::json Encode(const StatusRequest& request);
/// The reply's `result`; throws ParamError naming the path ("result.queue.limit") of a missing
/// member or one of the wrong type; members it does not know are ignored.
StatusResult DecodeStatusResult(const nlohmann::json& result);
/// The reply's `result` as the server sends it (`scene.source` and `cache.reason` only when set;
/// `scene.name` null when absent).
nlohmann::json Encode(const StatusResult& result);

}  // namespace imap::protocol
