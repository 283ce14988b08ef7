// End to end through the client library: every offered method, and the ones not offered.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>

#include "clients/client.h"
#include "protocol/base64.h"
#include "protocol/error_codes.h"
#include "protocol/types/grasp_plan.h"
#include "protocol/types/hand_over.h"
#include "protocol/types/load_scene.h"
#include "protocol/types/pick_place.h"
#include "protocol/types/plan_path.h"
#include "tests/e2e/imapd_fixture.h"

namespace imap::e2e {
namespace {

namespace pc = imap::protocol;

class MethodsTest : public ImapdSuite<MethodsTest> {
 protected:
  static void SetUpTestSuite() {
    models_ = new TempDir();
    std::filesystem::create_directories(models_->path() / "objects");
    // A unit right tetrahedron (volume 1/6) as ASCII STL, outward normals.
    std::ofstream(models_->path() / "objects" / "tet.stl") << R"(solid t
facet normal 0 0 -1
outer loop
vertex 0 0 0
vertex 0 1 0
vertex 1 0 0
endloop
endfacet
facet normal 0 -1 0
outer loop
vertex 0 0 0
vertex 1 0 0
vertex 0 0 1
endloop
endfacet
facet normal -1 0 0
outer loop
vertex 0 0 0
vertex 0 0 1
vertex 0 1 0
endloop
endfacet
facet normal 1 1 1
outer loop
vertex 1 0 0
vertex 0 1 0
vertex 0 0 1
endloop
endfacet
endsolid t
)";
    std::filesystem::create_symlink("/etc", models_->path() / "escape");
    // The default scene's assets live in deploy/models: a custom models root has none.
    StartImapd({"--workers", "2", "--empty-scene", "--models-root", models_->path().string()});
  }
  static void TearDownTestSuite() {
    StopImapd();
    delete models_;
  }
  static Client Connect() { return ImapdSuite::Connect(std::chrono::seconds(60)); }
  /// The error code of `method(params)` (0 when it succeeds); the message in last_message_.
  static int ErrorCode(Client& c, const std::string& method, const Json& params) {
    return e2e::ErrorCode(c, method, params, &last_message_);
  }

