#pragma once
/// @file
/// Services shared by every handler: configuration, start time, pool statistics, the loaded
/// scenes and the cache health. Everything reachable from here is immutable or thread-safe.

#include <atomic>
#include <chrono>
#include <cstdint>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include "server/cache_health.h"
#include "server/config.h"

namespace imap::scene {
class SceneModel;
struct SceneState;
}

namespace imap::tasks {
class ExchangeCache;
}

namespace imap::server {

class SceneRoadmaps;
class WorkerPool;
class Dispatcher;

/// A loaded, immutable scene and what Status and Scenes report about it, by name.
struct LoadedScene {
  std::string name;
  std::string source;  ///< the file it came from, or "<request>"
  std::shared_ptr<const scene::SceneModel> model;
  std::vector<std::string> robots;
  std::vector<std::string> objects;
  std::vector<std::string> supports;
  /// Warm roadmaps of its robots, built in the background (server/roadmaps.h); thread-safe.
  std::shared_ptr<SceneRoadmaps> roadmaps;
  /// Exchange configurations learnt by HandOver requests (core/tasks/exchange_cache.h).
  std::shared_ptr<tasks::ExchangeCache> exchanges;
  /// 1 when loaded; +1 per UpdateScene (a scene replaced by LoadScene continues from the
  /// replaced one's version + 1). Every reply carries the version its request used.
  std::uint64_t version = 1;
  /// The scene's current world, the edits applied: movable object poses, robot
  /// configurations, attachments. Requests start from it (their `world` applied on top).
  std::shared_ptr<const scene::SceneState> world;
};

/// Shared, thread-safe server services.
class ServerState {
 public:
  using Clock = std::chrono::steady_clock;

  ServerState(ServerConfig config, const WorkerPool& pool, const Dispatcher& dispatcher)
      : config_(std::move(config)), pool_(pool), dispatcher_(dispatcher), started_(Clock::now()) {}

  const ServerConfig& config() const { return config_; }
  const WorkerPool& pool() const { return pool_; }
  const Dispatcher& dispatcher() const { return dispatcher_; }
  /// Seconds since start-up.
  double uptime_s() const { return std::chrono::duration<double>(Clock::now() - started_).count(); }

  /// The active scene (nullptr when none is loaded); requests keep the pointer they got,
  /// so loading another scene never changes one under a running request.
  std::shared_ptr<const LoadedScene> scene() const {
    std::lock_guard lock(mutex_);
    return active_;
  }
  /// Every loaded scene, least recently made active first (the active one last).
  std::vector<std::shared_ptr<const LoadedScene>> scenes() const {
    std::lock_guard lock(mutex_);
    return scenes_;
  }
  /// True when a scene named `name` is loaded.
  bool HasScene(const std::string& name) const;

  /// How AddScene treats a loaded scene of the same name.
  enum class OnClash {
    kRefuse,   ///< throw imap::InvalidArgument (an inline LoadScene without "replace": true)
    kReplace,  ///< replace it (a scene file reloaded, or "replace": true)
  };
  /// Adds `scene` and makes it the active one. A loaded scene of the same name is replaced or,
  /// with OnClash::kRefuse, the call throws imap::InvalidArgument naming `field` and changes
  /// nothing. Then, above config().max_scenes, the least recently active scenes are evicted,
  /// never the active one nor the pinned one (the start-up scene, see PinScene). The
  /// background roadmap work of every replaced or evicted scene is stopped at once; requests
  /// still using one keep it until they finish.
  void AddScene(std::shared_ptr<const LoadedScene> scene, OnClash on_clash = OnClash::kReplace,
                const std::string& field = "scene.name");
  /// Marks the scene named `name` as never evicted (the start-up scene).
  void PinScene(const std::string& name);

  /// The version a new scene named `name` starts at: 1, or the loaded one's version + 1.
  std::uint64_t NextVersion(const std::string& name) const;

  /// Serialises scene edits (UpdateScene): held while an edit reads the active scene,
  /// builds its next version and ReplaceScene()s it.
  std::mutex& edit_mutex() const { return edit_mutex_; }
  /// Puts `next` (an edit of `current`, same name) in `current`'s place, active if `current`
  /// was. False, changing nothing, when `current` is no longer loaded (replaced or evicted
  /// meanwhile). `stop_previous` stops `current`'s background roadmap work (a static edit).
  bool ReplaceScene(const std::shared_ptr<const LoadedScene>& current, std::shared_ptr<const LoadedScene> next,
                    bool stop_previous);
  /// Unloads the scene named `name` (pinned or not) and stops its background work; when it was
  /// the active one, the most recently active of the others becomes active (none when it was
  /// the last). Returns the active scene afterwards (null for none); nullopt when no scene of
  /// that name is loaded.
  std::optional<std::shared_ptr<const LoadedScene>> RemoveScene(const std::string& name);

  /// Roadmap sets whose background work started (scene loads and static edits; Status).
  const std::shared_ptr<std::atomic<long long>>& roadmap_builds() const { return roadmap_builds_; }

  /// Whether the cache folders can be written (logged once per folder; Status reports it).
  CacheHealth& cache_health() const { return *cache_health_; }
  /// The same, shared with background work that may outlive a request.
  std::shared_ptr<CacheHealth> shared_cache_health() const { return cache_health_; }

  /// Open connections (maintained by the listener and sessions).
  std::atomic<int> connections{0};
  /// Requests accepted and not yet answered, all connections.
  std::atomic<int> requests_in_flight{0};
  /// Requests answered since start-up.
  std::atomic<long long> requests_total{0};

 private:
  const ServerConfig config_;
  const WorkerPool& pool_;
  const Dispatcher& dispatcher_;
  const Clock::time_point started_;
  mutable std::mutex mutex_;
  std::vector<std::shared_ptr<const LoadedScene>> scenes_;  ///< least recently active first
  std::shared_ptr<const LoadedScene> active_;
  std::string pinned_;
  mutable std::mutex edit_mutex_;
  const std::shared_ptr<std::atomic<long long>> roadmap_builds_ = std::make_shared<std::atomic<long long>>(0);
  const std::shared_ptr<CacheHealth> cache_health_ = std::make_shared<CacheHealth>();
};

}  // namespace imap::server
