#pragma once
/// @file
/// The daemon's warm roadmaps (issue: motion planning): when a scene is loaded, one roadmap per
/// robot is loaded from the cache directory or built against the static environment in a
/// background thread, robot after robot, with progress; PlanPath queries a roadmap once it is
/// ready. Stop() ends the background work early (the scene was replaced or evicted); destroying
/// the set (its last request finished, or the server stops) stops the build and joins the thread.

#include <atomic>
#include <condition_variable>
#include <filesystem>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "core/common/stop_token.h"
#include "core/planning/roadmap.h"

namespace imap::scene {
class SceneModel;
}

namespace imap::server {

class CacheHealth;

/// How the warm roadmaps are made.
struct RoadmapConfig {
  bool enabled = true;
  planning::RoadmapOptions options;  ///< kind, parameters, seed, resolution
  std::filesystem::path cache_dir;   ///< empty: no persistence
  /// Told of every save into cache_dir, failed or not (server/cache_health.h); may be null.
  std::shared_ptr<CacheHealth> cache_health;
  /// Incremented once per roadmap set whose background work starts (a scene loaded, or an
  /// edit of its static environment); may be null. Status reports it.
  std::shared_ptr<std::atomic<long long>> builds;
};

/// The roadmaps of one loaded scene. Thread-safe.
class SceneRoadmaps {
 public:
  /// One robot's roadmap as Status reports it.
  struct Entry {
    std::string robot;
    std::string state;     ///< "queued", "building", "ready", "failed", "stopped", "disabled"
    double progress = 0.0; ///< [0, 1]
    std::string source;    ///< "cache" or "built" once ready
    std::string message;   ///< cache warning or failure reason
    double seconds = 0.0;  ///< load or build time
    planning::RoadmapStats stats;
  };

  /// Starts the background thread (unless config.enabled is false).
  SceneRoadmaps(std::shared_ptr<const scene::SceneModel> scene, RoadmapConfig config);
  /// The roadmaps of `scene`, an edit of `previous`'s scene that kept its static environment,
  /// robots and mounts (movable objects, supports, configurations, attachments changed): no
  /// background work of its own. Each robot's roadmap is `previous`'s (or, while that is still
  /// being built, the one its build ends with), rebound to `scene` (Roadmap::Rebind) at the
  /// first Ready() call; Status reports the build it comes from. Stop() stops that build.
  SceneRoadmaps(std::shared_ptr<const scene::SceneModel> scene, std::shared_ptr<const SceneRoadmaps> previous);
  ~SceneRoadmaps();
  SceneRoadmaps(const SceneRoadmaps&) = delete;
  SceneRoadmaps& operator=(const SceneRoadmaps&) = delete;

  /// The ready roadmap of scene robot `robot`, or null (building, failed or disabled).
  /// For an edited scene the first call per robot rebinds the roadmap (O(graph)).
  std::shared_ptr<planning::Roadmap> Ready(int robot) const;
  /// Every robot's state.
  std::vector<Entry> Status() const;
  /// Blocks until every roadmap is ready, failed or stopped (tests, benchmarks).
  void Wait() const;
  /// Asks the background work to stop soon (returns at once); roadmaps already ready stay
  /// usable, the others end "stopped". Idempotent.
  void Stop() const;

 private:
  void Run();

  std::shared_ptr<const scene::SceneModel> scene_;
  /// The set that builds (null when this one does): an edit's roadmaps come from it.
  std::shared_ptr<const SceneRoadmaps> origin_;
  /// Per robot, for an edited scene: the roadmap to rebind at the first Ready() (the previous
  /// set's rebound one), null once rebound or when the origin's is to be used.
  mutable std::vector<std::shared_ptr<planning::Roadmap>> pending_;
  RoadmapConfig config_;
  mutable std::mutex mutex_;
  mutable std::condition_variable done_;
  std::vector<Entry> entries_;
  mutable std::vector<std::shared_ptr<planning::Roadmap>> ready_;
  mutable StopSource stop_;
  std::thread thread_;
};

}  // namespace imap::server