  static inline TempDir* models_ = nullptr;
  static inline std::string last_message_;
};

TEST_F(MethodsTest, StatusReportsVersionProtocolAndEmptyScene) {
  Client c = Connect();
  const pc::StatusResult s = c.status();
  EXPECT_EQ(s.protocol, "imap/1");
  EXPECT_EQ(s.version, "0.1.0");
  EXPECT_EQ(s.workers, 2);
  EXPECT_GE(s.uptime_s, 0.0);
  EXPECT_FALSE(s.scene.name);
  EXPECT_TRUE(s.scene.robots.empty());
  EXPECT_TRUE(s.roadmaps.empty());
  EXPECT_EQ(s.queue.limit, 1024);
  EXPECT_EQ(s.methods, (std::vector<std::string>{"Cancel", "Decompose", "GraspPlan", "HandOver", "Inspect", "LoadScene", "PickPlace",
                                                  "PlanPath", "Scenes", "Status", "UnloadScene", "UpdateScene"}));
}

TEST_F(MethodsTest, MethodsWithoutACapabilityAreNotFound) {
  Client c = Connect();
  for (const char* m : {"status", "Pick", "pickplace"}) {
    EXPECT_EQ(ErrorCode(c, m, Json::object()), pc::kMethodNotFound) << m;
    EXPECT_NE(last_message_.find(m), std::string::npos);
  }
}

TEST_F(MethodsTest, InspectBoxWithPoseGivesWorldFrameMassProperties) {
  Client c = Connect();
  pc::ObjectSpec box;
  box.kind = pc::ObjectSpec::Kind::kShape;
  box.shape = "box";
  box.shape_params = {{"sx", 1.0}, {"sy", 2.0}, {"sz", 3.0}};
  pc::Pose pose;
  pose.position = {1.0, -2.0, 0.5};
  const double h = std::sqrt(0.5);
  pose.orientation = {0.0, 0.0, h, h};  // 90 degrees about z: x <- -y
  box.pose = pose;
  const pc::InspectResult r = c.inspect(box, /*density=*/2.0);
  EXPECT_TRUE(r.closed);
  EXPECT_TRUE(r.oriented);
  EXPECT_EQ(r.components, 1);
  EXPECT_EQ(r.genus, 0);
  EXPECT_EQ(r.triangles, 12);
  EXPECT_EQ(r.vertices, 8);
  ASSERT_TRUE(r.volume && r.center_of_mass && r.inertia && r.principal_moments);
  EXPECT_NEAR(*r.volume, 6.0, 1e-12);
  ASSERT_TRUE(r.mass);
  EXPECT_NEAR(*r.mass, 12.0, 1e-12);
  EXPECT_NEAR((*r.center_of_mass)[0], 1.0, 1e-12);
  EXPECT_NEAR((*r.center_of_mass)[1], -2.0, 1e-12);
  EXPECT_NEAR((*r.center_of_mass)[2], 0.5, 1e-12);
  // Box inertia m/12 (b^2 + c^2): body Ixx = 13, Iyy = 10, Izz = 5; rotated 90 deg about z
  // the world x axis is the body y axis.
  EXPECT_NEAR((*r.inertia)[0][0], 10.0, 1e-9);
  EXPECT_NEAR((*r.inertia)[1][1], 13.0, 1e-9);
  EXPECT_NEAR((*r.inertia)[2][2], 5.0, 1e-9);
  EXPECT_NEAR((*r.inertia)[0][1], 0.0, 1e-9);
  EXPECT_NEAR((*r.principal_moments)[0], 5.0, 1e-9);
  EXPECT_NEAR((*r.principal_moments)[2], 13.0, 1e-9);
  // Rotated bbox: x extent 2 (was y), y extent 1.
  EXPECT_NEAR(r.bbox.max[0] - r.bbox.min[0], 2.0, 1e-12);
  EXPECT_NEAR(r.bbox.max[1] - r.bbox.min[1], 1.0, 1e-12);
  EXPECT_NEAR(r.hull_volume, 6.0, 1e-9);
  EXPECT_TRUE(r.issues.empty());
  EXPECT_TRUE(r.principal_axes);
  EXPECT_GE(r.stats.elapsed_ms, 0.0);
}

TEST_F(MethodsTest, InspectFileUnderTheModelsRootWithScale) {
  Client c = Connect();
  const Json r = c.call("Inspect", Json::parse(R"({"object":{"file":"objects/tet.stl","scale":2}})"));
  EXPECT_TRUE(r["closed"].get<bool>());
  EXPECT_EQ(r["triangles"], 4);
  EXPECT_NEAR(r["volume"].get<double>(), 8.0 / 6.0, 1e-12);
  EXPECT_NEAR(r["center_of_mass"][0].get<double>(), 0.5, 1e-12);  // 2 * 1/4
  EXPECT_NEAR(r["hull_volume"].get<double>(), 8.0 / 6.0, 1e-12);
}

TEST_F(MethodsTest, InspectInlineMeshAndBase64Data) {
  Client c = Connect();
  const Json mesh = Json::parse(R"({"vertices":[[0,0,0],[1,0,0],[0,1,0],[0,0,1]],
      "triangles":[[0,2,1],[0,1,3],[0,3,2],[1,2,3]]})");
  const Json r = c.call("Inspect", Json{{"object", {{"mesh", mesh}}}});
  EXPECT_NEAR(r["volume"].get<double>(), 1.0 / 6.0, 1e-12);
  const std::string obj = "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nf 1 3 2\nf 1 2 4\nf 1 4 3\nf 2 3 4\n";
  const Json d = c.call("Inspect", Json{{"object", {{"data", pc::EncodeBase64(obj)}, {"format", "obj"}}}});
  EXPECT_NEAR(d["volume"].get<double>(), 1.0 / 6.0, 1e-12);
  EXPECT_EQ(d["genus"], 0);
}

TEST_F(MethodsTest, InspectOpenMeshReportsIssuesInsteadOfMass) {
  Client c = Connect();
  const Json r = c.call("Inspect", Json::parse(R"({"object":{"mesh":{"vertices":[[0,0,0],[1,0,0],[0,1,0]],"triangles":[[0,1,2]]}}})"));
  EXPECT_FALSE(r["closed"].get<bool>());
  EXPECT_TRUE(r["volume"].is_null());
  EXPECT_TRUE(r["genus"].is_null());
  EXPECT_GE(r["issues"].size(), 2u);
  EXPECT_EQ(r["hull_volume"], 0.0);
}

