// protocol/types/world.h and update_scene.h: round trips and the strict checks.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "protocol/params.h"
#include "protocol/types/update_scene.h"
#include "protocol/types/world.h"

namespace imap::protocol {
namespace {

using nlohmann::json;
using ::testing::HasSubstr;

template <typename F>
std::string ErrorOf(F&& f) {
  try {
    f();
  } catch (const ParamError& e) {
    return e.what();
  }
  return "(no error)";
}

World FullWorld() {
  World w;
  w.robots["jido"].configuration = {{"base_x", 1.5}, {"arm_joint1", -0.25}};
  w.objects["glass"].pose.position = {1.0, 2.0, 0.75};
  w.objects["glass"].pose.orientation = {0.0, 0.0, 0.6, 0.8};
  WorldAttachment a;
  a.robot = "jido";
  a.link = "gripper_palm";
  a.X_LO = Pose{{0.0, 0.0, 0.12}, {}};
  w.attached["bottle"] = a;
  w.attached["mug"] = std::nullopt;
  return w;
}

TEST(WorldTypesTest, AWorldRoundTrips) {
  const World w = FullWorld();
  EXPECT_EQ(DecodeWorld(Encode(w), "params.world"), w);
  const json j = Encode(w);
  EXPECT_TRUE(j["attached"]["mug"].is_null());
  EXPECT_EQ(j["attached"]["bottle"]["link"], "gripper_palm");
  EXPECT_EQ(Encode(World{}), json::object());
}

TEST(WorldTypesTest, TheDocumentedExampleDecodes) {
  const World w = DecodeWorld(json::parse(R"({"robots": {"jido": {"configuration": {"base_x": 1.0}}},
      "objects": {"glass": {"pose": {"position": [1, 2, 0.75]}}},
      "attached": {"bottle": {"robot": "jido", "link": "gripper_palm"}}})"), "params.world");
  EXPECT_EQ(w.robots.at("jido").configuration.at("base_x"), 1.0);
  EXPECT_EQ(w.objects.at("glass").pose.position[2], 0.75);
  EXPECT_EQ(w.attached.at("bottle")->robot, "jido");
  EXPECT_FALSE(w.attached.at("bottle")->X_LO.has_value());
}

TEST(WorldTypesTest, BadWorldsAreRefusedNamingTheField) {
  EXPECT_THAT(ErrorOf([] { DecodeWorld(json::parse(R"({"robot": {}})"), "params.world"); }),
              HasSubstr("params.world.robot is not a member of params.world; did you mean robots?"));
  EXPECT_THAT(ErrorOf([] { DecodeWorld(json::parse(R"({"robots": {"jido": {"config": {}}}})"), "params.world"); }),
              HasSubstr("params.world.robots.jido.config is not a member"));
  EXPECT_THAT(ErrorOf([] { DecodeWorld(json::parse(R"({"robots": {"jido": {"configuration": {"a": "1"}}}})"), "params.world"); }),
              HasSubstr("params.world.robots.jido.configuration.a must be"));
  EXPECT_THAT(ErrorOf([] { DecodeWorld(json::parse(R"({"objects": {"glass": {"pose": {"position": [1, 2, 1e9]}}}})"), "params.world"); }),
              HasSubstr("params.world.objects.glass.pose.position"));
  EXPECT_THAT(ErrorOf([] { DecodeWorld(json::parse(R"({"objects": {"glass": {}}})"), "params.world"); }),
              HasSubstr("params.world.objects.glass.pose is required"));
  EXPECT_THAT(ErrorOf([] { DecodeWorld(json::parse(R"({"attached": {"b": {"robot": "jido", "lnk": "x"}}})"), "params.world"); }),
              HasSubstr("did you mean link?"));
  EXPECT_THAT(ErrorOf([] { DecodeWorld(json::parse(R"({"attached": {"b": 3}})"), "params.world"); }),
              HasSubstr("params.world.attached.b must be an object"));
  EXPECT_THAT(ErrorOf([] { DecodeWorld(json::parse("[]"), "params.world"); }), HasSubstr("params.world must be an object"));
}

TEST(UpdateSceneTypesTest, EveryEditRoundTrips) {
  UpdateSceneRequest r;
  r.if_version = 7;
  SceneEdit add;
  add.op = SceneEdit::Op::kAddObject;
  add.name = "cup";
  add.object = ObjectSpec{};
  add.object->kind = ObjectSpec::Kind::kShape;
  add.object->shape = "mug";
  add.pose = Pose{{1.0, 2.0, 0.75}, {}};
  r.edits.push_back(add);
  SceneEdit still = add;
  still.movable = false;
  r.edits.push_back(still);
  SceneEdit move;
  move.op = SceneEdit::Op::kMoveObject;
  move.name = "cup";
  move.pose = Pose{{1.5, 2.0, 0.75}, {}};
  r.edits.push_back(move);
  SceneEdit q;
  q.op = SceneEdit::Op::kSetConfiguration;
  q.robot = "jido";
  q.configuration = {{"base_x", 2.0}};
  r.edits.push_back(q);
  SceneEdit at;
  at.op = SceneEdit::Op::kAttach;
  at.object_name = "cup";
  at.robot = "jido";
  at.link = "gripper_palm";
  at.X_LO = Pose{};
  r.edits.push_back(at);
  SceneEdit de;
  de.op = SceneEdit::Op::kDetach;
  de.object_name = "cup";
  de.pose = Pose{{0.0, 0.0, 1.0}, {}};
  r.edits.push_back(de);
  SceneEdit top;
  top.op = SceneEdit::Op::kAddSupport;
  top.name = "shelf";
  top.top_of = "cabinet";
  r.edits.push_back(top);
  SceneEdit poly = top;
  poly.top_of.reset();
  poly.polygon = {{0, 0}, {1, 0}, {1, 1}};
  poly.height = 0.5;
  poly.body = "cabinet";
  r.edits.push_back(poly);
  SceneEdit box = top;
  box.top_of.reset();
  box.box = Vec3{0.4, 0.4, 0.5};
  box.pose = Pose{{2.0, 1.0, 0.25}, {}};
  r.edits.push_back(box);
  SceneEdit obstacle;
  obstacle.op = SceneEdit::Op::kAddObstacle;
  obstacle.name = "crate";
  obstacle.movable = false;
  obstacle.object = add.object;
  r.edits.push_back(obstacle);
  for (SceneEdit::Op op : {SceneEdit::Op::kRemoveObject, SceneEdit::Op::kRemoveSupport, SceneEdit::Op::kRemoveObstacle}) {
    SceneEdit rm;
    rm.op = op;
    rm.name = "x";
    r.edits.push_back(rm);
  }
  SceneEdit world;
  world.op = SceneEdit::Op::kSetWorld;
  world.world = FullWorld();
  r.edits.push_back(world);
  EXPECT_EQ(r.edits.size(), 14u);
  EXPECT_EQ(DecodeUpdateSceneRequest(Encode(r)), r);

  UpdateSceneResult res{"default", 8, {{"object_floating", "cup floats 12.0 mm above support 'table'"}}, true};
  EXPECT_EQ(DecodeUpdateSceneResult(Encode(res)), res);
  EXPECT_EQ(DecodeUnloadSceneRequest(Encode(UnloadSceneRequest{"kitchen"})).name, "kitchen");
  const UnloadSceneResult u{"kitchen", std::nullopt};
  EXPECT_EQ(DecodeUnloadSceneResult(Encode(u)), u);
  EXPECT_TRUE(Encode(u)["active"].is_null());
}

TEST(UpdateSceneTypesTest, BadEditsAreRefusedNamingTheEdit) {
  auto err = [](const char* text) { return ErrorOf([&] { DecodeUpdateSceneRequest(json::parse(text)); }); };
  EXPECT_THAT(err(R"({"edit": []})"), HasSubstr("params.edit is not a parameter of UpdateScene; did you mean edits?"));
  EXPECT_THAT(err(R"({})"), HasSubstr("params.edits is required"));
  EXPECT_THAT(err(R"({"edits": {}})"), HasSubstr("params.edits must be an array"));
  EXPECT_THAT(err(R"({"edits": [{"op": "move_objct", "name": "a"}]})"),
              HasSubstr("params.edits[0].op \"move_objct\" is not an edit; did you mean move_object?"));
  EXPECT_THAT(err(R"({"edits": [{"op": "frobnicate"}]})"), HasSubstr("(known: add_object, remove_object"));
  EXPECT_THAT(err(R"({"edits": [{"name": "a"}]})"), HasSubstr("params.edits[0].op is required"));
  EXPECT_THAT(err(R"({"edits": [{"op": "move_object", "name": "a"}]})"), HasSubstr("params.edits[0].pose is required"));
  EXPECT_THAT(err(R"({"edits": [{"op": "move_object", "name": "a", "pose": {}, "robot": "x"}]})"),
              HasSubstr("params.edits[0].robot is not a member of params.edits[0] (move_object)"));
  EXPECT_THAT(err(R"({"edits": [{"op": "add_support", "name": "s"}]})"), HasSubstr("exactly one of \"top_of\""));
  EXPECT_THAT(err(R"({"edits": [{"op": "add_support", "name": "s", "polygon": [[0, 0], [1, 0]], "height": 1}]})"),
              HasSubstr("params.edits[0].polygon must be an array of 3 to 1024"));
  EXPECT_THAT(err(R"({"edits": [{"op": "add_support", "name": "s", "box": [0.4, 0, 0.5]}]})"),
              HasSubstr("params.edits[0].box must be [sx, sy, sz]"));
  EXPECT_THAT(err(R"({"edits": [{"op": "add_object", "name": "c", "object": {"shape": "mug"}, "movable": 1}]})"),
              HasSubstr("params.edits[0].movable must be"));
  EXPECT_THAT(err(R"({"edits": [], "if_version": -1})"), HasSubstr("params.if_version"));
  EXPECT_THAT(err(R"({"edits": [], "if_version": 1.5})"), HasSubstr("params.if_version"));
  EXPECT_THAT(ErrorOf([] { DecodeUnloadSceneRequest(json::parse(R"({"nam": "x"})")); }),
              HasSubstr("did you mean name?"));
}

}  // namespace
}  // namespace imap::protocol
