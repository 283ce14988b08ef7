#pragma once
/// Helpers for the tasks tests: the default scene, loaded once per test binary.

#include <filesystem>
#include <memory>

#include "core/scene/scene_file.h"
#include "core/scene/scene_model.h"

#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wrange-loop-construct"
#include "test_support.h"
#pragma GCC diagnostic pop

namespace imap::tasks::testing {

inline std::shared_ptr<const scene::SceneModel> DefaultScene() {
  static const std::shared_ptr<const scene::SceneModel> scene = [] {
    scene::SceneLoadOptions o;
    o.acm.samples = 3000;
    o.acm.seed = 1;
    o.acm.cache_dir = std::filesystem::temp_directory_path() / "imap-tasks-tests-acm";
    return scene::LoadScene(imap::testing::SourceDir() / "deploy/scenes/default.json",
                            imap::testing::SourceDir() / "deploy/models", o);
  }();
  return scene;
}

}  // namespace imap::tasks::testing