TEST_F(MethodsTest, PathsOutsideTheModelsRootAreRefused) {
  Client c = Connect();
  for (const char* path : {"../etc/passwd", "/etc/passwd", "objects/../../x.stl"}) {
    EXPECT_EQ(ErrorCode(c, "Inspect", Json{{"object", {{"file", path}}}}), pc::kInvalidParams) << path;
    EXPECT_NE(last_message_.find("params.object.file"), std::string::npos) << last_message_;
  }
  // Through a symlink inside the root.
  EXPECT_EQ(ErrorCode(c, "Inspect", Json{{"object", {{"file", "escape/passwd"}}}}), pc::kInvalidParams);
  EXPECT_NE(last_message_.find("inside the models root"), std::string::npos) << last_message_;
  EXPECT_EQ(ErrorCode(c, "Inspect", Json{{"object", {{"file", "objects/none.stl"}}}}), pc::kNotFound);
}

TEST_F(MethodsTest, MeshWithNonFiniteVertexIsRefusedWithItsIndex) {
  Client c = Connect();
  const Json params = Json::parse(R"({"object":{"mesh":{"vertices":[[0,0,0],[1,0,0],[0,1,0],[0,0,null],[1,1,1]],"triangles":[[0,1,2]]}}})");
  EXPECT_EQ(ErrorCode(c, "Inspect", params), pc::kInvalidParams);
  EXPECT_NE(last_message_.find("vertices[3]"), std::string::npos) << last_message_;
  // NaN inside a mesh file: the loader refuses it (naming the vertex after welding).
  const std::string obj = "v 0 0 0\nv 1 0 0\nv nan 1 0\nv 0 0 1\nf 1 3 2\nf 1 2 4\nf 1 4 3\nf 2 3 4\n";
  const int code = ErrorCode(c, "Inspect", Json{{"object", {{"data", pc::EncodeBase64(obj)}, {"format", "obj"}}}});
  EXPECT_EQ(code, pc::kIoError);
  EXPECT_NE(last_message_.find("non-finite"), std::string::npos) << last_message_;
}

TEST_F(MethodsTest, WrongTypesAndMissingFieldsNameTheField) {
  Client c = Connect();
  EXPECT_EQ(ErrorCode(c, "Inspect", Json::object()), pc::kInvalidParams);
  EXPECT_EQ(last_message_, "params.object is required");
  EXPECT_EQ(ErrorCode(c, "Inspect", Json::parse(R"({"object":{"shape":"box"},"density":"heavy"})")), pc::kInvalidParams);
  EXPECT_EQ(last_message_, "params.density must be a number in (0, 100000], got \"heavy\"");
  EXPECT_EQ(ErrorCode(c, "Inspect", Json::parse(R"({"object":{"shape":"box","params":{"sx":-1}}})")), pc::kInvalidParams);
  EXPECT_NE(last_message_.find("params.object.params.sx"), std::string::npos);
  EXPECT_EQ(ErrorCode(c, "Inspect", Json::parse(R"({"object":{"shape":"box","params":{"radius":1}}})")), pc::kInvalidParams);
  EXPECT_NE(last_message_.find("not a parameter"), std::string::npos);
  EXPECT_EQ(ErrorCode(c, "Inspect", Json::parse(R"({"object":{"shape":"teapot"}})")), pc::kInvalidParams);
  EXPECT_EQ(ErrorCode(c, "Inspect", Json::parse(R"({"object":{"scene_object":"mug"}})")), pc::kNotFound);
  EXPECT_EQ(ErrorCode(c, "Inspect", Json::parse(R"({"object":{"data":"AAAA","format":"stl"}})")), pc::kIoError);
  EXPECT_EQ(ErrorCode(c, "Cancel", Json::object()), pc::kInvalidParams);
  EXPECT_EQ(ErrorCode(c, "Cancel", Json{{"id", 12345}}), pc::kNotFound);
  EXPECT_EQ(ErrorCode(c, "Status", Json::array({1})), pc::kInvalidParams);
}

TEST_F(MethodsTest, DeadlineOnALargeMeshTimesOut) {
  Client c = Connect();
  const Json params = Json::parse(R"({"object":{"shape":"icosphere","params":{"subdivisions":7}}})");
  try {
    c.call("Inspect", params, /*timeout_ms=*/1.0);
    FAIL() << "expected a timeout";
  } catch (const RpcError& e) {
    EXPECT_EQ(e.code(), pc::kTimedOut);
    EXPECT_EQ(e.data()["reason"], "deadline");
  }
  EXPECT_EQ(c.status().protocol, "imap/1");  // the connection is fine
}

