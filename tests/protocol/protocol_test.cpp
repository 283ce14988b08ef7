#include <gtest/gtest.h>

#include "protocol/base64.h"
#include "protocol/error_codes.h"
#include "protocol/framing.h"
#include "protocol/message.h"
#include "protocol/params.h"
#include "protocol/wire_types.h"

namespace imap::protocol {
namespace {

using Kind = LineFramer::Event::Kind;

std::vector<LineFramer::Event> FeedAll(LineFramer& f, std::initializer_list<std::string_view> chunks) {
  std::vector<LineFramer::Event> events;
  for (auto c : chunks) f.Feed(c, events);
  return events;
}

TEST(LineFramerTest, JoinsLinesSplitAcrossChunksAndStripsCr) {
  LineFramer f(100);
  const auto ev = FeedAll(f, {"{\"a\"", ":1}\r\n{\"b\":2}\n\n  \n{\"c\"", ":3}"});
  ASSERT_EQ(ev.size(), 2u);
  EXPECT_EQ(ev[0].line, "{\"a\":1}");
  EXPECT_EQ(ev[1].line, "{\"b\":2}");
  EXPECT_EQ(f.pending_bytes(), 7u);  // {"c":3} without newline yet
}

TEST(LineFramerTest, OversizedLineIsReportedOnceThenResyncs) {
  LineFramer f(10);
  const auto ev = FeedAll(f, {"0123456789", "ABCDEF", "GHI", "JK\nok\n"});
  ASSERT_EQ(ev.size(), 2u);
  EXPECT_EQ(ev[0].kind, Kind::kOversized);
  EXPECT_EQ(ev[1].kind, Kind::kLine);
  EXPECT_EQ(ev[1].line, "ok");
  EXPECT_FALSE(f.discarding());
}

TEST(LineFramerTest, LineOfExactlyTheLimitIsAccepted) {
  LineFramer f(5);
  const auto ev = FeedAll(f, {"12345\n123456\n"});
  ASSERT_EQ(ev.size(), 2u);
  EXPECT_EQ(ev[0].line, "12345");
  EXPECT_EQ(ev[1].kind, Kind::kOversized);
}

TEST(LineFramerTest, ZeroLimitIsRefused) { EXPECT_THROW(LineFramer(0), std::invalid_argument); }

TEST(ParseLineTest, InvalidJsonIsParseError) {
  const ParsedLine p = ParseLine("{nope");
  ASSERT_TRUE(p.line_error);
  EXPECT_EQ((*p.line_error)["error"]["code"], kParseError);
  EXPECT_TRUE((*p.line_error)["id"].is_null());
}

TEST(ParseLineTest, EmptyBatchIsInvalidRequest) {
  const ParsedLine p = ParseLine("[]");
  ASSERT_TRUE(p.line_error);
  EXPECT_EQ((*p.line_error)["error"]["code"], kInvalidRequest);
}

TEST(ParseLineTest, BatchKeepsOrderAndFlagsBadElements) {
  const ParsedLine p = ParseLine(R"([{"jsonrpc":"2.0","id":1,"method":"A"},5,{"jsonrpc":"2.0","method":"N"},{"jsonrpc":"1.0","id":"x","method":"B"}])");
  ASSERT_TRUE(p.is_batch);
  ASSERT_EQ(p.items.size(), 4u);
  ASSERT_TRUE(std::holds_alternative<Request>(p.items[0]));
  EXPECT_EQ(std::get<Request>(p.items[0]).id, 1);
  ASSERT_TRUE(std::holds_alternative<Json>(p.items[1]));
  EXPECT_EQ(std::get<Json>(p.items[1])["error"]["code"], kInvalidRequest);
  EXPECT_TRUE(std::get<Request>(p.items[2]).is_notification);
  EXPECT_EQ(std::get<Json>(p.items[3])["id"], "x");  // the id is echoed when readable
}

TEST(LooksLikeHttpTest, RequestLinesAndHostHeadersAreHttp) {
  for (const char* line : {"GET / HTTP/1.1", "POST /rpc HTTP/1.1", "PUT /x HTTP/1.0", "OPTIONS * HTTP/1.1",
                           "HEAD / HTTP/1.1", "DELETE /a HTTP/1.1", "PROPFIND /dav HTTP/1.1", "Host: 127.0.0.1:7070",
                           "host:localhost", "  HOST : example.org"})
    EXPECT_TRUE(LooksLikeHttp(line)) << line;
}

TEST(LooksLikeHttpTest, JsonRpcLinesAreNotHttp) {
  for (const char* line : {R"({"jsonrpc":"2.0","id":1,"method":"Status"})",
                           R"({"jsonrpc":"2.0","id":"Host: x","method":"GET / HTTP/1.1"})",
                           R"([{"jsonrpc":"2.0","method":"Status"}])", "{not json", "GET", "Hostname: x", "Host"})
    EXPECT_FALSE(LooksLikeHttp(line)) << line;
}

TEST(JsonDepthTest, CountsNestingAndSkipsStrings) {
  EXPECT_EQ(JsonNestingDepth("1"), 0u);
  EXPECT_EQ(JsonNestingDepth("[]"), 1u);
  EXPECT_EQ(JsonNestingDepth(R"({"a":[1,{"b":[]}]})"), 4u);
  EXPECT_EQ(JsonNestingDepth(R"(["[[[[\"[[[", "]]]"])"), 1u);  // brackets in strings, escaped quote
  EXPECT_EQ(JsonNestingDepth(std::string(1000, '['), 10), 11u);  // stops once past the limit
}

TEST(JsonDepthTest, DeepLineIsInvalidRequestAndNeverParsed) {
  // 200k levels: parsing (or destroying) a DOM this deep recursively would overflow the stack.
  const std::string deep = std::string(200000, '[') + std::string(200000, ']');
  const ParsedLine p = ParseLine(deep);
  ASSERT_TRUE(p.line_error);
  EXPECT_EQ((*p.line_error)["error"]["code"], kInvalidRequest);
  EXPECT_EQ((*p.line_error)["error"]["data"]["max_depth"], kMaxJsonDepth);
  // The same inside params of a notification.
  const std::string note = R"({"jsonrpc":"2.0","method":"Inspect","params":{"a":)" + std::string(100000, '[') +
                           std::string(100000, ']') + "}}";
  const ParsedLine n = ParseLine(note);
  ASSERT_TRUE(n.line_error);
  EXPECT_EQ((*n.line_error)["error"]["code"], kInvalidRequest);
}

TEST(JsonDepthTest, NestingUpToTheLimitIsAccepted) {
  // params object (depth 2) holding arrays up to depth kMaxJsonDepth in total.
  const std::size_t arrays = kMaxJsonDepth - 2;
  const std::string line = R"({"jsonrpc":"2.0","id":1,"method":"M","params":{"a":)" + std::string(arrays, '[') +
                           std::string(arrays, ']') + "}}";
  const ParsedLine ok = ParseLine(line);
  EXPECT_FALSE(ok.line_error);
  const std::string over = R"({"jsonrpc":"2.0","id":1,"method":"M","params":{"a":)" + std::string(arrays + 1, '[') +
                           std::string(arrays + 1, ']') + "}}";
  EXPECT_TRUE(ParseLine(over).line_error);
}

TEST(ParseRequestTest, RejectsBadIdsAndParams) {
  EXPECT_TRUE(std::holds_alternative<Json>(ParseRequest(Json::parse(R"({"jsonrpc":"2.0","id":[1],"method":"A"})"))));
  EXPECT_TRUE(std::holds_alternative<Json>(ParseRequest(Json::parse(R"({"jsonrpc":"2.0","id":1.5,"method":"A"})"))));
  EXPECT_TRUE(std::holds_alternative<Json>(ParseRequest(Json::parse(R"({"jsonrpc":"2.0","id":1,"method":"A","params":3})"))));
  EXPECT_TRUE(std::holds_alternative<Json>(ParseRequest(Json::parse(R"({"jsonrpc":"2.0","id":1,"method":7})"))));
}

TEST(ParseRequestTest, EnvelopeExtensionsFromTopLevelOrParams) {
  const auto a = std::get<Request>(ParseRequest(Json::parse(R"({"jsonrpc":"2.0","id":1,"method":"A","auth":"t","timeout_ms":50})")));
  EXPECT_EQ(a.auth, "t");
  EXPECT_EQ(a.timeout_ms, 50.0);
  const auto b = std::get<Request>(ParseRequest(Json::parse(R"({"jsonrpc":"2.0","id":1,"method":"A","params":{"auth":"u","timeout_ms":7,"x":1}})")));
  EXPECT_EQ(b.auth, "u");
  EXPECT_EQ(b.timeout_ms, 7.0);
  EXPECT_EQ(b.params, Json::parse(R"({"x":1})"));  // removed from params
  const auto bad = ParseRequest(Json::parse(R"({"jsonrpc":"2.0","id":1,"method":"A","timeout_ms":-1})"));
  ASSERT_TRUE(std::holds_alternative<Json>(bad));
  EXPECT_NE(std::get<Json>(bad)["error"]["message"].get<std::string>().find("timeout_ms"), std::string::npos);
}

TEST(ParseRequestTest, ProgressIsABooleanEnvelopeMemberRemovedFromParams) {
  const auto a = std::get<Request>(ParseRequest(Json::parse(R"({"jsonrpc":"2.0","id":1,"method":"A","progress":true})")));
  EXPECT_TRUE(a.progress);
  EXPECT_FALSE(a.envelope_error);
  const auto b = std::get<Request>(
      ParseRequest(Json::parse(R"({"jsonrpc":"2.0","id":1,"method":"A","params":{"progress":true,"x":1}})")));
  EXPECT_TRUE(b.progress);
  EXPECT_EQ(b.params, Json::parse(R"({"x":1})"));
  const auto c = std::get<Request>(ParseRequest(Json::parse(R"({"jsonrpc":"2.0","id":1,"method":"A"})")));
  EXPECT_FALSE(c.progress);
  const auto off = std::get<Request>(
      ParseRequest(Json::parse(R"({"jsonrpc":"2.0","id":1,"method":"A","progress":false,"params":{"progress":true}})")));
  EXPECT_FALSE(off.progress);  // the top level wins; params.progress is removed all the same
  EXPECT_EQ(off.params, Json::object());
  const auto null = std::get<Request>(ParseRequest(Json::parse(R"({"jsonrpc":"2.0","id":1,"method":"A","progress":null})")));
  EXPECT_FALSE(null.progress);  // null counts as absent
  EXPECT_FALSE(null.envelope_error);
}

TEST(ParseRequestTest, ANonBooleanProgressIsAnInvalidParamNamingItsPath) {
  const auto top = std::get<Request>(ParseRequest(Json::parse(R"({"jsonrpc":"2.0","id":1,"method":"A","progress":1})")));
  ASSERT_TRUE(top.envelope_error);
  EXPECT_EQ(*top.envelope_error, "progress must be a boolean (true or false), got 1");
  EXPECT_FALSE(top.progress);
  const auto inner = std::get<Request>(
      ParseRequest(Json::parse(R"({"jsonrpc":"2.0","id":1,"method":"A","params":{"progress":"yes"}})")));
  ASSERT_TRUE(inner.envelope_error);
  EXPECT_EQ(*inner.envelope_error, R"(params.progress must be a boolean (true or false), got "yes")");
  EXPECT_EQ(inner.params, Json::object());
}

TEST(ResponseTest, RoundTripsResultAndError) {
  auto r = ParseResponse(MakeResult(3, Json{{"a", 1}}));
  ASSERT_TRUE(r && r->result);
  EXPECT_EQ((*r->result)["a"], 1);
  auto e = ParseResponse(MakeError("q", kBusy, "busy", Json{{"n", 2}}));
  ASSERT_TRUE(e && e->error);
  EXPECT_EQ(e->error->code, kBusy);
  EXPECT_EQ(e->error->data["n"], 2);
  std::string why;
  EXPECT_FALSE(ParseResponse(Json::parse(R"({"id":1})"), &why));
  EXPECT_NE(why.find("exactly one"), std::string::npos);
}

TEST(ToLineTest, InvalidUtf8IsReplacedNotThrown) {
  const std::string line = ToLine(Json{{"s", std::string("a\xff" "b")}});
  EXPECT_EQ(line.back(), '\n');
  EXPECT_NE(line.find("\xef\xbf\xbd"), std::string::npos);
}

TEST(ErrorCodesTest, ServerRangeAndNames) {
  for (int code : {kPlanningFailed, kNoIkSolution, kStartInCollision, kGoalInCollision, kTimedOut, kCancelled, kBusy,
                   kNotFound, kUnauthorized, kRequestTooLarge, kIoError, kShuttingDown}) {
    EXPECT_LE(code, -32000);
    EXPECT_GE(code, -32099);
    EXPECT_NE(ErrorName(code), "unknown");
  }
  EXPECT_EQ(ErrorName(kTimedOut), "timed_out");
}

TEST(ParamsTest, MessagesNameTheField) {
  const Json p = Json::parse(R"({"density":"x","n":2.5,"flag":1})");
  try {
    GetPositiveNumberOr(p, "params", "density", 1.0);
    FAIL();
  } catch (const ParamError& e) {
    EXPECT_STREQ(e.what(), "params.density must be a positive number, got \"x\"");
  }
  EXPECT_THROW(GetIntegerOr(p, "params", "n", 0, 10, 1), ParamError);
  EXPECT_THROW(GetBoolOr(p, "params", "flag", false), ParamError);
  EXPECT_EQ(GetNumberOr(p, "params", "missing", 4.0), 4.0);
  try {
    RequireMember(p, "params", "object");
    FAIL();
  } catch (const ParamError& e) {
    EXPECT_STREQ(e.what(), "params.object is required");
  }
}

TEST(WireTypesTest, PoseDefaultsAndNormalises) {
  const Pose p = ParsePose(Json::parse(R"({"position":[1,2,3],"orientation":{"x":0,"y":0,"z":2,"w":0}})"), "pose");
  EXPECT_EQ(p.position[2], 3.0);
  EXPECT_DOUBLE_EQ(p.orientation.z, 1.0);
  const Pose id = ParsePose(Json::object(), "pose");
  EXPECT_EQ(id.orientation.w, 1.0);
  EXPECT_THROW(ParsePose(Json::parse(R"({"orientation":{"x":0,"y":0,"z":0,"w":0}})"), "pose"), ParamError);
  EXPECT_THROW(ParsePose(Json::parse(R"({"position":[1,2]})"), "pose"), ParamError);
  EXPECT_EQ(ToJson(p)["orientation"]["z"], 1.0);
}

TEST(WireTypesTest, ConfigurationIsKeyedByJointName) {
  const Configuration q = ParseConfiguration(Json::parse(R"({"base_x":0.5,"shoulder":-1})"), "goal");
  EXPECT_EQ(q.at("shoulder"), -1.0);
  EXPECT_THROW(ParseConfiguration(Json::parse("[1,2]"), "goal"), ParamError);
  EXPECT_THROW(ParseConfiguration(Json::parse(R"({"a":"x"})"), "goal"), ParamError);
}

TEST(WireTypesTest, MeshWithNonFiniteVertexNamesTheIndex) {
  const Json mesh = Json::parse(R"({"vertices":[[0,0,0],[1,0,0],[0,1,0],[0,null,1]],"triangles":[[0,1,2]]})");
  try {
    ParseMeshData(mesh, "params.object.mesh");
    FAIL();
  } catch (const ParamError& e) {
    EXPECT_NE(std::string(e.what()).find("params.object.mesh.vertices[3]"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("vertex 3"), std::string::npos) << e.what();
  }
  const Json bad_index = Json::parse(R"({"vertices":[[0,0,0],[1,0,0],[0,1,0]],"triangles":[[0,1,3]]})");
  EXPECT_THROW(ParseMeshData(bad_index, "m"), ParamError);
}

TEST(WireTypesTest, ObjectSpecNeedsExactlyOneSource) {
  EXPECT_THROW(ParseObjectSpec(Json::parse(R"({"file":"a.stl","shape":"box"})"), "o"), ParamError);
  EXPECT_THROW(ParseObjectSpec(Json::parse(R"({"pose":{}})"), "o"), ParamError);
  const ObjectSpec s = ParseObjectSpec(Json::parse(R"({"shape":"box","params":{"sx":1},"scale":2})"), "o");
  EXPECT_EQ(s.kind, ObjectSpec::Kind::kShape);
  EXPECT_EQ(s.scale, 2.0);
  EXPECT_THROW(ParseObjectSpec(Json::parse(R"({"shape":"box","scale":0})"), "o"), ParamError);
  EXPECT_THROW(ParseObjectSpec(Json::parse(R"({"data":"AAAA","format":"xyz"})"), "o"), ParamError);
  EXPECT_THROW(ParseObjectSpec(Json::parse(R"({"data":"!!","format":"stl"})"), "o"), ParamError);
}

TEST(WireTypesTest, FilePathsMustStayRelative) {
  EXPECT_TRUE(IsSafeRelativePath("objects/mug.stl"));
  EXPECT_TRUE(IsSafeRelativePath("./mug.stl"));
  EXPECT_FALSE(IsSafeRelativePath("/etc/passwd"));
  EXPECT_FALSE(IsSafeRelativePath("../x.stl"));
  EXPECT_FALSE(IsSafeRelativePath("objects/../../x.stl"));
  EXPECT_FALSE(IsSafeRelativePath("objects//x.stl"));
  EXPECT_FALSE(IsSafeRelativePath(""));
  EXPECT_FALSE(IsSafeRelativePath("a\\..\\b"));
  try {
    ParseObjectSpec(Json::parse(R"({"file":"../secret.stl"})"), "params.object");
    FAIL();
  } catch (const ParamError& e) {
    EXPECT_NE(std::string(e.what()).find("params.object.file"), std::string::npos);
  }
}

TEST(Base64Test, RoundTripsAllLengths) {
  std::string bytes;
  for (int n = 0; n < 40; ++n) {
    EXPECT_EQ(DecodeBase64(EncodeBase64(bytes)), bytes) << n;
    bytes.push_back(static_cast<char>(n * 37 + 11));
  }
  EXPECT_EQ(EncodeBase64("Man"), "TWFu");
  EXPECT_EQ(EncodeBase64("Ma"), "TWE=");
  EXPECT_EQ(DecodeBase64("TWE"), "Ma");  // padding optional
  EXPECT_FALSE(DecodeBase64("TW=E"));
  EXPECT_FALSE(DecodeBase64("T"));
}

}  // namespace
}  // namespace imap::protocol
