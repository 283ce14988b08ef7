#include "server/server_state.h"

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <algorithm>

#include "core/common/check.h"
#include "server/roadmaps.h"

namespace imap::server {

bool ServerState::HasScene(const std::string& name) const {
  std::lock_guard lock(mutex_);
  return std::any_of(scenes_.begin(), scenes_.end(), [&](const auto& s) { return s->name == name; });
}

void ServerState::PinScene(const std::string& name) {
  std::lock_guard lock(mutex_);
  pinned_ = name;
}

void ServerState::AddScene(std::shared_ptr<const LoadedScene> scene, OnClash on_clash, const std::string& field) {
  IMAP_CHECK_ARG(scene != nullptr, "ServerState::AddScene: scene is null");
  std::vector<std::shared_ptr<const LoadedScene>> dropped;
  {
    std::lock_guard lock(mutex_);
    const auto same = std::find_if(scenes_.begin(), scenes_.end(), [&](const auto& s) { return s->name == scene->name; });
    if (same != scenes_.end()) {
      IMAP_CHECK_ARG(on_clash == OnClash::kReplace,
                     fmt::format("{}: a scene named \"{}\" is already loaded; send \"replace\": true to replace it",
                                 field, scene->name));
      dropped.push_back(*same);
      scenes_.erase(same);
    }
    scenes_.push_back(scene);
    active_ = scene;
    const std::size_t limit = static_cast<std::size_t>(std::max(1, config_.max_scenes));
    for (auto it = scenes_.begin(); scenes_.size() > limit && it != scenes_.end();) {
      if (*it == active_ || (*it)->name == pinned_) {
        ++it;
        continue;
      }
      dropped.push_back(*it);
      it = scenes_.erase(it);
    }
  }
  for (const auto& s : dropped) {
    if (s->roadmaps) s->roadmaps->Stop();
    spdlog::info("scene '{}' {}; its background work is stopped", s->name,
                 s->name == scene->name ? "replaced" : fmt::format("evicted (--max-scenes {})", config_.max_scenes));
  }
}

std::uint64_t ServerState::NextVersion(const std::string& name) const {
  std::lock_guard lock(mutex_);
  for (const auto& s : scenes_)
    if (s->name == name) return s->version + 1;
  return 1;
}

bool ServerState::ReplaceScene(const std::shared_ptr<const LoadedScene>& current, std::shared_ptr<const LoadedScene> next,
                               bool stop_previous) {
  IMAP_CHECK_ARG(current != nullptr && next != nullptr && current->name == next->name,
                 "ServerState::ReplaceScene: an edit keeps the scene's name");
  {
    std::lock_guard lock(mutex_);
    const auto it = std::find(scenes_.begin(), scenes_.end(), current);
    if (it == scenes_.end()) return false;
    *it = next;
    if (active_ == current) active_ = next;
  }
  if (stop_previous && current->roadmaps) current->roadmaps->Stop();
  return true;
}

std::optional<std::shared_ptr<const LoadedScene>> ServerState::RemoveScene(const std::string& name) {
  std::shared_ptr<const LoadedScene> removed, active;
  {
    std::lock_guard lock(mutex_);
    const auto it = std::find_if(scenes_.begin(), scenes_.end(), [&](const auto& s) { return s->name == name; });
    if (it == scenes_.end()) return std::nullopt;
    removed = *it;
    scenes_.erase(it);
    if (active_ == removed) active_ = scenes_.empty() ? nullptr : scenes_.back();
    if (pinned_ == name) pinned_.clear();
    active = active_;
  }
  if (removed->roadmaps) removed->roadmaps->Stop();
  spdlog::info("scene '{}' unloaded; its background work is stopped", name);
  return active;
}

}  // namespace imap::server
