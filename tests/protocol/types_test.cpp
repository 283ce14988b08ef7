// The typed protocol layer (protocol/types): every type round-trips through its codec, request
// decoders are strict (unknown members with a suggestion, types, ranges), result decoders check
// types by path and ignore unknown members, and every example of PROTOCOL.md for Status, Scenes,
// Inspect, Decompose and Cancel round-trips exactly: Encode(Decode(example)) == example.
#include <gtest/gtest.h>

#include <algorithm>
#include <fstream>
#include <functional>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "protocol/params.h"
#include "protocol/types/cancel.h"
#include "protocol/types/decompose.h"
#include "protocol/types/inspect.h"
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
