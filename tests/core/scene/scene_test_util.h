#pragma once
/// Helpers for the scene tests: the default scene (loaded once per test binary) and small
/// scenes built from JSON text.

#include <filesystem>
#include <memory>
#include <nlohmann/json.hpp>

#include "core/scene/collision_checker.h"
#include "core/scene/scene_file.h"

// test_support.h trips -Wrange-loop-construct on GCC 12 (reported to the lead).
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wrange-loop-construct"
#include "test_support.h"
#pragma GCC diagnostic pop

namespace imap::scene::testing {

inline std::filesystem::path ModelsRoot() { return imap::testing::SourceDir() / "deploy" / "models"; }
inline std::filesystem::path ScenesDir() { return imap::testing::SourceDir() / "deploy" / "scenes"; }

/// Load options for tests: fewer samples, a cache folder private to the test binary.
inline SceneLoadOptions TestOptions(int samples = 3000) {
  SceneLoadOptions o;
  o.acm.samples = samples;
  o.acm.seed = 1;
  o.acm.cache_dir = std::filesystem::temp_directory_path() / "imap-scene-tests-acm";
  return o;
}

inline std::shared_ptr<const SceneModel> DefaultScene() {
  static const std::shared_ptr<const SceneModel> scene =
      LoadScene(ScenesDir() / "default.json", ModelsRoot(), TestOptions());
  return scene;
}

inline std::shared_ptr<const SceneModel> SceneFromText(const std::string& text) {
  return LoadSceneFromJson(nlohmann::json::parse(text), "test.json", ModelsRoot(), TestOptions());
}

}  // namespace imap::scene::testing
