// The scenes a server keeps (issue 17, defect 15): at most --max-scenes, least recently active
// evicted first, never the active or the start-up scene; an inline scene never replaces one of
// the same name unless asked; a replaced or evicted scene's background roadmap work stops.
#include "server/server_state.h"

#include <gtest/gtest.h>

#include <chrono>
#include <nlohmann/json.hpp>

#include "core/common/check.h"
#include "core/scene/scene_file.h"
#include "server/dispatcher.h"
#include "server/roadmaps.h"
#include "server/worker_pool.h"
// test_support.h trips -Wrange-loop-construct on GCC 12 (as in tests/core/scene/scene_test_util.h).
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wrange-loop-construct"
#include "test_support.h"
#pragma GCC diagnostic pop

namespace imap::server {
namespace {

std::shared_ptr<const LoadedScene> Named(const std::string& name) {
  auto s = std::make_shared<LoadedScene>();
  s->name = name;
  return s;
}

std::vector<std::string> Names(const ServerState& state) {
  std::vector<std::string> out;
  for (const auto& s : state.scenes()) out.push_back(s->name);
  return out;
}

class ServerStateTest : public ::testing::Test {
 protected:
  ServerConfig Config(int max_scenes) {
    ServerConfig c;
    c.max_scenes = max_scenes;
    return c;
  }
  WorkerPool pool_{1, 4};
  Dispatcher dispatcher_;
};

TEST_F(ServerStateTest, KeepsAtMostMaxScenesAndNeverEvictsThePinnedOne) {
  ServerState state(Config(3), pool_, dispatcher_);
  state.AddScene(Named("default"));
  state.PinScene("default");
  for (const char* n : {"a", "b", "c", "d", "e"}) state.AddScene(Named(n));
  EXPECT_EQ(Names(state), (std::vector<std::string>{"default", "d", "e"}));
  EXPECT_EQ(state.scene()->name, "e");
  // Reloading a kept scene makes it the most recently active: "d" is evicted next.
  state.AddScene(Named("d"));
  state.AddScene(Named("f"));
  EXPECT_EQ(Names(state), (std::vector<std::string>{"default", "d", "f"}));
  EXPECT_TRUE(state.HasScene("default"));
  EXPECT_FALSE(state.HasScene("e"));
}

TEST_F(ServerStateTest, MaxScenesFlagIsValidated) {
  ServerConfig c;
  EXPECT_EQ(c.max_scenes, 8);
  c.max_scenes = 1;
  try {
    ValidateConfig(c);
    FAIL() << "accepted --max-scenes 1";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("--max-scenes"), std::string::npos) << e.what();
  }
}

TEST_F(ServerStateTest, ANameClashIsRefusedUnlessReplacing) {
  ServerState state(Config(8), pool_, dispatcher_);
  const auto original = Named("default");
  state.AddScene(original);
  try {
    state.AddScene(Named("default"), ServerState::OnClash::kRefuse, "params.scene.name");
    FAIL() << "replaced";
  } catch (const InvalidArgument& e) {
    EXPECT_NE(std::string(e.what()).find("params.scene.name: a scene named \"default\" is already loaded"),
              std::string::npos)
        << e.what();
  }
  EXPECT_EQ(state.scene(), original);
  EXPECT_EQ(state.scenes().size(), 1u);
  const auto replacement = Named("default");
  state.AddScene(replacement, ServerState::OnClash::kReplace);
  EXPECT_EQ(state.scene(), replacement);
  EXPECT_EQ(state.scenes().size(), 1u);
}

TEST_F(ServerStateTest, AnEvictedScenesRoadmapBuildStops) {
  const auto root = imap::testing::SourceDir() / "deploy" / "models";
  scene::SceneLoadOptions options;
  options.acm.samples = 200;
  options.acm.cache_dir.clear();
  const auto model = scene::LoadSceneFromJson(
      nlohmann::json::parse(R"({"name": "busy", "environment": [{"name": "floor", "box": [6, 6, 0.02]}],
        "robots": [{"name": "jido", "model": "robots/jido.json", "base": [0, 0, 0]}]})"),
      "busy.json", root, options);
  auto busy = std::make_shared<LoadedScene>();
  busy->name = "busy";
  RoadmapConfig rc;
  rc.options.densify.nodes = 100000;  // far more than can be built before the eviction
  busy->roadmaps = std::make_shared<SceneRoadmaps>(model, rc);
  const std::shared_ptr<SceneRoadmaps> roadmaps = busy->roadmaps;
  ServerState state(Config(2), pool_, dispatcher_);
  state.AddScene(Named("default"));
  state.PinScene("default");
  state.AddScene(busy);
  busy.reset();
  const auto t0 = std::chrono::steady_clock::now();
  state.AddScene(Named("next"));  // evicts "busy"
  roadmaps->Wait();
  EXPECT_LT(std::chrono::steady_clock::now() - t0, std::chrono::seconds(10));
  ASSERT_EQ(roadmaps->Status().size(), 1u);
  EXPECT_EQ(roadmaps->Status()[0].state, "stopped");
  EXPECT_EQ(Names(state), (std::vector<std::string>{"default", "next"}));
}

}  // namespace
}  // namespace imap::server