TEST_F(MethodsTest, CancelStopsAnInFlightRequest) {
  Client c = Connect();
  const int64_t slow = c.send("Inspect", Json::parse(R"({"object":{"shape":"icosphere","params":{"subdivisions":8}}})"));
  const int64_t cancel = c.send("Cancel", Json{{"id", slow}});
  std::map<int64_t, pc::Response> replies;
  for (int i = 0; i < 2; ++i) {
    pc::Response r = c.receive();
    replies[r.id.get<int64_t>()] = r;
  }
  ASSERT_TRUE(replies[cancel].result) << replies[cancel].error->message;
  EXPECT_EQ((*replies[cancel].result)["cancelled"], true);
  ASSERT_TRUE(replies[slow].error);
  EXPECT_EQ(replies[slow].error->code, pc::kCancelled);
  EXPECT_EQ(replies[slow].error->data["reason"], "cancelled");
}

TEST_F(MethodsTest, TypedCancelNamesTheRequestItStopped) {
  Client c = Connect();
  const int64_t slow = c.send("Inspect", Json::parse(R"({"object":{"shape":"icosphere","params":{"subdivisions":8}}})"));
  const pc::CancelResult ack = c.cancel(slow);  // the Inspect's reply, if first, is kept for receive()
  EXPECT_TRUE(ack.cancelled);
  EXPECT_EQ(ack.id, slow);
  const pc::Response stopped = c.receive();
  EXPECT_EQ(stopped.id, slow);
  ASSERT_TRUE(stopped.error);
  EXPECT_EQ(stopped.error->code, pc::kCancelled);
  try {
    c.cancel(slow);  // no longer in flight
    FAIL() << "a Cancel of a finished request succeeded";
  } catch (const RpcError& e) {
    EXPECT_EQ(e.code(), pc::kNotFound);
  }
}

TEST_F(MethodsTest, TypedDecomposeReturnsWorldFramePartsAndExportedFiles) {
  Client c = Connect();
  pc::DecomposeRequest request;
  request.object.kind = pc::ObjectSpec::Kind::kShape;
  request.object.shape = "lshape";
  request.object.pose = pc::Pose{{1.0, 2.0, 3.0}, {}};
  request.export_ = pc::DecomposeRequest::Export{"stl", std::nullopt};
  const pc::DecomposeResult r = c.decompose(request);
  const pc::Decomposition& d = r.decomposition;
  EXPECT_EQ(d.method, "acd");
  EXPECT_EQ(r.source, "shape:lshape");
  ASSERT_EQ(d.parts.size(), 2u);
  ASSERT_TRUE(d.stats.elapsed_ms);
  EXPECT_GE(*d.stats.elapsed_ms, d.stats.decompose_ms);
  double volume = 0.0;
  for (const pc::Decomposition::Part& p : d.parts) {
    volume += p.volume;
    ASSERT_TRUE(p.mesh);  // output inline by default
    for (const pc::Vec3& v : p.mesh->vertices) EXPECT_NEAR(v[2], 3.0, 0.1);  // posed into W
  }
  EXPECT_NEAR(volume, d.stats.input_volume, 1e-9);
  ASSERT_TRUE(r.files);
  ASSERT_EQ(r.files->size(), 2u);
  EXPECT_EQ((*r.files)[1].name, "part_1.stl");
  EXPECT_EQ((*r.files)[1].part, 1);
  // Binary STL: an 80-byte header, a triangle count, 50 bytes per triangle.
  EXPECT_EQ((*r.files)[1].data.size(), 84u + 50u * static_cast<std::size_t>(d.parts[1].triangles));
}

// The bundled default scene (deploy/scenes/default.json, assets in deploy/models).
class SceneTest : public ImapdSuite<SceneTest> {
 protected:
  static void SetUpTestSuite() { StartImapd({"--workers", "1"}); }
  static Client Connect() { return ImapdSuite::Connect(/*reply_timeout=*/std::chrono::milliseconds(0)); }
};

