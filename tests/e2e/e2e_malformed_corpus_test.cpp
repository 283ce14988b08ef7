// End to end: the malformed-input corpus against one live imapd. Every case is a line a
// careless or hostile client could send; each must get its documented error code (never a
// result for bad input, never a reply that echoes a file's contents), the server must stay
// alive and serve another client afterwards, and repeating the costliest bad inputs must not
// grow its memory.
#include <signal.h>

#include <gtest/gtest.h>

#include <cstdint>
#include <fstream>
#include <functional>
#include <set>
#include <sstream>

#include "clients/client.h"
#include "protocol/base64.h"
#include "protocol/error_codes.h"
#include "tests/e2e/imapd_fixture.h"
#include "tests/test_support.h"

namespace imap::e2e {
namespace {

namespace pc = imap::protocol;
using Codes = std::set<int>;

/// One corpus case: the raw line sent and the error codes it may be answered with.
struct Case {
  std::string name;
  std::string line;
  Codes codes;
};

std::string Req(const std::string& method, const std::string& params, int id = 1) {
  return R"({"jsonrpc":"2.0","id":)" + std::to_string(id) + R"(,"method":")" + method + R"(","params":)" + params + "}";
}

std::string DataSpec(const std::string& bytes, const std::string& format) {
  return R"({"object":{"data":")" + pc::EncodeBase64(bytes) + R"(","format":")" + format + R"("}})";
}

std::string Le32(std::uint32_t v) { return std::string(reinterpret_cast<const char*>(&v), 4); }

/// A GLB (glTF 2.0 binary) of one triangle whose only buffer is the external file `uri`.
std::string GlbWithExternalBuffer(const std::string& uri) {
  std::string json = R"({"asset":{"version":"2.0"},"scene":0,"scenes":[{"nodes":[0]}],"nodes":[{"mesh":0}],)"
                     R"("meshes":[{"primitives":[{"attributes":{"POSITION":0}}]}],)"
                     R"("accessors":[{"bufferView":0,"componentType":5126,"count":3,"type":"VEC3"}],)"
                     R"("bufferViews":[{"buffer":0,"byteOffset":0,"byteLength":36}],)"
                     R"("buffers":[{"byteLength":36,"uri":")" + uri + R"("}]})";
  while (json.size() % 4 != 0) json.push_back(' ');
  std::string out = Le32(0x46546C67) + Le32(2) + Le32(static_cast<std::uint32_t>(12 + 8 + json.size())) +
                    Le32(static_cast<std::uint32_t>(json.size())) + Le32(0x4E4F534A) + json;
  return out;
}

/// The small valid meshes whose every truncation is a case.
std::vector<std::pair<std::string, std::string>> SmallMeshes() {
  const std::string off = "OFF\n4 4 6\n0 0 0\n1 0 0\n0 1 0\n0 0 1\n3 0 2 1\n3 0 1 3\n3 0 3 2\n3 1 2 3\n";
  const std::string obj = "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nf 1 3 2\nf 1 2 4\nf 1 4 3\nf 2 3 4\n";
  const std::string ply =
      "ply\nformat ascii 1.0\nelement vertex 4\nproperty float x\nproperty float y\nproperty float z\n"
      "element face 4\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n1 0 0\n0 1 0\n0 0 1\n"
      "3 0 2 1\n3 0 1 3\n3 0 3 2\n3 1 2 3\n";
  const std::string stl =
      "solid t\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\nvertex 0 1 0\nendloop\nendfacet\n"
      "endsolid t\n";
  return {{"off", off}, {"obj", obj}, {"ply", ply}, {"stl", stl}};
}

long RssKb(pid_t pid) {
  std::ifstream in("/proc/" + std::to_string(pid) + "/status");
  std::string key;
  long value = -1;
  std::string line;
  while (std::getline(in, line)) {
    std::istringstream s(line);
    s >> key;
    if (key == "VmRSS:") s >> value;
  }
  return value;
}

std::vector<Case> Corpus() {
  std::vector<Case> c;
  const Codes inv{pc::kInvalidParams};
  // The envelope and the framing.
  c.push_back({"not json", "{not json", {pc::kParseError}});
  c.push_back({"no method", R"({"jsonrpc":"2.0","id":1})", {pc::kInvalidRequest}});
  c.push_back({"empty batch", "[]", {pc::kInvalidRequest}});
  c.push_back({"wrong version", R"({"jsonrpc":"1.0","id":1,"method":"Status"})", {pc::kInvalidRequest}});
  c.push_back({"id object", R"({"jsonrpc":"2.0","id":{"a":1},"method":"Status"})", {pc::kInvalidRequest}});
  c.push_back({"id fraction", R"({"jsonrpc":"2.0","id":1.5,"method":"Status"})", {pc::kInvalidRequest}});
  c.push_back({"method number", R"({"jsonrpc":"2.0","id":1,"method":7})", {pc::kInvalidRequest}});
  c.push_back({"params string", R"({"jsonrpc":"2.0","id":1,"method":"Status","params":"x"})", {pc::kInvalidRequest}});
  c.push_back({"timeout negative", R"({"jsonrpc":"2.0","id":1,"method":"Status","timeout_ms":-1})", {pc::kInvalidRequest}});
  c.push_back({"auth number", R"({"jsonrpc":"2.0","id":1,"method":"Status","auth":5})", {pc::kInvalidRequest}});
  c.push_back({"unknown method", Req("Nope", "{}"), {pc::kMethodNotFound}});
  c.push_back({"nul byte", std::string(R"({"jsonrpc":"2.0","id":1,"method":"St)") + '\0' + R"(atus"})", {pc::kParseError}});
  c.push_back({"invalid utf-8", Req("Status", "{\"x\":\"\xff\xfe\"}"), {pc::kParseError, pc::kInvalidParams}});
  c.push_back({"number 1e999", Req("GraspPlan", R"({"object":{"shape":"cube"},"friction":1e999})"),
               {pc::kParseError, pc::kInvalidParams}});
  c.push_back({"58k nested arrays", std::string(58000, '[') + std::string(58000, ']'),
               {pc::kParseError, pc::kInvalidRequest}});
  c.push_back({"deep params", Req("Inspect", std::string(5000, '[') + std::string(5000, ']')),
               {pc::kParseError, pc::kInvalidRequest}});
  c.push_back({"deep object member", Req("Status", "{\"a\":" + std::string(3000, '[') + std::string(3000, ']') + "}"),
               {pc::kParseError, pc::kInvalidRequest}});
  // Strict params.
  c.push_back({"typo max_grasp", Req("GraspPlan", R"({"object":{"shape":"cube"},"max_grasp":3})"), inv});
  c.push_back({"status unknown param", Req("Status", R"({"verbose":true})"), inv});
  c.push_back({"inspect typo", Req("Inspect", R"({"object":{"shape":"cube"},"densty":2})"), inv});
  c.push_back({"max_grasps string", Req("GraspPlan", R"({"object":{"shape":"cube"},"max_grasps":"3"})"), inv});
  c.push_back({"max_grasps huge", Req("GraspPlan", R"({"object":{"shape":"cube"},"max_grasps":1000000000})"), inv});
  c.push_back({"object missing", Req("GraspPlan", "{}"), inv});
  c.push_back({"object two kinds", Req("Inspect", R"({"object":{"shape":"cube","file":"a.stl"}})"), inv});
  c.push_back({"object unknown member", Req("Inspect", R"({"object":{"shape":"cube","scal":2}})"), inv});
  c.push_back({"scale 1.8e19", Req("GraspPlan", R"({"object":{"shape":"cube","scale":1.8e19}})"), inv});
  c.push_back({"scale negative", Req("Inspect", R"({"object":{"shape":"cube","scale":-1}})"), inv});
  c.push_back({"scale tiny", Req("Inspect", R"({"object":{"shape":"cube","scale":1e-300}})"), inv});
  c.push_back({"pose 1e300", Req("GraspPlan", R"({"object":{"shape":"cube","pose":{"position":[1e300,0,0]}}})"), inv});
  c.push_back({"pose 2e4", Req("GraspPlan", R"({"object":{"shape":"cube","pose":{"position":[0,2e4,0]}}})"), inv});
  c.push_back({"quaternion zero",
               Req("Inspect", R"({"object":{"shape":"cube","pose":{"orientation":{"x":0,"y":0,"z":0,"w":0}}}})"), inv});
  c.push_back({"vertex 1e300",
               Req("GraspPlan", R"({"object":{"mesh":{"vertices":[[1e300,0,0],[0,1,0],[0,0,1]],"triangles":[[0,1,2]]}}})"),
               inv});
  c.push_back({"vertex 2e4",
               Req("GraspPlan", R"({"object":{"mesh":{"vertices":[[2e4,0,0],[0,1,0],[0,0,1]],"triangles":[[0,1,2]]}}})"),
               inv});
  c.push_back({"triangle index out of range",
               Req("Inspect", R"({"object":{"mesh":{"vertices":[[0,0,0],[0,1,0],[0,0,1]],"triangles":[[0,1,3]]}}})"), inv});
  c.push_back({"triangle index negative",
               Req("Inspect", R"({"object":{"mesh":{"vertices":[[0,0,0],[0,1,0],[0,0,1]],"triangles":[[0,-1,2]]}}})"), inv});
  c.push_back({"vertex not a triple",
               Req("Inspect", R"({"object":{"mesh":{"vertices":[[0,0],[0,1,0],[0,0,1]],"triangles":[[0,1,2]]}}})"), inv});
  c.push_back({"file dotdot", Req("Inspect", R"({"object":{"file":"../../etc/passwd"}})"), inv});
  c.push_back({"file absolute", Req("Inspect", R"({"object":{"file":"/etc/passwd"}})"), inv});
  c.push_back({"file missing", Req("Inspect", R"({"object":{"file":"objects/none.stl"}})"), {pc::kNotFound}});
  c.push_back({"file directory", Req("Inspect", R"({"object":{"file":"robots"}})"), {pc::kInvalidParams, pc::kIoError}});
  c.push_back({"data bad base64", Req("Inspect", R"({"object":{"data":"!!!","format":"stl"}})"), inv});
  c.push_back({"data bad format", Req("Inspect", R"({"object":{"data":"AAAA","format":"exe"}})"), inv});
  c.push_back({"data empty", Req("Inspect", R"({"object":{"data":"","format":"stl"}})"), {pc::kInvalidParams, pc::kIoError}});
  c.push_back({"glb buffer /etc/passwd", Req("Inspect", DataSpec(GlbWithExternalBuffer("/etc/passwd"), "glb")),
               {pc::kInvalidParams, pc::kIoError}});
  c.push_back({"glb buffer ../", Req("Inspect", DataSpec(GlbWithExternalBuffer("../../../../etc/passwd"), "glb")),
               {pc::kInvalidParams, pc::kIoError}});
  c.push_back({"glb buffer file uri", Req("Inspect", DataSpec(GlbWithExternalBuffer("file:///etc/passwd"), "glb")),
               {pc::kInvalidParams, pc::kIoError}});
  c.push_back({"ply 50M faces in 40 bytes",
               Req("Inspect", DataSpec("ply\nformat ascii 1.0\nelement face 50000000\nend_header\n", "ply")),
               {pc::kIoError}});
  {
    std::string stl(80, ' ');
    stl += Le32(1000000);
    stl += std::string(50, '\0');
    c.push_back({"stl count beyond the bytes", Req("Inspect", DataSpec(stl, "stl")), {pc::kIoError}});
  }
  c.push_back({"off count beyond the bytes", Req("Inspect", DataSpec("OFF\n40000000 40000000 0\n0 0 0\n", "off")),
               {pc::kIoError}});
  c.push_back({"obj index beyond vertices", Req("Inspect", DataSpec("v 0 0 0\nv 1 0 0\nf 1 2 9\n", "obj")),
               {pc::kIoError}});
  c.push_back({"unknown shape", Req("Inspect", R"({"object":{"shape":"mugg"}})"), inv});
  c.push_back({"shape absurd params", Req("Inspect", R"({"object":{"shape":"icosphere","params":{"subdivisions":100}}})"),
               inv});
  // Method params.
  c.push_back({"decompose method", Req("Decompose", R"({"object":{"shape":"mug"},"method":"foo"})"), inv});
  c.push_back({"decompose lambda", Req("Decompose", R"({"object":{"shape":"mug"},"lambda":-1})"), inv});
  c.push_back({"planpath no robot", Req("PlanPath", R"({"robot":"nobody","goal":{"base_x":1}})"),
               {pc::kNotFound, pc::kInvalidParams}});
  c.push_back({"planpath goal joint", Req("PlanPath", R"({"robot":"jido","goal":{"no_such_joint":1}})"), inv});
  c.push_back({"planpath goal 1e300", Req("PlanPath", R"({"robot":"jido","goal":{"base_x":1e300}})"), inv});
  c.push_back({"pickplace radius string",
               Req("PickPlace", R"({"robot":"jido","object":"glass","place":{"support":"kitchen_table","radius":"x"}})"),
               inv});
  c.push_back({"pickplace radius array",
               Req("PickPlace", R"({"robot":"jido","object":"glass","place":{"support":"kitchen_table","radius":[1]}})"),
               inv});
  c.push_back({"pickplace regrasp string",
               Req("PickPlace", R"({"robot":"jido","object":"glass","place":{"support":"kitchen_table"},"allow_regrasp":"yes"})"),
               inv});
  c.push_back({"handover same robot", Req("HandOver", R"({"giver":"jido","receiver":"jido","object":"glass"})"), inv});
  c.push_back({"cancel no id", Req("Cancel", "{}"), inv});
  c.push_back({"cancel id object", Req("Cancel", R"({"id":{"a":1}})"), inv});
  c.push_back({"loadscene dotdot", Req("LoadScene", R"({"file":"../../etc/passwd"})"), inv});
  c.push_back({"loadscene object outside root",
               Req("LoadScene", R"({"scene":{"name":"evil1","objects":[{"name":"x","mesh":"/etc/passwd"}]}})"),
               {pc::kInvalidParams, pc::kNotFound}});
  c.push_back({"loadscene object dotdot",
               Req("LoadScene", R"({"scene":{"name":"evil2","objects":[{"name":"x","mesh":"../../../../etc/passwd"}]}})"),
               {pc::kInvalidParams, pc::kNotFound}});
  c.push_back({"loadscene robot outside root",
               Req("LoadScene", R"({"scene":{"name":"evil3","robots":[{"name":"r","model":"/proc/self/environ"}]}})"),
               {pc::kInvalidParams, pc::kNotFound}});
  c.push_back({"loadscene replaces default",
               Req("LoadScene", R"({"scene":{"name":"default"}})"), {pc::kInvalidParams}});
  return c;
}

class MalformedCorpusTest : public ::testing::Test {};

// An error reply with one of `codes`, and nothing of /etc/passwd or the environment in it.
void ExpectError(const Json& reply, const Codes& codes, const std::string& name) {
  SCOPED_TRACE(name);
  const std::string text = reply.dump();
  EXPECT_EQ(text.find("root:x:0:0"), std::string::npos) << "a reply echoes /etc/passwd: " << text.substr(0, 300);
  EXPECT_EQ(text.find("PATH="), std::string::npos) << "a reply echoes an environment: " << text.substr(0, 300);
  ASSERT_TRUE(reply.is_object()) << text.substr(0, 300);
  ASSERT_TRUE(reply.contains("error")) << "bad input answered with a result: " << text.substr(0, 300);
  const int code = reply["error"]["code"].get<int>();
  EXPECT_TRUE(codes.count(code)) << "code " << code << " (" << pc::ErrorName(code)
                                 << "): " << reply["error"].value("message", "").substr(0, 300);
}

TEST_F(MalformedCorpusTest, EveryCaseGetsItsErrorAndTheServerKeepsServing) {
  ImapdProcess server({"--workers", "2", "--max-request-bytes", "1048576", "--request-timeout-ms", "60000"});
  Client c = Connect(server.port());
  const std::vector<Case> corpus = Corpus();
  ASSERT_GE(corpus.size(), 60u);
  for (const Case& k : corpus) {
    c.send_line(k.line);
    ExpectError(Json::parse(c.read_line()), k.codes, k.name);
  }
  // Every malformed reproducer of ../shared/data/malformed: a result or an I/O error.
  int reproducers = 0;
  if (const auto shared = imap::testing::SharedDataDir()) {
    for (const auto& e : std::filesystem::directory_iterator(*shared / "malformed")) {
      if (e.path().extension() != ".bin") continue;
      std::ifstream in(e.path(), std::ios::binary);
      const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
      const std::string name = e.path().filename().string();
      const std::string format = name.substr(0, name.find('-'));
      c.send_line(Req("Inspect", DataSpec(bytes, format)));
      const Json reply = Json::parse(c.read_line());
      if (reply.contains("error")) ExpectError(reply, {pc::kIoError, pc::kInvalidParams}, name);
      ++reproducers;
    }
  }
  // Every truncation of small valid meshes: a result or an error, never silence or a crash.
  int truncations = 0;
  for (const auto& [format, bytes] : SmallMeshes()) {
    for (std::size_t n = 1; n < bytes.size(); ++n) {
      c.send_line(Req("Inspect", DataSpec(bytes.substr(0, n), format)));
      const Json reply = Json::parse(c.read_line());
      if (reply.contains("error")) ExpectError(reply, {pc::kIoError, pc::kInvalidParams}, format + " cut at " + std::to_string(n));
      ++truncations;
    }
  }
  std::printf("corpus: %zu cases, %d reproducers, %d truncations\n", corpus.size(), reproducers, truncations);
  // Alive, and serving another client.
  EXPECT_EQ(kill(server.pid(), 0), 0);
  Client other = Connect(server.port());
  EXPECT_EQ(other.call("Status")["protocol"], "imap/1");
  EXPECT_EQ(server.Stop(), 0);
}

TEST_F(MalformedCorpusTest, RepeatingTheCostliestBadInputsDoesNotGrowMemory) {
  ImapdProcess server({"--workers", "2"});
  Client c = Connect(server.port());
  const std::vector<std::string> costly = {
      Req("Inspect", DataSpec("ply\nformat ascii 1.0\nelement face 50000000\nend_header\n", "ply")),
      Req("Inspect", DataSpec("OFF\n40000000 40000000 0\n0 0 0\n", "off")),
      std::string(58000, '[') + std::string(58000, ']'),
  };
  auto round = [&] {
    for (const std::string& line : costly) {
      c.send_line(line);
      EXPECT_TRUE(Json::parse(c.read_line()).contains("error"));
    }
  };
  round();  // first use: allocator pools and lazily built tables
  const long before = RssKb(server.pid());
  for (int i = 0; i < 20; ++i) round();
  const long after = RssKb(server.pid());
  std::printf("RSS %ld kB -> %ld kB after 20 rounds\n", before, after);
  EXPECT_LT(after - before, 50 * 1024);
  EXPECT_EQ(server.Stop(), 0);
}

TEST_F(MalformedCorpusTest, MeshLimitFlagsBoundEveryKindOfObject) {
  ImapdProcess server({"--workers", "1", "--max-mesh-triangles", "100", "--max-mesh-vertices", "60"});
  Client c = Connect(server.port());
  auto code_of = [&](const std::string& params, std::string* message) {
    c.send_line(Req("Inspect", params));
    const Json reply = Json::parse(c.read_line());
    if (!reply.contains("error")) return 0;
    *message = reply["error"].value("message", "");
    return reply["error"]["code"].get<int>();
  };
  std::string message;
  // Within the limits: a tetrahedron inline and a 80-triangle icosphere (subdivisions 1).
  EXPECT_EQ(code_of(DataSpec(SmallMeshes()[0].second, SmallMeshes()[0].first), &message), 0) << message;
  EXPECT_EQ(code_of(R"({"object":{"shape":"icosphere","params":{"subdivisions":1}}})", &message), 0) << message;
  // 320 triangles: refused before it is built, naming the limit.
  EXPECT_EQ(code_of(R"({"object":{"shape":"icosphere","params":{"subdivisions":2}}})", &message), pc::kInvalidParams);
  EXPECT_NE(message.find("limit of 100"), std::string::npos) << message;
  // An inline OBJ of 61 vertices (over --max-mesh-vertices) and one of 101 triangles.
  std::ostringstream many_vertices, many_triangles;
  for (int i = 0; i < 61; ++i) many_vertices << "v " << i << " 0 " << (i % 2) << "\n";
  many_vertices << "f 1 2 3\n";
  for (int i = 0; i < 3; ++i) many_triangles << "v " << i << " " << (i == 2) << " 0\n";
  for (int i = 0; i < 101; ++i) many_triangles << "f 1 2 3\n";
  EXPECT_EQ(code_of(DataSpec(many_vertices.str(), "obj"), &message), pc::kIoError);
  EXPECT_NE(message.find("vert"), std::string::npos) << message;
  EXPECT_EQ(code_of(DataSpec(many_triangles.str(), "obj"), &message), pc::kIoError);
  EXPECT_NE(message.find("triangle"), std::string::npos) << message;
  EXPECT_EQ(server.Stop(), 0);
}

}  // namespace
}  // namespace imap::e2e
