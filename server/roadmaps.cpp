#include "server/roadmaps.h"

#include <spdlog/spdlog.h>

#include <chrono>

#include "core/common/check.h"
#include "core/planning/motion_planner.h"
#include "core/planning/roadmap_cache.h"
#include "core/scene/scene_model.h"
#include "server/cache_health.h"

namespace imap::server {

SceneRoadmaps::SceneRoadmaps(std::shared_ptr<const scene::SceneModel> scene, RoadmapConfig config)
    : scene_(std::move(scene)), config_(std::move(config)) {
  const int n = static_cast<int>(scene_->robots().size());
  entries_.resize(static_cast<std::size_t>(n));
  ready_.resize(static_cast<std::size_t>(n));
  for (int r = 0; r < n; ++r) {
    entries_[static_cast<std::size_t>(r)].robot = scene_->robots()[static_cast<std::size_t>(r)].name;
    entries_[static_cast<std::size_t>(r)].state = config_.enabled ? "queued" : "disabled";
  }
  if (config_.enabled && n > 0) {
    if (config_.builds) ++*config_.builds;
    thread_ = std::thread([this] { Run(); });
  }
}

SceneRoadmaps::SceneRoadmaps(std::shared_ptr<const scene::SceneModel> scene, std::shared_ptr<const SceneRoadmaps> previous)
    : scene_(std::move(scene)) {
  IMAP_CHECK_ARG(previous != nullptr, "SceneRoadmaps: previous is null");
  IMAP_CHECK_ARG(previous->scene_->robots().size() == scene_->robots().size(),
                 "SceneRoadmaps: an edited scene has the robots of the previous one");
  origin_ = previous->origin_ ? previous->origin_ : previous;
  config_ = origin_->config_;
  const std::size_t n = scene_->robots().size();
  ready_.resize(n);
  pending_.resize(n);
  std::lock_guard lock(previous->mutex_);
  for (std::size_t r = 0; r < n; ++r) {
    // The previous set's own roadmap when it has one (it holds what its queries added),
    // else what it was to rebind, else (neither) the origin's at the first Ready().
    pending_[r] = previous->ready_[r] ? previous->ready_[r] : (previous->origin_ ? previous->pending_[r] : nullptr);
  }
}

SceneRoadmaps::~SceneRoadmaps() {
  stop_.RequestStop(StopReason::kShutdown);
  if (thread_.joinable()) thread_.join();
}

void SceneRoadmaps::Stop() const {
  if (origin_) {
    origin_->Stop();
    return;
  }
  stop_.RequestStop(StopReason::kCancelled);
}

void SceneRoadmaps::Run() {
  const StopToken stop = stop_.token();
  for (std::size_t r = 0; r < entries_.size(); ++r) {
    if (stop.stop_requested()) {
      std::lock_guard lock(mutex_);
      for (std::size_t k = r; k < entries_.size(); ++k) entries_[k].state = "stopped";
      break;
    }
    const auto t0 = std::chrono::steady_clock::now();
    {
      std::lock_guard lock(mutex_);
      entries_[r].state = "building";
    }
    try {
      auto roadmap = std::make_shared<planning::Roadmap>(scene_, static_cast<int>(r), config_.options);
      const planning::CacheResult cache = planning::LoadOrBuildRoadmap(
          *roadmap, config_.cache_dir, stop, [&](double fraction, const planning::RoadmapGraph&) {
            std::lock_guard lock(mutex_);
            entries_[r].progress = fraction;
          });
      // Verdicts against the movable objects and other robots of the scene's start world, so
      // that the first queries in it check only their own connections.
      planning::PrevalidationResult pre;
      if (!stop.stop_requested()) pre = planning::PrevalidateRoadmap(*roadmap, nullptr, stop);
      const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      std::lock_guard lock(mutex_);
      Entry& e = entries_[r];
      e.seconds = seconds;
      e.message = cache.warning;
      if (!cache.warning.empty()) spdlog::warn("roadmap of '{}': {}", e.robot, cache.warning);
      if (config_.cache_health && !config_.cache_dir.empty() && cache.status == planning::CacheStatus::kBuilt &&
          !cache.file.empty()) {
        if (cache.save_error.empty()) {
          config_.cache_health->Succeeded(config_.cache_dir);
        } else {
          config_.cache_health->Failed(config_.cache_dir, cache.save_error);
          if (e.message.empty()) e.message = "not saved: " + cache.save_error;
        }
      }
      if (stop.stop_requested() && cache.status != planning::CacheStatus::kLoaded) {
        e.state = "stopped";
        continue;
      }
      e.state = "ready";
      e.progress = 1.0;
      e.source = cache.status == planning::CacheStatus::kLoaded ? "cache" : "built";
      e.stats = roadmap->stats();
      ready_[r] = std::move(roadmap);
      spdlog::info("roadmap of '{}' {} in {:.2f} s: {} nodes, {} edges, {} components; {} edges re-validated "
                   "against the start world in {:.3f} s ({} blocked)",
                   e.robot, e.source, seconds, e.stats.nodes, e.stats.edges, e.stats.components, pre.revalidated_edges,
                   pre.seconds, pre.invalidated_edges);
    } catch (const std::exception& ex) {
      std::lock_guard lock(mutex_);
      entries_[r].state = "failed";
      entries_[r].message = ex.what();
      spdlog::error("roadmap of '{}' failed: {}", entries_[r].robot, ex.what());
    }
  }
  done_.notify_all();
}

std::shared_ptr<planning::Roadmap> SceneRoadmaps::Ready(int robot) const {
  std::lock_guard lock(mutex_);
  if (robot < 0 || robot >= static_cast<int>(ready_.size())) return nullptr;
  const std::size_t r = static_cast<std::size_t>(robot);
  if (ready_[r] || !origin_) return ready_[r];
  std::shared_ptr<planning::Roadmap> source = pending_[r] ? pending_[r] : origin_->Ready(robot);
  if (!source) return nullptr;  // the origin is still building (or failed)
  try {
    ready_[r] = source->Rebind(scene_);
    pending_[r].reset();
  } catch (const std::exception& e) {
    // Not expected (the edit kept the static scene); the caller plans without a roadmap.
    spdlog::error("roadmap of '{}' could not follow the scene edit: {}", scene_->robots()[r].name, e.what());
    return nullptr;
  }
  return ready_[r];
}

std::vector<SceneRoadmaps::Entry> SceneRoadmaps::Status() const {
  if (origin_) {
    std::vector<Entry> out = origin_->Status();
    std::lock_guard lock(mutex_);
    for (std::size_t r = 0; r < out.size(); ++r) {
      const std::shared_ptr<planning::Roadmap>& own = ready_[r] ? ready_[r] : pending_[r];
      if (own) {
        out[r].stats = own->stats();
        if (out[r].state != "ready") out[r].state = "ready";  // a build stopped after it was ready
      }
    }
    return out;
  }
  std::lock_guard lock(mutex_);
  std::vector<Entry> out = entries_;
  for (std::size_t r = 0; r < out.size(); ++r) {
    if (ready_[r]) out[r].stats = ready_[r]->stats();  // queries grow and re-validate it
  }
  return out;
}

void SceneRoadmaps::Wait() const {
  if (origin_) {
    origin_->Wait();
    return;
  }
  std::unique_lock lock(mutex_);
  done_.wait(lock, [&] {
    for (const Entry& e : entries_) {
      if (e.state == "queued" || e.state == "building") return false;
    }
    return true;
  });
}

}  // namespace imap::server