TEST_F(SceneTest, StatusAndScenesListTheDefaultSceneByName) {
  Client c = Connect();
  const pc::StatusResult s = c.status();
  EXPECT_EQ(s.scene.name, "default");
  EXPECT_NE(std::find(s.scene.robots.begin(), s.scene.robots.end(), "jido"), s.scene.robots.end());
  EXPECT_NE(std::find(s.scene.objects.begin(), s.scene.objects.end(), "mug"), s.scene.objects.end());
  EXPECT_FALSE(s.scene.supports.empty());
  const pc::ScenesResult scenes = c.scenes();
  EXPECT_EQ(scenes.active, "default");
  ASSERT_EQ(scenes.scenes.size(), 1u);
  EXPECT_TRUE(scenes.scenes[0].active);
  EXPECT_EQ(scenes.scenes[0].objects, s.scene.objects);
}

TEST_F(SceneTest, EveryReplyOfTheTypedMethodsIsExactlyTheEncodingOfItsType) {
  Client c = Connect();
  const Json status = c.call("Status");
  ASSERT_FALSE(status["roadmaps"].empty());  // the default scene's robots
  EXPECT_EQ(pc::Encode(pc::DecodeStatusResult(status)), status);
  const Json scenes = c.call("Scenes");
  EXPECT_EQ(pc::Encode(pc::DecodeScenesResult(scenes)), scenes);
  for (const char* params : {R"({"object":{"scene_object":"mug"}})",
                             R"({"object":{"mesh":{"vertices":[[0,0,0],[1,0,0],[0,1,0]],"triangles":[[0,1,2]]}}})"}) {
    const Json inspect = c.call("Inspect", Json::parse(params));
    EXPECT_EQ(pc::Encode(pc::DecodeInspectResult(inspect)), inspect) << params;
  }
  for (const char* params : {R"({"object":{"shape":"lshape"}})",
                             R"({"object":{"shape":"bottle"},"method":"iad","output":"summary","export":{"format":"obj"}})",
                             R"({"object":{"shape":"box"},"output":"summary","export":{"format":"glb","single_file":true}})"}) {
    const Json decompose = c.call("Decompose", Json::parse(params));
    EXPECT_EQ(pc::Encode(pc::DecodeDecomposeResult(decompose)), decompose) << params;
  }
  const int64_t slow = c.send("Inspect", Json::parse(R"({"object":{"shape":"icosphere","params":{"subdivisions":8}}})"));
  const Json cancel = c.call("Cancel", Json{{"id", slow}});
  EXPECT_EQ(pc::Encode(pc::DecodeCancelResult(cancel)), cancel);
  EXPECT_EQ(c.receive().id, slow);
}

