#pragma once
/// @file
/// Services shared by every handler: configuration, start time, pool statistics and the
/// loaded scene. Everything reachable from here is immutable or thread-safe.

#include <atomic>
#include <chrono>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "server/config.h"

namespace imap::scene {
class SceneModel;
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
  /// Every loaded scene, in load order.
  std::vector<std::shared_ptr<const LoadedScene>> scenes() const {
    std::lock_guard lock(mutex_);
    return scenes_;
  }
  /// Adds `scene` (replacing a loaded scene of the same name) and makes it the active one.
  void AddScene(std::shared_ptr<const LoadedScene> scene) {
    std::lock_guard lock(mutex_);
    std::erase_if(scenes_, [&](const auto& s) { return s->name == scene->name; });
    scenes_.push_back(scene);
    active_ = std::move(scene);
  }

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
  std::vector<std::shared_ptr<const LoadedScene>> scenes_;
  std::shared_ptr<const LoadedScene> active_;
};

}  // namespace imap::server
