#include "core/scene/scene_file.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "core/common/check.h"
#include "scene_test_util.h"

namespace imap::scene {
namespace {

using ::testing::HasSubstr;
using ::testing::ThrowsMessage;
using testing::DefaultScene;
using testing::SceneFromText;

TEST(SceneFileTest, DefaultSceneHasTheDocumentedNames) {
  const auto scene = DefaultScene();
  EXPECT_EQ(scene->name(), "default");
  for (const char* r : {"jido", "jido2", "human"}) EXPECT_TRUE(scene->FindRobot(r).has_value()) << r;
  for (const char* o : {"mug", "bottle", "glass", "banana", "bowl", "book", "box"}) {
    EXPECT_TRUE(scene->FindObject(o).has_value()) << o;
  }
  for (const char* s : {"living_table", "kitchen_table", "shelf_upper", "shelf_lower", "counter"}) {
    EXPECT_TRUE(scene->FindSupport(s).has_value()) << s;
  }
  EXPECT_EQ(scene->robots()[static_cast<std::size_t>(scene->GetRobot("jido2"))].model().name(), "jido2");
  EXPECT_EQ(scene->robots()[static_cast<std::size_t>(scene->GetRobot("human"))].model().description().base.type,
            robot::BaseType::kHolonomic);
}

TEST(SceneFileTest, SupportsComeFromTheFurnitureTops) {
  const auto scene = DefaultScene();
  const Support& table = scene->supports()[static_cast<std::size_t>(*scene->FindSupport("living_table"))];
  EXPECT_NEAR(table.height, 0.75, 1e-12);  // top slab centred at 0.73, 0.04 thick
  EXPECT_TRUE(table.Contains({1.5, 2.0}));
  EXPECT_TRUE(table.Contains({2.1, 2.4}));  // corner
  EXPECT_FALSE(table.Contains({2.11, 2.0}));
  const Support& counter = scene->supports()[static_cast<std::size_t>(*scene->FindSupport("counter"))];
  EXPECT_NEAR(counter.height, 0.9, 1e-12);
  EXPECT_NEAR(scene->supports()[static_cast<std::size_t>(*scene->FindSupport("shelf_upper"))].height, 1.2, 0);
}

TEST(SceneFileTest, ObjectsRestOnTheirSupports) {
  const auto scene = DefaultScene();
  const std::vector<std::pair<std::string, double>> expected = {
      {"mug", 0.75}, {"glass", 0.75}, {"bottle", 1.2}, {"book", 0.8}, {"bowl", 0.75}, {"box", 0.9}};
  for (const auto& [name, height] : expected) {
    const Body& b = scene->objects()[static_cast<std::size_t>(scene->GetObject(name))];
    double min_z = std::numeric_limits<double>::infinity();
    for (const Eigen::Vector3d& v : b.mesh->vertices) min_z = std::min(min_z, (b.X_WB * v).z());
    EXPECT_NEAR(min_z, height, 1e-9) << name;
  }
  // The upright book is 0.23 m tall: its top is 1.03 m, below the upper board (1.18 m).
  const Body& book = scene->objects()[static_cast<std::size_t>(scene->GetObject("book"))];
  EXPECT_NEAR(book.X_WB.translation().z(), 0.8 + 0.115, 1e-12);
}

TEST(SceneFileTest, NothingCollidesAtStart) {
  const auto scene = DefaultScene();
  SceneState state(*scene);
  CollisionData data(*scene);
  for (int r = 0; r < static_cast<int>(scene->robots().size()); ++r) {
    const auto pairs = FindCollisions(*scene, state, r, state.q[static_cast<std::size_t>(r)], data);
    EXPECT_TRUE(pairs.empty()) << scene->robots()[static_cast<std::size_t>(r)].name << ": " << pairs[0].a << " - "
                               << pairs[0].b;
    EXPECT_FALSE(IsInCollision(*scene, state, r, state.q[static_cast<std::size_t>(r)], data));
    EXPECT_GT(CalcClearance(*scene, state, r, state.q[static_cast<std::size_t>(r)], data).distance, 0.0);  // human 1 mm above the floor
  }
  // Objects touch only the body they stand on (the banana lies in the bowl without touching it).
  const std::map<std::string, std::string> support_body = {{"mug", "living_table"}, {"glass", "living_table"},
                                                           {"bottle", "shelf"},        {"book", "shelf"},
                                                           {"bowl", "kitchen_table"}, {"box", "counter"},
                                                           {"banana", ""}};
  for (const auto& [name, body] : support_body) {
    const int o = scene->GetObject(name);
    const int ignore = body.empty() ? -1 : *scene->FindEnvironmentBody(body);
    EXPECT_FALSE(IsObjectInCollision(*scene, state, o, state.X_WO[static_cast<std::size_t>(o)], data, ignore)) << name;
  }
}

TEST(SceneFileTest, ThesisScenariosAreExpressible) {
  // Glass from the living-room table to the kitchen table; bottle from the upper board to the lower.
  const auto scene = DefaultScene();
  SceneState state(*scene);
  CollisionData data(*scene);
  const Place& kitchen = scene->places()[static_cast<std::size_t>(*scene->FindPlace("kitchen_table_free"))];
  const Place& lower = scene->places()[static_cast<std::size_t>(*scene->FindPlace("shelf_lower_free"))];
  EXPECT_EQ(kitchen.support, "kitchen_table");
  EXPECT_NEAR(kitchen.X_WP.translation().z(), 0.75, 1e-12);
  const int glass = scene->GetObject("glass");
  const int bottle = scene->GetObject("bottle");
  Eigen::Isometry3d X = kitchen.X_WP;
  EXPECT_FALSE(IsObjectInCollision(*scene, state, glass, X, data, *scene->FindEnvironmentBody("kitchen_table")));
  X = lower.X_WP;
  EXPECT_FALSE(IsObjectInCollision(*scene, state, bottle, X, data, *scene->FindEnvironmentBody("shelf")));
  // Dropped into the bowl, the glass collides with it.
  EXPECT_TRUE(IsObjectInCollision(*scene, state, glass, state.X_WO[static_cast<std::size_t>(scene->GetObject("bowl"))],
                                  data, *scene->FindEnvironmentBody("kitchen_table")));
}

TEST(SceneFileTest, ErrorsNameTheField) {
  EXPECT_THAT([] { SceneFromText(R"({"objects": [{"name": "a", "box": [0.1, 0.1, 0.1], "on": "tabel", "xy": [0, 0]}]})"); },
              ThrowsMessage<InvalidArgument>(HasSubstr("test.json: objects[0].on names no support 'tabel'")));
  EXPECT_THAT([] { SceneFromText(R"({"objects": [{"name": "a", "procedural": "teapot"}]})"); },
              ThrowsMessage<InvalidArgument>(HasSubstr("objects[0].procedural 'teapot' is not one of")));
  EXPECT_THAT([] { SceneFromText(R"({"objects": [{"name": "a", "procedural": "mug", "params": {"radios": 1}}]})"); },
              ThrowsMessage<InvalidArgument>(HasSubstr("objects[0].params has unknown parameter 'radios'")));
  EXPECT_THAT([] { SceneFromText(R"({"environment": [{"name": "a", "box": [0.1, -1, 0.1]}]})"); },
              ThrowsMessage<InvalidArgument>(HasSubstr("environment[0].box sizes must be > 0")));
  EXPECT_THAT([] { SceneFromText(R"({"environment": [{"name": "a"}]})"); },
              ThrowsMessage<InvalidArgument>(HasSubstr("environment[0] must have exactly one of box")));
  EXPECT_THAT(
      [] {
        SceneFromText(R"({"supports": [{"name": "s", "height": 1, "polygon": [[0,0],[1,0],[1,1]]}],
                          "objects": [{"name": "a", "sphere": 0.1, "on": "s", "xy": [0.9, 0.5]}, {"name": "b", "sphere": 0.1, "on": "s", "xy": [0.1, 0.5]}]})");
      },
      ThrowsMessage<InvalidArgument>(HasSubstr("objects[1].xy (0.1, 0.5) is outside support 's'")));
  EXPECT_THAT([] { SceneFromText(R"({"robots": [{"name": "j", "model": "robots/jido.json", "configuration": {"elbow": 1}}]})"); },
              ThrowsMessage<InvalidArgument>(HasSubstr("robots[0].configuration names no configuration entry 'elbow'")));
  EXPECT_THAT([] { SceneFromText(R"({"robots": [{"name": "j", "model": "robots/jido.json", "configuration": {"arm_joint2": 3}}]})"); },
              ThrowsMessage<InvalidArgument>(HasSubstr("'arm_joint2' = 3 is outside")));
  EXPECT_THAT([] { SceneFromText(R"({"objects": [{"name": "a", "box": [1,1,1]}, {"name": "a", "box": [1,1,1]}]})"); },
              ThrowsMessage<InvalidArgument>(HasSubstr("duplicate object name 'a'")));
  EXPECT_THAT([] { SceneFromText(R"({"objects": [{"name": "a", "mesh": "objects/none.obj"}]})"); },
              ThrowsMessage<IoError>(HasSubstr("test.json: objects[0].mesh")));
  EXPECT_THAT([] { SceneFromText(R"({"robots": [{"name": "r", "model": "robots/nobody.json"}]})"); },
              ThrowsMessage<IoError>(HasSubstr("test.json: robots[0].model")));
  EXPECT_THAT([] { LoadScene("/nonexistent/scene.json", testing::ModelsRoot()); },
              ThrowsMessage<IoError>(HasSubstr("/nonexistent/scene.json")));
}

TEST(SceneFileTest, MeshObjectsLoadFromTheModelsRoot) {
  IMAP_REQUIRE_SHARED_DATA(data);
  const auto scene = LoadSceneFromJson(
      nlohmann::json::parse(R"({"objects": [{"name": "bunny", "mesh": "objects/stanford_bunny/bunny.off"}]})"),
      "mesh.json", data, testing::TestOptions());
  const Body& b = scene->objects()[0];
  EXPECT_EQ(b.mesh->num_triangles(), 6966);  // SOURCES.md
  EXPECT_THAT(b.source, HasSubstr("mesh objects/stanford_bunny/bunny.off"));
}

}  // namespace
}  // namespace imap::scene