TEST_F(SceneTest, EveryReplyOfThePlanningMethodsIsExactlyTheEncodingOfItsType) {
  Client c = Connect();
  // PlanPath: on the warm roadmap or cold, from a given start, and carrying the bottle from a
  // grasp of it (attached, so final_world has an attachment).
  for (const char* params : {R"({"robot":"jido","goal":{"base_x":6.0,"base_y":1.5}})",
                             R"({"robot":"jido","start":{"base_x":6.0,"base_y":1.5},"goal":{"base_x":5.5,"base_y":1.6},
                                 "planner":"rrt_connect","seed":4,"simplify":false,
                                 "object_poses":{"glass":{"position":[6.8,1.4,0.75]}}})"}) {
    const Json r = c.call("PlanPath", Json::parse(params));
    EXPECT_EQ(pc::Encode(pc::DecodePlanPathResult(r)), r) << params;
  }
  const Json g = c.call("GraspPlan", {{"robot", "jido"}, {"object", {{"scene_object", "bottle"}}}, {"max_grasps", 1}});
  ASSERT_TRUE(g.contains("robot"));
  EXPECT_EQ(pc::Encode(pc::DecodeGraspPlanResult(g)), g);
  // GraspPlan of a free hand, plain and on a decomposition (components and summary).
  for (const char* params : {R"({"object":{"shape":"box","params":{"sx":0.05,"sy":0.07,"sz":0.12}},"max_grasps":2})",
                             R"({"object":{"shape":"lshape"},"max_grasps":1,"decomposition":{"method":"acd"}})",
                             R"({"object":{"mesh":{"vertices":[[0,0,0],[0.1,0,0],[0,0.1,0],[0,0,0.1]],
                                 "triangles":[[0,2,1],[0,1,3],[0,3,2],[1,2,3],[0,1,2]]}},"max_grasps":1})"}) {
    const Json free = c.call("GraspPlan", Json::parse(params));
    EXPECT_EQ(pc::Encode(pc::DecodeGraspPlanResult(free)), free) << params;
  }
  const Json decomposed = c.call("GraspPlan", {{"robot", "jido"}, {"object", {{"scene_object", "bottle"}}},
                                               {"max_grasps", 1}, {"decomposition", {{"method", "acd"}}}});
  ASSERT_TRUE(decomposed["decomposition"].contains("components_tried"));
  EXPECT_EQ(pc::Encode(pc::DecodeGraspPlanResult(decomposed)), decomposed);
  const Json world = {{"robots", {{"jido", {{"configuration", g["grasps"][0]["robot_configuration"]}}}}},
                      {"attached", {{"bottle", {{"robot", "jido"}}}}}};
  const Json carry = c.call("PlanPath", {{"robot", "jido"}, {"goal", {{"base_x", 6.0}, {"base_y", 2.0}}},
                                         {"world", world}, {"planner", "rrt_connect"}, {"seed", 2}});
  ASSERT_EQ(carry["attached"], "bottle");
  EXPECT_EQ(pc::Encode(pc::DecodePlanPathResult(carry)), carry);

  const Json pick = c.call("PickPlace", Json::parse(R"({"robot":"jido","object":"glass",
      "place":{"support":"kitchen_table"},"planner":"rrt_connect","seed":2,"time_limit":120})"));
  ASSERT_FALSE(pick["motions"].empty());
  EXPECT_EQ(pc::Encode(pc::DecodePickPlaceResult(pick)), pick);
  const Json hand = c.call("HandOver", Json::parse(R"({"giver":"jido","receiver":"jido2","object":"glass",
      "planner":"rrt_connect","seed":1,"time_limit":200})"));
  ASSERT_FALSE(hand["motions"].empty());
  EXPECT_EQ(pc::Encode(pc::DecodeHandOverResult(hand)), hand);
}

TEST_F(SceneTest, TypedCallsOfThePlanningAndSceneMethodsReturnTheDecodedReplies) {
  Client c = Connect();
  pc::PlanPathRequest path;
  path.robot = "jido";
  path.goal = {{"base_x", 6.0}, {"base_y", 1.5}};
  path.planner = "rrt_connect";
  path.seed = 3;
  const pc::PlanPathResult p = c.plan_path(path);
  EXPECT_EQ(p.robot, "jido");
  EXPECT_EQ(p.solved_by, "rrt_connect");
  ASSERT_GE(p.waypoints.size(), 2u);
  EXPECT_EQ(p.waypoints.back().size(), p.joint_names.size());
  EXPECT_NEAR(p.final_world.robots.at("jido").configuration.at("base_x"), 6.0, 1e-9);
  EXPECT_NEAR(p.final_world.robots.at("jido").configuration.at("base_y"), 1.5, 1e-9);

  pc::GraspPlanRequest grasp;
  grasp.object.kind = pc::ObjectSpec::Kind::kSceneObject;
  grasp.object.name = "bottle";
  grasp.robot = "jido";
  grasp.max_grasps = 1;
  const pc::GraspPlanResult g = c.grasp_plan(grasp);
  ASSERT_EQ(g.grasps.size(), 1u);
  EXPECT_TRUE(g.grasps[0].robot_configuration.has_value());
  EXPECT_EQ(g.object.name, "bottle");

  pc::PickPlaceRequest pick;
  pick.robot = "jido";
  pick.object = "glass";
  pick.place.support = "kitchen_table";
  pick.motion.planner = "rrt_connect";
  pick.seed = 2;
  pick.time_limit = 120;
  const pc::PickPlaceResult pp = c.pick_place(pick);
  EXPECT_EQ(pp.final_support, "kitchen_table");
  ASSERT_FALSE(pp.motions.empty());
  EXPECT_EQ(pp.motions.front().type, "transit");
  EXPECT_EQ(pp.final_world.objects.at("glass").pose.position, pp.final_object_pose.position);

  pc::LoadSceneRequest load;
  load.scene = Json::parse(R"({"name":"typed","environment":[{"name":"floor","box":[2,2,0.02]}],
      "supports":[],"objects":[{"name":"cube","box":[0.1,0.1,0.1],"pose":{"xyz":[0,0,0.5]}}],"robots":[]})");
  load.replace = true;
  const pc::LoadSceneResult loaded = c.load_scene(load);
  EXPECT_EQ(loaded.name, "typed");
  EXPECT_EQ(loaded.objects, std::vector<std::string>{"cube"});
  EXPECT_FALSE(loaded.warnings.empty());  // the cube floats
  pc::UpdateSceneRequest update;
  pc::SceneEdit move;
  move.op = pc::SceneEdit::Op::kMoveObject;
  move.name = "cube";
  move.pose = pc::Pose{{0.0, 0.0, 0.06}, {}};
  update.edits = {move};
  update.if_version = loaded.version;
  const pc::UpdateSceneResult updated = c.update_scene(update);
  EXPECT_EQ(updated.version, static_cast<std::uint64_t>(loaded.version) + 1);
  EXPECT_FALSE(updated.rebuild);
  const pc::UnloadSceneResult unloaded = c.unload_scene(pc::UnloadSceneRequest{"typed"});
  EXPECT_EQ(unloaded.unloaded, "typed");
  if (unloaded.active != "default") c.load_scene(pc::LoadSceneRequest{"default.json", std::nullopt, std::nullopt});
  EXPECT_EQ(c.status().scene.name, "default");
}

