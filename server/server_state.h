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

namespace imap::server {

class WorkerPool;
class Dispatcher;

/// What Status and Scenes report about a loaded scene, by name.
struct SceneSummary {
  std::string name;
  std::string path;
  std::vector<std::string> robots;
  std::vector<std::string> objects;
  std::vector<std::string> supports;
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

  /// The loaded scene (nullptr when none is loaded).
  std::shared_ptr<const SceneSummary> scene() const {
    std::lock_guard lock(mutex_);
    return scene_;
  }
  void set_scene(std::shared_ptr<const SceneSummary> scene) {
    std::lock_guard lock(mutex_);
    scene_ = std::move(scene);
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
  std::shared_ptr<const SceneSummary> scene_;
};

}  // namespace imap::server
