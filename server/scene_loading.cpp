#include "server/scene_loading.h"

#include <spdlog/spdlog.h>

#include <chrono>
#include <set>

#include "core/scene/collision_checker.h"
#include "core/scene/scene_file.h"
#include "core/scene/scene_model.h"
#include "core/scene/self_collision.h"
#include "core/scene/world_checks.h"
#include "core/tasks/exchange_cache.h"
#include "server/cache_health.h"
#include "server/roadmaps.h"

namespace imap::server {

namespace {

scene::SceneLoadOptions Options(const ServerConfig& config) {
  scene::SceneLoadOptions options;  // self-collision cache: scene::DefaultCacheDir()
  if (!config.cache_dir.empty()) options.acm.cache_dir = config.cache_dir / "acm";
  return options;
}

}  // namespace

RoadmapConfig MakeRoadmapConfig(const ServerState& state) {
  const ServerConfig& config = state.config();
  RoadmapConfig r;
  r.enabled = config.roadmap != "none";
  r.options.kind = config.roadmap == "prm" ? planning::RoadmapKind::kPrm : planning::RoadmapKind::kVisibilityPrm;
  if (!config.cache_dir.empty()) r.cache_dir = config.cache_dir / "roadmaps";
  r.cache_health = state.shared_cache_health();
  r.builds = state.roadmap_builds();
  return r;
}

namespace {

/// Logs what the self-collision cache said for each robot model of `model` and records
/// failed writes in the cache health.
void ReportAcmCache(const scene::SceneModel& model, const ServerState& state) {
  const std::filesystem::path dir = Options(state.config()).acm.cache_dir;
  std::set<const scene::RobotCollisionModel*> seen;
  for (const auto& r : model.robots()) {
    if (!r.collision || !seen.insert(r.collision.get()).second) continue;
    if (!r.collision->cache_warning.empty()) spdlog::warn("robot '{}': {}", r.name, r.collision->cache_warning);
    if (!r.collision->srdf_disagreement.empty())
      spdlog::info("robot '{}': self-collision matrix vs SRDF: {}", r.name, r.collision->srdf_disagreement);
    if (!r.collision->cache_write_error.empty()) state.cache_health().Failed(dir, r.collision->cache_write_error);
  }
}

std::shared_ptr<const LoadedScene> Summarize(std::shared_ptr<const scene::SceneModel> model, std::string source,
                                             const ServerState& state) {
  ReportAcmCache(*model, state);
  auto out = std::make_shared<LoadedScene>();
  out->name = model->name();
  out->source = std::move(source);
  for (const auto& r : model->robots()) out->robots.push_back(r.name);
  for (const auto& o : model->objects()) out->objects.push_back(o.name);
  for (const auto& s : model->supports()) out->supports.push_back(s.name);
  out->roadmaps = std::make_shared<SceneRoadmaps>(model, MakeRoadmapConfig(state));
  out->exchanges = std::make_shared<tasks::ExchangeCache>();
  out->version = state.NextVersion(out->name);
  out->world = std::make_shared<const scene::SceneState>(*model);
  out->model = std::move(model);
  return out;
}

}  // namespace

std::shared_ptr<const LoadedScene> LoadSceneFile(const std::filesystem::path& file, const ServerState& state) {
  return Summarize(scene::LoadScene(file, state.config().models_root, Options(state.config())), file.string(), state);
}

std::shared_ptr<const LoadedScene> LoadSceneDocument(const nlohmann::json& doc, const std::string& source,
                                                     const ServerState& state) {
  return Summarize(scene::LoadSceneFromJson(doc, source, state.config().models_root, Options(state.config())), source,
                   state);
}

void CheckCacheFolders(ServerState& state) {
  const ServerConfig& config = state.config();
  const std::filesystem::path acm = Options(config).acm.cache_dir;
  if (!acm.empty()) state.cache_health().Probe(acm);
  if (!config.cache_dir.empty() && config.roadmap != "none") state.cache_health().Probe(MakeRoadmapConfig(state).cache_dir);
}

void LoadStartupScene(ServerState& state) {
  CheckCacheFolders(state);
  const ServerConfig& config = state.config();
  std::filesystem::path file = config.scene;
  if (file.empty()) {
    if (config.empty_scene || !std::filesystem::is_regular_file(DefaultScenePath())) {
      spdlog::info("serving with an empty scene{}", config.empty_scene ? " (--empty-scene)" : " (no default scene found)");
      return;
    }
    file = DefaultScenePath();
  }
  const auto t0 = std::chrono::steady_clock::now();
  auto loaded = LoadSceneFile(file, state);
  spdlog::info("scene '{}' loaded from {} in {:.0f} ms: {} robots, {} objects, {} supports", loaded->name,
               file.string(),
               std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count(),
               loaded->robots.size(), loaded->objects.size(), loaded->supports.size());
  for (const scene::WorldWarning& w : scene::CheckWorld(*loaded->model, *loaded->world))
    spdlog::warn("scene '{}': {}: {}", loaded->name, w.kind, w.message);
  state.PinScene(loaded->name);
  state.AddScene(std::move(loaded));
}

}  // namespace imap::server
