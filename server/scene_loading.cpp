#include "server/scene_loading.h"

#include <spdlog/spdlog.h>

#include <chrono>

#include "core/scene/scene_file.h"
#include "core/scene/scene_model.h"
#include "core/tasks/exchange_cache.h"
#include "server/roadmaps.h"

namespace imap::server {

namespace {

scene::SceneLoadOptions Options(const ServerConfig& config) {
  scene::SceneLoadOptions options;  // self-collision cache: scene::DefaultCacheDir()
  if (!config.cache_dir.empty()) options.acm.cache_dir = config.cache_dir / "acm";
  return options;
}

RoadmapConfig Roadmaps(const ServerConfig& config) {
  RoadmapConfig r;
  r.enabled = config.roadmap != "none";
  r.options.kind = config.roadmap == "prm" ? planning::RoadmapKind::kPrm : planning::RoadmapKind::kVisibilityPrm;
  if (!config.cache_dir.empty()) r.cache_dir = config.cache_dir / "roadmaps";
  return r;
}

std::shared_ptr<const LoadedScene> Summarize(std::shared_ptr<const scene::SceneModel> model, std::string source,
                                             const ServerConfig& config) {
  auto out = std::make_shared<LoadedScene>();
  out->name = model->name();
  out->source = std::move(source);
  for (const auto& r : model->robots()) out->robots.push_back(r.name);
  for (const auto& o : model->objects()) out->objects.push_back(o.name);
  for (const auto& s : model->supports()) out->supports.push_back(s.name);
  out->roadmaps = std::make_shared<SceneRoadmaps>(model, Roadmaps(config));
  out->exchanges = std::make_shared<tasks::ExchangeCache>();
  out->model = std::move(model);
  return out;
}

}  // namespace

std::shared_ptr<const LoadedScene> LoadSceneFile(const std::filesystem::path& file, const ServerConfig& config) {
  return Summarize(scene::LoadScene(file, config.models_root, Options(config)), file.string(), config);
}

std::shared_ptr<const LoadedScene> LoadSceneDocument(const nlohmann::json& doc, const std::string& source,
                                                     const ServerConfig& config) {
  return Summarize(scene::LoadSceneFromJson(doc, source, config.models_root, Options(config)), source, config);
}

void LoadStartupScene(ServerState& state) {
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
  auto loaded = LoadSceneFile(file, config);
  spdlog::info("scene '{}' loaded from {} in {:.0f} ms: {} robots, {} objects, {} supports", loaded->name,
               file.string(),
               std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count(),
               loaded->robots.size(), loaded->objects.size(), loaded->supports.size());
  state.AddScene(std::move(loaded));
}

}  // namespace imap::server
