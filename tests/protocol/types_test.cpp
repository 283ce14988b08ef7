// The typed protocol layer (protocol/types): every type round-trips through its codec, request
// decoders are strict (unknown members with a suggestion, types, ranges), result decoders check
// types by path and ignore unknown members, and every example of PROTOCOL.md for Status, Scenes,
// Inspect, Decompose, Cancel, LoadScene, GraspPlan, PlanPath, PickPlace and HandOver round-trips
// exactly: Encode(Decode(example)) == example.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <fstream>
#include <functional>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "protocol/params.h"
#include "protocol/types/cancel.h"
#include "protocol/types/decompose.h"
#include "protocol/types/grasp_plan.h"
#include "protocol/types/hand_over.h"
#include "protocol/types/inspect.h"
#include "protocol/types/load_scene.h"
#include "protocol/types/pick_place.h"
#include "protocol/types/plan_path.h"
#include "protocol/types/scenes.h"
#include "protocol/types/status.h"
#include "test_support.h"

namespace imap::protocol {
namespace {

using nlohmann::json;

template <class F>
std::string MessageOf(F&& f) {
  try {
    f();
  } catch (const ParamError& e) {
    return e.what();
  }
  return "";
}

bool StartsWith(const std::string& s, const std::string& prefix) { return s.rfind(prefix, 0) == 0; }

// ---------------------------------------------------------------------------------------------
// Fully populated values.

ObjectSpec ShapeSpec() {
  ObjectSpec spec;
  spec.kind = ObjectSpec::Kind::kShape;
  spec.shape = "box";
  spec.shape_params = {{"sx", 0.1}, {"sy", 0.2}, {"sz", 0.3}};
  spec.pose = Pose{{1.0, -2.0, 0.5}, {0.0, 0.0, 0.6, 0.8}};
  spec.scale = 2.0;
  return spec;
}

StatusResult FullStatus() {
  StatusResult s;
  s.version = "0.1.0";
  s.protocol = "imap/1";
  s.uptime_s = 12.5;
  s.workers = 2;
  s.queue = {3, 1, 1024};
  s.connections = 4;
  s.requests = {2, 41};
  s.methods = {"Cancel", "Status"};
  s.scene = {"default", "/scenes/default.json", {"jido"}, {"mug", "glass"}, {"kitchen_table"}};
  s.roadmaps = {{"jido", "ready", 1.0, "built", "", 2.5, 64, 80, 3, 30, 7, 2}};
  s.cache = {false, {{"/c/roadmaps", false, "read-only"}, {"/c/other", true, ""}}, "read-only"};
  return s;
}

InspectResult FullInspect() {
  InspectResult r;
  r.closed = r.oriented = r.outward = true;
  r.components = 1;
  r.genus = 0;
  r.triangles = 12;
  r.vertices = 8;
  r.bbox = {{0.5, 1.0, 1.5}, {1.5, 3.0, 4.5}};
  r.signed_volume = 6.0;
  r.density = 2.0;
  r.volume = 6.0;
  r.mass = 12.0;
  r.center_of_mass = Vec3{1.0, 2.0, 3.0};
  r.inertia = Mat3{Vec3{13.0, 0.1, 0.0}, Vec3{0.1, 10.0, 0.0}, Vec3{0.0, 0.0, 5.0}};
  r.principal_moments = Vec3{5.0, 10.0, 13.0};
  r.principal_axes = Mat3{Vec3{0.0, 0.0, 1.0}, Vec3{0.0, 1.0, 0.0}, Vec3{1.0, 0.0, 0.0}};
  r.hull_volume = 6.0;
  r.issues = {"a flat part"};
  r.source = "shape:box";
  r.stats = {1.5, 0.25, 0.125, 0.0625, 1.0};
  return r;
}

DecomposeRequest FullDecomposeRequest() {
  DecomposeRequest r;
  r.object = ShapeSpec();
  r.options.method = DecompositionMethod::kIad;
  r.options.lambda = 0.01;
  r.options.lambda_mode = LambdaMode::kAbsolute;
  r.options.max_parts = 8;
  r.options.min_part_volume = 0.001;
  r.options.relative_min_volume = false;
  r.options.fan_steps = 4;
  r.options.iad = IadOptions{IadMode::kRecursive, std::vector<int>{0, 2}, 3, 16};
  r.options.max_triangles = 500;
  r.options.repair = false;
  r.output = DecomposeOutput::kSummary;
  r.export_ = DecomposeRequest::Export{"glb", true};
  return r;
}

DecomposeResult FullDecompose() {
  DecomposeResult r;
  Decomposition& d = r.decomposition;
  d.method = "acd";
  d.stop_reason = "converged";
  d.partitions = 1;
  MeshData mesh;
  mesh.vertices = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
  mesh.triangles = {{0, 2, 1}, {0, 1, 3}, {0, 3, 2}, {1, 2, 3}};
  d.parts = {{0.5, 0.5, 0.0, 4, 1, 0, mesh}, {0.25, 0.3, 0.01, 6, 2, 0, std::nullopt}};
  Decomposition::Cut cut{{0.0, 0.0, 1.0}, {0.0, 0.0, 0.1}, 0.02,
                         Decomposition::Notch{{0.1, 0.0, 0.1}, {-0.1, 0.0, 0.1}, 0.03}};
  d.tree = {{-1, {1, 2}, -1, 0, 0, 0.75, 0.03, 10, cut}, {0, {}, 0, 0, 1, 0.5, 0.0, 4, std::nullopt}};
  d.stats = {1, 12, 2, 4, 0.01, 0.005, 0.75, 17.5, 18.25};
  d.repaired = std::vector<std::string>{"dropped 2 duplicate faces"};
  r.source = "shape:bottle";
  r.files = std::vector<DecomposeResult::File>{{"part_0.stl", 0, std::nullopt, std::string("solid\0\x01\xff", 8)},
                                               {"parts.glb", std::nullopt, 2, "glTF"}};
  return r;
}

// ---------------------------------------------------------------------------------------------
// Round trips of fully populated values.

TEST(TypesRoundTripTest, RequestsDecodeToWhatWasEncoded) {
  EXPECT_EQ(DecodeStatusRequest(Encode(StatusRequest{})), StatusRequest{});
  EXPECT_EQ(DecodeScenesRequest(Encode(ScenesRequest{})), ScenesRequest{});
  const InspectRequest inspect{ShapeSpec(), 2.5};
  EXPECT_EQ(DecodeInspectRequest(Encode(inspect)), inspect);
  const DecomposeRequest decompose = FullDecomposeRequest();
  EXPECT_EQ(DecodeDecomposeRequest(Encode(decompose)), decompose);
  for (const json& id : {json(7), json("job-1")}) {
    const CancelRequest cancel{id};
    EXPECT_EQ(DecodeCancelRequest(Encode(cancel)), cancel);
  }
}

TEST(TypesRoundTripTest, AbsentOptionalRequestMembersStayAbsent) {
  InspectRequest inspect;
  inspect.object.kind = ObjectSpec::Kind::kSceneObject;
  inspect.object.name = "mug";
  EXPECT_EQ(Encode(inspect), json::parse(R"({"object":{"scene_object":"mug"}})"));
  EXPECT_EQ(DecodeInspectRequest(Encode(inspect)), inspect);
  DecomposeRequest decompose;
  decompose.object = inspect.object;
  EXPECT_EQ(Encode(decompose), json::parse(R"({"object":{"scene_object":"mug"}})"));
  EXPECT_EQ(DecodeDecomposeRequest(Encode(decompose)), decompose);
}

TEST(TypesRoundTripTest, ResultsDecodeToWhatWasEncoded) {
  EXPECT_EQ(DecodeStatusResult(Encode(FullStatus())), FullStatus());
  StatusResult empty;  // no scene: name null, no source, no cache reason
  EXPECT_EQ(DecodeStatusResult(Encode(empty)), empty);
  EXPECT_TRUE(Encode(empty)["scene"]["name"].is_null());
  EXPECT_FALSE(Encode(empty)["scene"].contains("source"));

  const ScenesResult scenes{{{"default", "/s/default.json", false, {"jido"}, {"mug"}, {"table"}, 3},
                             {"tiny", "<request>", true, {}, {"cube"}, {}, 1}},
                            "tiny",
                            2};
  EXPECT_EQ(DecodeScenesResult(Encode(scenes)), scenes);
  EXPECT_EQ(DecodeScenesResult(Encode(ScenesResult{})), ScenesResult{});

  EXPECT_EQ(DecodeInspectResult(Encode(FullInspect())), FullInspect());
  InspectResult open = FullInspect();  // not a solid: no mass properties, no genus
  open.genus.reset();
  open.volume.reset();
  open.mass.reset();
  open.center_of_mass.reset();
  open.inertia.reset();
  open.principal_moments.reset();
  open.principal_axes.reset();
  EXPECT_EQ(DecodeInspectResult(Encode(open)), open);
  EXPECT_TRUE(Encode(open)["inertia"].is_null());

  EXPECT_EQ(DecodeDecomposeResult(Encode(FullDecompose())), FullDecompose());
  EXPECT_EQ(Encode(FullDecompose())["files"][0]["base64"], "c29saWQAAf8=");

  const CancelResult cancel{true, "job-1", 4};
  EXPECT_EQ(DecodeCancelResult(Encode(cancel)), cancel);
}

TEST(TypesRoundTripTest, DecompositionOptionsRoundTripInsideAnotherObject) {
  const DecompositionOptions options = FullDecomposeRequest().options;
  json obj{{"strategy", "complete"}};
  EncodeInto(options, obj);
  EXPECT_EQ(obj["strategy"], "complete");
  EXPECT_EQ(obj["iad"]["mode"], "recursive");
  EXPECT_EQ(DecodeDecompositionOptions(obj, "params.decomposition"), options);
}

// ---------------------------------------------------------------------------------------------
// Strict request decoding.

TEST(TypesStrictRequestTest, UnknownMembersAreRefusedWithTheClosestName) {
  EXPECT_EQ(MessageOf([] { DecodeStatusRequest(json{{"verbose", true}}); }),
            "params.verbose is not a parameter of Status (it takes none)");
  EXPECT_EQ(MessageOf([] { DecodeScenesRequest(json{{"name", "default"}}); }),
            "params.name is not a parameter of Scenes (it takes none)");
  EXPECT_EQ(MessageOf([] { DecodeCancelRequest(json{{"idd", 7}}); }),
            "params.idd is not a parameter of Cancel; did you mean id?");
  EXPECT_EQ(MessageOf([] { DecodeInspectRequest(json::parse(R"({"object":{"shape":"box"},"densty":2})")); }),
            "params.densty is not a parameter of Inspect; did you mean density?");
  EXPECT_EQ(MessageOf([] { DecodeDecomposeRequest(json::parse(R"({"object":{"shape":"box"},"max_part":3})")); }),
            "params.max_part is not a parameter of Decompose; did you mean max_parts?");
  EXPECT_EQ(MessageOf([] {
              DecodeDecomposeRequest(json::parse(R"({"object":{"shape":"box"},"iad":{"max_dept":2}})"));
            }),
            "params.iad.max_dept is not a member of params.iad; did you mean max_depth?");
  EXPECT_EQ(MessageOf([] {
              DecodeDecomposeRequest(
                  json::parse(R"({"object":{"shape":"box"},"export":{"format":"glb","singel_file":true}})"));
            }),
            "params.export.singel_file is not a member of params.export; did you mean single_file?");
}

TEST(TypesStrictRequestTest, WrongTypesAreRefusedNamingTheField) {
  EXPECT_EQ(MessageOf([] { DecodeStatusRequest(json::array()); }), "params must be an object, got []");
  EXPECT_EQ(MessageOf([] { DecodeCancelRequest(json{{"id", 1.5}}); }),
            "params.id must be a request id (string or integer), got 1.5");
  EXPECT_EQ(MessageOf([] { DecodeCancelRequest(json::object()); }), "params.id is required");
  EXPECT_EQ(MessageOf([] { DecodeInspectRequest(json::parse(R"({"object":"box"})")); }),
            "params.object must be an object with one of scene_object, file, mesh, data, shape, got \"box\"");
  EXPECT_EQ(MessageOf([] { DecodeInspectRequest(json::parse(R"({"object":{"shape":"box"},"density":"1"})")); }),
            "params.density must be a number in (0, 100000], got \"1\"");
  EXPECT_EQ(MessageOf([] { DecodeDecomposeRequest(json::parse(R"({"object":{"shape":"box"},"output":1})")); }),
            "params.output must be a string, got 1");
  EXPECT_EQ(MessageOf([] { DecodeDecomposeRequest(json::parse(R"({"object":{"shape":"box"},"repair":1})")); }),
            "params.repair must be a boolean, got 1");
  EXPECT_EQ(MessageOf([] {
              DecodeDecomposeRequest(json::parse(R"({"object":{"shape":"box"},"iad":{"axes":1}})"));
            }),
            "params.iad.axes must be an array of 0, 1, 2");
  EXPECT_EQ(MessageOf([] {
              DecodeDecomposeRequest(json::parse(R"({"object":{"shape":"box"},"max_parts":3.0})"));
            }),
            "params.max_parts must be an integer in [1, 4096], got 3.0");
}

TEST(TypesStrictRequestTest, OutOfRangeAndUnknownValuesAreRefused) {
  EXPECT_EQ(MessageOf([] { DecodeInspectRequest(json::parse(R"({"object":{"shape":"box"},"density":1e300})")); }),
            "params.density must be a number in (0, 100000], got 1e+300");
  EXPECT_EQ(MessageOf([] { DecodeInspectRequest(json::parse(R"({"object":{"shape":"box"},"density":0})")); }),
            "params.density must be a number in (0, 100000], got 0");
  EXPECT_EQ(MessageOf([] { DecodeDecomposeRequest(json::parse(R"({"object":{"shape":"box"},"fan_steps":33})")); }),
            "params.fan_steps must be an integer in [0, 32], got 33");
  EXPECT_EQ(MessageOf([] {
              DecodeDecomposeRequest(json::parse(R"({"object":{"shape":"box"},"iad":{"axes":[0,3]}})"));
            }),
            "params.iad.axes[1] must be an integer in [0, 2], got 3");
  EXPECT_EQ(MessageOf([] { DecodeDecomposeRequest(json::parse(R"({"object":{"shape":"box"},"method":"vhacd"})")); }),
            "params.method must be \"acd\", \"iad\" or \"exact\", got \"vhacd\"");
  EXPECT_EQ(MessageOf([] {
              DecodeDecomposeRequest(json::parse(R"({"object":{"shape":"box"},"export":{"format":"off"}})"));
            }),
            "params.export.format must be \"obj\", \"stl\", \"ply\" or \"glb\", got \"off\"");
  EXPECT_EQ(MessageOf([] {
              DecodeDecomposeRequest(
                  json::parse(R"({"object":{"shape":"box"},"export":{"format":"stl","single_file":true}})"));
            }),
            "params.export.single_file needs format \"glb\"");
  // Format names ignore ASCII case and are kept as given (the file names end in them).
  EXPECT_EQ(DecodeDecomposeRequest(json::parse(R"({"object":{"shape":"box"},"export":{"format":"STL"}})"))
                .export_->format,
            "STL");
}

TEST(TypesStrictRequestTest, NullMembersCountAsAbsent) {
  const InspectRequest r = DecodeInspectRequest(json::parse(R"({"object":{"shape":"box"},"density":null})"));
  EXPECT_FALSE(r.density);
  const DecomposeRequest d =
      DecodeDecomposeRequest(json::parse(R"({"object":{"shape":"box"},"method":null,"export":null})"));
  EXPECT_FALSE(d.options.method);
  EXPECT_FALSE(d.export_);
}

// ---------------------------------------------------------------------------------------------
// Result decoding: types checked by path, unknown members ignored.

TEST(TypesResultTest, WrongTypesAndMissingMembersAreNamedByPath) {
  json inspect = Encode(FullInspect());
  inspect["stats"]["elapsed_ms"] = "1";
  EXPECT_EQ(MessageOf([&] { DecodeInspectResult(inspect); }), "result.stats.elapsed_ms must be a number, got \"1\"");
  json status = Encode(FullStatus());
  status["roadmaps"][0]["nodes"] = 1.5;
  EXPECT_EQ(MessageOf([&] { DecodeStatusResult(status); }), "result.roadmaps[0].nodes must be an integer, got 1.5");
  status = Encode(FullStatus());
  status["queue"].erase("limit");
  EXPECT_EQ(MessageOf([&] { DecodeStatusResult(status); }), "result.queue.limit is required");
  json decompose = Encode(FullDecompose());
  decompose["tree"][0]["cut"]["plane"]["normal"] = json::array({0, 1});
  EXPECT_EQ(MessageOf([&] { DecodeDecomposeResult(decompose); }),
            "result.tree[0].cut.plane.normal must be an array of 3 numbers, got [0,1]");
  decompose = Encode(FullDecompose());
  decompose["files"][0]["base64"] = "@@";
  EXPECT_EQ(MessageOf([&] { DecodeDecomposeResult(decompose); }), "result.files[0].base64 must be base64 (RFC 4648)");
  EXPECT_EQ(MessageOf([] { DecodeScenesResult(json::parse(R"({"scenes":[{"name":1}]})")); }),
            "result.scenes[0].name must be a string, got 1");
  EXPECT_EQ(MessageOf([] { DecodeCancelResult(json::parse(R"({"cancelled":"yes","id":1})")); }),
            "result.cancelled must be a boolean, got \"yes\"");
}

TEST(TypesResultTest, UnknownResultMembersAreIgnored) {
  json status = Encode(FullStatus());
  status["future_member"] = 3;
  status["scene"]["attached"] = json::object();
  EXPECT_EQ(DecodeStatusResult(status), FullStatus());
  json decompose = Encode(FullDecompose());
  decompose["warnings"] = json::array({"x"});
  decompose["parts"][0]["colour"] = "red";
  EXPECT_EQ(DecodeDecomposeResult(decompose), FullDecompose());
  json inspect = Encode(FullInspect());
  inspect["stats"]["gpu_ms"] = 1;
  EXPECT_EQ(DecodeInspectResult(inspect), FullInspect());
}

// ---------------------------------------------------------------------------------------------
// The planning methods: PlanPath, PickPlace, HandOver, GraspPlan.

World FullWorld() {
  World w;
  w.robots["jido"].configuration = {{"base_x", 0.5}, {"arm_joint1", -1.25}};
  w.objects["glass"].pose = Pose{{1.0, 2.0, 0.75}, {0.0, 0.0, 0.6, 0.8}};
  w.objects["bottle"].pose = Pose{{1.5, 2.0, 0.75}, {0.0, 0.0, 0.0, 1.0}};
  w.attached["bottle"] = WorldAttachment{"jido", "gripper_palm", Pose{{0.0, 0.0, 0.1}, {0.0, 0.0, 0.0, 1.0}}};
  w.attached["glass"] = std::nullopt;
  return w;
}

PlanPathRequest FullPlanPathRequest() {
  PlanPathRequest r;
  r.robot = "jido";
  r.goal = {{"base_x", 6.0}, {"base_y", 1.5}};
  r.start = Configuration{{"base_x", 0.5}};
  r.planner = "prm";
  r.time_limit = 2.5;
  r.resolution = 0.01;
  r.seed = 42;
  r.simplify = false;
  r.attach = PlanPathRequest::Attach{"bottle", "gripper_palm"};
  r.approach = PlanPathRequest::Approach{0.05, Vec3{0.0, 0.0, 2.0}, "glass"};
  r.world = FullWorld();
  return r;
}

PlanPathResult FullPlanPath() {
  PlanPathResult r;
  r.robot = "jido";
  r.planner = "roadmap";
  r.solved_by = "rrt_connect";
  r.joint_names = {"base_x", "base_y"};
  r.waypoints = {{0.5, 0.5}, {3.0, 1.0}, {6.0, 1.5}};
  r.length = 5.54;
  r.attached = "bottle";
  r.final_world = FullWorld();
  r.final_world.attached.erase("glass");
  r.warnings = {{"robot_in_collision", "jido/base_link - environment/table, depth 3.0 mm"}};
  r.stats = {0.44, 10, 2, {"ready", 64, 80, 3, 30}, 0.51};
  r.scene_version = 3;
  return r;
}

TEST(TypesPlanningRoundTripTest, PlanPathRequestsAndResultsDecodeToWhatWasEncoded) {
  EXPECT_EQ(DecodePlanPathRequest(Encode(FullPlanPathRequest())), FullPlanPathRequest());
  PlanPathRequest minimal;
  minimal.robot = "jido";
  minimal.goal = {{"base_x", 1.0}};
  EXPECT_EQ(Encode(minimal), json::parse(R"({"robot":"jido","goal":{"base_x":1.0}})"));
  EXPECT_EQ(DecodePlanPathRequest(Encode(minimal)), minimal);
  PlanPathRequest aliased = minimal;
  aliased.object_poses = ObjectPoses{{"glass", Pose{{1.0, 2.0, 0.75}, {}}}};
  EXPECT_EQ(DecodePlanPathRequest(Encode(aliased)), aliased);

  EXPECT_EQ(DecodePlanPathResult(Encode(FullPlanPath())), FullPlanPath());
  PlanPathResult bare = FullPlanPath();
  bare.attached.reset();
  bare.scene_version.reset();
  bare.warnings.clear();
  EXPECT_TRUE(Encode(bare)["attached"].is_null());
  EXPECT_EQ(DecodePlanPathResult(Encode(bare)), bare);
}

TEST(TypesPlanningStrictRequestTest, PlanPathRefusesUnknownMembersWrongTypesAndRanges) {
  const auto decode = [](const char* text) { DecodePlanPathRequest(json::parse(text)); };
  EXPECT_EQ(MessageOf([&] { decode(R"({"robot":"jido","goal":{},"planer":"prm"})"); }),
            "params.planer is not a parameter of PlanPath; did you mean planner?");
  EXPECT_EQ(MessageOf([&] { decode(R"({"robot":"jido","goal":{},"attach":{"object":"x","lnk":"a"}})"); }),
            "params.attach.lnk is not a member of params.attach; did you mean link?");
  EXPECT_EQ(MessageOf([&] { decode(R"({"robot":"jido","goal":{},"approach":{"distanc":0.1}})"); }),
            "params.approach.distanc is not a member of params.approach; did you mean distance?");
  EXPECT_EQ(MessageOf([&] { decode(R"({"robot":"jido"})"); }), "params.goal is required");
  EXPECT_EQ(MessageOf([&] { decode(R"({"robot":7,"goal":{}})"); }), "params.robot must be a string, got 7");
  EXPECT_EQ(MessageOf([&] { decode(R"({"robot":"jido","goal":[1,2]})"); }), "params.goal must be an object, got [1,2]");
  EXPECT_EQ(MessageOf([&] { decode(R"({"robot":"jido","goal":{"base_x":"1"}})"); }),
            "params.goal.base_x must be a number in [-10000, 10000], got \"1\"");
  EXPECT_EQ(MessageOf([&] { decode(R"({"robot":"jido","goal":{},"planner":"astar"})"); }),
            "params.planner must be \"roadmap\", \"rrt_connect\", \"rrt\", \"prm\" or \"visibility_prm\", got \"astar\"");
  EXPECT_EQ(MessageOf([&] { decode(R"({"robot":"jido","goal":{},"resolution":1})"); }),
            "params.resolution must be a number in [0.0001, 0.5], got 1");
  EXPECT_EQ(MessageOf([&] { decode(R"({"robot":"jido","goal":{},"time_limit":601})"); }),
            "params.time_limit must be a number in (0, 600], got 601");
  EXPECT_EQ(MessageOf([&] { decode(R"({"robot":"jido","goal":{},"seed":-1})"); }),
            "params.seed must be an integer in [0, 9007199254740992], got -1");
  EXPECT_EQ(MessageOf([&] { decode(R"({"robot":"jido","goal":{},"approach":{"direction":[0,0,0]}})"); }),
            "params.approach.direction must be a vector of length in (1e-9, 1e4], got [0,0,0]");
  EXPECT_EQ(MessageOf([&] {
              decode(R"({"robot":"jido","goal":{},"world":{"objects":{}},"object_poses":{}})");
            }),
            "params.object_poses is an alias of params.world.objects: give one of them, not both");
  EXPECT_EQ(MessageOf([&] { decode(R"({"robot":"jido","goal":{},"world":{"robot":{}}})"); }),
            "params.world.robot is not a member of params.world; did you mean robots?");
}

TEST(TypesPlanningResultTest, PlanPathResultTypesAreCheckedByPathAndUnknownMembersIgnored) {
  json r = Encode(FullPlanPath());
  r["stats"]["roadmap"]["nodes"] = "64";
  EXPECT_EQ(MessageOf([&] { DecodePlanPathResult(r); }), "result.stats.roadmap.nodes must be an integer, got \"64\"");
  r = Encode(FullPlanPath());
  r["waypoints"][1][0] = true;
  EXPECT_EQ(MessageOf([&] { DecodePlanPathResult(r); }), "result.waypoints[1][0] must be a number, got true");
  r = Encode(FullPlanPath());
  r["final_world"]["objects"]["glass"]["pose"]["orientation"].erase("w");
  EXPECT_EQ(MessageOf([&] { DecodePlanPathResult(r); }), "result.final_world.objects.glass.pose.orientation.w is required");
  r = Encode(FullPlanPath());
  r["future"] = 1;
  r["final_world"]["future"] = 1;
  r["stats"]["roadmap"]["future"] = 1;
  EXPECT_EQ(DecodePlanPathResult(r), FullPlanPath());
}

std::vector<Motion> FullMotions() {
  return {{"transit", "jido", std::nullopt, -1, "roadmap", std::nullopt, 4.1, {{0.0, 0.5}, {1.0, 0.5}}},
          {"lift", "jido", "glass", 2, std::nullopt, "living_table", 0.04, {{1.0, 0.5}, {1.0, 0.54}}},
          {"transfer", "jido", "glass", 2, "rrt_connect", std::nullopt, 2.5, {{1.0, 0.54}, {3.0, 0.54}}}};
}

HeldGrasp FullHeldGrasp(const std::string& robot) {
  return {2, robot, Pose{{0.0, 0.01, 0.1}, {0.0, 0.6, 0.0, 0.8}}, {0.0, 0.0, 1.0}, {{"gripper_joint", 0.035}}};
}

std::vector<TraceEntry> FullTrace() {
  return {{"grasp_set", "grasp_set", "success", 6.25, ""}, {"transfer", "transfer", "failure", 1.5, "no path"}};
}

PickPlaceRequest FullPickPlaceRequest() {
  PickPlaceRequest r;
  r.robot = "jido";
  r.object = "glass";
  r.place.support = "kitchen_table";
  r.place.region = std::vector<std::array<double, 2>>{{0.0, 0.0}, {1.0, 0.0}, {1.0, 1.0}};
  r.motion = {"rrt", 0.01, 0.05, 0.02};
  r.time_limit = 30.0;
  r.seed = 7;
  r.max_grasps = 20;
  r.place_candidates = 8;
  r.allow_regrasp = false;
  TaskDecomposition d;
  d.options.lambda = 0.02;
  d.options.max_parts = 8;
  d.strategy = "complete";
  d.try_whole_first = true;
  r.decomposition = d;
  r.world = FullWorld();
  return r;
}

PickPlaceResult FullPickPlace() {
  PickPlaceResult r;
  r.robot = "jido";
  r.object = "glass";
  r.joint_names = {"base_x", "gripper_joint"};
  r.motions = FullMotions();
  r.grasps = {FullHeldGrasp("jido")};
  r.placements = {{"pick", Pose{{1.0, 2.0, 0.75}, {}}, "living_table"}, {"intermediate", Pose{}, std::nullopt}};
  r.intermediate_placements = 1;
  r.final_object_pose = Pose{{6.0, 1.0, 0.8}, {0.0, 0.0, 0.6, 0.8}};
  r.final_support = "kitchen_table";
  r.trace = FullTrace();
  r.final_world = FullWorld();
  r.final_world.attached.clear();
  r.warnings = {{"object_floating", "glass floats 8.0 mm above living_table"}};
  r.stats = {950.5, "ready", 10, 951.0};
  r.scene_version = 2;
  return r;
}

HandOverRequest FullHandOverRequest() {
  HandOverRequest r;
  r.giver = "jido";
  r.receiver = "human";
  r.object = "bottle";
  r.motion = {"roadmap", 0.02, 0.1, 0.04};
  r.time_limit = 60.0;
  r.seed = 9;
  r.object_poses = ObjectPoses{{"bottle", Pose{{1.5, 2.0, 0.75}, {}}}};
  r.exchange_region = HandOverRequest::Region{{-1.0, -2.0}, {3.0, 4.0}};
  r.allow_fallback = false;
  TaskDecomposition d;
  d.options.method = DecompositionMethod::kIad;
  d.strategy = "iterative";
  r.decomposition = d;
  return r;
}

HandOverResult FullHandOver() {
  HandOverResult r;
  r.giver = "jido";
  r.receiver = "human";
  r.object = "bottle";
  r.joint_names = {{"jido", {"base_x", "gripper_joint"}}, {"human", {"base_x", "hand"}}};
  r.fallback = false;
  r.motions = FullMotions();
  r.giver_grasp = FullHeldGrasp("jido");
  r.receiver_grasp = FullHeldGrasp("human");
  r.exchange = HandOverResult::Exchange{Pose{{2.0, 2.0, 1.1}, {}}, {{"base_x", 1.0}}, {{"base_x", 3.0}}};
  r.exchange_source = "learnt";
  r.final_object_pose = Pose{{2.0, 2.0, 1.1}, {}};
  r.trace = FullTrace();
  r.final_world = FullWorld();
  r.final_world.attached.erase("glass");
  r.stats = {120.5, "ready", "not_ready", 121.0};
  r.scene_version = 4;
  return r;
}

HandOverResult FallbackHandOver() {
  HandOverResult r = FullHandOver();
  r.fallback = true;
  r.exchange.reset();
  r.exchange_source.reset();
  r.fallback_reason = "no double grasp: the object is too small for two hands";
  r.receiver_configuration = Configuration{{"base_x", 2.5}, {"hand", 0.3}};
  r.final_support = "coffee_table";
  return r;
}

TEST(TypesPlanningRoundTripTest, TaskRequestsAndResultsDecodeToWhatWasEncoded) {
  EXPECT_EQ(DecodePickPlaceRequest(Encode(FullPickPlaceRequest())), FullPickPlaceRequest());
  PickPlaceRequest at_place;
  at_place.robot = "jido";
  at_place.object = "glass";
  at_place.place.place = "sink";
  at_place.place.radius = 0.2;
  EXPECT_EQ(Encode(at_place), json::parse(R"({"robot":"jido","object":"glass","place":{"place":"sink","radius":0.2}})"));
  EXPECT_EQ(DecodePickPlaceRequest(Encode(at_place)), at_place);
  PickPlaceRequest at_pose = at_place;
  at_pose.place = {Pose{{1.0, 2.0, 0.8}, {}}, "kitchen_table", std::nullopt, std::nullopt, std::nullopt};
  EXPECT_EQ(DecodePickPlaceRequest(Encode(at_pose)), at_pose);
  EXPECT_EQ(DecodeHandOverRequest(Encode(FullHandOverRequest())), FullHandOverRequest());

  EXPECT_EQ(DecodePickPlaceResult(Encode(FullPickPlace())), FullPickPlace());
  PickPlaceResult unsupported = FullPickPlace();
  unsupported.final_support.reset();
  EXPECT_TRUE(Encode(unsupported)["final_support"].is_null());
  EXPECT_EQ(DecodePickPlaceResult(Encode(unsupported)), unsupported);
  EXPECT_EQ(DecodeHandOverResult(Encode(FullHandOver())), FullHandOver());
  EXPECT_FALSE(Encode(FullHandOver()).contains("fallback_reason"));
  EXPECT_FALSE(Encode(FullHandOver()).contains("final_support"));
  EXPECT_EQ(DecodeHandOverResult(Encode(FallbackHandOver())), FallbackHandOver());
  EXPECT_TRUE(Encode(FallbackHandOver())["exchange"].is_null());
  HandOverResult on_nothing = FallbackHandOver();
  on_nothing.final_support.reset();
  EXPECT_TRUE(Encode(on_nothing)["final_support"].is_null());
  EXPECT_EQ(DecodeHandOverResult(Encode(on_nothing)), on_nothing);
}

TEST(TypesPlanningRoundTripTest, MotionsGraspsAndTraceEncodeAsTheRepliesCarryThem) {
  const json transit = Encode(FullMotions()[0]);
  EXPECT_TRUE(transit["object"].is_null());
  EXPECT_EQ(transit["solved_by"], "roadmap");
  EXPECT_FALSE(transit.contains("support"));
  const json lift = Encode(FullMotions()[1]);
  EXPECT_FALSE(lift.contains("solved_by"));
  EXPECT_EQ(lift["support"], "living_table");
  EXPECT_EQ(Encode(FullTrace()[1]), json::parse(R"({"state":"transfer","operator":"transfer","flag":"failure",
                                                    "duration_ms":1.5,"reason":"no path"})"));
  EXPECT_EQ(Encode(FullHeldGrasp("jido"))["hand"], json::parse(R"({"gripper_joint":0.035})"));
}

TEST(TypesPlanningStrictRequestTest, PickPlaceAndHandOverRefuseUnknownMembersWrongTypesAndRanges) {
  const auto pick = [](const char* text) { DecodePickPlaceRequest(json::parse(text)); };
  const auto hand = [](const char* text) { DecodeHandOverRequest(json::parse(text)); };
  EXPECT_EQ(MessageOf([&] { pick(R"({"robot":"jido","object":"glass","place":{"support":"t"},"max_grasp":3})"); }),
            "params.max_grasp is not a parameter of PickPlace; did you mean max_grasps?");
  EXPECT_EQ(MessageOf([&] { pick(R"({"robot":"jido","object":"glass","place":{"suport":"t"}})"); }),
            "params.place.suport is not a member of params.place; did you mean support?");
  EXPECT_EQ(MessageOf([&] { pick(R"({"robot":"jido","object":"glass","place":{"support":"t","place":"p"}})"); }),
            "params.place must have exactly one of \"pose\" (with an optional \"support\"), \"support\" or \"place\"");
  EXPECT_EQ(MessageOf([&] { pick(R"({"robot":"jido","object":"glass","place":{"support":"t","radius":1}})"); }),
            "params.place.radius is not a member of params.place (a support) (known: support, region)");
  EXPECT_EQ(MessageOf([&] { pick(R"({"robot":"jido","object":"glass","place":{"support":"t","region":[[0,0],[1,0]]}})"); }),
            "params.place.region must be an array of at least 3 [x, y] points");
  EXPECT_EQ(MessageOf([&] { pick(R"({"robot":"jido","object":"glass","place":{"place":"p","radius":6}})"); }),
            "params.place.radius must be a number in (0, 5], got 6");
  EXPECT_EQ(MessageOf([&] { pick(R"({"robot":"jido","object":"glass","place":{"support":"t"},"max_grasps":101})"); }),
            "params.max_grasps must be an integer in [1, 100], got 101");
  EXPECT_EQ(MessageOf([&] { pick(R"({"robot":"jido","object":"glass","place":{"support":"t"},"lift_height":0})"); }),
            "params.lift_height must be a number in (0, 0.5], got 0");
  EXPECT_EQ(MessageOf([&] { pick(R"({"robot":"jido","place":{"support":"t"}})"); }), "params.object is required");
  EXPECT_EQ(MessageOf([&] { hand(R"({"giver":"jido","receiver":"human","object":"b","alow_fallback":true})"); }),
            "params.alow_fallback is not a parameter of HandOver; did you mean allow_fallback?");
  EXPECT_EQ(MessageOf([&] { hand(R"({"giver":"jido","receiver":"jido","object":"b"})"); }),
            "params.giver and params.receiver must be different robots");
  EXPECT_EQ(MessageOf([&] { hand(R"({"giver":"jido","receiver":"human","object":"b","exchange_region":{"min":[1,1],"max":[0,2]}})"); }),
            "params.exchange_region.min must be below params.exchange_region.max");
  EXPECT_EQ(MessageOf([&] { hand(R"({"giver":"jido","receiver":"human","object":"b","exchange_region":{"min":[1],"max":[0,2]}})"); }),
            "params.exchange_region.min must be [x, y]");
  EXPECT_EQ(MessageOf([&] { hand(R"({"giver":"jido","receiver":"human","object":"b","approach_distance":2})"); }),
            "params.approach_distance must be a number in [0, 1], got 2");
  // decomposition: GraspPlan's members, checked the same way.
  EXPECT_EQ(MessageOf([&] {
              pick(R"({"robot":"jido","object":"glass","place":{"support":"t"},"decomposition":{"stratgy":"complete"}})");
            }),
            "params.decomposition.stratgy is not a member of params.decomposition; did you mean strategy?");
  EXPECT_EQ(MessageOf([&] {
              pick(R"({"robot":"jido","object":"glass","place":{"support":"t"},"decomposition":{"strategy":"all"}})");
            }),
            "params.decomposition.strategy must be \"iterative\" or \"complete\", got \"all\"");
  EXPECT_EQ(MessageOf([&] { pick(R"({"robot":"jido","object":"glass","place":{"support":"t"},"decomposition":1})"); }),
            "params.decomposition must be an object, got 1");
  EXPECT_EQ(MessageOf([&] { hand(R"({"giver":"jido","receiver":"human","object":"b","decomposition":{"lambda":-1}})"); })
                .find("params.decomposition.lambda"),
            0u);
  EXPECT_EQ(MessageOf([&] {
              hand(R"({"giver":"jido","receiver":"human","object":"b","decomposition":{"try_whole_first":"yes"}})");
            }),
            "params.decomposition.try_whole_first must be a boolean, got \"yes\"");
}

TEST(TypesPlanningResultTest, TaskResultTypesAreCheckedByPathAndUnknownMembersIgnored) {
  json r = Encode(FullPickPlace());
  r["motions"][1]["grasp"] = "2";
  EXPECT_EQ(MessageOf([&] { DecodePickPlaceResult(r); }), "result.motions[1].grasp must be an integer, got \"2\"");
  r = Encode(FullPickPlace());
  r["grasps"][0]["hand"]["gripper_joint"] = nullptr;
  EXPECT_EQ(MessageOf([&] { DecodePickPlaceResult(r); }), "result.grasps[0].hand.gripper_joint must be a number, got null");
  json h = Encode(FullHandOver());
  h["stats"]["roadmaps"].erase("receiver");
  EXPECT_EQ(MessageOf([&] { DecodeHandOverResult(h); }), "result.stats.roadmaps.receiver is required");
  h = Encode(FullHandOver());
  h["trace"][0]["duration_ms"] = "6";
  EXPECT_EQ(MessageOf([&] { DecodeHandOverResult(h); }), "result.trace[0].duration_ms must be a number, got \"6\"");
  r = Encode(FullPickPlace());
  r["motions"][0]["colour"] = "red";
  r["stats"]["future"] = 1;
  EXPECT_EQ(DecodePickPlaceResult(r), FullPickPlace());
  h = Encode(FullHandOver());
  h["exchange"]["future"] = 1;
  h["future"] = 1;
  EXPECT_EQ(DecodeHandOverResult(h), FullHandOver());
}

TEST(TypesLoadSceneTest, RequestsAndResultsRoundTripAndRequestsAreStrict) {
  const LoadSceneRequest by_file{"kitchen.json", std::nullopt, std::nullopt};
  EXPECT_EQ(DecodeLoadSceneRequest(Encode(by_file)), by_file);
  const LoadSceneRequest inline_scene{std::nullopt, json::parse(R"({"name":"tiny","robots":[]})"), true};
  EXPECT_EQ(DecodeLoadSceneRequest(Encode(inline_scene)), inline_scene);
  const LoadSceneResult result{"tiny", "<request>", true, {"jido"}, {"cube"}, {"table"}, 3,
                               {{"object_off_support", "cube stands on no support"}}, 3.25, 3};
  EXPECT_EQ(DecodeLoadSceneResult(Encode(result)), result);
  json future = Encode(result);
  future["stats"]["parse_ms"] = 1.0;
  future["roadmaps"] = json::array();
  EXPECT_EQ(DecodeLoadSceneResult(future), result);
  future["version"] = "3";
  EXPECT_EQ(MessageOf([&] { DecodeLoadSceneResult(future); }), "result.version must be an integer, got \"3\"");

  EXPECT_EQ(MessageOf([] { DecodeLoadSceneRequest(json::parse(R"({"fil":"a.json"})")); }),
            "params.fil is not a parameter of LoadScene; did you mean file?");
  const std::string exactly_one =
      "params must have exactly one of \"file\" (relative to the scenes directory) and \"scene\" (a scene document)";
  EXPECT_EQ(MessageOf([] { DecodeLoadSceneRequest(json::object()); }), exactly_one);
  EXPECT_EQ(MessageOf([] { DecodeLoadSceneRequest(json::parse(R"({"file":"a.json","scene":{}})")); }), exactly_one);
  EXPECT_EQ(MessageOf([] { DecodeLoadSceneRequest(json::parse(R"({"file":"../etc/a.json"})")); }),
            "params.file must be a path relative to the scenes directory (no absolute path, no \"..\"), got \"../etc/a.json\"");
  EXPECT_EQ(MessageOf([] { DecodeLoadSceneRequest(json::parse(R"({"scene":{},"replace":"yes"})")); }),
            "params.replace must be a boolean, got \"yes\"");
  EXPECT_TRUE(StartsWith(MessageOf([] { DecodeLoadSceneRequest(json::parse(R"({"scene":[]})")); }),
                         "params.scene must be an object"));
}

GraspPlanRequest FullFreeHandGraspPlanRequest() {
  GraspPlanRequest r;
  r.object = ShapeSpec();
  r.end_effector = "barrett";
  r.hand = std::map<std::string, double>{{"coupling", 0.5}, {"inner_max", 2.0}, {"tip_radius", 0.02}};
  ObjectSpec wall;
  wall.kind = ObjectSpec::Kind::kShape;
  wall.shape = "box";
  r.obstacles = std::vector<ObjectSpec>{wall};
  r.max_grasps = 5;
  r.friction = 0.8;
  r.cone_edges = 6;
  r.seed = 11;
  r.threads = 2;
  r.frames = GraspPlanRequest::Frames{2, 0.3, 8, 4};
  r.spread_steps = 4;
  r.standoff_steps = 2;
  r.stability = GraspPlanRequest::Stability{0.0, 0.25, 1.0};
  r.clearance_weight = 0.5;
  r.density = 900.0;
  r.quality_metric = "linf";
  r.robot_attempts = 100;
  GraspPlanRequest::Decompose d;
  d.options.method = DecompositionMethod::kAcd;
  d.options.max_parts = 4;
  d.strategy = "complete";
  d.try_whole_first = true;
  r.decomposition = d;
  return r;
}

GraspPlanResult FullGraspPlan(bool robot) {
  GraspPlanResult r;
  r.friction = 0.5;
  r.cone_edges = 8;
  r.quality_metric = "l1";
  GraspPlanResult::Grasp g;
  g.quality = {0.05, 0.25, 0.01, 0.0475, robot ? std::optional<double>(0.12) : std::nullopt};
  g.contacts = {{{1.0, 2.0, 0.5}, {0.0, -1.0, 0.0}, {1.0, 0.0, 0.0}, 6}, {{1.0, 1.9, 0.5}, {0.0, 1.0, 0.0}, {1.0, 0.0, 0.0}, 9}};
  g.fingertips = {{1.0, 2.01, 0.5}, {1.0, 1.89, 0.5}};
  g.frame = Pose{{1.0, 1.95, 0.5}, {0.0, 0.0, 0.6, 0.8}};
  g.hand_pose = Pose{{1.0, 1.95, 0.38}, {0.0, 0.0, 0.6, 0.8}};
  g.hand_joints = {{"opening", 0.09}};
  g.candidate = 4;
  g.component = 2;
  if (robot) {
    g.robot_configuration = Configuration{{"base_x", 0.5}, {"gripper", 0.03}};
    g.tool_pose = Pose{{1.0, 1.95, 0.38}, {}};
    g.fingertip_gap = 4e-5;
  }
  r.grasps = {g};
  r.end_effector = "gripper3";
  r.object = {robot ? std::optional<std::string>("glass") : std::nullopt, Pose{{1.0, 2.0, 0.5}, {}}, {1.0, 2.0, 0.5},
              13.5, !robot, robot ? std::nullopt : std::optional<std::string>("shape:box")};
  const std::vector<GraspPlanResult::ComponentTried> tried = {{2, 12, 0.001, 1, 30, 2.5}};
  r.decomposition = GraspPlanResult::DecompositionSummary{FullDecompose().decomposition, "iterative",
                                                          robot ? std::optional(tried) : std::nullopt};
  r.decomposition->decomposition.parts[0].mesh.reset();  // the summary carries no meshes
  r.warnings = {{"approximate_mass", "the mesh is not a closed, outward solid: mass properties are approximate"}};
  r.stats.candidates = 1080;
  r.stats.evaluated = 64;
  r.stats.contacts_found = 54;
  r.stats.force_closure = 50;
  r.stats.collision_free = 32;
  r.stats.rejected = {{"hand_hits_object", 18}, {"not_force_closure", 4}};
  r.stats.frames_ms = 0.75;
  r.stats.generate_ms = 1.25;
  r.stats.force_closure_ms = 0.125;
  r.stats.collision_ms = 1.5;
  r.stats.quality_ms = 10.25;
  r.stats.planner_ms = 14.5;
  r.stats.elapsed_ms = 28.75;
  if (robot) {
    r.robot = "rover";
    r.stats.robot = GraspPlanResult::RobotStats{6, 4, 1, 0, 2, 1, 3, 4.5, 33.0};
  } else {
    r.stats.components_tried = tried;
  }
  r.scene_version = 5;
  return r;
}

TEST(TypesPlanningRoundTripTest, GraspPlanRequestsAndBothResultShapesDecodeToWhatWasEncoded) {
  EXPECT_EQ(DecodeGraspPlanRequest(Encode(FullFreeHandGraspPlanRequest())), FullFreeHandGraspPlanRequest());
  GraspPlanRequest robot;
  robot.object.kind = ObjectSpec::Kind::kSceneObject;
  robot.object.name = "glass";
  robot.robot = "jido";
  robot.end_effector = "gripper3";
  robot.world = FullWorld();
  robot.max_grasps = 1;
  EXPECT_EQ(DecodeGraspPlanRequest(Encode(robot)), robot);

  for (const bool with_robot : {false, true}) {
    SCOPED_TRACE(with_robot ? "robot" : "free hand");
    const GraspPlanResult r = FullGraspPlan(with_robot);
    EXPECT_EQ(DecodeGraspPlanResult(Encode(r)), r);
    const json j = Encode(r);
    EXPECT_EQ(j.contains("robot"), with_robot);
    EXPECT_EQ(j["object"].contains("source"), !with_robot);
    EXPECT_EQ(j["stats"].contains("components_tried"), !with_robot);
    EXPECT_EQ(j["decomposition"].contains("components_tried"), with_robot);
    EXPECT_EQ(j["grasps"][0]["quality"].contains("clearance"), with_robot);
  }
}

TEST(TypesPlanningStrictRequestTest, GraspPlanRefusesUnknownMembersWrongTypesRangesAndMisplacedMembers) {
  const auto decode = [](const char* text) { DecodeGraspPlanRequest(json::parse(text)); };
  EXPECT_EQ(MessageOf([&] { decode(R"({"object":{"shape":"box"},"max_grasp":3})"); }),
            "params.max_grasp is not a parameter of GraspPlan; did you mean max_grasps?");
  EXPECT_EQ(MessageOf([&] { decode(R"({"object":{"shape":"box"},"max_grasps":0})"); }),
            "params.max_grasps must be an integer in [1, 1000], got 0");
  EXPECT_EQ(MessageOf([&] { decode(R"({"object":{"shape":"box"},"quality_metric":"l2"})"); }),
            "params.quality_metric must be \"l1\" or \"linf\", got \"l2\"");
  EXPECT_EQ(MessageOf([&] { decode(R"({"object":{"shape":"box"},"end_effector":"claw"})"); }),
            "params.end_effector must be \"gripper3\", \"barrett\" or \"human_hand\", got \"claw\"");
  EXPECT_EQ(MessageOf([&] { decode(R"({"object":{"shape":"box"},"frames":{"roll_step":2}})"); }),
            "params.frames.roll_step is not a member of params.frames; did you mean roll_steps?");
  EXPECT_EQ(MessageOf([&] { decode(R"({"object":{"shape":"box"},"hand":{"coupling":2}})"); }),
            "params.hand.coupling is not a member of params.hand (gripper3) (known: tip_radius, tip_spacing, "
            "max_opening, min_opening, finger_length)");
  EXPECT_EQ(MessageOf([&] { decode(R"({"object":{"shape":"box"},"end_effector":"barrett","hand":{"coupling":11}})"); }),
            "params.hand.coupling must be a number in (0, 10], got 11");
  EXPECT_EQ(MessageOf([&] { decode(R"({"object":{"shape":"box"},"decomposition":{"strategy":"greedy"}})"); }),
            "params.decomposition.strategy must be \"iterative\" or \"complete\", got \"greedy\"");
  EXPECT_EQ(MessageOf([&] { decode(R"({"object":{"shape":"box"},"robot":"jido"})"); }),
            "params.object must be {\"scene_object\": NAME} when params.robot is given");
  EXPECT_EQ(MessageOf([&] { decode(R"({"object":{"scene_object":"glass","scale":2},"robot":"jido"})"); }),
            "params.object.scale does not apply with params.robot (the scene object is grasped as the scene has it)");
  EXPECT_EQ(MessageOf([&] { decode(R"({"object":{"scene_object":"glass"},"robot":"jido","density":2})"); }),
            "params.density applies to the free hand only, not with params.robot");
  EXPECT_EQ(MessageOf([&] { decode(R"({"object":{"shape":"box"},"world":{}})"); }),
            "params.world applies with params.robot only (the free hand takes the object's \"pose\" and \"obstacles\")");
  EXPECT_EQ(MessageOf([&] { decode(R"({"object":{"shape":"box"},"obstacles":{}})"); }),
            "params.obstacles must be an array of object specs");
}

TEST(TypesPlanningResultTest, GraspPlanResultTypesAreCheckedByPathAndUnknownMembersIgnored) {
  json r = Encode(FullGraspPlan(true));
  r["grasps"][0]["contacts"][1]["face"] = 1.5;
  EXPECT_EQ(MessageOf([&] { DecodeGraspPlanResult(r); }), "result.grasps[0].contacts[1].face must be an integer, got 1.5");
  r = Encode(FullGraspPlan(true));
  r["stats"]["robot"].erase("robot_ms");
  EXPECT_EQ(MessageOf([&] { DecodeGraspPlanResult(r); }), "result.stats.robot.robot_ms is required");
  r = Encode(FullGraspPlan(false));
  r["stats"]["rejected"]["not_force_closure"] = "4";
  EXPECT_EQ(MessageOf([&] { DecodeGraspPlanResult(r); }),
            "result.stats.rejected.not_force_closure must be an integer, got \"4\"");
  r = Encode(FullGraspPlan(false));
  r["grasps"][0]["future"] = 1;
  r["object"]["future"] = 1;
  r["decomposition"]["future"] = 1;
  EXPECT_EQ(DecodeGraspPlanResult(r), FullGraspPlan(false));
}

// ---------------------------------------------------------------------------------------------
// PROTOCOL.md examples.

// The ```json blocks of the "### <Method>" sections of PROTOCOL.md named in `sections`, parsed.
std::map<std::string, std::vector<json>> ProtocolExamples(const std::vector<std::string>& sections) {
  std::ifstream in(imap::testing::SourceDir() / "protocol" / "PROTOCOL.md");
  EXPECT_TRUE(in) << "cannot read protocol/PROTOCOL.md";
  std::map<std::string, std::vector<json>> out;
  std::string line, section, block;
  bool in_block = false;
  while (std::getline(in, line)) {
    if (in_block) {
      if (StartsWith(line, "```")) {
        in_block = false;
        if (std::find(sections.begin(), sections.end(), section) == sections.end()) continue;
        json j = json::parse(block, nullptr, /*allow_exceptions=*/false);
        EXPECT_FALSE(j.is_discarded()) << "PROTOCOL.md, section " << section << ": an example is not JSON:\n"
                                       << block;
        out[section].push_back(std::move(j));
      } else {
        block += line + "\n";
      }
    } else if (StartsWith(line, "```json")) {
      in_block = true;
      block.clear();
    } else if (StartsWith(line, "### ")) {
      section = line.substr(4);
    } else if (StartsWith(line, "## ")) {
      section.clear();
    }
  }
  return out;
}

struct MethodCodec {
  std::string method;
  std::function<json(const json&)> request;  // Encode(Decode(params))
  std::function<json(const json&)> result;   // Encode(Decode(result))
};

TEST(TypesProtocolDocTest, EveryExampleOfTheseMethodsRoundTripsExactly) {
  const std::vector<MethodCodec> codecs = {
      {"Status", [](const json& p) { return Encode(DecodeStatusRequest(p)); },
       [](const json& r) { return Encode(DecodeStatusResult(r)); }},
      {"Scenes", [](const json& p) { return Encode(DecodeScenesRequest(p)); },
       [](const json& r) { return Encode(DecodeScenesResult(r)); }},
      {"Inspect", [](const json& p) { return Encode(DecodeInspectRequest(p)); },
       [](const json& r) { return Encode(DecodeInspectResult(r)); }},
      {"Decompose", [](const json& p) { return Encode(DecodeDecomposeRequest(p)); },
       [](const json& r) { return Encode(DecodeDecomposeResult(r)); }},
      {"Cancel", [](const json& p) { return Encode(DecodeCancelRequest(p)); },
       [](const json& r) { return Encode(DecodeCancelResult(r)); }},
      {"PlanPath", [](const json& p) { return Encode(DecodePlanPathRequest(p)); },
       [](const json& r) { return Encode(DecodePlanPathResult(r)); }},
      {"LoadScene", [](const json& p) { return Encode(DecodeLoadSceneRequest(p)); },
       [](const json& r) { return Encode(DecodeLoadSceneResult(r)); }},
      {"PickPlace", [](const json& p) { return Encode(DecodePickPlaceRequest(p)); },
       [](const json& r) { return Encode(DecodePickPlaceResult(r)); }},
      {"GraspPlan", [](const json& p) { return Encode(DecodeGraspPlanRequest(p)); },
       [](const json& r) { return Encode(DecodeGraspPlanResult(r)); }},
      {"HandOver", [](const json& p) { return Encode(DecodeHandOverRequest(p)); },
       [](const json& r) { return Encode(DecodeHandOverResult(r)); }},
  };
  std::vector<std::string> methods;
  for (const MethodCodec& c : codecs) methods.push_back(c.method);
  const auto examples = ProtocolExamples(methods);
  for (const MethodCodec& c : codecs) {
    SCOPED_TRACE(c.method);
    const auto it = examples.find(c.method);
    ASSERT_NE(it, examples.end()) << "PROTOCOL.md has no section ### " << c.method;
    int requests = 0, replies = 0;
    for (const json& message : it->second) {
      if (message.contains("method")) {
        EXPECT_EQ(message["method"], c.method);
        const json params = message.value("params", json::object());
        EXPECT_EQ(c.request(params), params) << message.dump();
        ++requests;
      } else {
        ASSERT_TRUE(message.contains("result")) << message.dump();
        EXPECT_EQ(c.result(message["result"]), message["result"]) << message.dump();
        ++replies;
      }
    }
    EXPECT_GE(requests, 1);
    EXPECT_GE(replies, 1);
  }
}

}  // namespace
}  // namespace imap::protocol