TEST_F(SceneTest, InspectSceneObjectIsInTheWorldFrameAtItsScenePose) {
  Client c = Connect();
  const Json in_scene = c.call("Inspect", Json::parse(R"({"object":{"scene_object":"mug"}})"));
  const Json at_origin = c.call("Inspect", Json::parse(R"({"object":{"scene_object":"mug","pose":{"position":[0,0,0]}}})"));
  EXPECT_TRUE(in_scene["closed"].get<bool>());
  EXPECT_NEAR(in_scene["volume"].get<double>(), at_origin["volume"].get<double>(), 1e-12);
  // The mug stands on a table: its centre of mass is well above the floor, and moving it
  // to the origin moves the centre of mass by the scene pose.
  EXPECT_GT(in_scene["center_of_mass"][2].get<double>(), 0.5);
  EXPECT_LT(std::abs(at_origin["center_of_mass"][2].get<double>()), 0.2);
  try {
    c.call("Inspect", Json::parse(R"({"object":{"scene_object":"teapot"}})"));
    FAIL();
  } catch (const RpcError& e) {
    EXPECT_EQ(e.code(), pc::kNotFound);
    EXPECT_NE(std::string(e.what()).find("teapot"), std::string::npos);
  }
}

TEST_F(SceneTest, LoadSceneFromADocumentBecomesActive) {
  Client c = Connect();
  const Json doc = Json::parse(R"({"name":"tiny","environment":[{"name":"floor","box":[2,2,0.02]}],
      "supports":[],"objects":[{"name":"cube","box":[0.1,0.1,0.1],"pose":{"xyz":[0,0,0.5]}}],"robots":[]})");
  const Json loaded = c.call("LoadScene", Json{{"scene", doc}});
  EXPECT_EQ(loaded["name"], "tiny");
  EXPECT_EQ(c.call("Scenes")["active"], "tiny");
  EXPECT_EQ(c.status().scene.name, "tiny");
  // The reply is exactly the encoding of its type (warnings included: the cube floats).
  ASSERT_FALSE(loaded["warnings"].empty());
  EXPECT_EQ(pc::Encode(pc::DecodeLoadSceneResult(loaded)), loaded);
  // Put the default back for the other tests.
  const Json back = c.call("LoadScene", Json{{"file", "default.json"}});
  EXPECT_EQ(pc::Encode(pc::DecodeLoadSceneResult(back)), back);
}

TEST_F(SceneTest, LoadSceneRefusesBadInput) {
  Client c = Connect();
  auto code = [&](const Json& params) {
    try {
      c.call("LoadScene", params);
    } catch (const RpcError& e) {
      return e.code();
    }
    return 0;
  };
  EXPECT_EQ(code(Json::object()), pc::kInvalidParams);
  EXPECT_EQ(code(Json{{"file", "/etc/passwd"}}), pc::kInvalidParams);
  EXPECT_EQ(code(Json{{"file", "nothing.json"}}), pc::kNotFound);
  EXPECT_NE(code(Json{{"scene", {{"name", "bad"}, {"objects", 5}}}}), 0);
  EXPECT_EQ(c.status().scene.name, "default");  // unchanged by failures
}

}  // namespace
}  // namespace imap::e2e
