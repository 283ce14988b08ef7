#include "server/scene_loading.h"

#include <spdlog/spdlog.h>

#include <stdexcept>

#include "server/server_state.h"

namespace imap::server {

void LoadStartupScene(ServerState& state) {
  const ServerConfig& config = state.config();
  if (!config.scene.empty())
    throw std::runtime_error("--scene " + config.scene.string() +
                             ": this build has no scene loader yet (core/scene); run without --scene");
  spdlog::info("no scene loader in this build: serving with an empty scene (default scene {} not loaded)",
               DefaultScenePath().string());
}

}  // namespace imap::server
